"""One Mitsuba scene per sequence (two in the JIT variants: the backdrop's and the bubbles'):
built once, its bubble geometry rewritten every frame.

The kernel Mitsuba generates depends on the number of shapes, and its tracing cost on their
count, so all the bubbles of a frame are one mesh shape: each frame rewrites its vertices,
normals and faces (any number of bubbles, of any resolution), and a table from face to bubble
gives the id layer. The kernels compile once for the whole sequence and
memory stays flat. The mesh's buffers keep room to spare, in sizes that only grow by powers of
two (a new size builds new small kernels): spare vertices wait on a point just behind the
camera, where no camera ray meets them, and spare faces have no area.

A frame is rendered as one or more sub-frame states (`shutter`): each moves the bubbles to its
time and renders its share of the samples, always the same count, into the frame's average, so
motion blur adds no kernel. In the JIT variants the states' bubbles lie apart in the one mesh
(`shutter.Copies`, a scene of their own beside the backdrop's), so a frame builds its
ray-tracing structure once and traces every state in one kernel launch. Mitsuba sees the
scene scaled to bubbles of radius about 1 (`shutter.mitsuba_scale`): its fixed ray offset would
bend the rays of millimetre bubbles in a scene in metres too little. Depths come back in scene
units.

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
from collections.abc import Iterable
from dataclasses import replace

import numpy as np

from bubble_render.render import variant as variants
from bubble_render.render.bubble_layout import bounding, lay_out, shape_changes
from bubble_render.render.camera import FrameCamera
from bubble_render.render.footprint import Footprint, bubble_rectangles
from bubble_render.render.frame_render import FrameRender, averaged
from bubble_render.render.integrator import PixelTracer, TracerView, registry_id
from bubble_render.render.lighting import environment_transform, light_transform, mitsuba_lights
from bubble_render.render.memory import keep_freed_memory
from bubble_render.render.shutter import (
    apart,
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
)
from bubble_render.render.vectors import motion_vectors
from bubble_render.render.view import (
    View,
    camera_view,
    footprint_pinhole,
    lens_margin,
    plate_emission,
    plate_texels,
    water_extent,
)
from bubble_render.render.water import check_water, water_sigma
from bubble_render.scene import Scene
from bubble_render.sim.bubble_mesh import BubbleMesh
from bubble_render.sim.trajectory import FrameMotion

__all__ = ["SequenceRenderer"]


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
    lenses : iterable of FrameCamera
        Other frames' cameras whose lenses it will be given (`set_lens`: a zoom, a focus
        pull): the plate's margin, the water's extent and the kind of lens make room for them.
    """

    def __init__(
        self,
        scene: Scene,
        camera: FrameCamera,
        plate: np.ndarray,
        sky: np.ndarray,
        variant: str,
        lenses: Iterable[FrameCamera] = (),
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
        self._scene_view = scene
        self._camera = camera
        self._view = camera_view(scene, camera, self.origin, self.scale)
        #: the lens it renders with now, and the view of every lens it may be given (`set_lens`)
        self._lens = camera.lens()
        self._lens_views = {self._lens: self._view}
        for other in lenses:
            self._lens_views.setdefault(other.lens(), self._lens_view(other))
        #: the camera as the footprint projects with it, Mitsuba units
        self._pinhole = footprint_pinhole(self._view, settings.resolution)
        check_water(scene, camera)
        self._sigma = sigma = water_sigma(scene)
        #: what the plate emits per unit seen: the direct view's water absorption taken back
        #: (of the view and the water alone: the same for every plate of a lens)
        self._emission = plate_emission(self._view, sigma, self.scale, settings.resolution)
        self._margin = max(
            lens_margin(view, settings.resolution) for view in self._lens_views.values()
        )
        self._take_plate(plate)
        water = self._load(scene, sky, sigma)
        self._shape_kinds = self._shape_lookup()
        self._tracing = self._tracing_strategy(sigma, water)
        #: where spare vertices wait, scene units: just behind the camera
        self._park_point = self.origin + (self._view.position - 1e-3 * self._view.forward) / (
            self.scale
        )
        #: the frame's bubbles as the mesh holds them
        self._layout = lay_out([], (0, 0), self._park_point, -self._view.forward)
        #: each bubble's bounding box ((N, 3) lows and highs) and sphere about its centre ((N,)
        #: radii), scene units, as the state shapes it
        self._bounds, self._radii = self._layout.bounds, self._layout.radii
        #: whether a frame's plate or view has replaced those it was made with (`restore`)
        self.moved = False
        dr.eval()  # the set-up's pending work runs now, not fused into the first frame's kernel

    def restore(self, plate: np.ndarray, sky: np.ndarray) -> None:
        """Back to the plate and environment it was made with (the same ones, given again),
        unmoved and with its first lens: a renderer kept from a run whose frames moved it
        (`set_plate`, `set_view`, `set_lens`)."""
        self.set_lens(self._camera)
        self.set_plate(plate)
        self.set_view(sky, np.eye(3), np.zeros(3))
        self.moved = False

    def _lens_view(self, camera: FrameCamera) -> View:
        """The reference camera's view with `camera`'s lens (field of view, lens radius, focus)."""
        lensed = replace(
            self._camera,
            fov=camera.fov,
            aperture=camera.aperture,
            focus_distance=camera.focus_distance,
        )
        return camera_view(self._scene_view, lensed, self.origin, self.scale)

    def set_lens(self, camera: FrameCamera) -> None:
        """Render the frames from now on with `camera`'s lens (a zoom's field of view, a focus
        pull's distance, the lens radius; made room for as `lenses`), the plate laid out anew
        to fill its view; nothing changes where it is the current one."""
        lens = camera.lens()
        if lens == self._lens:
            return
        if lens not in self._lens_views:
            raise ValueError(f"a lens the renderer was not made for: {lens}")
        self.moved = True
        self._lens, self._view = lens, self._lens_views[lens]
        view = self._view
        self._pinhole = footprint_pinhole(view, self.settings.resolution)
        params = self.params
        self._set_lens_parameters()
        params["plate.to_world"] = self._plate_to_world()
        self._emission = plate_emission(view, self._sigma, self.scale, self.settings.resolution)
        self._tracing.set_lens(self._pinhole)
        self.set_plate(self.seen_plate)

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
                params["sky.data"] = type(params["sky.data"])(
                    wrapped.astype(np.float32, copy=False)
                )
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
        if self.jit:
            # a scene of their own, rebuilt each frame, which the backdrop's never is
            self.bubbles = mi.load_dict({"type": "scene", "bubbles": self._bubble_mesh(None)})
        else:  # Mitsuba's integrators see one scene
            description["bubbles"] = self._bubble_mesh(water)
        self.scene = mi.load_dict(description)
        self.params = mi.traverse(self.scene)
        if not self.jit:
            self.bubbles = self.scene
        self._bubble_params = mi.traverse(self.bubbles) if self.jit else self.params
        if len(self._lens_views) > 1:
            self._set_lens_parameters()
            self.params.update()
        # what the sampler makes of the count (multijitter: a product of two near-equal
        # numbers), for the header
        sampler = self.scene.sensors()[0].sampler().clone()
        sampler.set_sample_count(self.state_spp)
        self.state_spp = int(sampler.sample_count())
        return water

    def _texture(self, seen: np.ndarray) -> np.ndarray:
        """The plate's texels that show the (h, w, 3) image `seen` (`view.plate_texels`)."""
        return plate_texels(seen, self._emission, self._margin)

    def _tracing_strategy(self, sigma: np.ndarray | None, water) -> JitTracing | ScalarTracing:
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
            self.bubbles,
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

    def _camera_to_world(self):
        return self._mi.ScalarTransform4f().look_at(
            origin=self._view.position.tolist(), target=[0.0, 0.0, 0.0], up=self._view.up.tolist()
        )

    def _sensor(self, crop: Crop | None = None) -> dict:
        """A pinhole, or a thin lens when any of its lenses has an aperture; its film cropped to the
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
        if any(view.aperture > 0 for view in self._lens_views.values()):
            sensor["type"] = "thinlens"
            sensor["aperture_radius"] = self._view.aperture
            sensor["focus_distance"] = self._view.focus_distance
        return sensor

    def _set_lens_parameters(self) -> None:
        """The sensor's field of view, and a thin lens' radius and focus, the current view's;
        data to the kernel, not constants in it (Mitsuba makes the field of view opaque
        itself), so that a zoom or a focus pull compiles nothing."""
        import drjit as dr

        params, view = self.params, self._view
        params["sensor.x_fov"] = view.fov
        if "sensor.focus_distance" in params:
            kind = type(params["sensor.focus_distance"])
            for name, value in (
                ("aperture_radius", view.aperture),
                ("focus_distance", view.focus_distance),
            ):
                params[f"sensor.{name}"] = dr.opaque(kind, value) if dr.is_jit_v(kind) else value

    def _plate_to_world(self):
        """Where the plate rectangle stands: filling the view at the plate's depth, and the
        thin lens' margin beyond it (the plate's edge texels repeated there)."""
        mi = self._mi
        width, height = self.settings.resolution
        distance = self._view.plate_distance
        texel = 2.0 * distance * self._view.tangent / width
        half_width = texel * (width / 2 + self._margin)
        half_height = texel * (height / 2 + self._margin)
        # Rectangle frame = camera frame turned 180 degrees about its up axis: faces the camera,
        # and its u axis runs to the camera's right like the image's columns.
        return (
            self._camera_to_world()
            @ mi.ScalarTransform4f().translate([0.0, 0.0, distance])
            @ mi.ScalarTransform4f().scale([-half_width, half_height, -1.0])
        )

    def _water_extent(self) -> tuple[np.ndarray, float]:
        """The water's cube (`view.water_extent`) around the widest of the lenses' views."""
        widest = max(self._lens_views.values(), key=lambda view: view.tangent)
        return water_extent(widest, self.settings.resolution)

    def _plate_shape(self) -> dict:
        """The emitting plate rectangle (`_plate_to_world`)."""
        mi = self._mi
        return {
            "type": "rectangle",
            "to_world": self._plate_to_world(),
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

    def _shape_lookup(self) -> np.ndarray:
        """What each shape is (1 the bubbles, -1 the backdrop: the plate and the water's cube,
        0 any other), indexed as the
        variant's shape_index AOV numbers shapes (registry ids in the JIT variants, 1 + position
        in the scene's shape list in scalar)."""
        mi = self._mi
        shapes = list(self.scene.shapes())
        if self.jit:
            shapes += list(self.bubbles.shapes())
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
        """The bubbles' mesh's parameter `key` (``bubbles.faces``, ...) made `values`."""
        params = self._bubble_params
        current = params[key]
        value = type(current)(np.ascontiguousarray(values).ravel())
        if len(value) == len(current):
            params[key] = value
            return
        # a buffer that changes size: SceneParameters would compare it with the old one element
        # by element in the scalar variants, and fail
        node, value_type, _, _ = params.properties[key]
        params.set_dirty(key)
        params.set_property(node, value_type, value)

    def set_bubbles(self, meshes: list[BubbleMesh], offsets: np.ndarray | None = None) -> None:
        """Make this frame's bubbles the scene's, each moved by its row of the (N, 3) `offsets`
        (scene units) if given."""
        self._lay_out(meshes)
        self._move_bubbles(offsets)

    def _lay_out(self, meshes: list[BubbleMesh]) -> None:
        """This frame's bubbles as the mesh's faces (`bubble_layout.lay_out`), once per
        sub-frame state the mesh holds (`_copies`), and their vertices to be placed
        (`_move_bubbles`, `_trace_together`)."""
        layout = lay_out(meshes, self._layout.capacity, self._park_point, -self._view.forward)
        self._layout = layout
        copies = self._copies
        vertex_room = layout.capacity[0]
        faces = np.vstack([layout.faces + copy * vertex_room for copy in range(copies)])
        self._assign("bubbles.faces", faces.astype(np.uint32))
        self._tracing.set_face_slots(np.tile(layout.face_slots, copies))
        self._bounds, self._radii = layout.bounds, layout.radii

    def _state_vertices(self, offsets: np.ndarray | None, shape: np.ndarray | None) -> np.ndarray:
        """(V, 3) the mesh's vertices, scene units: each bubble at its frame position moved by
        its row of `offsets`, its vertices moved by `shape` ((V, 3): its change of shape) if
        given; the bounds follow the shape."""
        layout = self._layout
        vertices = layout.vertices
        self._bounds, self._radii = layout.bounds, layout.radii
        if shape is not None:
            vertices = vertices + shape
            self._bounds, self._radii = bounding(vertices[: layout.used_vertices], layout.starts)
        if offsets is not None:
            vertices = vertices + np.vstack([offsets, np.zeros(3)])[layout.vertex_owner]
        return vertices

    def _move_bubbles(self, offsets: np.ndarray | None, shape: np.ndarray | None = None) -> None:
        """Put the bubbles where `_state_vertices` says, in every copy the mesh holds."""
        vertices = self._to_mitsuba(self._state_vertices(offsets, shape))
        self._place(np.tile(vertices, (self._copies, 1)))

    def _place(self, vertices: np.ndarray) -> None:
        """The mesh's (V, 3) `vertices`, Mitsuba units, with the mesher's normals."""
        self._assign("bubbles.vertex_positions", vertices)
        # new positions make Mitsuba recompute the normals: keep the mesher's (and the PLY's)
        self._assign("bubbles.vertex_normals", np.tile(self._layout.normals, (self._copies, 1)))
        self._bubble_params.update()

    @property
    def _copies(self) -> int:
        """Sub-frame states the bubbles' mesh holds at once: every one of a frame's in the JIT
        variants (one kernel launch traces them all: `shutter.Copies`), one in scalar."""
        return len(self.times) if self.jit else 1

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
        the way, from its own towards theirs (`shape_changes`). The JIT variants trace every
        state in one launch over one acceleration structure (`_trace_together`), scalar one
        state after another. Only the pixels some state's bubbles can reach are traced
        (`footprint`); every other pixel is the plate, exactly. What follows the states (their
        average, the slots' ranking) runs on the traced pixels only, so its cost follows the
        bubbles too.
        """
        if motion is None and len(self.times) > 1 and meshes:
            raise ValueError("an open shutter needs the bubbles' motion")
        start = time.perf_counter()
        self._lay_out(meshes)
        changes: list[np.ndarray | None] = [None, None]
        if neighbours is not None and len(self.times) > 1 and meshes:
            spare = np.zeros((self._layout.capacity[0] - self._layout.used_vertices, 3))
            changes = [
                None if other is None else np.vstack([shape_changes(meshes, other), spare])
                for other in neighbours
            ]
        moments = []
        for moment in self.times:
            offsets = state_motion = shape = None
            if moment != 0 and meshes and motion is not None:
                offsets = state_offsets(moment, motion.backward, motion.forward)
            if self.spread > 0 and meshes and motion is not None:
                velocities = state_velocities(moment, motion.backward, motion.forward)
                state_motion = StateMotion(velocities * self.scale, self.spread)
            towards = changes[0] if moment < 0 else changes[1]
            if towards is not None and moment != 0:
                shape = abs(moment) * towards
            moments.append((offsets, state_motion, shape))
        tracing = self._tracing
        if isinstance(tracing, JitTracing):
            states = [self._trace_together(tracing, moments, seed)]
        else:
            states = []
            for index, (offsets, state_motion, shape) in enumerate(moments):
                self._move_bubbles(offsets, shape)
                footprint = self.footprint(offsets, state_motion)
                states.append(tracing.trace(footprint, state_seed(seed, index)))
        image, slots, slot_coverage, samples = averaged(states, self.seen_plate)
        vectors = self._vectors(image, slots[..., 0], motion)
        image[..., FRAME_CHANNELS.index("Z")] /= self.scale  # depth back in scene units
        return FrameRender(
            image,
            self._view.plate_distance / self.scale,
            self._layout.bubble_ids,
            time.perf_counter() - start,
            self.state_spp * len(self.times),
            samples,
            slots,
            slot_coverage,
            vectors,
        )

    def _trace_together(self, tracing: JitTracing, moments: list, seed: int) -> TracedState:
        """Every sub-frame state of `moments` ((offsets, motion, shape) each, as `render` makes
        them) traced by `tracing` in one launch: the states' bubbles laid apart in the one mesh
        (`shutter.Copies`), each sample taking its state by its time."""
        vertices, footprints, motions = [], [], []
        for offsets, state_motion, shape in moments:
            vertices.append(self._to_mitsuba(self._state_vertices(offsets, shape)))
            footprints.append(self.footprint(offsets, state_motion))
            motions.append(state_motion)
        copies = None
        if len(moments) > 1 and len(self._layout.starts):
            copies = apart([fp.spheres for fp in footprints if fp.spheres is not None])
            vertices = [
                moved + shift for moved, shift in zip(vertices, copies.offsets, strict=True)
            ]
        self._place(np.vstack(vertices))
        return tracing.trace(footprints, seed, motions, copies)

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
