"""One Mitsuba scene per sequence: built once, its bubble geometry rewritten every frame.

The kernel Mitsuba generates depends on the number of shapes, and its tracing cost on their
count, so all the bubbles of a frame are one mesh shape: each frame rewrites its vertices,
normals and faces (any number of bubbles, of any resolution), and a table from face to bubble
gives the id layer. The kernels compile once for the whole sequence and
memory stays flat. The mesh's buffers keep room to spare, in sizes that only grow by powers of
two (a new size builds new small kernels): spare vertices wait on a point just behind the
camera, where no camera ray meets them, and spare faces have no area.

A frame is rendered as one or more sub-frame states (`shutter`): each moves the bubbles to its
time and renders its share of the samples, always the same count, into the frame's average, so
motion blur adds no kernel. Mitsuba sees the scene scaled to bubbles of radius about 1
(`shutter.mitsuba_scale`): its fixed ray offset would bend the rays of millimetre bubbles in a
scene in metres too little. Depths come back in scene units.

The plate is a black, emitting rectangle that exactly fills the view behind the bubbles (nearest
texel lookup and a box pixel filter), so directly seen pixels are the plate itself and refraction
shows it. Bubble coverage (the EXR's alpha) cannot come from the film once the plate fills the
view. Each state traces only the pixels its bubbles can reach (`footprint`); the others are the
plate. How it traces them is the variant's strategy (`tracing`): the pixel tracer over a list of
pixels in the JIT variants (llvm, cuda), film crops of Mitsuba's integrators in scalar_rgb.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from bubble_render.render import variant as variants
from bubble_render.render.camera import FrameCamera, pixel_cosines
from bubble_render.render.cryptomatte import ranked
from bubble_render.render.footprint import Footprint, Pinhole, bubble_rectangles
from bubble_render.render.integrator import SLOTS, PixelTracer, TracerView, registry_id
from bubble_render.render.lighting import environment_transform, light_transform, mitsuba_lights
from bubble_render.render.memory import keep_freed_memory
from bubble_render.render.shutter import (
    mitsuba_scale,
    shutter_times,
    state_offsets,
    state_seed,
    state_spread,
    state_velocities,
    to_mitsuba,
)
from bubble_render.render.tracing import (
    FRAME_CHANNELS,
    LUMINANCE,
    PLATE_TEXELS,
    Crop,
    JitTracing,
    ScalarTracing,
    StateMotion,
    TracedState,
    Tracing,
)
from bubble_render.render.vectors import motion_vectors
from bubble_render.render.water import check_water, water_sigma
from bubble_render.scene import Scene
from bubble_render.sim.bubble_mesh import BubbleMesh
from bubble_render.sim.trajectory import FrameMotion

__all__ = ["FrameRender", "SequenceRenderer"]

#: the radiance an all-black plate emits
BLACK_PLATE = 1e-9


class FrameRender:
    """One rendered frame: the film's channels, and the layers derived from them on first use
    (so that the writer's thread, not the renderer's, does that work).

    Parameters
    ----------
    image : (h, w, len(FRAME_CHANNELS)) float32
        The `FRAME_CHANNELS`, averaged over each pixel's samples: R, G, B; A (1 where the first
        hit is a bubble) and, premultiplied by it, the bubble's camera depth (scene units) and
        normal (x, y, z); ``reflect``, ``transmit`` and the weighted ``stmap``.
    plate_distance : float
        Camera depth of the plate, scene units.
    bubble_ids : (N,) float
        The bubble id of each slot.
    seconds : float
        Wall seconds spent in Mitsuba.
    spp : int
        Samples per pixel over all the frame's sub-frame states.
    samples : (h, w) float32, optional
        Samples each pixel took over all states (0: not traced, the plate); `spp` everywhere
        if not given.
    slots, slot_coverage : (h, w, SLOTS) int, float32, optional
        The bubbles each pixel's camera rays first met, as slot + 1 (0: none), highest coverage
        first, and the share of the samples that met each; none if not given.
    vectors : (h, w, 4) float32, optional
        Motion vectors in pixels: forward u, v to the next frame, backward u, v to the
        previous one (`vectors.motion_vectors`); 0 if not given.
    """

    def __init__(
        self,
        image: np.ndarray,
        plate_distance: float,
        bubble_ids: np.ndarray,
        seconds: float,
        spp: int,
        samples: np.ndarray | None = None,
        slots: np.ndarray | None = None,
        slot_coverage: np.ndarray | None = None,
        vectors: np.ndarray | None = None,
    ):
        self.image = image
        self.plate_distance = plate_distance
        self.bubble_ids = bubble_ids
        self.seconds = seconds
        self.spp = spp
        size = image.shape[:2]
        self.samples = np.full(size, spp, np.float32) if samples is None else samples
        self.slots = np.zeros((*size, SLOTS), np.int64) if slots is None else slots
        self.slot_coverage = (
            np.zeros((*size, SLOTS), np.float32) if slot_coverage is None else slot_coverage
        )
        self.vectors = np.zeros((*size, 4), np.float32) if vectors is None else vectors

    def channel(self, name: str) -> np.ndarray:
        """(h, w) the `FRAME_CHANNELS` channel `name`."""
        return self.image[..., FRAME_CHANNELS.index(name)]

    @property
    def traced(self) -> float:
        """Share of the pixels some state path traced (the others are the plate)."""
        return float((self.samples > 0).mean())

    @property
    def beauty(self) -> np.ndarray:
        """(h, w, 3) linear radiance: the bubbles over the plate."""
        return self.image[..., :3]

    @cached_property
    def coverage(self) -> np.ndarray:
        """(h, w) fraction of each pixel's camera rays whose first hit is a bubble."""
        return np.clip(self.channel("A"), 0.0, 1.0)

    @cached_property
    def _weight(self) -> np.ndarray:
        return np.where(self.channel("A") > 0, self.channel("A"), 1.0)

    @cached_property
    def bubble_depth(self) -> np.ndarray:
        """(h, w) camera z-depth of the bubbles at the pixel (their mean); 0 where none."""
        depth = np.where(self.coverage > 0, self.channel("Z") / self._weight, 0.0)
        return depth.astype(np.float32)

    @cached_property
    def depth(self) -> np.ndarray:
        """(h, w) camera z-depth of the bubble at the pixel; of the plate where none covers it."""
        depth = np.where(self.coverage > 0, self.bubble_depth, self.plate_distance)
        return depth.astype(np.float32)

    @cached_property
    def normals(self) -> np.ndarray:
        """(h, w, 3) world-space unit normal of the bubble at the pixel; 0 where none."""
        start = FRAME_CHANNELS.index("N.X")
        normals = self.image[..., start : start + 3] / self._weight[..., None]
        length = np.linalg.norm(normals, axis=-1, keepdims=True)
        return (normals / np.where(length > 0, length, 1.0)).astype(np.float32)

    @cached_property
    def ids(self) -> np.ndarray:
        """(h, w) the id of the bubble that covers most of the pixel; -1 where none."""
        return np.r_[-1.0, self.bubble_ids][self.slots[..., 0]].astype(np.float32)

    @property
    def reflect(self) -> np.ndarray:
        """(h, w, 3) the bubbles' light that does not come from the plate (reflections of the
        environment, lights)."""
        start = FRAME_CHANNELS.index("reflect.R")
        return self.image[..., start : start + 3]

    @property
    def transmit(self) -> np.ndarray:
        """(h, w, 3) the weight of the plate texel at `stmap` in the bubbles' light: the light
        of paths that reach the plate is ``transmit`` times it."""
        start = FRAME_CHANNELS.index("transmit.R")
        return self.image[..., start : start + 3]

    @cached_property
    def stmap(self) -> np.ndarray:
        """(h, w, 2) the plate coordinate (0-1, v up) the pixel's paths reached, their mean
        weighted by ``transmit``'s luminance; 0 where none reached it."""
        weight = self.transmit @ LUMINANCE
        start = FRAME_CHANNELS.index("stmap.u")
        weighted = self.image[..., start : start + 2]
        safe = np.where(weight > 0, weight, 1.0)[..., None]
        return np.where(weight[..., None] > 0, weighted / safe, 0.0).astype(np.float32)


@dataclass(frozen=True)
class _View:
    """The camera and the plate in Mitsuba's units (scene units times `scale`)."""

    position: np.ndarray  # (3,)
    forward: np.ndarray  # (3,) unit
    plate_distance: float  # camera depth of the plate
    tangent: float  # tan(fov / 2), horizontal
    focus_distance: float
    aperture: float  # lens radius; 0: a pinhole
    up: np.ndarray  # (3,) the look-at frame's up vector
    fov: float  # horizontal, degrees


class SequenceRenderer:
    """Renders the frames of one sequence with one Mitsuba scene.

    Parameters
    ----------
    scene : Scene
        The validated scene: render settings, lights, environment.
    camera : FrameCamera
        The camera (the scene's first frame's, or the default framing); a moving camera's
        other frames are brought into its view (`camera.view_transform`).
    plate : (height, width, 3) float32
        Linear plate, already the size of the render.
    sky : (h, w, 3) float32
        Linear equirectangular environment.
    variant : str
        A Mitsuba variant this machine can run.
    """

    def __init__(
        self,
        scene: Scene,
        camera: FrameCamera,
        plate: np.ndarray,
        sky: np.ndarray,
        variant: str,
    ):
        variants.set_variant(variant)
        import drjit as dr
        import mitsuba as mi

        keep_freed_memory()  # each frame's arrays reuse the last one's pages
        self._mi = mi
        self.variant = variant
        self.settings = settings = scene.render
        self.jit = not variant.startswith("scalar")
        self.scale = mitsuba_scale(scene)
        #: the scene point Mitsuba's origin is (its ray offset grows with the distance to it)
        self.origin = np.array(camera.target, dtype=np.float64)
        self.times = shutter_times(scene.shutter, settings.motion_blur.steps)
        #: frame intervals each state's samples spread over (JIT variants; 0: closed shutter)
        self.spread = state_spread(scene.shutter, settings.motion_blur.steps) if self.jit else 0.0
        #: samples per pixel of each sub-frame state: one count for all, so one kernel
        self.state_spp = math.ceil(settings.spp / len(self.times))  # `_load` rounds it
        self._view = self._camera_view(scene, camera)
        #: the camera as the footprint projects with it, Mitsuba units
        self._pinhole = self._footprint_camera()
        check_water(scene, camera)
        self._sigma = sigma = water_sigma(scene)
        width, height = settings.resolution
        #: what the plate emits per unit seen: the direct view's water absorption taken back
        #: (of the view and the water alone: the same for every plate of a sequence)
        self._emission = np.ones((height, width, 3), dtype=np.float32)
        if sigma is not None:
            self._emission = self._water_transmittance(sigma, self._view, width, height)
        self._margin = self._lens_margin()
        self._take_plate(plate)
        water = self._load(scene, sky, sigma)
        self._shape_kinds = self._shape_lookup()
        self._tracing = self._tracing_strategy(sigma, water)
        #: where spare vertices wait, scene units: just behind the camera
        self._park_point = self.origin + (self._view.position - 1e-3 * self._view.forward) / (
            self.scale
        )
        #: vertices and faces the bubble mesh holds room for
        self._capacity = (0, 0)
        self._vertices = self._normals = np.zeros((0, 3))
        #: each vertex's bubble (its row of the offsets), the spare ones the row past the last
        self._vertex_owner = np.zeros(0, dtype=np.int64)
        self._bubble_ids = np.zeros(0)
        #: each bubble's bounding box, scene units: (N, 3) lows and highs
        self._bounds = (np.zeros((0, 3)), np.zeros((0, 3)))
        #: each bubble's bounding sphere about the box's centre, scene units: its (N,) radii
        self._radii = np.zeros(0)
        #: the bounds and radii of the frame's own shapes, before any change of shape
        self._frame_bounds = (self._bounds, self._radii)
        #: each bubble's first vertex, and the vertices the bubbles use (the rest are spare)
        self._starts = np.zeros(0, dtype=np.int64)
        self._used_vertices = 0
        #: whether a frame's plate or view has replaced those it was made with (`restore`)
        self.moved = False
        dr.eval()  # the set-up's pending work runs now, not fused into the first frame's kernel

    def _footprint_camera(self) -> Pinhole:
        view = self._view
        width, height = self.settings.resolution
        return Pinhole(
            position=view.position,
            forward=view.forward,
            up=view.up,
            tangent=view.tangent,
            width=width,
            height=height,
            aperture=view.aperture,
            focus_distance=view.focus_distance,
        )

    def restore(self, plate: np.ndarray, sky: np.ndarray) -> None:
        """Back to the plate and environment it was made with (the same ones, given again),
        unmoved: a renderer kept from a run whose frames moved it (`set_plate`, `set_view`)."""
        self.set_plate(plate)
        self.set_view(sky, np.eye(3), np.zeros(3))
        self.moved = False

    def set_plate(self, plate: np.ndarray) -> None:
        """Render the frames from now on over (h, w, 3) linear `plate` (a plate sequence's
        frame), already the size of the render: it is seen, refracted and reflected."""
        self.moved = True
        self._take_plate(plate)
        self.params[PLATE_TEXELS] = type(self.params[PLATE_TEXELS])(self._plate)
        self.params.update()
        self._tracing.set_plate(self.seen_plate, self._plate)

    def set_view(
        self, sky: np.ndarray | None, rotation: np.ndarray, translation: np.ndarray
    ) -> None:
        """Light the frames from now on with the (h, w, 3) linear equirectangular `sky` (None:
        the one it has; the same size), turned by the (3, 3) `rotation` after the scene's own
        ``render.environment.rotation``, and the area lights moved by `rotation` and the (3,)
        `translation`: a moving camera's frame, `camera.view_transform`."""
        self.moved = True
        params = self.params
        if "sky.to_world" in params:
            params["sky.to_world"] = environment_transform(self.settings, rotation)
            if sky is not None:
                # Mitsuba's envmap keeps its texels with a column of wrap-around on each side
                wrapped = np.concatenate([sky[:, -1:], sky, sky[:, :1]], axis=1)
                params["sky.data"] = type(params["sky.data"])(wrapped.astype(np.float32))
        for index, light in enumerate(self.settings.lights):
            view = (rotation, translation)
            params[f"light_{index}.to_world"] = light_transform(
                light, self.origin, self.scale, view
            )
        params.update()

    def _take_plate(self, plate: np.ndarray) -> None:
        """The plate as the view sees it, and the texels the plate emits to show it so."""
        #: what a pixel no bubble can reach shows: the plate as the view sees it
        self.seen_plate = np.ascontiguousarray(plate, dtype=np.float32)
        # what the plate emits (seen through the bubbles) is never negative, though an 8-bit
        # plate's saturated colours may decode below 0 through a display transform's inverse
        self._plate = self._texture(np.maximum(self.seen_plate, 0.0))

    def _load(self, scene: Scene, sky: np.ndarray, sigma: np.ndarray | None):
        """Load the Mitsuba scene (`scene`, `params`): the sensor, the plate, the water (scalar:
        the JIT tracer weighs its segments by the water's transmittance itself), the lights and
        the bubbles' mesh; round `state_spp` to what its sampler takes. Its water medium, if
        any."""
        mi = self._mi
        description = {"type": "scene", "sensor": self._sensor(), "plate": self._plate_shape()}
        water = self._water(description, sigma) if sigma is not None and not self.jit else None
        description.update(mitsuba_lights(scene, sky, self.origin, self.scale))
        description["bubbles"] = self._bubble_mesh(water)
        self.scene = mi.load_dict(description)
        self.params = mi.traverse(self.scene)
        # what the sampler makes of the count (multijitter: a product of two near-equal
        # numbers), for the header
        sampler = self.scene.sensors()[0].sampler().clone()
        sampler.set_sample_count(self.state_spp)
        self.state_spp = int(sampler.sample_count())
        return water

    def _texture(self, seen: np.ndarray) -> np.ndarray:
        """The plate's texels that show the (h, w, 3) image `seen` as the view sees it: times
        the water's emission, padded by the lens' margin, rows bottom-up."""
        texels = seen * self._emission
        if not texels.any():
            # Mitsuba samples an emitter's texels by their share of its power: give a black
            # plate a floor far below any display, not a 0/0 (NaN pixels)
            texels = np.full_like(texels, BLACK_PLATE)
        margin = self._margin
        texels = np.pad(texels, ((margin, margin), (margin, margin), (0, 0)), mode="edge")
        # Bitmap rows run top-down, texture v bottom-up.
        return np.ascontiguousarray(texels[::-1], dtype=np.float32)

    def _tracing_strategy(self, sigma: np.ndarray | None, water) -> Tracing:
        """How the states' pixels are traced: the pixel tracer (JIT variants, water and all),
        else film crops of Mitsuba's integrators."""
        view, settings = self._view, self.settings
        if not self.jit:
            return ScalarTracing(
                self.scene,
                self.params,
                resolution=settings.resolution,
                spp=self.state_spp,
                max_depth=settings.max_depth,
                sensor=self._sensor,
                water=water,
                texture=self._texture,
                plate_texels=self._plate,
                shape_kinds=self._shape_kinds,
                tangent=view.tangent,
            )
        water_view: dict = {}
        if sigma is not None:
            center, half = self._water_extent()
            water_view = {
                "water_sigma": sigma / self.scale,
                "water_center": center,
                "water_half": half,
            }
        tracer = PixelTracer(
            self.scene,
            TracerView(
                position=view.position,
                forward=view.forward,
                plate_margin=self._margin,
                **water_view,
            ),
            self._shape_kinds,
            settings.max_depth,
            self.state_spp,
            settings.sampler,
            self.seen_plate @ LUMINANCE,
            sample_emitters=settings.roughness > 0,
        )
        return JitTracing(tracer, self.seen_plate, settings.noise or 0.0, self._pinhole)

    def _to_mitsuba(self, points) -> np.ndarray:
        return to_mitsuba(points, self.origin, self.scale)

    def _camera_view(self, scene: Scene, camera: FrameCamera) -> _View:
        position = self._to_mitsuba(camera.position)
        view = -position  # the target is Mitsuba's origin
        target_distance = float(np.linalg.norm(view))
        focus = camera.focus_distance
        return _View(
            position=position,
            forward=view / target_distance,
            plate_distance=target_distance + scene.background_distance * self.scale,
            tangent=float(np.tan(np.radians(camera.fov) / 2)),
            focus_distance=target_distance if focus is None else focus * self.scale,
            aperture=camera.aperture * self.scale,
            up=np.array(camera.up, dtype=np.float64),
            fov=camera.fov,
        )

    def _camera_to_world(self):
        return self._mi.ScalarTransform4f().look_at(
            origin=self._view.position.tolist(), target=[0.0, 0.0, 0.0], up=self._view.up.tolist()
        )

    def _sensor(self, crop: Crop | None = None) -> dict:
        """A pinhole, or a thin lens when the camera has an aperture; its film cropped to the
        ``column_start, row_start, column_stop, row_stop`` rectangle `crop` if given."""
        width, height = self.settings.resolution
        film = {
            "type": "hdrfilm",
            "width": width,
            "height": height,
            "pixel_format": "rgb",
            "rfilter": {"type": "box"},
        }
        if crop is not None:
            film.update(
                crop_offset_x=crop[0],
                crop_offset_y=crop[1],
                crop_width=crop[2] - crop[0],
                crop_height=crop[3] - crop[1],
            )
        sensor = {
            "type": "perspective",
            "fov": self._view.fov,
            "fov_axis": "x",
            "to_world": self._camera_to_world(),
            "film": film,
            "sampler": {"type": self.settings.sampler, "sample_count": self.state_spp},
        }
        # camera rays must reach the plate, however many Mitsuba units away it is
        sensor["far_clip"] = 2.0 * self._view.plate_distance
        if self._view.aperture > 0:
            sensor["type"] = "thinlens"
            sensor["aperture_radius"] = self._view.aperture
            sensor["focus_distance"] = self._view.focus_distance
        return sensor

    def _lens_margin(self) -> int:
        """Texels the plate reaches past the view on each side: rays from the edge of a thin
        lens through the focus plane's border meet the plate's plane up to
        ``aperture |D / focus - 1|`` outside the view (0 for a pinhole). At most a quarter of
        the frame's width: a lens far wider than that (rays past the margin see the
        environment) must not make a plate of gigabytes."""
        view = self._view
        if view.aperture == 0:
            return 0
        width = self.settings.resolution[0]
        overshoot = view.aperture * abs(view.plate_distance / view.focus_distance - 1.0)
        texel = 2.0 * view.plate_distance * view.tangent / width
        return min(math.ceil(overshoot / texel) + 1, max(self.settings.resolution) // 4)

    def _plate_shape(self) -> dict:
        """The emitting plate rectangle that fills the view at the plate's depth (and the thin
        lens' margin beyond it, the plate's edge texels repeated there)."""
        mi = self._mi
        width, height = self.settings.resolution
        distance = self._view.plate_distance
        texel = 2.0 * distance * self._view.tangent / width
        half_width = texel * (width / 2 + self._margin)
        half_height = texel * (height / 2 + self._margin)
        # Rectangle frame = camera frame turned 180 degrees about its up axis: faces the camera,
        # and its u axis runs to the camera's right like the image's columns.
        plate_to_world = (
            self._camera_to_world()
            @ mi.ScalarTransform4f().translate([0.0, 0.0, distance])
            @ mi.ScalarTransform4f().scale([-half_width, half_height, -1.0])
        )
        return {
            "type": "rectangle",
            "to_world": plate_to_world,
            # The plate only emits, so directly seen pixels are the plate itself. A black mirror,
            # not a black diffuse surface: a path that meets it ends without sampling a light.
            "bsdf": {"type": "conductor", "specular_reflectance": {"type": "rgb", "value": 0.0}},
            "emitter": {
                "type": "area",
                "radiance": {
                    "type": "bitmap",
                    "bitmap": mi.Bitmap(self._plate),
                    "filter_type": "nearest",
                    "raw": True,
                },
            },
        }

    def _water(self, description: dict, sigma: np.ndarray):
        """Put the absorbing water around the camera, the plate and the bubbles; its medium."""
        mi = self._mi
        sigma = sigma / self.scale  # per Mitsuba unit
        water = mi.load_dict(
            {
                "type": "homogeneous",
                "albedo": {"type": "rgb", "value": 0.0},
                "sigma_t": {"type": "rgb", "value": (sigma / sigma.max()).tolist()},
                "scale": float(sigma.max()),
            }
        )
        description["sensor"]["medium"] = water
        description["plate"]["exterior"] = water
        center, half = self._water_extent()
        description["water"] = {
            "type": "cube",
            "to_world": mi.ScalarTransform4f().translate(center.tolist()).scale(half),
            "bsdf": {"type": "null"},
            "interior": water,
        }
        return water

    def _water_extent(self) -> tuple[np.ndarray, float]:
        """The water's cube around the camera, the plate and the bubbles: centre, half side."""
        view = self._view
        width, height = self.settings.resolution
        half_width = view.plate_distance * view.tangent
        center = view.position + view.forward * view.plate_distance / 2
        return center, 1.5 * max(view.plate_distance, half_width, half_width * height / width)

    def _bubble_mesh(self, water):
        """The one mesh shape of every bubble, air inside, water outside."""
        mi = self._mi
        roughness = self.settings.roughness
        bsdf = (
            {"type": "roughdielectric", "alpha": roughness}
            if roughness > 0
            else {"type": "dielectric"}
        )
        props = mi.Properties()
        props["bsdf"] = mi.load_dict({**bsdf, "int_ior": "air", "ext_ior": "water"})
        if water is not None:
            props["exterior"] = water
        return mi.Mesh("bubbles", 3, 1, props=props, has_vertex_normals=True)

    def _water_transmittance(self, sigma: np.ndarray, view: _View, width: int, height: int):
        """1 / transmittance of the water between the camera and each plate pixel: emitting the
        plate this much brighter keeps the directly seen plate equal to the plate. `sigma` is
        per scene unit."""
        path = view.plate_distance / self.scale / pixel_cosines(view.tangent, width, height)
        return np.exp(path[..., None] * sigma[None, None, :]).astype(np.float32)

    def _shape_lookup(self) -> np.ndarray:
        """What each shape is (1 the bubbles, -1 the backdrop: the plate and the water's cube,
        0 any other), indexed as the
        variant's shape_index AOV numbers shapes (registry ids in the JIT variants, 1 + position
        in the scene's shape list in scalar)."""
        mi = self._mi
        shapes = self.scene.shapes()
        if self.jit:
            keys = [registry_id(mi.ShapePtr(shape)) for shape in shapes]
        else:
            keys = list(range(1, len(shapes) + 1))
        table = np.zeros(max(keys) + 1)
        # a camera ray that first meets the water's bounding cube has missed the plate
        kinds = {"bubbles": 1, "plate": -1, "water": -1}
        for key, shape in zip(keys, shapes, strict=True):
            table[key] = kinds.get(shape.id(), 0)
        return table

    def _assign(self, key: str, values: np.ndarray) -> None:
        current = self.params[key]
        value = type(current)(np.ascontiguousarray(values).ravel())
        if len(value) == len(current):
            self.params[key] = value
            return
        # a buffer that changes size: SceneParameters would compare it with the old one element
        # by element in the scalar variants, and fail
        node, value_type, _, _ = self.params.properties[key]
        self.params.set_dirty(key)
        self.params.set_property(node, value_type, value)

    def set_bubbles(self, meshes: list[BubbleMesh], offsets: np.ndarray | None = None) -> None:
        """Make this frame's bubbles the scene's, each moved by its row of the (N, 3) `offsets`
        (scene units) if given."""
        self._lay_out(meshes)
        self._move_bubbles(offsets)

    def _lay_out(self, meshes: list[BubbleMesh]) -> None:
        """This frame's bubbles as the mesh's faces, and their vertices to be placed
        (`_move_bubbles`)."""
        counts = [len(mesh.vertices) for mesh in meshes]
        starts = np.cumsum([0, *counts])
        used_vertices, used_faces = int(starts[-1]), sum(len(mesh.faces) for mesh in meshes)
        # sizes only ever grow, by powers of two: Mitsuba builds a kernel for each new size
        vertex_room = max(self._capacity[0], _power_of_two(used_vertices + 1))
        face_room = max(self._capacity[1], _power_of_two(used_faces + 1))
        self._capacity = (vertex_room, face_room)
        spare_vertices, spare_faces = vertex_room - used_vertices, face_room - used_faces
        # spare room: vertices on a point behind the camera, faces of no area on the first one
        self._vertices = np.concatenate(
            [*(mesh.vertices for mesh in meshes), np.tile(self._park_point, (spare_vertices, 1))]
        )
        self._normals = np.concatenate(
            [*(mesh.normals for mesh in meshes), np.tile(-self._view.forward, (spare_vertices, 1))]
        )
        faces = np.concatenate(
            [
                *(mesh.faces + start for mesh, start in zip(meshes, starts[:-1], strict=True)),
                np.full((spare_faces, 3), used_vertices),
            ]
        )
        self._vertex_owner = np.repeat(np.arange(len(meshes) + 1), [*counts, spare_vertices])
        face_counts = [len(mesh.faces) for mesh in meshes]
        slots = np.repeat(np.arange(1, len(meshes) + 1), face_counts)
        face_slots = np.concatenate([slots, np.zeros(spare_faces)]).astype(np.float32)
        self._assign("bubbles.faces", faces.astype(np.uint32))
        self._tracing.set_face_slots(face_slots)
        self._bubble_ids = np.array([mesh.bubble_id for mesh in meshes], dtype=np.float64)
        self._starts, self._used_vertices = starts[:-1], used_vertices
        self._frame_bounds = _bounding(self._vertices[:used_vertices], self._starts)
        self._bounds, self._radii = self._frame_bounds

    def _move_bubbles(self, offsets: np.ndarray | None, shape: np.ndarray | None = None) -> None:
        """Put each bubble at its frame position moved by its row of `offsets`, its vertices
        moved by `shape` ((V, 3) scene units: its change of shape) if given; the bounds follow
        the shape."""
        vertices = self._vertices
        self._bounds, self._radii = self._frame_bounds
        if shape is not None:
            vertices = vertices + shape
            used = self._used_vertices
            self._bounds, self._radii = _bounding(vertices[:used], self._starts)
        if offsets is not None:
            vertices = vertices + np.vstack([offsets, np.zeros(3)])[self._vertex_owner]
        self._assign("bubbles.vertex_positions", self._to_mitsuba(vertices))
        # new positions make Mitsuba recompute the normals: keep the mesher's (and the PLY's)
        self._assign("bubbles.vertex_normals", self._normals)
        self.params.update()

    def render(
        self,
        meshes: list[BubbleMesh],
        seed: int,
        motion: FrameMotion | None = None,
        neighbours: tuple[list[BubbleMesh] | None, list[BubbleMesh] | None] | None = None,
    ) -> FrameRender:
        """Beauty and bubble layers of one frame: the average of its sub-frame states.

        `motion` (needed when the shutter is open) moves each bubble across the shutter;
        `neighbours`, the previous and the next frame's meshes, change each bubble's shape on
        the way, from its own towards theirs (`shape_changes`). Each state traces only the
        pixels its bubbles can reach (`footprint`); every other pixel is the plate, exactly.
        What follows the states (their average, the slots' ranking) runs on the pixels some
        state traced only, so its cost follows the bubbles too.
        """
        if motion is None and len(self.times) > 1 and meshes:
            raise ValueError("an open shutter needs the bubbles' motion")
        start = time.perf_counter()
        self._lay_out(meshes)
        changes: list[np.ndarray | None] = [None, None]
        if neighbours is not None and len(self.times) > 1 and meshes:
            spare = np.zeros((self._capacity[0] - self._used_vertices, 3))
            changes = [
                None if other is None else np.vstack([shape_changes(meshes, other), spare])
                for other in neighbours
            ]
        states = []
        for index, moment in enumerate(self.times):
            offsets = state_motion = shape = None
            if moment != 0 and meshes and motion is not None:
                offsets = state_offsets(moment, motion.backward, motion.forward)
            if self.spread > 0 and meshes and motion is not None:
                velocities = state_velocities(moment, motion.backward, motion.forward)
                state_motion = StateMotion(velocities * self.scale, self.spread)
            towards = changes[0] if moment < 0 else changes[1]
            if towards is not None and moment != 0:
                shape = abs(moment) * towards
            self._move_bubbles(offsets, shape)
            footprint = self.footprint(offsets, state_motion)
            states.append(self._tracing.trace(footprint, state_seed(seed, index), state_motion))
        image, slots, slot_coverage, samples = _averaged(states, self.seen_plate)
        vectors = self._vectors(image, slots[..., 0], motion)
        image[..., FRAME_CHANNELS.index("Z")] /= self.scale  # depth back in scene units
        return FrameRender(
            image,
            self._view.plate_distance / self.scale,
            self._bubble_ids,
            time.perf_counter() - start,
            self.state_spp * len(states),
            samples,
            slots,
            slot_coverage,
            vectors,
        )

    def _vectors(self, image: np.ndarray, slots: np.ndarray, motion: FrameMotion | None):
        """(h, w, 4) forward and backward motion vectors of the frame's bubble surface (depths
        in Mitsuba units in `image`); 0 without `motion`."""
        vectors = np.zeros((*slots.shape, 4), dtype=np.float32)
        if motion is None or not len(motion.forward):
            return vectors
        coverage = image[..., FRAME_CHANNELS.index("A")]
        depth = image[..., FRAME_CHANNELS.index("Z")] / np.where(coverage > 0, coverage, 1.0)
        for start, rows in ((0, motion.forward), (2, -motion.backward)):
            moved = motion_vectors(depth, slots, rows * self.scale, self._pinhole)
            vectors[..., start : start + 2] = moved
        return vectors

    def footprint(
        self, offsets: np.ndarray | None = None, motion: StateMotion | None = None
    ) -> Footprint:
        """What each bubble of the current frame, moved by its row of `offsets` (scene units),
        can reach: its screen rectangle (`footprint.bubble_rectangles`) and bounding sphere,
        in Mitsuba units; with `motion`, wherever it is during the state's spread of time."""
        lows, highs = self._bounds
        if offsets is not None:
            lows, highs = lows + offsets, highs + offsets
        lows, highs = self._to_mitsuba(lows), self._to_mitsuba(highs)
        radii = self._radii * self.scale
        if motion is not None:
            sweep = np.abs(np.asarray(motion.velocities)) * motion.spread / 2
            lows, highs = lows - sweep, highs + sweep
            radii = radii + np.linalg.norm(sweep, axis=1)
        rectangles = bubble_rectangles(lows, highs, self._pinhole)
        return Footprint(rectangles, ((lows + highs) / 2, radii))


#: the largest change of shape, over the bubble's radius, that is taken for one: beyond it the
#: two meshes are not the same bubble's vertex for vertex (its axis of revolution turned)
SHAPE_CHANGE_LIMIT = 0.4


def shape_changes(meshes: list[BubbleMesh], others: list[BubbleMesh]) -> np.ndarray:
    """(V, 3): how far each vertex of `meshes` moves, about its bubble's centre, to take the
    shape of the same bubble in `others` (another frame's meshes); 0 for a bubble that `others`
    lacks, meshes with other vertices (another level of detail), or vertices more than
    `SHAPE_CHANGE_LIMIT` of its radius apart on average.

    Examples
    --------
    >>> square = np.array([[1.0, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], np.float32)
    >>> here = BubbleMesh(7, square, np.zeros((0, 3), np.int32), square)
    >>> there = BubbleMesh(7, square * [1.2, 0.8, 1.0] + 5, here.faces, square)
    >>> shape_changes([here], [there])[:2].round(2).tolist()
    [[0.2, 0.0, 0.0], [0.0, -0.2, 0.0]]
    """
    others_by_id = {other.bubble_id: other for other in others}
    changes = []
    for mesh in meshes:
        change = np.zeros((len(mesh.vertices), 3))
        other = others_by_id.get(mesh.bubble_id)
        if other is not None and len(other.vertices) == len(mesh.vertices):
            own = mesh.vertices - mesh.vertices.mean(axis=0)
            theirs = other.vertices - other.vertices.mean(axis=0)
            radius = float(np.linalg.norm(own, axis=1).max())
            difference = theirs - own
            if np.linalg.norm(difference, axis=1).mean() <= SHAPE_CHANGE_LIMIT * radius:
                change = difference
        changes.append(change)
    return np.vstack(changes) if changes else np.zeros((0, 3))


def _averaged(
    states: list[TracedState], seen_plate: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The frame that is the average of its sub-frame `states`, a state that did not trace a
    pixel having seen the (h, w, 3) `seen_plate` there, exactly: (h, w, len(FRAME_CHANNELS)) its
    channels, (h, w, SLOTS) its ranked slots and their coverage, (h, w) the samples each pixel
    took. The work runs on the pixels some state traced only, so its cost follows the bubbles."""
    height, width = seen_plate.shape[:2]
    plate = seen_plate.reshape(-1, 3)
    # each pixel's row among those some state traced (-1: none did)
    row_of = np.full(height * width, -1, dtype=np.int64)
    for state in states:
        row_of[state.pixels] = 0
    reached = np.flatnonzero(row_of >= 0)
    row_of[reached] = np.arange(len(reached))
    count = len(states)
    total = np.zeros((len(reached), len(FRAME_CHANNELS)))
    untraced = np.full(len(reached), count)
    state_slots = np.zeros((len(reached), count * SLOTS), dtype=np.int64)
    state_coverage = np.zeros(state_slots.shape, dtype=np.float32)
    samples = np.zeros(height * width, dtype=np.float32)
    for index, state in enumerate(states):
        rows = row_of[state.pixels]
        total[rows] += state.frame
        untraced[rows] -= 1
        columns = slice(index * SLOTS, (index + 1) * SLOTS)
        state_slots[rows, columns] = state.slots
        state_coverage[rows, columns] = state.coverage / count
        samples[state.pixels] += state.samples
    missed = np.flatnonzero(untraced)
    total[missed, :3] += untraced[missed, None] * plate[reached[missed]]
    image = np.zeros((height * width, len(FRAME_CHANNELS)), dtype=np.float32)
    image[:, :3] = plate
    image[reached] = total / count
    slots = np.zeros((height * width, SLOTS), dtype=np.int64)
    slot_coverage = np.zeros(slots.shape, dtype=np.float32)
    if count == 1:
        # a state's slots are ranked already
        slots[reached], slot_coverage[reached] = state_slots, state_coverage
    else:
        # a pixel whose samples met no bubble keeps no slot: ranking it would give zeros
        met = np.count_nonzero(state_slots, axis=1) > 0
        slots[reached[met]], slot_coverage[reached[met]] = ranked(
            state_slots[met], state_coverage[met], SLOTS
        )
    return (
        image.reshape(height, width, -1),
        slots.reshape(height, width, SLOTS),
        slot_coverage.reshape(height, width, SLOTS),
        samples.reshape(height, width),
    )


def _bounding(
    vertices: np.ndarray, starts: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray]:
    """The bounding box of each bubble's vertices, ((N, 3) lows, (N, 3) highs), and the radius
    (N,) of the sphere about the box's centre that holds them: bubble `k`'s are the (V, 3)
    `vertices` from `starts[k]` to the next start (a mesh has vertices: starts ascend)."""
    if not len(starts):
        return (np.zeros((0, 3)), np.zeros((0, 3))), np.zeros(0)
    lows = np.minimum.reduceat(vertices, starts, axis=0)
    highs = np.maximum.reduceat(vertices, starts, axis=0)
    owner = np.repeat(np.arange(len(starts)), np.diff([*starts, len(vertices)]))
    reach = np.linalg.norm(vertices - ((lows + highs) / 2)[owner], axis=1)
    return (lows, highs), np.maximum.reduceat(reach, starts)


def _power_of_two(count: int) -> int:
    """The least power of two >= `count`."""
    return 1 << max(0, count - 1).bit_length()
