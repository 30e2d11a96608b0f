"""The JIT variants' tracer: a list of pixels in, their radiance and bubble layers out.

The pixels to trace are data (an index array), not a crop window baked into the kernel, so any
set of pixels, of any size, runs the same kernel: the whole sequence compiles once. Each lane
is one pixel and loops over its own samples, keeping its sums in registers, so a pixel's value
never depends on the order threads finish in (no atomic adds) and memory follows the pixels, not
the samples.

The path tracer is Mitsuba's ``path`` (Russian roulette from depth 5; emitter sampling with
multiple importance sampling where a rough bubble can use it, none for smooth bubbles, where no
surface could) written out, so that the camera ray's first hit, which the path
meets anyway, also gives the layers: whether it is a bubble (the coverage) and, weighted by it,
the bubble's camera depth, its normal and its slot (looked up from the face it hit). A sample
whose first hit is the backdrop (the plate, or nothing) is not path traced: it sees the
pixel's own plate texel, which the caller adds from the plate itself (the plate fills the
view texel for pixel, so the chief ray of any point of a pixel meets that pixel's texel: with a
thin lens the plate stays as sharp as the footage it is). A path that meets the plate later
(through a bubble) takes its emission and ends there: the plate only emits, so it samples no
light and traces no shadow ray.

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

import numpy as np

from bubble_render.render.samples import PixelSamples

__all__ = ["CHANNELS", "FEWEST_ROUNDS", "NOISE_FLOOR", "ROUND", "PixelTracer", "TracerView"]

#: the tracer's channels per pixel, in order: the path-traced radiance (R, G, B), the share of
#: samples that saw the backdrop, the bubble coverage (A) and, premultiplied by it, the depth, the
#: normal and the slot + 1; then the number of samples the pixel took
CHANNELS = ("R", "G", "B", "backdrop", "A", "Z", "N.X", "N.Y", "N.Z", "slot", "samples")
#: luminance under which the noise target is absolute rather than relative
NOISE_FLOOR = 0.05
#: adaptive sampling: samples of a round (one stratified set), and the fewest rounds a pixel takes
ROUND, FEWEST_ROUNDS = 32, 2
#: path depth from which Russian roulette may end a path (Mitsuba's default)
RUSSIAN_ROULETTE_DEPTH = 5


@dataclass(frozen=True)
class TracerView:
    """What the tracer needs of the camera and the water, in Mitsuba units.

    forward : (3,) float
        Unit viewing direction (the depth layer is measured along it).
    water_sigma : (3,) float or None
        Absorption per unit length, when the camera is in absorbing water.
    water_center, water_half : (3,) float, float
        The water's extent, a cube (light from the environment crosses the water to its side).
    """

    forward: np.ndarray
    water_sigma: np.ndarray | None = None
    water_center: np.ndarray | None = None
    water_half: float = 0.0


class PixelTracer:
    """Traces lists of pixels through one Mitsuba scene (a JIT variant set).

    Parameters
    ----------
    scene : mitsuba.Scene
        The scene: its sensor, its shapes, its emitters.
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
        self, scene, view, shape_kinds, max_depth, spp, sampler, plate_luminance, sample_emitters
    ):
        import drjit as dr
        import mitsuba as mi

        self._dr, self._mi = dr, mi
        self.scene = scene
        self.sensor = scene.sensors()[0]
        self.width, self.height = (int(v) for v in self.sensor.film().size())
        self.view = view
        self.max_depth = int(max_depth)
        self.spp = int(spp)
        self.sampler = sampler
        self.sample_emitters = bool(sample_emitters)
        self.shape_kinds = mi.Float(np.asarray(shape_kinds, dtype=np.float32))
        self.plate_luminance = mi.Float(np.ascontiguousarray(plate_luminance, np.float32).ravel())
        #: the bubble slot + 1 of each face of the bubbles' mesh (0: a spare face); set per frame
        self.face_slots = mi.Float(0.0)
        self._forward = mi.ScalarVector3f(*np.asarray(view.forward, dtype=float))
        self._water = view.water_sigma is not None
        if self._water:
            self._sigma = mi.ScalarColor3f(*np.asarray(view.water_sigma, dtype=float))
            center = np.asarray(view.water_center, dtype=float)
            self._box_min = mi.ScalarPoint3f(*(center - view.water_half))
            self._box_max = mi.ScalarPoint3f(*(center + view.water_half))

    def trace(self, pixels: np.ndarray, seed: int, noise: float = 0.0) -> np.ndarray:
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

        Returns
        -------
        channels : (n, len(CHANNELS)) float32
        """
        dr, mi = self._dr, self._mi
        if len(pixels) == 0:
            return np.zeros((0, len(CHANNELS)), dtype=np.float32)
        indices = mi.UInt32(np.asarray(pixels, dtype=np.uint32))
        adaptive = noise > 0 and self.spp >= FEWEST_ROUNDS * ROUND
        round_size = ROUND if adaptive else self.spp
        # opaque: seeds and counts are data, so a new value compiles nothing
        sampler = PixelSamples.seeded(
            self.sampler, indices, dr.opaque(mi.UInt32, seed % (1 << 32)), round_size
        )
        rounds = self.spp // round_size
        outputs = self._pixels(
            sampler,
            indices,
            dr.opaque(mi.UInt32, FEWEST_ROUNDS if adaptive else rounds),
            dr.opaque(mi.UInt32, rounds),
            dr.opaque(mi.Float, noise if adaptive else 0.0),
        )
        dr.eval(*outputs)
        return np.stack([np.asarray(channel) for channel in outputs], axis=1).astype(np.float32)

    def _pixels(self, sampler, indices, fewest, most, noise):
        """Each lane: one pixel's loop over its samples, in rounds of stratified sets (the
        sampler's count); the channels' means and the number of samples."""
        dr, mi = self._dr, self._mi
        film_size = mi.ScalarVector2f(self.width, self.height)
        corner = mi.Point2f(mi.Float(indices % self.width), mi.Float(indices // self.width))
        plate_luminance = dr.gather(mi.Float, self.plate_luminance, indices)
        lens = self.sensor.needs_aperture_sample()
        round_size = sampler.count

        def body(sampler, sums, luminance, rounds, active):
            this_round, means, squares = luminance
            position = (corner + sampler.next_2d()) / film_size
            aperture = sampler.next_2d() if lens else mi.Point2f(0.5)
            ray, _ = self.sensor.sample_ray_differential(0.0, 0.0, position, aperture)
            values = self._sample(sampler, mi.Ray3f(ray))
            sums = tuple(total + value for total, value in zip(sums, values, strict=True))
            seen = mi.luminance(mi.Color3f(values[0], values[1], values[2]))
            this_round += seen + values[3] * plate_luminance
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
            return sampler, sums, (this_round, means, squares), rounds, active

        sums = tuple(mi.Float(0.0) for _ in range(len(CHANNELS) - 1))
        luminance = (mi.Float(0.0), mi.Float(0.0), mi.Float(0.0))
        state = (sampler, sums, luminance, mi.UInt32(0), mi.Bool(True))
        _, sums, _, rounds, _ = dr.while_loop(
            state, lambda *state: state[-1], body, label="bubble-render pixels"
        )
        samples = mi.Float(rounds * round_size)
        return [total / samples for total in sums] + [samples]

    def _kind(self, hit, active=True):
        """1 where `hit` is the bubbles' mesh, -1 the backdrop, 0 any other shape."""
        dr, mi = self._dr, self._mi
        identity = dr.reinterpret_array(mi.UInt32, hit.shape)
        return dr.gather(mi.Float, self.shape_kinds, identity, hit.is_valid() & active)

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

    def _sample(self, sampler, ray):
        """One camera sample: [R, G, B, backdrop, A, Z A, N A (3), slot A]."""
        dr, mi = self._dr, self._mi
        first = self.scene.ray_intersect_preliminary(ray, coherent=True)
        hit = first.compute_surface_interaction(ray, mi.RayFlags.All)
        kind = self._kind(hit)
        slot = dr.gather(mi.Float, self.face_slots, hit.prim_index, kind > 0)
        bubble = hit.is_valid() & (slot > 0)
        backdrop = ~hit.is_valid() | (kind < 0)
        radiance = self._path(sampler, ray, first, ~backdrop)
        coverage = dr.select(bubble, 1.0, 0.0)
        depth = dr.select(bubble, hit.t * dr.dot(ray.d, self._forward), 0.0)
        normal = hit.sh_frame.n
        return (
            radiance.x,
            radiance.y,
            radiance.z,
            dr.select(backdrop, 1.0, 0.0),
            coverage,
            coverage * depth,
            coverage * normal.x,
            coverage * normal.y,
            coverage * normal.z,
            coverage * slot,
        )

    def _path(self, sampler, ray, first, active):
        """Radiance along the path of camera `ray`, whose preliminary first hit is `first`."""
        dr, mi = self._dr, self._mi
        scene = self.scene
        context = mi.BSDFContext()

        def body(sampler, ray, hit, radiance, throughput, eta, depth, previous, state):
            previous_pdf, previous_delta, in_water, active = state
            si = hit.compute_surface_interaction(ray, mi.RayFlags.All, active)
            if self._water:
                segment = dr.select(si.is_valid(), si.t, self._water_distance(ray.o, ray.d))
                throughput = self._absorbed(throughput, segment, in_water)
            # light reached by the path itself, weighed against emitter sampling's chance of it
            emitter = si.emitter(scene)
            if self.sample_emitters:
                emitted = mi.DirectionSample3f(scene, si, previous)
                emitter_pdf = scene.pdf_emitter_direction(
                    previous, emitted, active & ~previous_delta
                )
                weight = dr.select(previous_delta, 1.0, _power_heuristic(previous_pdf, emitter_pdf))
                radiance += throughput * weight * emitter.eval(si, active)
            else:
                radiance += throughput * emitter.eval(si, active)
            # the backdrop only emits: a path ends on it
            kind = self._kind(si, active)
            active_next = active & si.is_valid() & (kind >= 0) & (depth + 1 < self.max_depth)
            bsdf = si.bsdf(ray)
            if self.sample_emitters:
                radiance, scattered, scattered_weight = self._emitter_sample(
                    sampler, si, bsdf, throughput, radiance, active_next
                )
            else:
                scattered, scattered_weight = bsdf.sample(
                    context, si, sampler.next_1d(), sampler.next_2d(), active_next
                )
            # the next vertex
            ray = si.spawn_ray(si.to_world(scattered.wo))
            throughput *= scattered_weight
            eta *= scattered.eta
            crossed = active_next & (kind > 0)
            crossed &= mi.has_flag(scattered.sampled_type, mi.BSDFFlags.Transmission)
            in_water = in_water ^ crossed
            previous = mi.Interaction3f(si)
            previous_pdf = scattered.pdf
            previous_delta = mi.has_flag(scattered.sampled_type, mi.BSDFFlags.Delta)
            depth[si.is_valid()] += 1
            # Russian roulette, as Mitsuba's path tracer plays it
            largest = dr.max(throughput)
            survival = dr.minimum(largest * eta * eta, 0.95)
            roulette = depth >= RUSSIAN_ROULETTE_DEPTH
            survives = sampler.next_1d() < survival
            throughput[roulette] *= dr.rcp(survival)
            active = active_next & (~roulette | survives) & (largest != 0)
            hit = scene.ray_intersect_preliminary(ray, coherent=False, active=active)
            state = (previous_pdf, previous_delta, in_water, active)
            return sampler, ray, hit, radiance, throughput, eta, depth, previous, state

        camera = dr.zeros(mi.Interaction3f)  # as the previous vertex: a delta "BSDF"
        camera.p = ray.o
        state = (mi.Float(1.0), mi.Bool(True), mi.Bool(self._water), mi.Bool(active))
        initial = (
            sampler,
            mi.Ray3f(ray),
            first,
            mi.Spectrum(0.0),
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
        return result[3]

    def _emitter_sample(self, sampler, si, bsdf, throughput, radiance, active):
        """Light reached by sampling an emitter from `si`, added to `radiance` with its
        multiple importance weight; and the BSDF's own sample, the path's next direction."""
        dr, mi = self._dr, self._mi
        scene = self.scene
        sample = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
        direction, light = scene.sample_emitter_direction(si, sampler.next_2d(), True, sample)
        sample &= direction.pdf != 0
        if self._water:
            reach = dr.minimum(direction.dist, self._water_distance(si.p, direction.d))
            light = self._absorbed(light, reach, mi.Bool(True))
        value, bsdf_pdf, scattered, scattered_weight = bsdf.eval_pdf_sample(
            mi.BSDFContext(),
            si,
            si.to_local(direction.d),
            sampler.next_1d(),
            sampler.next_2d(),
            active,
        )
        weight = dr.select(direction.delta, 1.0, _power_heuristic(direction.pdf, bsdf_pdf))
        radiance[sample] += throughput * value * light * weight
        return radiance, scattered, scattered_weight


def _power_heuristic(first_pdf, second_pdf):
    """The power heuristic's weight of the technique that has `first_pdf`."""
    import drjit as dr

    first, second = first_pdf * first_pdf, second_pdf * second_pdf
    return dr.detach(dr.select(first > 0, first / (first + second), 0.0), True)
