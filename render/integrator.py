"""The JIT variants' tracer: a list of pixels in, their radiance and bubble layers out.

The pixels to trace are data (an index array), not a crop window baked into the kernel, so any
set of pixels, of any size, runs the same kernel: the whole sequence compiles once. Each lane
is one pixel and loops over its own samples, keeping its sums in registers, so a pixel's value
never depends on the order threads finish in (no atomic adds) and memory follows the pixels, not
the samples.

The path tracer is Mitsuba's ``path`` (emitter sampling with multiple importance sampling where
a rough bubble can use it, none for smooth bubbles, where no surface could) written out, with
two changes. At a smooth bubble's surface the path splits: the reflection and the refraction are
both traced, each with its Fresnel share; a branch that ends at once (in the environment, on the
plate or on a light) is added there, and the path follows the other, choosing by chance only
where both meet more surfaces (another bubble, or past a merged bubble's neck). Entering or
leaving a lone convex bubble one branch always ends, so its light carries no noise from the
choice of branch; the noise left is mostly the pixel's own (its edges, the sun's glints: sharp
features that the samples' positions resolve). Mitsuba chooses one branch by its share, so a
glint of the sun seen through an internal reflection (a few per cent of paths) was speckle. And
Russian roulette plays from the second vertex on paths whose weight has fallen under a tenth
(`ROULETTE_WEIGHT`). It is written out so that the camera ray's first hit, which the path meets
anyway, also gives the layers: whether it is a bubble (the coverage) and, weighted by it, the
bubble's camera depth, its normal and its slot (looked up from the face it hit). A sample whose
first hit is the backdrop (the plate, or nothing) is not path traced: it sees the pixel's own
plate texel, which the caller adds from the plate itself (the plate fills the view texel for
pixel, so the chief ray of any point of a pixel meets that pixel's texel: with a thin lens the
plate stays as sharp as the footage it is). A path that meets the plate later (through a bubble)
takes its emission and ends there: the plate only emits, so it samples no light and traces no
shadow ray.

The layers a compositor re-plates with come from the same paths: the light of a path that
ends on the plate is that plate texel's emission times the path's weight, so the tracer keeps
the light of every other emitter (``reflect``), the weight of the plate (``transmit``: with the
water, the share the direct view's absorption leaves, so that it multiplies the plate as seen)
and, weighted by the weight's luminance, the plate coordinate the path reached first
(``stmap``: its straight-through refraction; the weaker internal reflections that reach the
plate later, elsewhere, are counted at that first coordinate too, so that one coordinate a
pixel keeps to the plate detail most of its light shows).
The bubbles a pixel's camera rays first meet are counted per slot, up to `SLOTS` distinct
bubbles a pixel, and ranked by their counts in the kernel (Cryptomatte's ranks).

Water absorbs along every path segment outside the bubbles: the tracer weights each segment
by its transmittance ``exp(-sigma t)`` (no free-flight sampling, so no extra noise), up to the
water's extent for light from the environment.

Adaptive sampling (`render.noise`): a pixel takes its samples in rounds, each a stratified set
of its own, and stops once the spread of its rounds' mean luminances says the standard error of
its mean has fallen to the target (relative to the luminance, with a floor for dark pixels).
Whole rounds keep the stratification (the first k samples of one large stratified set are no
better than independent ones), and the spread of independent rounds is an honest error for
stratified samples, which the samples' own spread overstates. The decision uses the pixel's
own samples only, so a frame re-renders identically.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from bubble_render.render.samples import PixelSamples
from bubble_render.render.shutter import Copies

__all__ = [
    "CHANNELS",
    "FEWEST_ROUNDS",
    "NOISE_FLOOR",
    "ROUND",
    "SLOTS",
    "PixelTracer",
    "TracerView",
]

#: distinct bubbles whose coverage a pixel keeps (the first met; more are rare and dropped)
SLOTS = 4
#: the tracer's channels per pixel, means over its samples: the path-traced light from the plate
#: and from everything else (``reflect``), the share of samples that saw the backdrop, the bubble
#: coverage (A) and, premultiplied by it, the depth and the normal; the plate's weight
#: (``transmit``) and, times its luminance, the plate coordinate first reached; the slot + 1 of
#: each of the pixel's bubbles (0: none) and its share of the samples; then the number of samples
#: taken
CHANNELS = (
    *("plate.R", "plate.G", "plate.B", "reflect.R", "reflect.G", "reflect.B"),
    *("backdrop", "A", "Z", "N.X", "N.Y", "N.Z"),
    *("transmit.R", "transmit.G", "transmit.B", "stmap.u", "stmap.v"),
    *(f"slot{k}" for k in range(SLOTS)),
    *(f"coverage{k}" for k in range(SLOTS)),
    "samples",
)
#: the channels a pixel sums its samples' values of (the slots are ids, counted apart)
_SUMMED = CHANNELS[: CHANNELS.index("slot0")]
#: luminance under which the noise target is absolute rather than relative
NOISE_FLOOR = 0.05
#: adaptive sampling: samples of a round (one stratified set), and the fewest rounds a pixel takes
ROUND, FEWEST_ROUNDS = 32, 2
#: Russian roulette: the path depth from which it may end a path, and the weight under which it
#: does. Where a bubble's surface splits a path in two, the path follows its internal
#: reflections, whose weights fall by the Fresnel reflectance (a few per cent) each: ending most
#: of them after the first costs little light and saves most of the depth (measured on the
#: default scene: 1.7x faster than Mitsuba's depth 5 and weight 1 at the same noise)
RUSSIAN_ROULETTE_DEPTH, ROULETTE_WEIGHT = 2, 0.1


@dataclass(frozen=True)
class TracerView:
    """What the tracer needs of the camera, the plate and the water, in Mitsuba units.

    position, forward : (3,) float
        The camera's centre and unit viewing direction (the depth layer is measured along it).
    plate_margin : int
        Texels the plate's texture has beyond the view on each side (the lens' margin).
    water_sigma : (3,) float or None
        Absorption per unit length, when the camera is in absorbing water.
    water_center, water_half : (3,) float, float
        The water's extent, a cube (light from the environment crosses the water to its side).
    """

    position: np.ndarray
    forward: np.ndarray
    plate_margin: int = 0
    water_sigma: np.ndarray | None = None
    water_center: np.ndarray | None = None
    water_half: float = 0.0


class PixelTracer:
    """Traces lists of pixels through the backdrop's scene and the bubbles' (a JIT variant set).

    Parameters
    ----------
    scene : mitsuba.Scene
        The backdrop: the sensor, the plate, the lights and the environment.
    bubbles : mitsuba.Scene
        The bubbles' mesh alone (a frame's sub-frame states laid apart in it: `Copies`).
    view : TracerView
    shape_kinds : (K,) float
        What each shape is, indexed by its registry id: 1 the bubbles' mesh, -1 the plate (the
        backdrop), 0 any other.
    max_depth : int
        Longest path, the emitter's vertex included (as Mitsuba's ``path`` counts).
    spp : int
        The most samples a pixel takes in one call (the sampler is set up for it).
    sampler : str
        The kind of sample numbers, one of `samples.KINDS`.
    plate_luminance : (h, w) float
        The plate's luminance, for the noise estimate of samples that see it.
    sample_emitters : bool
        Whether any surface can scatter other than ideally (a rough bubble): only then does
        sampling an emitter find light, and a path's vertex sample the lights. With smooth
        bubbles (a plate and lights that only emit), every path finds its light by itself.
    """

    def __init__(
        self,
        scene,
        bubbles,
        view,
        shape_kinds,
        max_depth,
        spp,
        sampler,
        plate_luminance,
        sample_emitters,
    ):
        import drjit as dr
        import mitsuba as mi

        self._dr, self._mi = dr, mi
        self.scene = scene
        self.bubbles = bubbles
        self.sensor = scene.sensors()[0]
        self.width, self.height = (int(v) for v in self.sensor.film().size())
        self.view = view
        self.max_depth = int(max_depth)
        self.spp = int(spp)
        self.sampler = sampler
        self.sample_emitters = bool(sample_emitters)
        self.shape_kinds = mi.Float(np.asarray(shape_kinds, dtype=np.float32))
        self.set_plate_luminance(plate_luminance)
        #: the bubble slot + 1 of each face of the bubbles' mesh (0: a spare face); set per frame
        self.face_slots = mi.Float(0.0)
        self._position = mi.ScalarPoint3f(*np.asarray(view.position, dtype=float))
        self._forward = mi.ScalarVector3f(*np.asarray(view.forward, dtype=float))
        # texture (u, v) of the plate, margin and all, to STMap's 0-1 over the view
        margin = view.plate_margin
        self._plate_scale = mi.ScalarVector2f(
            (self.width + 2 * margin) / self.width, (self.height + 2 * margin) / self.height
        )
        self._plate_shift = mi.ScalarVector2f(margin / self.width, margin / self.height)
        self._plate_emitter = _backdrop_emitter(scene, shape_kinds)
        self._water = view.water_sigma is not None
        if self._water:
            self._sigma = mi.ScalarColor3f(*np.asarray(view.water_sigma, dtype=float))
            center = np.asarray(view.water_center, dtype=float)
            self._box_min = mi.ScalarPoint3f(*(center - view.water_half))
            self._box_max = mi.ScalarPoint3f(*(center + view.water_half))

    def set_plate_luminance(self, plate_luminance: np.ndarray) -> None:
        """(h, w) the plate's luminance, for the noise estimate of samples that see it."""
        flat = np.ascontiguousarray(plate_luminance, np.float32).ravel()
        self.plate_luminance = self._mi.Float(flat)

    def trace(
        self,
        pixels: np.ndarray,
        seed: int,
        noise: float = 0.0,
        velocities: np.ndarray | None = None,
        spread: float = 0.0,
        copies: Copies | None = None,
        reached: np.ndarray | None = None,
    ) -> np.ndarray:
        """The `CHANNELS` of each pixel, averaged over its samples.

        Parameters
        ----------
        pixels : (n,) int
            Flat pixel indices (row * width + column).
        seed : int
            The sample seed.
        noise : float
            0: every pixel takes `spp` samples, one stratified set. Above 0, adaptive: a pixel
            takes rounds of `ROUND` stratified samples, at least `FEWEST_ROUNDS`, until the
            standard error of its mean luminance (from the spread of its rounds' means) falls
            to `noise` times the luminance (or `NOISE_FLOOR` under it), or it has `spp`.
        velocities : (k, n, 3) float, optional
            In each of the mesh's k sub-frame states (1 without `copies`), the velocity of
            the bubble each pixel sees, Mitsuba units per frame interval (needed with
            `copies`). Each sample then takes its own time, stratified over the shares of
            `spread` frame intervals of the states that reach its pixel, and its camera ray is
            moved against that bubble's motion over the time from its state's: it meets the
            geometry where that bubble would be at the sample's time (bubbles moving alike, as
            a state's neighbours do, all).
        spread : float
            Frame intervals each state's samples spread over (0: all at the state's time).
        copies : Copies, optional
            The k states' copies in the mesh (k > 1); none: the mesh holds one state.
        reached : (n, k) bool, optional
            With `copies`: the states whose bubbles each pixel can see (at least one). A pixel
            takes `spp` samples (or adaptive rounds up to them) for each, all spread over
            their times: its channels are the mean over those states alone.

        Returns
        -------
        channels : (n, len(CHANNELS)) float32
        """
        dr, mi = self._dr, self._mi
        if len(pixels) == 0:
            return np.zeros((0, len(CHANNELS)), dtype=np.float32)
        indices = mi.UInt32(_aligned(np.asarray(pixels, dtype=np.uint32)))
        adaptive = noise > 0 and self.spp >= FEWEST_ROUNDS * ROUND
        round_size = ROUND if adaptive else self.spp
        # opaque: seeds and counts are data, so a new value compiles nothing
        sampler = PixelSamples.seeded(
            self.sampler, indices, dr.opaque(mi.UInt32, seed % (1 << 32)), round_size
        )
        if reached is None:
            reached = np.ones((len(pixels), 1), dtype=bool)
        if copies is not None and (velocities is None or not reached.any(axis=1).all()):
            raise ValueError(
                "copies of the states need the bubbles' motion, and each pixel a state"
            )
        counts = reached.sum(axis=1)
        # each pixel's rounds: `spp` samples' worth for each state it sees
        most = counts * (self.spp // round_size)
        motion = None
        if velocities is not None:
            # state by state, then pixel by pixel: a sample's row is state * n + its lane
            columns = np.asarray(velocities, dtype=np.float32).reshape(-1, 3).T
            # pixel by pixel, the states it sees first: a sample's state is at lane * k + i
            states_seen = np.argsort(~reached, axis=1, kind="stable").astype(np.uint32).ravel()
            motion = (
                mi.Vector3f(*(mi.Float(_aligned(column)) for column in columns)),
                dr.opaque(mi.Float, spread),
                dr.opaque(mi.UInt32, len(pixels)),
                mi.UInt32(_aligned(states_seen)),
                mi.Float(_aligned(counts.astype(np.float32))),
            )
        most_rounds = mi.UInt32(_aligned(most.astype(np.uint32)))
        outputs = self._pixels(
            sampler,
            indices,
            dr.opaque(mi.UInt32, FEWEST_ROUNDS) if adaptive else most_rounds,
            most_rounds,
            dr.opaque(mi.Float, noise if adaptive else 0.0),
            adaptive,
            motion,
            copies,
        )
        dr.eval(*outputs.values())
        return np.stack([np.asarray(outputs[name], dtype=np.float32) for name in CHANNELS], axis=1)

    def _pixels(self, sampler, indices, fewest, most, noise, adaptive, motion=None, copies=None):
        """Each lane: one pixel's loop over its samples, in rounds of stratified sets (the
        sampler's count), at least `fewest` and at most `most` (its own; `adaptive`: stopping
        between them at the `noise` target); its `CHANNELS` by name. `motion`, (velocities,
        spread, pixels, the states each pixel sees and their count), gives each sample its own
        time, and with `copies` its state's copy (`trace`)."""
        dr, mi = self._dr, self._mi
        film_size = mi.ScalarVector2f(self.width, self.height)
        corner = mi.Point2f(mi.Float(indices % self.width), mi.Float(indices // self.width))
        plate_luminance = dr.gather(mi.Float, self.plate_luminance, indices)
        lens = self.sensor.needs_aperture_sample()
        round_size = sampler.count
        lane = dr.arange(mi.UInt32, dr.width(indices))
        states, laid_apart = 1, None
        if copies is not None:
            states = len(copies.offsets)
            columns = np.asarray(copies.offsets, dtype=np.float32).T
            # opaque: each frame's box is data, so a new one compiles nothing
            low, high = (
                mi.Point3f(*(dr.opaque(mi.Float, float(value)) for value in corner))
                for corner in (copies.low, copies.high)
            )
            laid_apart = (mi.Vector3f(*(mi.Float(column) for column in columns)), low, high)

        def body(sampler, sums, slots, luminance, rounds, active):
            this_round, means, squares = luminance
            position = (corner + sampler.next_2d()) / film_size
            aperture = sampler.next_2d() if lens else mi.Point2f(0.5)
            ray, _ = self.sensor.sample_ray_differential(0.0, 0.0, position, aperture)
            ray = mi.Ray3f(ray)
            copy = None
            if motion is not None:
                velocities, time_spread, pixels, seen, counts = motion
                # the sample's state among those its pixel sees, and where in the state's share
                # of the shutter: a fixed count's rounds take one state each (as many samples
                # for each), an adaptive round spreads over them all (its mean is the pixel's)
                moment = sampler.next_1d()
                if adaptive:
                    count = dr.gather(mi.Float, counts, lane)
                    moment *= count
                    which = dr.minimum(mi.UInt32(moment), mi.UInt32(count) - 1)
                else:
                    which = rounds
                    moment += mi.Float(which)
                state = dr.gather(mi.UInt32, seen, lane * states + which)
                velocity = dr.gather(mi.Vector3f, velocities, state * pixels + lane)
                # the geometry at the sample's time is the state's moved by velocity * time:
                # the ray moved back by as much meets it there
                ray.o -= velocity * ((moment - mi.Float(which) - 0.5) * time_spread)
                if laid_apart is not None:
                    offsets, low, high = laid_apart
                    copy = (dr.gather(mi.Vector3f, offsets, state), low, high)
            values, slot = self._sample(sampler, ray, copy)
            sums = {name: sums[name] + values[name] for name in sums}
            slots = _counted(slots, slot)
            seen = mi.luminance(
                mi.Color3f(*(values[f"plate.{c}"] + values[f"reflect.{c}"] for c in "RGB"))
            )
            this_round += seen + values["backdrop"] * plate_luminance
            sampler.advance()
            ended = sampler.index % round_size == 0
            mean = this_round / round_size
            means[ended] += mean
            squares[ended] += mean * mean
            this_round[ended] = 0.0
            rounds[ended] += 1
            done = mi.Float(rounds)
            average = means / done
            spread = dr.maximum(squares / done - average * average, 0.0)
            error = dr.sqrt(spread / dr.maximum(done - 1.0, 1.0))
            converged = (
                ended & (rounds >= fewest) & (error <= noise * dr.maximum(average, NOISE_FLOOR))
            )
            active = (rounds < most) & ~converged
            return sampler, sums, slots, (this_round, means, squares), rounds, active

        sums = {name: mi.Float(0.0) for name in _SUMMED}
        slots = tuple((mi.Float(0.0), mi.Float(0.0)) for _ in range(SLOTS))
        luminance = (mi.Float(0.0), mi.Float(0.0), mi.Float(0.0))
        state = (sampler, sums, slots, luminance, mi.UInt32(0), mi.Bool(True))
        _, sums, slots, _, rounds, _ = dr.while_loop(
            state, lambda *state: state[-1], body, label="bubble-render pixels"
        )
        samples = mi.Float(rounds * round_size)
        outputs = {name: total / samples for name, total in sums.items()}
        for k, (slot, count) in enumerate(_by_coverage(slots)):
            outputs[f"slot{k}"] = slot
            outputs[f"coverage{k}"] = count / samples
        outputs["samples"] = samples
        return outputs

    def _kind(self, hit, active=True):
        """1 where `hit` is the bubbles' mesh, -1 the backdrop, 0 any other shape."""
        dr, mi = self._dr, self._mi
        identity = dr.reinterpret_array(mi.UInt32, hit.shape)
        return dr.gather(mi.Float, self.shape_kinds, identity, hit.is_valid() & active)

    def _intersect(self, ray, copy, active, backdrop=True, coherent=False):
        """The preliminary hit of `ray`: the nearer of the bubbles' and (with `backdrop`) the
        backdrop's. `copy`, (offset, low, high), is the sample's state's copy of the bubbles
        (`Copies`): the ray, clipped to the bubbles' box, is moved by the offset to meet that
        copy alone; None: the mesh holds one state, where the bubbles are."""
        dr, mi = self._dr, self._mi
        active = mi.Bool(active)
        bubble_ray, start, inside = mi.Ray3f(ray), mi.Float(0.0), active
        if copy is not None:
            offset, low, high = copy
            inverse = dr.rcp(ray.d)
            near, far = (low - ray.o) * inverse, (high - ray.o) * inverse
            start = dr.maximum(dr.max(dr.minimum(near, far)), 0.0)
            end = dr.minimum(dr.min(dr.maximum(near, far)), ray.maxt)
            inside = active & (end > start)
            bubble_ray.o = ray(start) + offset
            bubble_ray.maxt = end - start
        hit = self.bubbles.ray_intersect_preliminary(bubble_ray, coherent, inside)
        hit.t = dr.select(inside & hit.is_valid(), hit.t + start, dr.inf)
        if not backdrop:
            return hit
        behind = mi.Ray3f(ray)
        behind.maxt = dr.select(hit.is_valid(), hit.t, ray.maxt)
        nearer = self.scene.ray_intersect_preliminary(behind, coherent, active)
        return dr.select(nearer.is_valid(), nearer, hit)

    def _surface(self, hit, ray, copy, active):
        """The surface interaction of `ray` at its preliminary `hit` (`_intersect`), where
        the bubbles are (not their `copy`)."""
        dr, mi = self._dr, self._mi
        if copy is None:
            return hit.compute_surface_interaction(ray, mi.RayFlags.All, active)
        offset = dr.select(self._kind(hit, active) > 0, copy[0], 0.0)
        moved = mi.Ray3f(ray)
        moved.o = ray.o + offset
        si = hit.compute_surface_interaction(moved, mi.RayFlags.All, active)
        si.p -= offset
        return si

    def _water_distance(self, origin, direction):
        """Distance from `origin` (inside the water) along `direction` to the cube's side."""
        dr = self._dr
        inverse = dr.rcp(direction)
        exits = dr.maximum((self._box_min - origin) * inverse, (self._box_max - origin) * inverse)
        return dr.maximum(dr.min(exits), 0.0)

    def _absorbed(self, weight, distance, in_water):
        """`weight` times the water's transmittance over `distance` where `in_water`."""
        dr, mi = self._dr, self._mi
        if not self._water:
            return weight
        return dr.select(in_water, weight * mi.Spectrum(dr.exp(-self._sigma * distance)), weight)

    def _sample(self, sampler, ray, copy):
        """One camera sample, its rays meeting the bubbles of its state's `copy` (`_intersect`):
        its values by `CHANNELS` name (the averaged ones), and the slot + 1 of the bubble its
        camera ray first meets (0: none)."""
        dr, mi = self._dr, self._mi
        first = self._intersect(ray, copy, True, coherent=True)
        kind = self._kind(first)
        slot = dr.gather(mi.Float, self.face_slots, first.prim_index, kind > 0)
        bubble = first.is_valid() & (slot > 0)
        backdrop = ~first.is_valid() | (kind < 0)
        # the first hit's shading normal comes from the path's own first vertex
        light, normal = self._path(sampler, ray, first, ~backdrop, copy)
        coverage = dr.select(bubble, 1.0, 0.0)
        depth = dr.select(bubble, first.t * dr.dot(ray.d, self._forward), 0.0)
        values = {
            "backdrop": dr.select(backdrop, 1.0, 0.0),
            "A": coverage,
            "Z": coverage * depth,
            "N.X": coverage * normal.x,
            "N.Y": coverage * normal.y,
            "N.Z": coverage * normal.z,
        }
        for name in ("plate", "reflect", "transmit"):
            for index, channel in enumerate("RGB"):
                values[f"{name}.{channel}"] = light[name][index]
        values["stmap.u"], values["stmap.v"] = light["stmap"].x, light["stmap"].y
        return values, dr.select(bubble, slot, 0.0)

    def _reached_plate(self, lights, weight, uv, on_plate, distance, sampled=False):
        """`lights` with a path's arrival on the plate at texture `uv`, with `weight`, where
        `on_plate`; `distance` from the camera to the point (the water's direct view there).
        `sampled`: the arrival of an emitter sample, whose point on the plate is the light's
        sample rather than where the path goes, so it is never the path's first."""
        dr, mi = self._dr, self._mi
        if self._water:
            # the plate emits what the direct view's absorption takes back: its weight as seen
            weight = weight * mi.Spectrum(dr.exp(self._sigma * distance))
        weight = dr.select(on_plate, weight, 0.0)
        coordinate = mi.Point2f(uv) * self._plate_scale - self._plate_shift
        # each arrival counts at the coordinate of the path's first: its straight-through
        # refraction, which holds most of the plate's weight. An internal reflection reaches
        # the plate a few per cent as bright, far from it, and its own coordinate would pull
        # the mean away from where the pixel's plate detail is
        if not sampled:
            first = on_plate & ~lights["arrived"]
            lights["first_coordinate"] = dr.select(first, coordinate, lights["first_coordinate"])
            lights["arrived"] = lights["arrived"] | on_plate
        counted = dr.select(lights["arrived"], lights["first_coordinate"], coordinate)
        lights["transmit"] += weight
        lights["stmap"] += mi.luminance(weight) * counted
        return lights

    def _arrive(self, lights, ray, hit, throughput, in_water, active, copy, previous=None):
        """A path's arrival along `ray` at its preliminary `hit` (`_intersect` with `copy`):
        the surface interaction there and its kind, the `throughput` the water leaves over the
        segment, and `lights` with the
        light of an emitter there (the environment where it hit nothing) and, on the plate, its
        weight and coordinate. `previous` (the last vertex, the pdf of the direction it took and
        whether that was ideal) weighs the light against emitter sampling's chance of it."""
        dr, mi = self._dr, self._mi
        scene = self.scene
        si = self._surface(hit, ray, copy, active)
        if self._water:
            segment = dr.select(si.is_valid(), si.t, self._water_distance(ray.o, ray.d))
            throughput = self._absorbed(throughput, segment, in_water)
        kind = self._kind(si, active)
        on_plate = active & (kind < 0)
        weight = throughput
        if previous is not None:
            vertex, pdf, delta = previous
            emitted = mi.DirectionSample3f(scene, si, vertex)
            emitter_pdf = scene.pdf_emitter_direction(vertex, emitted, active & ~delta)
            weight = throughput * dr.select(delta, 1.0, _power_heuristic(pdf, emitter_pdf))
        # selected, not multiplied: a lane that did not arrive may hold any weight
        light = dr.select(active, weight * si.emitter(scene).eval(si, active), 0.0)
        lights["plate"] += dr.select(on_plate, light, 0.0)
        lights["reflect"] += dr.select(on_plate, 0.0, light)
        lights = self._reached_plate(
            lights, weight, si.uv, on_plate, dr.norm(si.p - self._position)
        )
        return si, kind, throughput, lights

    def _scatter(self, sampler, si, bsdf, crossing, active, copy):
        """The path's next step from `si`, and the branch that ends there.

        Returns
        -------
        followed : (ray, hit, sample, weight, crosses)
            The ray the path follows, its preliminary hit, the BSDF sample and its weight, and
            where it crosses the water's boundary (a transmission where `crossing`).
        ended : (ray, hit, weight, crosses, ends) or None
            The other branch, to be added now where `ends`; None where no surface can split
            (rough bubbles).

        At an ideal dielectric (a smooth bubble's surface) both branches are traced instead of
        one chosen by chance: the reflection with its Fresnel reflectance, the refraction with
        its transmittance (times eta squared: radiance crossing an interface). A branch that
        ends at once (in the environment, on the plate or on a light) is added where it ends and
        the path follows the other; where both meet more surfaces (another bubble, or past a
        merged bubble's neck) the path takes one, by chance in proportion to its weight. Entering or
        leaving a lone convex bubble one branch always ends. At any other surface the BSDF
        samples one direction as usual."""
        dr, mi = self._dr, self._mi
        context = mi.BSDFContext()
        choice, direction = sampler.next_1d(), sampler.next_2d()
        if self.sample_emitters:
            # rough bubbles: no surface of the scene is an ideal dielectric
            sample, weight = bsdf.sample(context, si, choice, direction, active)
            ray = si.spawn_ray(si.to_world(sample.wo))
            hit = self._intersect(ray, copy, active)
            crosses = crossing & mi.has_flag(sample.sampled_type, mi.BSDFFlags.Transmission)
            return (ray, hit, sample, weight, crosses), None
        flags = bsdf.flags()
        split = active & mi.has_flag(flags, mi.BSDFFlags.DeltaReflection)
        split &= mi.has_flag(flags, mi.BSDFFlags.DeltaTransmission)
        # the dielectric reflects for a sample at or under its Fresnel reflectance, and refracts
        # above it (unless the reflection is total: then there is no second branch)
        one, one_weight = bsdf.sample(context, si, dr.select(split, 0.0, choice), direction, active)
        other, other_weight = bsdf.sample(context, si, 1.0, direction, split)
        split &= mi.has_flag(other.sampled_type, mi.BSDFFlags.Transmission)
        one_weight = dr.select(split, one_weight * one.pdf, one_weight)
        other_weight = dr.select(split, other_weight * other.pdf, 0.0)
        one_ray = si.spawn_ray(si.to_world(one.wo))
        other_ray = si.spawn_ray(si.to_world(other.wo))
        one_hit = self._intersect(one_ray, copy, active)
        other_hit = self._intersect(other_ray, copy, split)
        # every surface but a bubble's only emits (the plate, the lights' black mirrors)
        one_ends = ~one_hit.is_valid() | (self._kind(one_hit, active) <= 0)
        other_ends = ~other_hit.is_valid() | (self._kind(other_hit, split) <= 0)
        both_go_on = split & ~one_ends & ~other_ends
        total = dr.max(one_weight) + dr.max(other_weight)
        chance = dr.select(both_go_on & (total > 0), dr.max(one_weight) / total, 1.0)
        follow_other = split & ((one_ends & ~other_ends) | (both_go_on & (choice >= chance)))
        # the sampler's numbers are under 1, so a branch is followed only with a chance above 0
        followed_chance = dr.select(both_go_on & follow_other, 1.0 - chance, chance)
        one_crosses = crossing & mi.has_flag(one.sampled_type, mi.BSDFFlags.Transmission)
        followed = (
            dr.select(follow_other, other_ray, one_ray),
            dr.select(follow_other, other_hit, one_hit),
            dr.select(follow_other, other, one),
            dr.select(follow_other, other_weight, one_weight) / followed_chance,
            dr.select(follow_other, crossing, one_crosses),
        )
        ended = (
            dr.select(follow_other, one_ray, other_ray),
            dr.select(follow_other, one_hit, other_hit),
            dr.select(follow_other, one_weight, other_weight),
            dr.select(follow_other, one_crosses, crossing),
            split & dr.select(follow_other, one_ends, other_ends),
        )
        return followed, ended

    def _path(self, sampler, ray, first, active, copy):
        """The light along the path of camera `ray`, whose preliminary first hit is `first`
        (the bubbles of `copy`, `_intersect`):
        ``plate`` (its emission reached), ``reflect`` (every other emitter's), ``transmit``
        (the plate's weight) and ``stmap`` (the plate coordinate the path first reached,
        times that weight's luminance); and the shading normal at the first hit (0 where the
        path is not `active`)."""
        dr, mi = self._dr, self._mi

        def body(sampler, ray, hit, lights, throughput, eta, depth, previous, state):
            previous_pdf, previous_delta, in_water, first_normal, active = state
            last = (previous, previous_pdf, previous_delta) if self.sample_emitters else None
            si, kind, throughput, lights = self._arrive(
                lights, ray, hit, throughput, in_water, active, copy, last
            )
            first_normal[active & (depth == 0)] = si.sh_frame.n
            # only a bubble scatters: the plate and the lights only emit, so a path ends on them
            active_next = active & si.is_valid() & (kind > 0) & (depth + 1 < self.max_depth)
            bsdf = si.bsdf(ray)
            if self.sample_emitters:
                lights = self._emitter_sample(
                    sampler, si, bsdf, throughput, lights, active_next, copy
                )
            crossing = active_next  # at a bubble's surface, whose transmission crosses the water
            followed, ended = self._scatter(sampler, si, bsdf, crossing, active_next, copy)
            if ended is not None:
                end_ray, end_hit, end_weight, end_crosses, ends = ended
                lights = self._arrive(
                    lights,
                    end_ray,
                    end_hit,
                    throughput * end_weight,
                    in_water ^ end_crosses,
                    ends,
                    copy,
                )[3]
            # the next vertex
            ray, hit, scattered, scattered_weight, crosses = followed
            throughput *= scattered_weight
            eta *= scattered.eta
            in_water = in_water ^ crosses
            previous = mi.Interaction3f(si)
            previous_pdf = scattered.pdf
            previous_delta = mi.has_flag(scattered.sampled_type, mi.BSDFFlags.Delta)
            depth[si.is_valid()] += 1
            # Russian roulette: a path whose weight (undoing eta squared: radiance that went in
            # through a bubble's surface comes out again) has fallen under ROULETTE_WEIGHT goes
            # on with the chance of its share of it, and ROULETTE_WEIGHT after
            largest = dr.max(throughput)
            survival = dr.minimum(largest * eta * eta / ROULETTE_WEIGHT, 1.0)
            roulette = depth >= RUSSIAN_ROULETTE_DEPTH
            survives = sampler.next_1d() < survival
            throughput[roulette] *= dr.rcp(survival)
            active = active_next & (~roulette | survives) & (largest != 0)
            state = (previous_pdf, previous_delta, in_water, first_normal, active)
            return sampler, ray, hit, lights, throughput, eta, depth, previous, state

        camera = dr.zeros(mi.Interaction3f)  # as the previous vertex: a delta "BSDF"
        camera.p = ray.o
        state = (
            mi.Float(1.0),
            mi.Bool(True),
            mi.Bool(self._water),
            mi.Vector3f(0.0),
            mi.Bool(active),
        )
        lights = {
            "plate": mi.Spectrum(0.0),
            "reflect": mi.Spectrum(0.0),
            "transmit": mi.Spectrum(0.0),
            "stmap": mi.Point2f(0.0),
            "first_coordinate": mi.Point2f(0.0),
            "arrived": mi.Bool(False),
        }
        initial = (
            sampler,
            mi.Ray3f(ray),
            first,
            lights,
            mi.Spectrum(1.0),
            mi.Float(1.0),
            mi.UInt32(0),
            camera,
            state,
        )
        result = dr.while_loop(
            initial,
            lambda *state: state[-1][-1],
            body,
            label="bubble-render path",
            max_iterations=self.max_depth,
        )
        _, _, _, lights, *_, (_, _, _, first_normal, _) = result
        return lights, first_normal

    def _emitter_sample(self, sampler, si, bsdf, throughput, lights, active, copy):
        """`lights` with the light reached by sampling an emitter from `si` (a vertex among
        the bubbles of `copy`), with its multiple importance weight against the BSDF's
        sampling of it."""
        dr, mi = self._dr, self._mi
        scene = self.scene
        sample = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
        direction, light = scene.sample_emitter_direction(si, sampler.next_2d(), False, sample)
        shadow = si.spawn_ray_to(direction.p)
        blocked = scene.ray_test(shadow, sample)
        blocked |= self._intersect(shadow, copy, sample & ~blocked, backdrop=False).is_valid()
        sample &= (direction.pdf != 0) & ~blocked
        reach = direction.dist
        if self._water:
            reach = dr.minimum(reach, self._water_distance(si.p, direction.d))
        value, bsdf_pdf = bsdf.eval_pdf(mi.BSDFContext(), si, si.to_local(direction.d), active)
        mis = dr.select(direction.delta, 1.0, _power_heuristic(direction.pdf, bsdf_pdf))
        weight = self._absorbed(throughput * value * mis, reach, mi.Bool(True))
        weight = dr.select(sample, weight, 0.0)
        emitter = dr.reinterpret_array(mi.UInt32, direction.emitter)
        on_plate = sample & (emitter == self._plate_emitter)
        light = weight * light
        lights["plate"] += dr.select(on_plate, light, 0.0)
        lights["reflect"] += dr.select(on_plate, 0.0, light)
        return self._reached_plate(
            lights,
            weight * dr.rcp(dr.maximum(direction.pdf, 1e-30)),
            direction.uv,
            on_plate,
            dr.norm(direction.p - self._position),
            sampled=True,
        )


#: bytes the pixel list is aligned to: drjit reads a numpy array in place, and bakes whether
#: its address is aligned into the kernel's vector loads (a second kernel otherwise)
ALIGNMENT = 64


def _aligned(values: np.ndarray) -> np.ndarray:
    """A copy of the 1-D `values` whose first element's address is `ALIGNMENT`-aligned."""
    spare = ALIGNMENT // values.itemsize
    buffer = np.empty(len(values) + spare, dtype=values.dtype)
    start = (-buffer.ctypes.data % ALIGNMENT) // values.itemsize
    aligned = buffer[start : start + len(values)]
    aligned[:] = values
    return aligned


def _by_coverage(slots):
    """`slots` ((slot + 1, count) pairs) most counted first, equal counts by slot, empty pairs
    last: the order of `cryptomatte.ranked`, by exchanging neighbours (a sorting network)."""
    import drjit as dr

    ordered = list(slots)
    for end in range(len(ordered) - 1, 0, -1):
        for k in range(end):
            (slot, count), (next_slot, next_count) = ordered[k], ordered[k + 1]
            ahead = (next_count > count) | ((next_count == count) & (next_slot < slot))
            ordered[k] = (dr.select(ahead, next_slot, slot), dr.select(ahead, next_count, count))
            ordered[k + 1] = (
                dr.select(ahead, slot, next_slot),
                dr.select(ahead, count, next_count),
            )
    return ordered


def _counted(slots, slot):
    """`slots` ((slot + 1, count) pairs, filled in order) with one more sample of `slot`
    (0: no bubble): added to its pair, or to the first free one; dropped when none is free."""
    import drjit as dr

    placed = slot <= 0
    counted = []
    for held, count in slots:
        here = ~placed & ((held == slot) | (held == 0))
        counted.append((dr.select(here, slot, held), dr.select(here, count + 1.0, count)))
        placed |= here
    return tuple(counted)


def registry_id(pointer) -> int:
    """The registry id of one shape or emitter (a `mi.ShapePtr` or `mi.EmitterPtr` of width 1):
    the number a JIT variant's rays carry for it."""
    import drjit as dr
    import mitsuba as mi

    identity: Any = dr.reinterpret_array(mi.UInt32, pointer)  # typed as object in drjit's stubs
    return int(identity[0])


def _backdrop_emitter(scene, shape_kinds) -> int:
    """The registry id of the backdrop's (the plate's) emitter; 0 when it has none."""
    import mitsuba as mi

    for shape in scene.shapes():
        key = registry_id(mi.ShapePtr(shape))
        if shape_kinds[key] < 0 and shape.emitter() is not None:
            return registry_id(mi.EmitterPtr(shape.emitter()))
    return 0


def _power_heuristic(first_pdf, second_pdf):
    """The power heuristic's weight of the technique that has `first_pdf`."""
    import drjit as dr

    first, second = first_pdf * first_pdf, second_pdf * second_pdf
    return dr.detach(dr.select(first > 0, first / (first + second), 0.0), True)
