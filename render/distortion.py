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
  frame's centre, x right and y down as OpenCV has them, is seen at
  ``x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)`` and likewise
  ``y (...) + p1 (r^2 + 2 y^2) + 2 p2 x y``; the pinhole's focal length in pixels scales both.
  A distorted pixel's undistorted point is found by Newton's method; a model that no point of
  the frame comes from, or that folds the frame over itself, is refused (`check_model`).

The plate was filmed through the same lens, so the renderer lays it out undistorted on its
canvas (`plate_map`: the source map undone) before the bubbles refract it: the undistorted
element sees the scene as the pinhole would, and distorted again it lands where the plate shows
it.
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = [
    "check_model",
    "distorted",
    "lens_model",
    "model_source_map",
    "plate_map",
    "stmap_source_map",
]

#: Newton's steps inverting the radial-tangential model (it converges in a few where it can)
INVERSE_STEPS = 30
#: the most a found point may miss its distorted pixel by, in pixels
INVERSE_TOLERANCE = 1e-3
#: Newton's steps undoing a source map (`plate_map`): a lens' map is smooth, a few do
PLATE_MAP_STEPS = 20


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


def _jacobian(points: np.ndarray, k1, k2, k3, p1, p2) -> np.ndarray:
    """(..., 2, 2) derivatives of `lens_model` at `points`: rows the distorted x and y,
    columns d/dx and d/dy."""
    x, y = points[..., 0], points[..., 1]
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    slope = k1 + r2 * (2 * k2 + 3 * k3 * r2)  # d radial / d r^2
    cross = 2 * x * y * slope
    return np.stack(
        [
            np.stack(
                [
                    radial + 2 * x * x * slope + 2 * p1 * y + 6 * p2 * x,
                    cross + 2 * p1 * x + 2 * p2 * y,
                ],
                axis=-1,
            ),
            np.stack(
                [
                    cross + 2 * p1 * x + 2 * p2 * y,
                    radial + 2 * y * y * slope + 6 * p1 * y + 2 * p2 * x,
                ],
                axis=-1,
            ),
        ],
        axis=-2,
    )


def _inverse(seen: np.ndarray, coefficients, focal: float) -> tuple[np.ndarray, np.ndarray]:
    """The undistorted points the model shows at (..., 2) `seen`, by Newton's method, and
    whether each is found: the model meets it within `INVERSE_TOLERANCE` pixels (at `focal`
    pixels a unit) and does not fold there (its Jacobian's determinant is over 0)."""
    point = seen.copy()
    for _ in range(INVERSE_STEPS):
        miss = lens_model(point, *coefficients) - seen
        if np.nanmax(np.abs(miss)) * focal < INVERSE_TOLERANCE / 10:
            break
        (a, b), (c, d) = np.moveaxis(_jacobian(point, *coefficients), (-2, -1), (0, 1))
        determinant = a * d - b * c
        with np.errstate(all="ignore"):
            step_x = (d * miss[..., 0] - b * miss[..., 1]) / determinant
            step_y = (a * miss[..., 1] - c * miss[..., 0]) / determinant
        step = np.stack([step_x, step_y], axis=-1)
        point = np.where(np.isfinite(step), point - step, point)
    miss = np.linalg.norm(lens_model(point, *coefficients) - seen, axis=-1) * focal
    (a, b), (c, d) = np.moveaxis(_jacobian(point, *coefficients), (-2, -1), (0, 1))
    return point, np.isfinite(miss) & (a * d - b * c > 0) & (miss < INVERSE_TOLERANCE)


def _frame_points(width: int, height: int, fov: float) -> tuple[np.ndarray, float]:
    """Each pixel centre of the frame on the image plane at unit focal length (x right, y
    down, about the centre), and the focal length in pixels."""
    focal = width / 2 / math.tan(math.radians(fov) / 2)
    columns, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    return np.stack([(columns - width / 2) / focal, (rows - height / 2) / focal], -1), focal


@functools.lru_cache(maxsize=2)
def _solved(coefficients: tuple, width: int, height: int, fov: float):
    """`_inverse` over the frame's pixels, and the focal length in pixels: kept, as the
    preflight's check and the run's distortion ask for the same (seconds at 1080p)."""
    seen, focal = _frame_points(width, height, fov)
    point, found = _inverse(seen, coefficients, focal)
    return point, found, focal


def check_model(coefficients, width: int, height: int, fov: float) -> str:
    """Why the radial-tangential `coefficients` cannot distort a `width` x `height` frame of
    horizontal field of view `fov`, or '' when they can: every pixel's undistorted point must
    be found, the model not folding the frame over itself."""
    _, found, _ = _solved(tuple(coefficients), width, height, float(fov))
    if found.all():
        return ""
    rows, columns = np.nonzero(~found)
    return (
        f"no undistorted point shows at {len(rows)} of the frame's pixels (the first at column "
        f"{columns[0]}, row {rows[0]}): the model folds the frame over itself there, or no "
        "point comes to it; lower the coefficients"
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
    `overscan` pixels more on each side (`check_model` passed: every point is found)."""
    point, _, focal = _solved(tuple(coefficients), width, height, float(fov))
    column = point[..., 0] * focal + width / 2 - 0.5 + overscan
    row = point[..., 1] * focal + height / 2 - 0.5 + overscan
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


def plate_map(source: np.ndarray, canvas: tuple[int, int]) -> np.ndarray:
    """(H, W, 2) for each pixel of the (H, W) `canvas`, the (column, row) of the distorted frame
    whose light the (h, w, 2) `source` map (a pixel of the distorted frame: its canvas
    coordinates) takes from that pixel: the source map undone, by Newton's method on its
    bilinear interpolation, and held to the frame's edge where the frame shows no light of the
    canvas (the overscan's corners). `distorted` with it lays the plate as filmed out
    undistorted on the canvas.

    Examples
    --------
    >>> columns, rows = np.meshgrid(np.arange(4.0), np.arange(3.0))
    >>> shifted = np.stack([columns + 1.5, rows + 1.0], axis=-1)  # light from 1.5 right, 1 down
    >>> plate_map(shifted, (5, 7))[2, 3].tolist()  # the canvas pixel's light: that frame pixel
    [1.5, 1.0]
    """
    height, width = source.shape[:2]
    rows, columns = canvas
    target = np.stack(np.meshgrid(np.arange(columns), np.arange(rows)), axis=-1).astype(float)
    # the map with its derivatives along the frame's columns and rows, sampled together
    fields = np.concatenate(
        [source, np.gradient(source, axis=1), np.gradient(source, axis=0)], axis=-1
    )
    middle = source[height // 2, width // 2] - [width // 2, height // 2]
    low, high = np.zeros(2), np.array([width - 1.0, height - 1.0])
    point = np.clip(target - middle, low, high)
    for _ in range(PLATE_MAP_STEPS):
        sampled = distorted(fields, point)
        miss = sampled[..., :2] - target
        (a, c), (b, d) = np.moveaxis(sampled[..., 2:4], -1, 0), np.moveaxis(sampled[..., 4:], -1, 0)
        with np.errstate(all="ignore"):
            determinant = a * d - b * c
            step = np.stack(
                [
                    (d * miss[..., 0] - b * miss[..., 1]) / determinant,
                    (a * miss[..., 1] - c * miss[..., 0]) / determinant,
                ],
                axis=-1,
            )
        step = np.where(np.isfinite(step), step, 0.0)
        moved = np.clip(point - step, low, high)
        if np.abs(moved - point).max() < INVERSE_TOLERANCE / 10:
            return moved
        point = moved
    return point
