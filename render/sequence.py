"""One Mitsuba scene per sequence: built once, its bubble geometry rewritten every frame.

The kernel Mitsuba generates depends on the number of shapes, so the scene holds a fixed pool of
mesh shapes, as many as the sequence's first rendered frame has bubbles (merges only ever lower
the count). Each frame writes every live bubble into a shape and parks the rest, shrunk to a
point just behind the camera where no camera ray meets them, so the kernels compile once for the
whole sequence and memory stays flat.

The plate is a black, emitting rectangle that exactly fills the view behind the bubbles (nearest
texel lookup and a box pixel filter), so directly seen pixels are the plate itself and refraction
shows it. Bubble coverage (the EXR's alpha) cannot come from the film once the plate fills the
view. In the JIT variants (llvm, cuda) one pass gives radiance and the bubble layers together
(`integrator`); in scalar_rgb, where a Python integrator would run once per sample, a one-bounce
pass with the plate swapped for white gives the coverage (same samples), and a one-sample AOV
pass the depth, normals and ids.
"""

from __future__ import annotations

import time
from functools import cached_property

import numpy as np

from bubble_render.render import variant as variants
from bubble_render.render.camera import up_vector
from bubble_render.render.integrator import make_layered_integrator
from bubble_render.render.lighting import mitsuba_lights
from bubble_render.scene import Camera, Scene
from bubble_render.sim.mesh import BubbleMesh

__all__ = ["POPE_FRY", "FrameRender", "SequenceRenderer"]

#: parked shapes are shrunk by this factor onto a point behind the camera
PARK_SCALE = 1e-7
#: absorption of pure water (Pope and Fry 1997) at 650, 510 and 475 nm, per metre
POPE_FRY = (0.34, 0.0325, 0.0114)


class FrameRender:
    """One rendered frame: the film's channels, and the layers derived from them on first use
    (so that the writer's thread, not the renderer's, does that work).

    Parameters
    ----------
    image : (h, w, 9) float32
        R, G, B; then, averaged over each pixel's samples, A (1 where the first hit is a bubble)
        and, premultiplied by it, the bubble's camera depth, normal (x, y, z) and pool slot + 1.
    plate_distance : float
        Camera depth of the plate.
    bubble_ids : (pool,) float
        The bubble id in each pool slot (-1 for a parked shape).
    seconds : float
        Wall seconds spent in Mitsuba.
    """

    def __init__(
        self, image: np.ndarray, plate_distance: float, bubble_ids: np.ndarray, seconds: float
    ):
        self.image = image
        self.plate_distance = plate_distance
        self.bubble_ids = bubble_ids
        self.seconds = seconds

    @property
    def beauty(self) -> np.ndarray:
        """(h, w, 3) linear radiance: the bubbles over the plate."""
        return self.image[..., :3]

    @cached_property
    def coverage(self) -> np.ndarray:
        """(h, w) fraction of each pixel's camera rays whose first hit is a bubble."""
        return np.clip(self.image[..., 3], 0.0, 1.0)

    @cached_property
    def _weight(self) -> np.ndarray:
        return np.where(self.image[..., 3] > 0, self.image[..., 3], 1.0)

    @cached_property
    def depth(self) -> np.ndarray:
        """(h, w) camera z-depth of the bubble at the pixel; of the plate where none covers it."""
        depth = np.where(self.coverage > 0, self.image[..., 4] / self._weight, self.plate_distance)
        return depth.astype(np.float32)

    @cached_property
    def normals(self) -> np.ndarray:
        """(h, w, 3) world-space unit normal of the bubble at the pixel; 0 where none."""
        normals = self.image[..., 5:8] / self._weight[..., None]
        length = np.linalg.norm(normals, axis=-1, keepdims=True)
        return (normals / np.where(length > 0, length, 1.0)).astype(np.float32)

    @cached_property
    def ids(self) -> np.ndarray:
        """(h, w) the id of the bubble at the pixel; -1 where none. Where two bubbles share a
        pixel, the slot their average rounds to."""
        slot = np.rint(np.where(self.coverage > 0, self.image[..., 8] / self._weight, 0.0))
        slot = np.clip(slot.astype(int), 0, len(self.bubble_ids))
        return np.r_[-1.0, self.bubble_ids][slot].astype(np.float32)


class SequenceRenderer:
    """Renders the frames of one sequence with one Mitsuba scene.

    Parameters
    ----------
    scene : Scene
        The validated scene: render settings, lights, environment.
    camera : Camera
        The camera (the scene's, or the default framing).
    plate : (height, width, 3) float32
        Linear plate, already the size of the render.
    sky : (h, w, 3) float32
        Linear equirectangular environment.
    first_meshes : list of BubbleMesh
        The first rendered frame's bubbles: they size the pool of shapes.
    variant : str
        A Mitsuba variant this machine can run.
    """

    def __init__(
        self,
        scene: Scene,
        camera: Camera,
        plate: np.ndarray,
        sky: np.ndarray,
        first_meshes: list[BubbleMesh],
        variant: str,
    ):
        variants.set_variant(variant)
        import mitsuba as mi

        self._mi = mi
        self.variant = variant
        self.settings = settings = scene.render
        self.jit = not variant.startswith("scalar")
        self.pool_size = max(1, len(first_meshes))
        width, height = settings.resolution
        position, target = np.array(camera.position), np.array(camera.target)
        view = target - position
        self.forward = view / np.linalg.norm(view)
        camera_to_world = mi.ScalarTransform4f().look_at(
            origin=position.tolist(),
            target=target.tolist(),
            up=up_vector(camera.position, camera.target),
        )
        self._park_point = position - 1e-3 * self.forward
        distance = float(np.linalg.norm(view)) + settings.background_distance
        self._plate_distance = distance
        tangent = np.tan(np.radians(camera.fov) / 2)
        half_width, half_height = distance * tangent, distance * tangent * height / width
        # Rectangle frame = camera frame turned 180 degrees about its up axis: faces the camera,
        # and its u axis runs to the camera's right like the image's columns.
        plate_to_world = (
            camera_to_world
            @ mi.ScalarTransform4f().translate([0.0, 0.0, distance])
            @ mi.ScalarTransform4f().scale([-half_width, half_height, -1.0])
        )
        medium = self._water_medium(scene)
        if medium is not None:
            plate = plate * self._water_transmittance(medium[1], distance, tangent, width, height)
        # Bitmap rows run top-down, texture v bottom-up.
        self._plate = np.ascontiguousarray(plate[::-1], dtype=np.float32)
        self._white = np.ones_like(self._plate)
        inner_type = "volpath" if medium is not None else "path"
        self._inner = mi.load_dict({"type": inner_type, "max_depth": settings.max_depth})
        sensor = {
            "type": "perspective",
            "fov": camera.fov,
            "fov_axis": "x",
            "to_world": camera_to_world,
            "film": {
                "type": "hdrfilm",
                "width": width,
                "height": height,
                "pixel_format": "rgb",
                "rfilter": {"type": "box"},
            },
            "sampler": {"type": settings.sampler, "sample_count": settings.spp},
        }
        plate_shape = {
            "type": "rectangle",
            "to_world": plate_to_world,
            # black: the plate only emits, so directly seen pixels are the plate itself
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.0}},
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
        description = {"type": "scene", "sensor": sensor, "plate": plate_shape}
        if medium is not None:
            water, _ = medium
            sensor["medium"] = water
            plate_shape["exterior"] = water
            center = (position + target) / 2
            half = 1.5 * max(distance, half_width, half_height)
            description["water"] = {
                "type": "cube",
                "to_world": mi.ScalarTransform4f().translate(center.tolist()).scale(half),
                "bsdf": {"type": "null"},
                "interior": water,
            }
        description.update(mitsuba_lights(scene, sky))
        bsdf = (
            {"type": "roughdielectric", "alpha": settings.roughness}
            if settings.roughness > 0
            else {"type": "dielectric"}
        )
        bsdf = mi.load_dict({**bsdf, "int_ior": "air", "ext_ior": "water"})
        template = first_meshes[0] if first_meshes else None
        for index in range(self.pool_size):
            props = mi.Properties()
            props["bsdf"] = bsdf
            if medium is not None:
                props["exterior"] = medium[0]
            description[f"bubble_{index}"] = mi.Mesh(
                f"bubble_{index}",
                len(template.vertices) if template else 3,
                len(template.faces) if template else 1,
                props=props,
                has_vertex_normals=True,
            )
        self.scene = mi.load_dict(description)
        self.params = mi.traverse(self.scene)
        self._plate_key = "plate.emitter.radiance.data"
        self._parked = _point_mesh(self._park_point, template)
        self._slots = self._slot_lookup()
        #: what the beauty pass renders with: everything at once in the JIT variants
        self.integrator = self._inner
        if self.jit:
            table = mi.Float(self._slots.astype(np.float32))
            self.integrator = make_layered_integrator(self._inner, self.forward, table)
        else:
            self._coverage_integrator = mi.load_dict({"type": "path", "max_depth": 1})
            self._aov_integrator = mi.load_dict(
                {"type": "aov", "aovs": "dd:depth,nn:sh_normal,id:shape_index"}
            )
        self._pixel_cosine = _pixel_cosines(tangent, width, height)
        self._bubble_ids = np.full(self.pool_size, -1.0)

    def _water_medium(self, scene: Scene):
        """The absorbing water medium and its per-unit coefficients, or None."""
        water = scene.render.water
        if not water.absorption:
            return None
        sigma = np.array(POPE_FRY) * water.metres_per_unit
        medium = self._mi.load_dict(
            {
                "type": "homogeneous",
                "albedo": {"type": "rgb", "value": 0.0},
                "sigma_t": {"type": "rgb", "value": (sigma / sigma.max()).tolist()},
                "scale": float(sigma.max()),
            }
        )
        return medium, sigma

    @staticmethod
    def _water_transmittance(sigma, distance, tangent, width, height) -> np.ndarray:
        """1 / transmittance of the water between the camera and each plate pixel: emitting the
        plate this much brighter keeps the directly seen plate equal to the plate."""
        cosine = _pixel_cosines(tangent, width, height)
        path = distance / cosine
        return np.exp(path[..., None] * sigma[None, None, :]).astype(np.float32)

    def _slot_lookup(self) -> np.ndarray:
        """Pool slot + 1 of each shape, indexed as the variant's shape_index AOV numbers shapes
        (registry ids in the JIT variants, 1 + position in the scene's shape list in scalar)."""
        mi = self._mi
        import drjit as dr

        shapes = self.scene.shapes()
        names = [shape.id() for shape in shapes]
        if self.jit:
            keys = [int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(s))[0]) for s in shapes]
        else:
            keys = list(range(1, len(shapes) + 1))
        table = np.zeros(max(keys) + 1)
        for key, name in zip(keys, names, strict=True):
            if name.startswith("bubble_"):
                table[key] = int(name.removeprefix("bubble_")) + 1
        return table

    def _assign(self, key: str, values: np.ndarray) -> None:
        self.params[key] = type(self.params[key])(np.ascontiguousarray(values).ravel())

    def set_bubbles(self, meshes: list[BubbleMesh]) -> None:
        """Write this frame's bubbles into the pool and park the unused shapes."""
        if len(meshes) > self.pool_size:
            raise ValueError(
                f"{len(meshes)} bubbles do not fit a pool of {self.pool_size}: bubbles only merge"
            )
        for index in range(self.pool_size):
            mesh = meshes[index] if index < len(meshes) else self._parked
            name = f"bubble_{index}"
            self._assign(f"{name}.vertex_positions", mesh.vertices)
            self._assign(f"{name}.faces", mesh.faces.astype(np.uint32))
            self._assign(f"{name}.vertex_normals", mesh.normals)
        self._bubble_ids = np.array(
            [m.bubble_id for m in meshes] + [-1] * (self.pool_size - len(meshes)), dtype=np.float64
        )
        self.params.update()

    def render(self, meshes: list[BubbleMesh], seed: int) -> FrameRender:
        """Beauty and bubble layers of one frame."""
        self.set_bubbles(meshes)
        start = time.perf_counter()
        image = self._render_jit(seed) if self.jit else self._render_scalar(seed)
        return FrameRender(
            image, self._plate_distance, self._bubble_ids, time.perf_counter() - start
        )

    def _render_jit(self, seed: int) -> np.ndarray:
        mi = self._mi
        spp = self.settings.spp
        return np.array(
            mi.render(self.scene, integrator=self.integrator, spp=spp, seed=seed), dtype=np.float32
        )

    def _render_scalar(self, seed: int) -> np.ndarray:
        """The JIT pass's channels from three scalar passes: beauty; coverage with the plate
        white, one bounce, the same samples; depth, normal and shape from one sample a pixel."""
        mi = self._mi
        spp = self.settings.spp
        beauty = np.array(
            mi.render(self.scene, integrator=self.integrator, spp=spp, seed=seed), dtype=np.float32
        )[..., :3]
        self._set_plate(self._white)
        try:
            lit = np.array(
                mi.render(self.scene, integrator=self._coverage_integrator, spp=spp, seed=seed),
                dtype=np.float32,
            )
        finally:
            self._set_plate(self._plate)
        coverage = np.clip(1.0 - lit[..., :3].mean(axis=2), 0.0, 1.0)
        layers = np.array(
            mi.render(self.scene, integrator=self._aov_integrator, spp=1, seed=seed),
            dtype=np.float32,
        )[..., -5:]
        slot = self._slots[np.clip(np.rint(layers[..., 4]).astype(int), 0, len(self._slots) - 1)]
        # where the one sample missed the bubbles it saw the plate: its depth, and no normal
        hit = (slot > 0).astype(np.float32)
        depth = layers[..., 0] * self._pixel_cosine
        premultiplied = [depth, *(layers[..., 1:4] * hit[..., None]).transpose(2, 0, 1), slot]
        return np.dstack([beauty, coverage, *(layer * coverage for layer in premultiplied)]).astype(
            np.float32
        )

    def _set_plate(self, texels: np.ndarray) -> None:
        self.params[self._plate_key] = type(self.params[self._plate_key])(texels)
        self.params.update()


def _pixel_cosines(tangent: float, width: int, height: int) -> np.ndarray:
    """(h, w) cosine between each pixel centre's ray and the viewing direction."""
    x = ((np.arange(width) + 0.5) / width * 2 - 1) * tangent
    y = ((np.arange(height) + 0.5) / height * 2 - 1) * tangent * height / width
    return 1.0 / np.sqrt(1.0 + x[None, :] ** 2 + y[:, None] ** 2)


def _point_mesh(point: np.ndarray, template: BubbleMesh | None) -> BubbleMesh:
    """A mesh of the template's topology shrunk onto `point` (parks an unused shape)."""
    if template is None:
        vertices = np.zeros((3, 3), np.float32)
        faces = np.array([[0, 1, 2]], np.int32)
        normals = np.tile(np.array([0, 0, 1], np.float32), (3, 1))
        template = BubbleMesh(-1, vertices, faces, normals)
    center = template.vertices.mean(axis=0)
    vertices = (point + PARK_SCALE * (template.vertices - center)).astype(np.float32)
    return BubbleMesh(-1, vertices, template.faces, template.normals)
