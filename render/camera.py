"""The scene file's camera as geometry: its up vector, what it sees of a bubble, and the camera
a scene without one gets."""

from __future__ import annotations

import numpy as np

from bubble_render.scene import Camera, Scene
from bubble_render.sim.bubbles import Bubbles

__all__ = ["default_camera", "pixel_cosines", "pixels_across", "up_vector"]


def up_vector(position, target) -> list[float]:
    """The up direction for a look-at frame: +y, unless it looks (nearly) straight up or down,
    where +z serves instead."""
    view = np.subtract(target, position)
    return [0.0, 1.0, 0.0] if abs(view[1]) < 0.999 * np.linalg.norm(view) else [0.0, 0.0, 1.0]


def pixels_across(centers: np.ndarray, radii: np.ndarray, camera: Camera, width: int) -> np.ndarray:
    """On-screen diameter in pixels of spheres seen by the pinhole camera.

    Parameters
    ----------
    centers : (N, 3) float
    radii : (N,) float
    camera : Camera
    width : int
        Image width: the field of view is horizontal.

    Returns
    -------
    diameters : (N,) float
        Infinite for a sphere at or behind the camera's plane.
    """
    position = np.asarray(camera.position, dtype=np.float64)
    forward = np.subtract(camera.target, position)
    forward = forward / np.linalg.norm(forward)
    depth = (centers - position) @ forward
    focal = width / (2.0 * np.tan(np.radians(camera.fov) / 2.0))
    return np.where(depth > 0, 2.0 * radii * focal / np.where(depth > 0, depth, 1.0), np.inf)


def default_camera(scene: Scene, bubbles_per_frame: list[Bubbles]) -> Camera:
    """A camera that frames the region the bubbles cover over the frames, at the plate's aspect.

    It looks along -z at the centre of that region, from as far as the horizontal field of view
    needs to show the region with a tenth of its size to spare on each side.
    """
    fov = Camera().fov
    points = [b.control_points.reshape(-1, 2) for b in bubbles_per_frame if len(b)]
    if not points:
        return Camera()
    every = np.concatenate(points)
    low, high = every.min(axis=0), every.max(axis=0)
    center = (low + high) / 2
    half = (high - low) / 2 * 1.2 + 1e-9
    width, height = scene.render.resolution
    tangent = np.tan(np.radians(fov) / 2)
    distance = max(half[0] / tangent, half[1] * width / height / tangent)
    target = (float(center[0]), float(center[1]), 0.0)
    # derived, not written by anyone: it may stand past the limits a scene file's camera keeps
    return Camera.model_construct(
        fov=fov, position=(target[0], target[1], float(distance)), target=target
    )


def pixel_cosines(tangent: float, width: int, height: int) -> np.ndarray:
    """(h, w) cosine between each pixel centre's ray and the viewing direction of a pinhole whose
    horizontal field of view is ``2 atan(tangent)``."""
    x = ((np.arange(width) + 0.5) / width * 2 - 1) * tangent
    y = ((np.arange(height) + 0.5) / height * 2 - 1) * tangent * height / width
    return 1.0 / np.sqrt(1.0 + x[None, :] ** 2 + y[:, None] ** 2)
