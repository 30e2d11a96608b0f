"""The water between the camera and the plate: how much light it absorbs on the way."""

from __future__ import annotations

import math

import numpy as np

from bubble_render.errors import SceneError
from bubble_render.render.camera import FrameCamera
from bubble_render.scene import Scene

__all__ = ["MAX_OPTICAL_DEPTH", "POPE_FRY", "check_water", "plate_path", "water_sigma"]

#: absorption of pure water (Pope and Fry 1997) at 650, 510 and 475 nm, per metre
POPE_FRY = (0.34, 0.0325, 0.0114)
#: the most absorption allowed on the way to the plate's corner: e^-60 (1e-26) of its light
#: is far below any image, and the plate, emitted e^60 brighter to show as itself, stays far
#: inside float32 (e^88)
MAX_OPTICAL_DEPTH = 60.0


def water_sigma(scene: Scene) -> np.ndarray | None:
    """(3,) absorption of the water per scene unit, or None when the water is clear."""
    if not scene.render.water.absorption:
        return None
    return np.array(POPE_FRY) * scene.metres_per_unit


def plate_path(scene: Scene, camera: FrameCamera) -> float:
    """The longest way from the camera to the plate (to the frame's corner), scene units."""
    distance = math.dist(camera.position, camera.target) + scene.background_distance
    width, height = scene.render.resolution
    tangent = math.tan(math.radians(camera.fov) / 2)
    return distance * math.hypot(1.0, tangent, tangent * height / width)


def check_water(scene: Scene, camera: FrameCamera) -> None:
    """Refuse absorbing water so deep between the camera and the plate that no light of the
    plate would reach the camera (and its compensation would overflow).

    Raises
    ------
    SceneError
        Naming the depth of water and what to lower.
    """
    sigma = water_sigma(scene)
    if sigma is None:
        return
    path = plate_path(scene, camera)
    depth = path * float(sigma.max())
    if depth > MAX_OPTICAL_DEPTH:
        metres = path * scene.metres_per_unit
        raise SceneError(
            f"the plate is {metres:.4g} m of water from the camera: the water would absorb all "
            f"but e^-{depth:.0f} of its light; lower the camera's distance, "
            "render.background_distance or render.water.metres_per_unit",
            source=scene.source_name,
            key="render.water.absorption",
        )
