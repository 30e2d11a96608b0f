"""The camera of a sequence's one Mitsuba scene, and the plate behind the bubbles, in Mitsuba's
units (scene units times `shutter.mitsuba_scale`, about the scene point Mitsuba's origin is):
where they stand, what the plate's texels are, and the water's extent around them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bubble_render.render.camera import FrameCamera, pixel_cosines
from bubble_render.render.footprint import Pinhole
from bubble_render.render.shutter import to_mitsuba
from bubble_render.scene import Scene

__all__ = [
    "BLACK_PLATE",
    "View",
    "camera_view",
    "footprint_pinhole",
    "lens_margin",
    "plate_emission",
    "plate_texels",
    "water_extent",
]

#: the radiance an all-black plate emits
BLACK_PLATE = 1e-9


@dataclass(frozen=True)
class View:
    """The camera and the plate in Mitsuba's units (scene units times the scale)."""

    position: np.ndarray  # (3,)
    forward: np.ndarray  # (3,) unit
    plate_distance: float  # camera depth of the plate
    tangent: float  # tan(fov / 2), horizontal
    focus_distance: float
    aperture: float  # lens radius; 0: a pinhole
    up: np.ndarray  # (3,) the look-at frame's up vector
    fov: float  # horizontal, degrees


def camera_view(scene: Scene, camera: FrameCamera, origin: np.ndarray, scale: float) -> View:
    """`camera` and the scene's plate in Mitsuba's units: `origin` (the scene point Mitsuba's
    origin is, the camera's target) and `scale` (Mitsuba units per scene unit)."""
    position = to_mitsuba(camera.position, origin, scale)
    view = -position  # the target is Mitsuba's origin
    target_distance = float(np.linalg.norm(view))
    focus = camera.focus_distance
    return View(
        position=position,
        forward=view / target_distance,
        plate_distance=target_distance + scene.background_distance * scale,
        tangent=float(np.tan(np.radians(camera.fov) / 2)),
        focus_distance=target_distance if focus is None else focus * scale,
        aperture=camera.aperture * scale,
        up=np.array(camera.up, dtype=np.float64),
        fov=camera.fov,
    )


def footprint_pinhole(view: View, resolution: tuple[int, int]) -> Pinhole:
    """The camera as the footprint projects with it, Mitsuba units."""
    width, height = resolution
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


def lens_margin(view: View, resolution: tuple[int, int]) -> int:
    """Texels the plate reaches past the view on each side: rays from the edge of a thin lens
    through the focus plane's border meet the plate's plane up to ``aperture |D / focus - 1|``
    outside the view (0 for a pinhole). At most a quarter of the frame's width: a lens far
    wider than that (rays past the margin see the environment) must not make a plate of
    gigabytes."""
    if view.aperture == 0:
        return 0
    width = resolution[0]
    overshoot = view.aperture * abs(view.plate_distance / view.focus_distance - 1.0)
    texel = 2.0 * view.plate_distance * view.tangent / width
    return min(math.ceil(overshoot / texel) + 1, max(resolution) // 4)


def plate_emission(
    view: View, sigma: np.ndarray | None, scale: float, resolution: tuple[int, int]
) -> np.ndarray:
    """(h, w, 3) what the plate emits per unit seen: 1 / the transmittance of the water (`sigma`
    per scene unit; None: no water) between the camera and each plate pixel, so that the
    directly seen plate stays the plate."""
    width, height = resolution
    if sigma is None:
        return np.ones((height, width, 3), dtype=np.float32)
    path = view.plate_distance / scale / pixel_cosines(view.tangent, width, height)
    return np.exp(path[..., None] * sigma[None, None, :]).astype(np.float32)


def plate_texels(seen: np.ndarray, emission: np.ndarray, margin: int) -> np.ndarray:
    """The plate's texels that show the (h, w, 3) image `seen` as the view sees it: times
    `emission` (`plate_emission`), padded by the lens' `margin`, rows bottom-up."""
    texels = seen * emission
    if not texels.any():
        # Mitsuba samples an emitter's texels by their share of its power: give a black plate
        # a floor far below any display, not a 0/0 (NaN pixels)
        texels = np.full_like(texels, BLACK_PLATE)
    texels = np.pad(texels, ((margin, margin), (margin, margin), (0, 0)), mode="edge")
    # Bitmap rows run top-down, texture v bottom-up.
    return np.ascontiguousarray(texels[::-1], dtype=np.float32)


def water_extent(view: View, resolution: tuple[int, int]) -> tuple[np.ndarray, float]:
    """The water's cube around the camera, the plate and the bubbles: centre, half side."""
    width, height = resolution
    half_width = view.plate_distance * view.tangent
    center = view.position + view.forward * view.plate_distance / 2
    return center, 1.5 * max(view.plate_distance, half_width, half_width * height / width)
