"""How a frame's pixels are traced: one strategy per kind of Mitsuba variant.

Both take what the bubbles can reach on screen (a `footprint.Footprint`) and give the same
thing, a `TracedState`: those pixels' frame channels, the bubbles their camera rays first met
and the samples each took, which `SequenceRenderer` averages over the frame's sub-frame states.

- `JitTracing` (llvm, cuda): the pixel tracer (`integrator.PixelTracer`) over the flat indices
  of the pixels whose rays can meet a bubble's bounding sphere, one kernel for any footprint,
  every sub-frame state in one launch (the states laid apart in the mesh: `shutter.Copies`).
- `ScalarTracing` (scalar_rgb), one state at a time, where a Python integrator would run once
  per sample: each merged rectangle of the footprint is a film crop (a new crop compiles
  nothing in scalar), rendered by Mitsuba's own integrators in passes: the beauty; the same
  samples over a black, a white and a (u, v, 1) plate, which the light is linear in; the
  coverage; the layers from one-sample AOV renders.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from bubble_render.render.camera import pixel_cosines
from bubble_render.render.cryptomatte import ranked
from bubble_render.render.footprint import (
    Footprint,
    Pinhole,
    footprint_pixels,
    merged_rectangles,
    pixel_owners,
)
from bubble_render.render.integrator import CHANNELS, SLOTS, PixelTracer
from bubble_render.render.shutter import Copies

__all__ = [
    "AOV_SAMPLES",
    "CROP_SENSORS",
    "FRAME_CHANNELS",
    "LUMINANCE",
    "JitTracing",
    "ScalarTracing",
    "StateMotion",
    "TracedState",
]

#: a frame's channels: radiance; coverage; premultiplied by it, depth and normal; the light
#: that does not come from the plate, the plate's weight and, times that weight's luminance, the
#: plate coordinate reached (`integrator` tells how)
FRAME_CHANNELS = (
    *("R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"),
    *("reflect.R", "reflect.G", "reflect.B", "transmit.R", "transmit.G", "transmit.B"),
    *("stmap.u", "stmap.v"),
)
#: Rec.709 luminance weights of linear R, G, B
LUMINANCE = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
#: crop sensors the scalar variant keeps at most
CROP_SENSORS = 64
#: one-sample AOV renders the scalar variant takes a pixel's depth, normal and bubbles from
AOV_SAMPLES = 8

Crop = tuple[int, int, int, int]


class TracedState(NamedTuple):
    """The pixels one sub-frame state traced.

    pixels : (n,) int
        Flat indices (row * width + column), each once.
    frame : (n, len(FRAME_CHANNELS)) float
        Their frame channels, averaged over each pixel's samples (depth in Mitsuba units).
    slots : (n, SLOTS) int
        The bubbles their camera rays first met, as slot + 1 (0: none), highest coverage first.
    coverage : (n, SLOTS) float32
        The share of the samples that met each slot.
    samples : (n,) float32 or float
        The samples each pixel took.
    """

    pixels: np.ndarray
    frame: np.ndarray
    slots: np.ndarray
    coverage: np.ndarray
    samples: np.ndarray | float


class StateMotion(NamedTuple):
    """How a sub-frame state's bubbles move while its samples are taken.

    velocities : (N, 3) float
        Each bubble's, in the camera's (Mitsuba's) units per frame interval.
    spread : float
        Frame intervals the state's samples spread over, about its own time.
    """

    velocities: np.ndarray
    spread: float


#: the plate emitter's texels among the scene's parameters
PLATE_TEXELS = "plate.emitter.radiance.data"


class JitTracing:
    """The JIT variants' strategy: the pixel tracer over the footprint's pixels.

    Parameters
    ----------
    tracer : PixelTracer
    seen_plate : (h, w, 3) float32
        The plate as the view sees it: what a sample that met no bubble shows.
    noise : float
        Adaptive sampling's target (`render.noise`); 0 for a fixed count.
    camera : Pinhole
        The camera the footprint's spheres are seen with (Mitsuba units).
    """

    def __init__(self, tracer: PixelTracer, seen_plate: np.ndarray, noise: float, camera: Pinhole):
        self._tracer = tracer
        self._seen_plate = seen_plate.reshape(-1, 3)
        self._noise = noise
        self._camera = camera

    def set_face_slots(self, face_slots: np.ndarray) -> None:
        """(faces,) float32 each face's slot (0: spare room) for the frame's mesh."""
        import mitsuba as mi

        self._tracer.face_slots = mi.Float(face_slots)

    def set_plate(self, seen_plate: np.ndarray, plate_texels: np.ndarray) -> None:
        """A new plate (a plate sequence's frame), already the scene's: (h, w, 3) as the view
        sees it, and its texels as the plate emits them."""
        self._seen_plate = seen_plate.reshape(-1, 3)
        self._tracer.set_plate_luminance(seen_plate @ LUMINANCE)

    def set_lens(self, camera: Pinhole) -> None:
        """A new lens (a zoom's field of view, a focus pull), already the scene's sensor's:
        the camera as the footprint projects with it; `set_plate` follows."""
        self._camera = camera

    def trace(
        self,
        footprints: list[Footprint],
        seed: int,
        motions: list[StateMotion | None],
        copies: Copies | None = None,
    ) -> TracedState:
        """The pixels some sub-frame state's `footprints` hold, traced with `seed` in one
        launch: each pixel for each state that can reach it, with `motions` (one per state)
        each sample at its own time within its state's spread; with `copies`, the states laid
        apart in the mesh (a sample meets its own). A state that cannot reach a pixel sees the
        plate there, exactly: its share of the pixel is the plate's, not traced."""
        # the pixels whose rays can meet a bubble's sphere: a rectangle's corners cannot
        seen_by = [footprint_pixels(footprint, self._camera) for footprint in footprints]
        pixels = np.unique(np.concatenate(seen_by))
        reached = np.stack([np.isin(pixels, seen, assume_unique=True) for seen in seen_by], 1)
        # lanes of a vector run as long as the longest: pixels that see as many states together
        order = np.argsort(reached.sum(axis=1), kind="stable")
        velocities, spread = None, 0.0
        moving = all(motion is not None and motion.spread > 0 for motion in motions)
        # laid apart, the states are chosen by time: at their states' times alone if they
        # do not move within them
        if (moving or copies is not None) and len(pixels):
            rows = [
                np.zeros((len(footprint.rectangles), 3)) if motion is None else motion.velocities
                for footprint, motion in zip(footprints, motions, strict=True)
            ]
            # a pixel in no bubble's rectangle of a state meets none of its bubbles there
            velocities = np.stack(
                [
                    np.vstack([row, np.zeros(3)]).astype(np.float32)[
                        pixel_owners(footprint, self._camera, pixels[order])
                    ]
                    for footprint, row in zip(footprints, rows, strict=True)
                ]
            )
            spread = motions[0].spread if moving and motions[0] is not None else 0.0
        traced = np.empty((len(pixels), len(CHANNELS)), dtype=np.float32)
        traced[order] = self._tracer.trace(
            pixels[order],
            seed,
            self._noise,
            velocities,
            spread,
            copies,
            reached[order] if copies is not None else None,
        )
        # the traced states' share of each pixel; the others saw the plate
        share = reached.mean(axis=1, keepdims=True, dtype=np.float32)
        for first, stop in (("plate.R", "slot0"), ("coverage0", "samples")):
            traced[:, CHANNELS.index(first) : CHANNELS.index(stop)] *= share
        traced[:, CHANNELS.index("backdrop")] += 1.0 - share[:, 0]

        def channels(*names):
            return traced[:, [CHANNELS.index(name) for name in names]]

        # samples that met no bubble saw the pixel's own plate texel
        beauty = (
            channels("plate.R", "plate.G", "plate.B")
            + channels("reflect.R", "reflect.G", "reflect.B")
            + channels("backdrop") * self._seen_plate[pixels]
        )
        frame = np.concatenate([beauty, channels(*FRAME_CHANNELS[3:])], axis=1)
        slots = channels(*(f"slot{k}" for k in range(SLOTS)))
        coverage = channels(*(f"coverage{k}" for k in range(SLOTS)))
        return TracedState(
            pixels, frame, np.rint(slots).astype(np.int64), coverage, channels("samples")[:, 0]
        )


class ScalarTracing:
    """scalar_rgb's strategy: film crops of Mitsuba's integrators, in passes.

    Parameters
    ----------
    scene : mitsuba.Scene
        The sequence's scene; its plate emitter is swapped for the probe plates and back.
    params : mitsuba.SceneParameters
        The scene's parameters (``mi.traverse(scene)``), which the renderer updates too.
    resolution : (int, int)
        Width and height of the frame, pixels.
    spp : int
        Samples per pixel of a state.
    max_depth : int
    sensor : callable
        ``sensor(crop)``: the description of the scene's sensor with its film cropped to
        ``crop`` (column_start, row_start, column_stop, row_stop).
    water : mitsuba.Medium, optional
        The absorbing water, which the sensors sit in and the beauty is path traced through.
    texture : callable
        ``texture(seen)``: the plate's texels that show the (h, w, 3) image ``seen``.
    plate_texels : (h', w', 3) float32
        The plate's own texels, ``texture(seen_plate)``.
    shape_kinds : (k,) float
        What each shape index is (1 the bubbles, -1 the backdrop, 0 any other).
    tangent : float
        tan(fov / 2) of the horizontal field of view.
    """

    def __init__(
        self,
        scene,
        params,
        *,
        resolution: tuple[int, int],
        spp: int,
        max_depth: int,
        sensor: Callable[[Crop], dict],
        water,
        texture: Callable[[np.ndarray], np.ndarray],
        plate_texels: np.ndarray,
        shape_kinds: np.ndarray,
        tangent: float,
    ):
        import mitsuba as mi

        self._mi = mi
        self._scene = scene
        self._params = params
        self._spp = spp
        self._sensor = sensor
        self._water = water
        self._shape_kinds = shape_kinds
        beauty = "volpath" if water is not None else "path"
        self._beauty = mi.load_dict({"type": beauty, "max_depth": max_depth})
        self._coverage = mi.load_dict({"type": "path", "max_depth": 1})
        self._aovs = mi.load_dict(
            {"type": "aov", "aovs": "dd:depth,nn:sh_normal,id:shape_index,pi:prim_index"}
        )
        width, height = resolution
        self._width, self._height = width, height
        self._texture = texture
        #: the seen plate coordinate of each pixel: STMap's u, v (v up)
        self._coordinates = np.dstack(
            np.meshgrid((np.arange(width) + 0.5) / width, 1.0 - (np.arange(height) + 0.5) / height)
        ).astype(np.float32)
        self._plate_texels = plate_texels
        self._white = np.ones_like(plate_texels)
        self._face_slots = np.zeros(1, dtype=np.float32)
        #: crop sensors by rectangle: in scalar a new sensor compiles nothing
        self._crop_sensors: dict[Crop, object] = {}
        self._take_lens(tangent)

    def _take_lens(self, tangent: float) -> None:
        """What follows the lens: each pixel's cosine, the probe plates (the texels follow the
        view's water path) and the crop sensors."""
        width, height = self._width, self._height
        self._pixel_cosine = pixel_cosines(tangent, width, height)
        seen = np.ones((height, width, 3), dtype=np.float32)
        #: plates the light is linear in: black (no plate light), white, and u, v, 1 in R, G, B
        self._probe_plates = {
            "black": self._texture(0.0 * seen),
            "white": self._texture(seen),
            "ramp": self._texture(np.dstack([self._coordinates, seen[..., :1]])),
        }
        self._crop_sensors.clear()

    def set_face_slots(self, face_slots: np.ndarray) -> None:
        self._face_slots = face_slots

    def set_plate(self, seen_plate: np.ndarray, plate_texels: np.ndarray) -> None:
        self._plate_texels = plate_texels

    def set_lens(self, camera: Pinhole) -> None:
        self._take_lens(camera.tangent)

    def trace(self, footprint: Footprint, seed: int) -> TracedState:
        """The pixels of the one sub-frame state's `footprint` (the scene's geometry now),
        traced with `seed` at the state's time."""
        # film crops: whole rectangles (a crop of Mitsuba's film cannot skip its corners)
        pieces = [
            (_rectangle_pixels(rectangle, self._width), *self._crop(seed, tuple(rectangle)))
            for rectangle in merged_rectangles(footprint.rectangles).tolist()
        ]
        if not pieces:
            slots = np.zeros((0, SLOTS), np.int64)
            coverage = np.zeros((0, SLOTS), np.float32)
            return TracedState(
                slots[:, 0], np.zeros((0, len(FRAME_CHANNELS))), slots, coverage, 0.0
            )
        pixels, frame, slots, coverage = (
            np.concatenate(part) for part in zip(*pieces, strict=True)
        )
        return TracedState(pixels, frame, slots, coverage, float(self._spp))

    def _crop(self, seed: int, crop: Crop):
        """The pixels in `crop`, row by row: (n, len(FRAME_CHANNELS)) their frame channels and
        (n, SLOTS) their slots and the slots' coverage.

        The STMap's u is weighted by the red channel's weight, v by the green's."""
        mi = self._mi
        sensor = self._crop_sensor(crop)

        def rendered(integrator, samples=self._spp, sample_seed=seed):
            image = mi.render(
                self._scene, integrator=integrator, sensor=sensor, spp=samples, seed=sample_seed
            )
            return np.array(image, dtype=np.float32)

        def over(texels, integrator):
            self._set_plate(texels)
            try:
                return rendered(integrator)[..., :3]
            finally:
                self._set_plate(self._plate_texels)

        beauty = rendered(self._beauty)[..., :3]
        probes = {name: over(texels, self._beauty) for name, texels in self._probe_plates.items()}
        backdrop = over(self._white, self._coverage).mean(axis=2, keepdims=True)
        coverage = np.clip(1.0 - backdrop[..., 0], 0.0, 1.0)
        reflect = probes["black"]
        transmit = np.maximum(probes["white"] - reflect - backdrop, 0.0)
        own = self._coordinates[crop[1] : crop[3], crop[0] : crop[2]]
        stmap = probes["ramp"][..., :2] - reflect[..., :2] - backdrop * own
        stmap = stmap / np.where(transmit[..., :2] > 0, transmit[..., :2], 1.0)
        stmap *= (transmit @ LUMINANCE)[..., None]
        depth, normals, slots, slot_coverage = self._layers(rendered, seed, crop, coverage)
        premultiplied = [depth, *normals.transpose(2, 0, 1)]
        image = np.dstack(
            [
                beauty,
                coverage,
                *(layer * coverage for layer in premultiplied),
                reflect,
                transmit,
                stmap,
            ]
        )
        return (
            image.reshape(-1, len(FRAME_CHANNELS)).astype(np.float32),
            slots.reshape(-1, SLOTS),
            slot_coverage.reshape(-1, SLOTS),
        )

    def _layers(self, rendered, seed: int, crop: Crop, coverage: np.ndarray):
        """Depth, unit normals and ranked slots with their coverage (`coverage` shared among
        the slots met) in `crop`, from `AOV_SAMPLES` one-sample AOV renders."""
        kinds = self._shape_kinds
        height, width = coverage.shape
        met = []
        depth = np.zeros((height, width), dtype=np.float32)
        normals = np.zeros((height, width, 3), dtype=np.float32)
        for index in range(AOV_SAMPLES):
            sample_seed = (seed + index) % (1 << 32)
            layers = rendered(self._aovs, 1, sample_seed)[..., -6:]
            kind = kinds[np.clip(np.rint(layers[..., 4]).astype(int), 0, len(kinds) - 1)]
            face = np.clip(np.rint(layers[..., 5]).astype(int), 0, len(self._face_slots) - 1)
            slot = np.where(kind > 0, self._face_slots[face], 0.0).astype(np.int64)
            hit = (slot > 0)[..., None]
            depth = depth + np.where(hit[..., 0], layers[..., 0], 0.0)
            normals = normals + np.where(hit, layers[..., 1:4], 0.0)
            met.append(slot)
        stacked = np.stack(met, axis=-1)
        hits = (stacked > 0).sum(axis=-1)
        cosine = self._pixel_cosine[crop[1] : crop[3], crop[0] : crop[2]]
        depth = depth / np.maximum(hits, 1) * cosine
        length = np.linalg.norm(normals, axis=-1, keepdims=True)
        unit_normals = normals / np.where(length > 0, length, 1.0)
        share = (coverage / np.maximum(hits, 1))[..., None] * np.ones(stacked.shape)
        slots, slot_coverage = ranked(
            stacked.reshape(-1, AOV_SAMPLES), share.reshape(-1, AOV_SAMPLES), SLOTS
        )
        shape = (*coverage.shape, SLOTS)
        return depth, unit_normals, slots.reshape(shape), slot_coverage.reshape(shape)

    def _crop_sensor(self, crop: Crop):
        """The scene's sensor with its film cropped to `crop`, made once per rectangle."""
        if crop not in self._crop_sensors:
            if len(self._crop_sensors) >= CROP_SENSORS:
                self._crop_sensors.clear()
            description = self._sensor(crop)
            if self._water is not None:
                description["medium"] = self._water
            self._crop_sensors[crop] = self._mi.load_dict(description)
        return self._crop_sensors[crop]

    def _set_plate(self, texels: np.ndarray) -> None:
        self._params[PLATE_TEXELS] = type(self._params[PLATE_TEXELS])(texels)
        self._params.update()


def _rectangle_pixels(rectangle, width: int) -> np.ndarray:
    """Flat indices of the pixels of a ``column_start, row_start, column_stop, row_stop``
    rectangle, row by row."""
    column_start, row_start, column_stop, row_stop = (int(v) for v in rectangle)
    rows = np.arange(row_start, row_stop)[:, None]
    return (rows * width + np.arange(column_start, column_stop)[None, :]).ravel()
