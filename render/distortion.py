"""Lens distortion of the rendered element: the pinhole's image bent as the plate's lens bent the
plate, from a distortion STMap or a radial-tangential model.

Both become a *source map*: for each pixel of the distorted image (the plate's frame), where in
the undistorted render (its canvas, the overscan included) its light comes from, in the canvas'
pixel coordinates (pixel centres at whole numbers). `distorted` samples any image through it.

- An STMap, as Nuke's LensDistortion node writes one for distorting (and as its STMap node
  reads it): per pixel of the distorted frame, u and v in red and green, 0 to 1 across the
  undistorted frame, v up; outside 0-1 reaches into the overscan.
- The radial-tangential model (Brown-Conrady, as OpenCV writes its coefficients ``k1, k2, p1,
  p2, k3``): an undistorted point (x, y) on the image plane at unit focal length, about the
  frame's centre, is seen at ``x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)``
  and likewise ``y (...) + p1 (r^2 + 2 y^2) + 2 p2 x y``; the pinhole's focal length in pixels
  scales both. A distorted pixel's undistorted point is found by fixed-point iteration.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["distorted", "lens_model", "model_source_map", "stmap_source_map"]

#: fixed-point steps inverting the radial-tangential model: each gains about a digit for the
#: distortions lenses have (|k1| r^2 under 0.3)
INVERSE_STEPS = 20


def lens_model(
    points: np.ndarray, k1: float, k2: float, k3: float, p1: float, p2: float
) -> np.ndarray:
    """(..., 2) where the radial-tangential model shows undistorted image-plane `points`
    (unit focal length, about the centre).

    Examples
    --------
    >>> lens_model(np.array([[0.5, 0.0]]), -0.2, 0.0, 0.0, 0.0, 0.0).tolist()  # barrel: inwards
    [[0.475, 0.0]]
    """
    x, y = points[..., 0], points[..., 1]
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    return np.stack(
        [
            x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
            y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y,
        ],
        axis=-1,
    )


def model_source_map(
    coefficients: tuple[float, float, float, float, float],
    width: int,
    height: int,
    fov: float,
    overscan: int = 0,
) -> np.ndarray:
    """(height, width, 2) canvas coordinates (column, row) of each distorted pixel's light
    under the radial-tangential model `coefficients` (k1, k2, k3, p1, p2), for a pinhole of
    horizontal field of view `fov` degrees whose frame is `width` x `height`, rendered with
    `overscan` pixels more on each side."""
    focal = width / 2 / math.tan(math.radians(fov) / 2)
    columns, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    # image-plane y up, as the model's coefficients are written for
    seen = np.stack([(columns - width / 2) / focal, (height / 2 - rows) / focal], axis=-1)
    point = seen.copy()
    for _ in range(INVERSE_STEPS):
        point = point + (seen - lens_model(point, *coefficients))
    column = point[..., 0] * focal + width / 2 - 0.5 + overscan
    row = height / 2 - point[..., 1] * focal - 0.5 + overscan
    return np.stack([column, row], axis=-1)


def stmap_source_map(stmap: np.ndarray, overscan: int = 0) -> np.ndarray:
    """(h, w, 2) canvas coordinates of each distorted pixel's light from an (h, w, >=2) STMap
    (u, v in its first two channels, 0-1 across the frame, v up) of the frame's size."""
    height, width = stmap.shape[:2]
    column = stmap[..., 0] * width - 0.5 + overscan
    row = (1.0 - stmap[..., 1]) * height - 0.5 + overscan
    return np.stack([column, row], axis=-1).astype(np.float64)


def distorted(image: np.ndarray, source: np.ndarray, nearest: bool = False) -> np.ndarray:
    """`image` ((H, W) or (H, W, C), the canvas) seen through the (h, w, 2) `source` map:
    bilinear between the four canvas pixels about each source point, or the `nearest` one
    (for identifiers and depths, which must not blend); 0 outside the canvas.

    Examples
    --------
    >>> ramp = np.arange(4.0)[None, :].repeat(2, axis=0)
    >>> distorted(ramp, np.array([[[1.5, 0.0], [9.0, 0.0]]])).tolist()  # between 1 and 2; off
    [[1.5, 0.0]]
    """
    height, width = image.shape[:2]
    column, row = source[..., 0], source[..., 1]
    inside = (column > -0.5) & (column < width - 0.5) & (row > -0.5) & (row < height - 0.5)
    flat = image.reshape(height, width, -1)
    if nearest:
        picked = flat[
            np.clip(np.rint(row).astype(np.int64), 0, height - 1),
            np.clip(np.rint(column).astype(np.int64), 0, width - 1),
        ]
    else:
        left = np.clip(np.floor(column).astype(np.int64), 0, width - 2)
        top = np.clip(np.floor(row).astype(np.int64), 0, height - 2)
        across = np.clip(column - left, 0.0, 1.0)[..., None]
        down = np.clip(row - top, 0.0, 1.0)[..., None]
        upper = flat[top, left] * (1 - across) + flat[top, left + 1] * across
        lower = flat[top + 1, left] * (1 - across) + flat[top + 1, left + 1] * across
        picked = upper * (1 - down) + lower * down
    picked = np.where(inside[..., None], picked, 0.0).astype(image.dtype)
    return picked.reshape(source.shape[:2] + image.shape[2:])
