"""Key frames of a simulation drawn as contours in one PNG, like the paper's Figures 5-7.

One panel per key frame, left to right and top to bottom, all at the same scale, each centred on
its frame's bubbles (they rise out of any fixed window). No renderer is involved.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bubble_render.render.images import srgb_to_linear, write_png

__all__ = ["draw_keyframes"]

PANELS_PER_ROW = 5
INK = np.array([0.10, 0.22, 0.45])
FRAME_LINE = np.array([0.80, 0.80, 0.80])


def _stamp(image: np.ndarray, points: np.ndarray, colour: np.ndarray, radius: int) -> None:
    """Ink a polyline's sample points, each as a small disc, into an (h, w, 3) image."""
    offsets = [(dy, dx) for dy in range(-radius, radius + 1) for dx in range(-radius, radius + 1)]
    height, width = image.shape[:2]
    for dy, dx in offsets:
        if dy * dy + dx * dx > radius * radius:
            continue
        rows = np.clip(np.round(points[:, 1]).astype(int) + dy, 0, height - 1)
        cols = np.clip(np.round(points[:, 0]).astype(int) + dx, 0, width - 1)
        image[rows, cols] = colour


def _densify(ring: np.ndarray, spacing: float) -> np.ndarray:
    """Points every `spacing` pixels along a closed ring, ``(m, 2) -> (k, 2)``."""
    closed = np.vstack([ring, ring[:1]])
    steps = np.maximum(1, np.ceil(np.linalg.norm(np.diff(closed, axis=0), axis=1) / spacing))
    t = np.concatenate([np.arange(int(n)) / n + i for i, n in enumerate(steps)])
    index = np.floor(t).astype(int)
    fraction = (t - index)[:, None]
    return closed[index] * (1 - fraction) + closed[index + 1] * fraction


def draw_keyframes(
    contours_per_frame: list[np.ndarray], path: str | Path, panel: int = 320
) -> None:
    """Draw key frames' contours into one image, one panel per frame.

    Parameters
    ----------
    contours_per_frame : list of (N_k, m, 2) float
        The (densely sampled) closed contours of each key frame, in order.
    path : path
        Where the PNG goes.
    panel : int
        Panel height and width in pixels.
    """
    extents = [np.ptp(c.reshape(-1, 2), axis=0) for c in contours_per_frame if c.size]
    scale = 0.9 * panel / max(1e-12, float(np.max(extents, initial=0.0)))
    count = len(contours_per_frame)
    rows, columns = -(-count // PANELS_PER_ROW), min(count, PANELS_PER_ROW)
    image = np.ones((rows * panel, columns * panel, 3))
    for index, contours in enumerate(contours_per_frame):
        top, left = (index // PANELS_PER_ROW) * panel, (index % PANELS_PER_ROW) * panel
        border = np.array(
            [
                [left, top],
                [left + panel - 1, top],
                [left + panel - 1, top + panel - 1],
                [left, top + panel - 1],
            ],
            float,
        )
        _stamp(image, _densify(border, 0.5), FRAME_LINE, 0)
        if not contours.size:
            continue
        middle = (contours.reshape(-1, 2).min(axis=0) + contours.reshape(-1, 2).max(axis=0)) / 2
        for ring in contours:
            pixels = (ring - middle) * scale
            pixels = np.stack([left + panel / 2 + pixels[:, 0], top + panel / 2 - pixels[:, 1]], -1)
            _stamp(image, _densify(pixels, 0.5), INK, 1)
    write_png(path, srgb_to_linear(image))
