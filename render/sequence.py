"""One Mitsuba scene per sequence: built once, its bubble geometry rewritten every frame.

The kernel Mitsuba generates depends on the number of shapes, so the scene holds a fixed pool of
mesh shapes, as many as the sequence's first rendered frame has bubbles (merges only ever lower
the count). Each frame writes every live bubble into a shape and parks the rest, shrunk to a
point just behind the camera where no camera ray meets them. One kernel compiles per pass for the
whole sequence and memory stays flat.

Bubble coverage (the EXR's alpha) cannot come from the film once the plate fills the view, so a
second, one-bounce pass with the plate's texture swapped for white measures it: what stays dark
is covered by a bubble. It uses the beauty pass's samples (same sampler, spp and seed).
"""

from __future__ import annotations

import numpy as np

from bubble_render.render import variant as variants
from bubble_render.render.camera import up_vector
from bubble_render.scene import Render
from bubble_render.sim.mesh import BubbleMesh

__all__ = ["SequenceRenderer"]

#: parked shapes are shrunk by this factor onto a point behind the camera
PARK_SCALE = 1e-7


class SequenceRenderer:
    """Renders the frames of one sequence with one Mitsuba scene.

    Parameters
    ----------
    settings : Render
        Resolution, spp, depth, sampler, camera and background distance.
    plate : (height, width, 3) float32
        Linear plate, already the size of the render.
    sky : (h, w, 3) float32
        Linear equirectangular environment light.
    first_meshes : list of BubbleMesh
        The first rendered frame's bubbles: they size the pool of shapes.
    variant : str
        A Mitsuba variant this machine can run.
    """

    def __init__(
        self,
        settings: Render,
        plate: np.ndarray,
        sky: np.ndarray,
        first_meshes: list[BubbleMesh],
        variant: str,
    ):
        variants.set_variant(variant)
        import mitsuba as mi

        self._mi = mi
        self.variant = variant
        self.settings = settings
        self.pool_size = max(1, len(first_meshes))
        width, height = settings.resolution
        camera = settings.camera
        position, target = np.array(camera.position), np.array(camera.target)
        view = target - position
        self._camera_to_world = mi.ScalarTransform4f().look_at(
            origin=position.tolist(), target=target.tolist(), up=up_vector(camera)
        )
        self._park_point = position - 1e-3 * view / np.linalg.norm(view)
        distance = float(np.linalg.norm(view)) + settings.background_distance
        half_width = distance * np.tan(np.radians(camera.fov) / 2)
        half_height = half_width * height / width
        # Rectangle frame = camera frame turned 180 degrees about its up axis: faces the camera,
        # and its u axis runs to the camera's right like the image's columns.
        plate_to_world = (
            self._camera_to_world
            @ mi.ScalarTransform4f().translate([0.0, 0.0, distance])
            @ mi.ScalarTransform4f().scale([-half_width, half_height, -1.0])
        )
        # Bitmap rows run top-down, texture v bottom-up.
        self._plate = np.ascontiguousarray(plate[::-1], dtype=np.float32)
        scene = {
            "type": "scene",
            "integrator": {"type": "path", "max_depth": settings.max_depth},
            "sensor": {
                "type": "perspective",
                "fov": camera.fov,
                "fov_axis": "x",
                "to_world": self._camera_to_world,
                "film": {
                    "type": "hdrfilm",
                    "width": width,
                    "height": height,
                    "pixel_format": "rgb",
                    "rfilter": {"type": "box"},
                },
                "sampler": {"type": settings.sampler, "sample_count": settings.spp},
            },
            "sky": {"type": "envmap", "bitmap": mi.Bitmap(np.ascontiguousarray(sky))},
            "plate": {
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
            },
        }
        bsdf = mi.load_dict({"type": "dielectric", "int_ior": "air", "ext_ior": "water"})
        template = first_meshes[0] if first_meshes else None
        for index in range(self.pool_size):
            props = mi.Properties()
            props["bsdf"] = bsdf
            vertex_count = len(template.vertices) if template else 3
            face_count = len(template.faces) if template else 1
            scene[f"bubble_{index}"] = mi.Mesh(
                f"bubble_{index}", vertex_count, face_count, props=props, has_vertex_normals=True
            )
        self.scene = mi.load_dict(scene)
        self.params = mi.traverse(self.scene)
        self._coverage_integrator = mi.load_dict({"type": "path", "max_depth": 1})
        self._plate_key = "plate.emitter.radiance.data"
        self._white = np.ones_like(self._plate)
        self._parked = _point_mesh(self._park_point, template)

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
        self.params.update()

    def render(self, meshes: list[BubbleMesh], seed: int) -> tuple[np.ndarray, np.ndarray]:
        """Beauty and bubble coverage of one frame.

        Returns
        -------
        beauty : (height, width, 3) float32
            Linear radiance: the bubbles over the plate.
        coverage : (height, width) float32
            Fraction of each pixel's samples whose camera ray first meets a bubble.
        """
        mi = self._mi
        self.set_bubbles(meshes)
        spp = self.settings.spp
        beauty = np.array(mi.render(self.scene, spp=spp, seed=seed), dtype=np.float32)
        self._set_plate(self._white)
        try:
            lit = np.array(
                mi.render(self.scene, integrator=self._coverage_integrator, spp=spp, seed=seed),
                dtype=np.float32,
            )
        finally:
            self._set_plate(self._plate)
        coverage = np.clip(1.0 - lit.mean(axis=2), 0.0, 1.0)
        return beauty[..., :3], coverage

    def _set_plate(self, texels: np.ndarray) -> None:
        self.params[self._plate_key] = type(self.params[self._plate_key])(texels)
        self.params.update()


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
