"""Measures and shapes of closed 2D contours, batched over bubbles.

Contours are counter-clockwise point rings, ``(..., n, 2)``; the last point joins the first.
"""

from __future__ import annotations

import numpy as np

__all__ = ["centroid", "circle", "circularity", "perimeter", "scaled_about", "signed_area"]


def signed_area(points: np.ndarray) -> np.ndarray:
    """Shoelace area, positive for counter-clockwise rings.

    Parameters
    ----------
    points : (..., n, 2) float

    Returns
    -------
    area : (...,) float
    """
    return 0.5 * np.sum(_cross_terms(points), axis=-1)


def _cross_terms(points: np.ndarray) -> np.ndarray:
    """``x_i y_{i+1} - x_{i+1} y_i`` for every edge, the last closing the ring."""
    x, y = points[..., 0], points[..., 1]
    inner = x[..., :-1] * y[..., 1:] - x[..., 1:] * y[..., :-1]
    closing = x[..., -1:] * y[..., :1] - x[..., :1] * y[..., -1:]
    return np.concatenate([inner, closing], axis=-1)


def centroid(points: np.ndarray) -> np.ndarray:
    """Area centroid of each ring.

    Parameters
    ----------
    points : (..., n, 2) float

    Returns
    -------
    center : (..., 2) float
    """
    x, y = points[..., 0], points[..., 1]
    xn = np.concatenate([x[..., 1:], x[..., :1]], axis=-1)
    yn = np.concatenate([y[..., 1:], y[..., :1]], axis=-1)
    cross = _cross_terms(points)
    area6 = 3.0 * np.sum(cross, axis=-1)
    return np.stack(
        [np.sum((x + xn) * cross, axis=-1) / area6, np.sum((y + yn) * cross, axis=-1) / area6],
        axis=-1,
    )


def perimeter(points: np.ndarray) -> np.ndarray:
    """Length of each closed ring, ``(..., n, 2) -> (...,)``."""
    return np.sum(np.linalg.norm(np.roll(points, -1, -2) - points, axis=-1), axis=-1)


def circularity(points: np.ndarray) -> np.ndarray:
    """``4 pi A / P^2``: 1 for a circle, smaller for any other ring."""
    return 4.0 * np.pi * signed_area(points) / perimeter(points) ** 2


def circle(center: np.ndarray, radius: np.ndarray, count: int) -> np.ndarray:
    """Counter-clockwise rings of `count` points whose polygon area is exactly ``pi r^2``.

    Parameters
    ----------
    center : (N, 2) float
    radius : (N,) float
    count : int

    Returns
    -------
    points : (N, count, 2) float
    """
    angle = 2.0 * np.pi * np.arange(count) / count
    unit = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    # A regular polygon inscribed in radius R has area (count/2) R^2 sin(2 pi / count).
    scale = np.sqrt(2.0 * np.pi / (count * np.sin(2.0 * np.pi / count)))
    return center[:, None, :] + (radius[:, None, None] * scale) * unit[None]


def scaled_about(points: np.ndarray, centers: np.ndarray, scales) -> np.ndarray:
    """`points` scaled by `scales` about `centers`, shape by shape.

    Parameters
    ----------
    points : (N, n, d) or (n, d) float
    centers : (N, d) or (d,) float
    scales : (N,) float or float

    Examples
    --------
    >>> scaled_about(np.array([[2.0, 0.0], [0.0, 2.0]]), np.array([1.0, 1.0]), 2.0).tolist()
    [[3.0, -1.0], [-1.0, 3.0]]
    """
    centers = np.asarray(centers)[..., None, :]
    return centers + (points - centers) * np.asarray(scales)[..., None, None]
