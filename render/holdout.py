"""Obstacles as holdouts (`world.obstacles`): a bubble behind an obstacle, from the camera, is
not in the element, and the plate (which shows the real obstacle) is seen there.

Each obstacle's triangles are rasterised from the frame's camera (a pinhole at the pixels'
centres) into a depth buffer; where the obstacle is nearer the camera than the bubble a pixel
sees (the frame's ``Z`` over its ``A``), the pixel is the plate alone: no coverage, no layers.
The holdout is whole pixels: at an obstacle's silhouette the bubble's edge is as sharp as the
pixel grid.
"""

from __future__ import annotations

import math

import numpy as np

from bubble_render.render.camera import FrameCamera
from bubble_render.render.frame_render import FrameRender
from bubble_render.render.tracing import FRAME_CHANNELS

__all__ = ["held_out", "obstacle_depths"]

#: the nearest camera depth a triangle is drawn from (scene units): one that reaches nearer, or
#: behind the camera, is cut there
NEAR = 1e-6


def obstacle_depths(
    triangles: np.ndarray, camera: FrameCamera, width: int, height: int
) -> np.ndarray:
    """(height, width) the camera depth of the nearest obstacle at each pixel centre (inf: none).

    Parameters
    ----------
    triangles : (F, 3, 3) float
        The obstacles' triangles, scene units.
    camera : FrameCamera
        A pinhole at its position, its horizontal field of view over `width`.
    """
    axes = camera.axes()  # columns: right, up, back
    seen = (triangles - np.asarray(camera.position)) @ axes
    seen[..., 2] *= -1.0  # x right, y up, depth ahead
    ahead = seen[..., 2] > NEAR
    pieces = [seen[ahead.all(axis=1)]]
    for crossing in seen[ahead.any(axis=1) & ~ahead.all(axis=1)]:
        pieces.append(_cut(crossing))
    seen = np.concatenate(pieces)
    focal = width / (2.0 * math.tan(math.radians(camera.fov) / 2.0))
    depth = seen[..., 2]
    columns = width / 2 + focal * seen[..., 0] / depth
    rows = height / 2 - focal * seen[..., 1] / depth
    buffer = np.full((height, width), np.inf)
    for corner_columns, corner_rows, corner_depths in zip(columns, rows, depth, strict=True):
        _draw(buffer, corner_columns, corner_rows, corner_depths)
    return buffer


def _cut(triangle: np.ndarray) -> np.ndarray:
    """(k, 3, 3) the part of a (3, 3) camera-space triangle (x, y, depth) at a depth of `NEAR`
    or more, as one or two triangles (Sutherland and Hodgman's clipping against that plane)."""
    kept = []
    for corner, following in zip(triangle, np.roll(triangle, -1, axis=0), strict=True):
        if corner[2] >= NEAR:
            kept.append(corner)
        if (corner[2] >= NEAR) != (following[2] >= NEAR):
            share = (NEAR - corner[2]) / (following[2] - corner[2])
            kept.append(corner + share * (following - corner))
    polygon = np.array(kept)
    return np.array([[polygon[0], polygon[k], polygon[k + 1]] for k in range(1, len(polygon) - 1)])


def _draw(buffer: np.ndarray, columns: np.ndarray, rows: np.ndarray, depths: np.ndarray) -> None:
    """Draw one triangle (its corners' pixel columns, rows and depths) into `buffer`, nearest
    first, at the pixel centres it covers; depth goes between the corners as its reciprocal
    does (perspective-correct)."""
    height, width = buffer.shape
    left = max(math.floor(columns.min() - 0.5), 0)
    right = min(math.ceil(columns.max() - 0.5), width - 1)
    top = max(math.floor(rows.min() - 0.5), 0)
    bottom = min(math.ceil(rows.max() - 0.5), height - 1)
    if left > right or top > bottom:
        return
    x, y = np.meshgrid(np.arange(left, right + 1) + 0.5, np.arange(top, bottom + 1) + 0.5)
    (x0, x1, x2), (y0, y1, y2) = columns, rows
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    if abs(area) < 1e-12:
        return
    w0 = ((x1 - x) * (y2 - y) - (x2 - x) * (y1 - y)) / area
    w1 = ((x2 - x) * (y0 - y) - (x0 - x) * (y2 - y)) / area
    w2 = 1.0 - w0 - w1
    inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
    if not inside.any():
        return
    depth = 1.0 / (w0 / depths[0] + w1 / depths[1] + w2 / depths[2])
    window = buffer[top : bottom + 1, left : right + 1]
    window[inside] = np.minimum(window[inside], depth[inside])


def held_out(result: FrameRender, depths: np.ndarray, plate: np.ndarray) -> int:
    """Hold out of `result` (in place) the pixels where an obstacle (`obstacle_depths`) is
    nearer the camera than the bubble: each becomes the (h, w, 3) `plate` alone. Returns how
    many pixels it held out."""
    image = result.image
    coverage = image[..., FRAME_CHANNELS.index("A")]
    bubble = image[..., FRAME_CHANNELS.index("Z")] / np.where(coverage > 0, coverage, 1.0)
    behind = (coverage > 0) & (depths < bubble)
    image[behind] = 0.0
    image[behind, :3] = plate[behind]
    for layer in (result.slots, result.slot_coverage, result.vectors):
        layer[behind] = 0
    return int(behind.sum())
