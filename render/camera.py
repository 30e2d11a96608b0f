"""The scene file's camera as geometry: its up vector and what it sees of a bubble."""

from __future__ import annotations

import numpy as np

from bubble_render.scene import Camera

__all__ = ["pixels_across", "up_vector"]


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
