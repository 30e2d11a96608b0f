"""Background plates and the environment light: the built-in underwater look, or image files.

The built-in plate and sky are generated, not shipped: the same values on every machine (the
plate's display values: linearised through the PNG's display transform, as an 8-bit plate is).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import NamedTuple

import numpy as np
import OpenImageIO as oiio

from bubble_render.render.buffers import pixels_of
from bubble_render.render.daylight import directions, view_axes
from bubble_render.render.images import Palette, display_to_linear, linear_palette, read_image

__all__ = [
    "PlateLight",
    "fit_to_view",
    "load_plate",
    "plate_environment",
    "plate_light",
    "underwater_plate",
]

#: the critical angle of water as published, 48.6 degrees: light from above the surface arrives
#: within this cone (`daylight.critical_angle` gives it unrounded; the built-in sky and the
#: plate's light keep the rounded edge they were made with, so their frames stay as they were)
SNELL_WINDOW_DEGREES = 48.6
#: how much brighter than the plate's top the light from above is in a plate environment
#: (daylight through the surface; 10 lights the built-in plate's bubbles as the built-in sky)
WINDOW_GAIN = 10.0
#: the plate seen as light is this small (width): soft, as light through water is
PLATE_LIGHT_WIDTH = 64


def underwater_plate(
    width: int, height: int, transform: tuple[str, str] | None = None
) -> np.ndarray:
    """A deterministic underwater backdrop: depth gradient, light shafts, shimmer, drifting specks.

    It is made as display values, linearised as `display_to_linear` does with `transform`, so
    that a PNG through that display transform shows it as made.

    Returns
    -------
    plate : (height, width, 3) float32
        Linear Rec.709 radiance, about 0 to 1.
    """
    rng = np.random.default_rng(20200101)  # fixed: the backdrop never changes with the scene seed
    v, u = np.meshgrid(
        (np.arange(height) + 0.5) / height, (np.arange(width) + 0.5) / width, indexing="ij"
    )
    aspect = width / height
    x = (u - 0.5) * aspect
    surface = np.array([0.32, 0.70, 0.78])
    deep = np.array([0.015, 0.10, 0.20])
    depth = v**0.8
    encoded = surface * (1 - depth)[..., None] + deep * depth[..., None]
    # Shafts fan out from the sun above the surface and fade with depth.
    source_x, source_y = 0.25 * aspect, -0.6
    angle = np.arctan2(x - source_x, v - source_y)
    shafts = np.zeros_like(angle)
    for centre, width_, strength in zip(
        rng.uniform(-0.45, 0.45, 9),
        rng.uniform(0.01, 0.05, 9),
        rng.uniform(0.3, 1.0, 9),
        strict=True,
    ):
        shafts += strength * np.exp(-(((angle - centre) / width_) ** 2))
    shafts *= (1 - v) ** 1.6
    encoded = encoded + 0.22 * shafts[..., None] * np.array([0.75, 0.95, 1.0])
    # Caustic shimmer just under the surface.
    ripple = np.sin(40 * x + 3 * np.sin(23 * v + 5 * x)) * np.sin(31 * v - 2 * np.sin(17 * x))
    encoded = encoded + (0.06 * np.clip(ripple, 0, None) * np.exp(-v / 0.18))[..., None]
    # Suspended specks, softly lit: each only where it is above 1e-14 (8 radii), not the frame
    rows, columns = v[:, 0], x[0, :]
    for _ in range(int(140 * aspect)):
        px, py = rng.uniform(-0.5 * aspect, 0.5 * aspect), rng.uniform(0, 1)
        radius, brightness = rng.uniform(0.0015, 0.005), rng.uniform(0.05, 0.25) * (1.2 - py)
        near = np.s_[
            np.searchsorted(rows, py - 8 * radius) : np.searchsorted(rows, py + 8 * radius),
            np.searchsorted(columns, px - 8 * radius) : np.searchsorted(columns, px + 8 * radius),
        ]
        speck = np.exp(-((x[near] - px) ** 2 + (v[near] - py) ** 2) / (2 * radius**2))
        encoded[near] += brightness * speck[..., None]
    vignette = 1.0 - 0.45 * ((u - 0.5) ** 2 + (v - 0.45) ** 2) * 2
    encoded = np.clip(encoded * vignette[..., None], 0.0, 1.0)
    return display_to_linear(encoded, transform).astype(np.float32)


def fit_to_view(
    image: np.ndarray,
    width: int,
    height: int,
    offset: tuple[float, float] = (0.0, 0.0),
    scale: float = 1.0,
) -> np.ndarray:
    """Crop to the view's aspect ratio, then resize to (height, width, 3).

    Parameters
    ----------
    image : (rows, cols, 3) float
    width, height : int
        The view.
    offset : (2,) float
        Where the crop sits in the room the image leaves it, across and up: -1 at the left or
        bottom edge, 0 centred, 1 at the right or top edge.
    scale : float
        >= 1: the crop is the largest of the view's aspect divided by `scale` (a zoom).

    Examples
    --------
    >>> strip = np.arange(8, dtype=np.float32)[None, :, None].repeat(3, 2).repeat(4, 0)
    >>> fit_to_view(strip, 4, 4, offset=(-1, 0))[0, :, 0].tolist()
    [0.0, 1.0, 2.0, 3.0]
    >>> fit_to_view(strip, 4, 4, offset=(1, 0))[0, :, 0].tolist()
    [4.0, 5.0, 6.0, 7.0]
    """
    rows, cols = image.shape[:2]
    crop_cols, crop_rows = min(cols, rows * width / height), min(rows, cols * height / width)
    keep_cols = max(1, round(crop_cols / scale))
    keep_rows = max(1, round(crop_rows / scale))
    left = round((cols - keep_cols) * (1 + offset[0]) / 2)
    top = round((rows - keep_rows) * (1 - offset[1]) / 2)
    image = image[top : top + keep_rows, left : left + keep_cols]
    if image.shape[:2] == (height, width):
        return image
    return _resized(image, width, height)


def _resized(image: np.ndarray, width: int, height: int, filtername: str = "") -> np.ndarray:
    """`image` at `width` x `height`, through OpenImageIO's `filtername` (its default: a
    windowed sinc, sharp, and wide when it shrinks by much)."""
    source = oiio.ImageBuf(np.ascontiguousarray(image, dtype=np.float32))
    roi = oiio.ROI(0, width, 0, height, 0, 1, 0, 3)
    resized = oiio.ImageBufAlgo.resize(source, filtername=filtername, roi=roi)
    return pixels_of(resized, f"cannot resize the plate to {width}x{height}")[..., :3]


def load_plate(
    path: str | Path,
    width: int,
    height: int,
    offset: tuple[float, float] = (0.0, 0.0),
    scale: float = 1.0,
    transform: tuple[str, str] | None = None,
) -> tuple[np.ndarray, Palette | None]:
    """A plate image as linear (height, width, 3) float32 that fills the view exactly, framed
    as `fit_to_view` says; an 8-bit (display-referred) one linearised as `display_to_linear`
    does with `transform`, so that the PNG through it shows the plate as it was. With it, the
    plate's `Palette` where the file is the view's size and its framing the default (so that
    no pixel is resampled), else None."""
    pixels, linear = read_image(path)
    palette = None
    if not linear:
        whole = pixels.shape[:2] == (height, width) and tuple(offset) == (0, 0) and scale == 1
        palette = linear_palette(pixels, transform) if whole and transform else None
        pixels = palette.image() if palette is not None else display_to_linear(pixels, transform)
    framed = fit_to_view(pixels, width, height, offset, scale)
    return np.ascontiguousarray(framed, dtype=np.float32), palette


def plate_environment(
    plate: np.ndarray,
    forward: np.ndarray,
    up: np.ndarray,
    tangent: float,
    width: int = 256,
    height: int = 128,
) -> np.ndarray:
    """Equirectangular light made from the plate, so that a new plate alone relights the rims.

    Behind the bubbles (the directions the camera looks into) it is the plate itself, softened
    and its edges carried on beyond the view; everywhere else a vertical gradient of the
    plate's own colours, its top rows above and its bottom rows below, brightened by
    `WINDOW_GAIN` within Snell's window overhead, where daylight enters the water.

    Parameters
    ----------
    plate : (h, w, 3) float
        The linear plate as the view shows it.
    forward, up : (3,) float
        The camera's viewing direction and up vector (world).
    tangent : float
        ``tan(fov / 2)``, horizontal.
    width, height : int
        Size of the map.

    Returns
    -------
    sky : (height, width, 3) float32
        Linear radiance, in Mitsuba's ``envmap`` layout (top row straight up, +y).
    """
    light = plate_light(plate, forward, up, tangent, width, height)
    theta = (np.arange(height) + 0.5) / height * 180.0
    window = 1.0 / (1.0 + np.exp((theta - SNELL_WINDOW_DEGREES) / 2.5))
    gradient = light.gradient * (1.0 + (WINDOW_GAIN - 1.0) * window)[:, None, None]
    return light.over(gradient).astype(np.float32)


@functools.lru_cache(maxsize=2)
def _plate_view(
    forward: tuple[float, float, float],
    up: tuple[float, float, float],
    tangent: float,
    plate: tuple[int, int],
    small: tuple[int, int],
    width: int,
    height: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where the plate lies in each direction of a `width` x `height` map, for a camera looking
    along `forward` (`up`, ``tan(fov / 2)`` `tangent`) at a (rows, columns) `plate`, read
    through the (rows, columns) `small` plate: the directions behind the view (`PlateLight`'s
    ``where`` and ``weight``), the small plate's texel each sees (its flat index), and, a row
    of the map each, where in the small plate's rows its elevation falls. Read-only and kept:
    a still camera's plate sequence asks for the same every frame."""
    direction = directions(width, height)
    # the view's axes as columns: one product gives each direction in the camera's frame, in
    # single precision (the light is made anew every frame of a moving camera)
    axes = np.stack(view_axes(np.array(forward), np.array(up)), axis=1).astype(np.float32)
    across, above, depth = np.moveaxis(direction.astype(np.float32) @ axes, -1, 0)
    ahead = np.where(depth > 1e-6, depth, np.float32(1e-6))
    x = across / ahead / np.float32(tangent)
    y = above / ahead / np.float32(tangent * plate[0] / plate[1])
    beyond = np.maximum(np.maximum(np.abs(x), np.abs(y)) - 1.0, 0.0)
    behind = np.where(depth > 0, np.exp(-((beyond / 0.5) ** 2)), 0.0)
    col = np.clip(((x + 1) / 2 * small[1]).astype(int), 0, small[1] - 1)
    row = np.clip(((1 - y) / 2 * small[0]).astype(int), 0, small[0] - 1)
    # by elevation alone: one value a row of the map, the same across it
    place = (1.0 - (direction[:, :1, 1] + 1.0) / 2.0) * (small[0] - 1)
    # a fifth of the map: the plate is blended in there alone (a plate sequence's light is
    # made anew every frame)
    where = np.flatnonzero(behind > 0)
    kept = where, behind.reshape(-1, 1)[where], (row * small[1] + col).reshape(-1)[where], place
    for array in kept:
        array.setflags(write=False)
    return kept


class PlateLight(NamedTuple):
    """The plate as light in each direction of an equirectangular map (`plate_light`): what
    the camera sees in the directions behind the bubbles, and the plate's colours by elevation.

    Attributes
    ----------
    where : (m,) int
        The map's directions (flat indices) behind the bubbles: within the view and beyond it,
        where the plate's light falls off.
    weight : (m, 1) float32
        How far each is behind them: 1 within the view, falling off beyond it.
    seen : (m, 3) float32
        The softened plate in those directions, its edges carried on beyond the view.
    gradient : (height, width, 3) float
        The plate's mean rows from top to bottom by elevation: up sees the top, down the bottom.
    """

    where: np.ndarray
    weight: np.ndarray
    seen: np.ndarray
    gradient: np.ndarray

    def over(self, light: np.ndarray) -> np.ndarray:
        """(height, width, 3) `light` with the plate seen over it where the bubbles are in
        front of it, ``weight * seen + (1 - weight) * light``: in place where it is writable
        and C-contiguous, else on a copy."""
        if not light.flags.writeable or not light.flags.c_contiguous:
            light = light.copy()
        flat = light.reshape(-1, 3)
        flat[self.where] = flat[self.where] * (np.float32(1.0) - self.weight) + (
            self.weight * self.seen
        )
        return light


def plate_light(
    plate: np.ndarray,
    forward: np.ndarray,
    up: np.ndarray,
    tangent: float,
    width: int,
    height: int,
) -> PlateLight:
    """The plate as light in each direction of an equirectangular map (`PlateLight`).

    Parameters as `plate_environment`'s.
    """
    rows, cols = plate.shape[:2]
    # no light is negative: an 8-bit plate's saturated colours may decode below 0 through the
    # inverse of a display transform with gamut compression (ACES 2.0's). Averaged by a box,
    # which rings nowhere and takes 2 ms where a sinc takes 60 (a plate sequence's light is
    # made anew every frame)
    shape = (PLATE_LIGHT_WIDTH, max(1, round(PLATE_LIGHT_WIDTH * rows / cols)))
    small = _resized(np.maximum(plate, 0.0), *shape, filtername="box")
    view = (tuple(map(float, forward)), tuple(map(float, up)), float(tangent))
    where, weight, texel, place = _plate_view(*view, (rows, cols), small.shape[:2], width, height)
    seen = np.take(small.reshape(-1, small.shape[2]), texel, axis=0)
    profile = small.mean(axis=1)
    gradient = np.stack(
        [np.interp(place, np.arange(len(profile)), profile[:, c]) for c in range(3)], axis=-1
    )
    return PlateLight(where, weight, seen, np.broadcast_to(gradient, (height, width, 3)))
