"""Surfaces of revolution of 2D contours: splitting at the poles, and the enclosed volume.

A bubble's 3D surface revolves its contour about its axis (a line through the centroid). The
axis splits the contour into halves ``a`` (left of the axis direction) and ``b``. The volume
bubble-render holds is the mean of the volumes swept by the two halves,
``V = pi (M_a + M_b)`` with ``M`` the first moment ``∫∫ |h| dA`` of each side's region about
the axis: exactly the volume of the surface for a contour symmetric about its axis (Pappus), and
the volume `sim.mesh` restores on the mesh in every case.
"""

from __future__ import annotations

import numpy as np

__all__ = ["along_profile", "axis_frame", "revolved_volume", "split_at_poles"]


def axis_frame(points: np.ndarray, centers: np.ndarray, axes: np.ndarray):
    """Coordinates along the axis ``s`` and across it ``h`` (left positive).

    Parameters
    ----------
    points : (N, n, 2) float
    centers : (N, 2) float
    axes : (N, 2) float
        Unit axis directions.

    Returns
    -------
    s, h : (N, n) float
    """
    relative = points - centers[:, None, :]
    s = relative[..., 0] * axes[:, None, 0] + relative[..., 1] * axes[:, None, 1]
    h = relative[..., 1] * axes[:, None, 0] - relative[..., 0] * axes[:, None, 1]
    return s, h


def revolved_volume(points: np.ndarray, centers: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Volume held for each bubble: ``pi (M_a + M_b)``.

    By Green's theorem the first moment ``∫∫ |h| dA`` of each side is ``∮ -sign(h) h^2/2 ds``
    over the contour's edges, each edge split where it crosses the axis (the closing cut along
    the axis, where ``h = 0``, adds nothing).

    Parameters
    ----------
    points : (N, n, 2) float
        Counter-clockwise contours.
    centers : (N, 2) float
        Points on the axes (the centroids).
    axes : (N, 2) float

    Returns
    -------
    volume : (N,) float
        For a circle of radius r about a diameter: ``4/3 pi r^3`` as its polygon allows.
    """
    s0, h0 = axis_frame(points, centers, axes)
    s1, h1 = np.roll(s0, -1, axis=-1), np.roll(h0, -1, axis=-1)
    left0, left1 = h0 >= 0, h1 >= 0
    moment = np.where(left0, -1.0, 1.0) * (s1 - s0) * (h0 * h0 + h0 * h1 + h1 * h1) / 6.0
    crossing = left0 != left1
    if crossing.any():  # the few edges that cross the axis: each part counts on its own side
        a0, b0, a1, b1 = s0[crossing], h0[crossing], s1[crossing], h1[crossing]
        cut = a0 + b0 / (b0 - b1) * (a1 - a0)
        first = np.where(left0[crossing], -1.0, 1.0) * (cut - a0) * b0 * b0
        second = np.where(left1[crossing], -1.0, 1.0) * (a1 - cut) * b1 * b1
        moment[crossing] = (first + second) / 6.0
    return np.pi * moment.sum(axis=-1)


def split_at_poles(curve: np.ndarray, center: np.ndarray, axis: np.ndarray):
    """The halves of one closed curve between its axis crossings of least and greatest ``s``.

    Parameters
    ----------
    curve : (m, 2) float
        Counter-clockwise.
    center : (2,) float
    axis : (2,) float

    Returns
    -------
    half_a, half_b : (k, 2) float
        Both run from the first pole to the second; ``a`` lies left of the axis direction.
    """
    s, h = axis_frame(curve[None], center[None], axis[None])
    s, h = s[0], h[0]
    # A point within rounding of the axis is on it: noise must not add crossings at a pole.
    h = np.where(np.abs(h) <= 1e-9 * np.abs(h).max(), 0.0, h)
    following = np.roll(np.arange(len(curve)), -1)
    crossing = np.flatnonzero((h <= 0) != (h[following] <= 0))
    fraction = h[crossing] / (h[crossing] - h[following[crossing]])
    points = curve[crossing] + fraction[:, None] * (curve[following[crossing]] - curve[crossing])
    position = s[crossing] + fraction * (s[following[crossing]] - s[crossing])
    first, second = np.argmin(position), np.argmax(position)
    i, j = crossing[first], crossing[second]

    def between(start: int, stop: int) -> np.ndarray:
        # curve points after edge `start` up to and including the start of edge `stop`
        index = np.arange(start + 1, start + 1 + (stop - start) % len(curve)) % len(curve)
        return curve[index]

    # Counter-clockwise, the curve runs from the greatest-s pole to the least on the left side.
    half_a = np.vstack([points[second], between(j, i), points[first]])[::-1]
    half_b = np.vstack([points[first], between(i, j), points[second]])
    return _distinct(half_a), _distinct(half_b)


def _distinct(polyline: np.ndarray) -> np.ndarray:
    """The polyline without points that repeat their predecessor (a crossing at a vertex)."""
    steps = np.sqrt(np.sum(np.diff(polyline, axis=0) ** 2, axis=1))
    keep = np.r_[True, steps > 1e-12 * max(float(steps.sum()), 1e-300)]
    return polyline[keep]


def along_profile(polyline: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """Points at the given fractions of a polyline, measured by length and turning together.

    Each edge counts its share of the polyline's length plus its share of the total turning
    (the angle the direction turns through at its start), so rings crowd where the profile bends
    and a small lobe gets as many as a long flat side; for a circular arc this is plain arc
    length. ``(k,) -> (k, 2)``.
    """
    steps = np.diff(polyline, axis=0)
    length = np.sqrt(np.sum(steps**2, axis=1))
    heading = np.arctan2(steps[:, 1], steps[:, 0])
    turning = np.abs(np.angle(np.exp(1j * np.diff(heading, prepend=heading[0]))))
    weight = length / length.sum()
    if turning.sum() > 0:
        weight = weight + turning / turning.sum()
    cumulative = np.concatenate([[0.0], np.cumsum(weight)])
    targets = fractions * cumulative[-1]
    return np.stack([np.interp(targets, cumulative, polyline[:, k]) for k in range(2)], axis=-1)
