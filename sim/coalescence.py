"""Coalescence: touching contours become one (the paper's steps 5-10).

A broad phase on bounding circles (a k-d tree) leaves few candidate pairs; shapely decides which
really intersect; union-find groups them into clusters, so three or more bubbles touching in one
step become one. The union of a cluster's polygons replaces the paper's intersection points and
inner-point removal; its outline is refitted with the closed B-spline (step 9).
"""

from __future__ import annotations

import numpy as np
import shapely
from bubble_render.sim import bspline, contour
from scipy.spatial import cKDTree

__all__ = ["clusters", "merge"]


def clusters(points: np.ndarray) -> list[list[int]]:
    """Groups of two or more bubbles whose contours touch or overlap.

    Parameters
    ----------
    points : (N, n, 2) float

    Returns
    -------
    groups : list of list of int
        Indices into `points`, each group sorted, groups in order of their first member.
    """
    if len(points) < 2:
        return []
    centers = contour.centroid(points)
    reach = np.linalg.norm(points - centers[:, None, :], axis=-1).max(axis=1)
    pairs = cKDTree(centers).query_pairs(2.0 * reach.max(), output_type="ndarray")
    if len(pairs) == 0:
        return []
    gap = np.linalg.norm(centers[pairs[:, 0]] - centers[pairs[:, 1]], axis=1)
    pairs = pairs[gap <= reach[pairs[:, 0]] + reach[pairs[:, 1]]]
    polygons = shapely.make_valid(shapely.polygons(points))
    pairs = pairs[shapely.intersects(polygons[pairs[:, 0]], polygons[pairs[:, 1]])]
    root = np.arange(len(points))

    def find(i: int) -> int:
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i

    for a, b in pairs:
        ra, rb = find(a), find(b)
        if ra != rb:
            root[max(ra, rb)] = min(ra, rb)
    groups: dict[int, list[int]] = {}
    for i in np.unique(pairs):
        groups.setdefault(find(i), []).append(int(i))
    return [sorted(group) for _, group in sorted(groups.items())]


def merge(points: np.ndarray, areas: np.ndarray, axes: np.ndarray, count: int):
    """One contour and axis for a cluster of touching bubbles.

    Parameters
    ----------
    points : (k, n, 2) float
        The cluster's contours.
    areas : (k,) float
        Their held areas; the largest bubble decides the axis when no contact chord exists.
    axes : (k, 2) float
    count : int
        Points of the merged contour.

    Returns
    -------
    merged : (count, 2) float
        Counter-clockwise, evenly spaced in arc length (its area is set by the caller).
    axis : (2,) float
        Unit axis of revolution: perpendicular to the contact chord AB of two bubbles (the line
        through both centres for two circles); for larger clusters the line from the largest
        bubble's centre to the others' area centroid; a bubble that swallows another keeps its own.
    """
    polygons = shapely.make_valid(shapely.polygons(points))
    union = shapely.union_all(polygons)
    if union.geom_type != "Polygon":
        union = max(getattr(union, "geoms", [union]), key=lambda part: part.area)
    outline = shapely.get_coordinates(shapely.geometry.polygon.orient(union, 1.0).exterior)[:-1]
    merged = bspline.resample_even(_even_polyline(outline, count)[None])[0]
    return merged, _merged_axis(polygons, points, areas, axes)


def _even_polyline(outline: np.ndarray, count: int) -> np.ndarray:
    """(count, 2) points evenly spaced along a closed polyline, starting at its lowest point."""
    start = int(np.argmin(outline[:, 1]))
    ring = np.roll(outline, -start, axis=0)
    closed = np.vstack([ring, ring[:1]])
    cumulative = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    targets = np.arange(count) / count * cumulative[-1]
    return np.stack([np.interp(targets, cumulative, closed[:, k]) for k in range(2)], axis=-1)


def _merged_axis(polygons, points: np.ndarray, areas: np.ndarray, axes: np.ndarray) -> np.ndarray:
    largest = int(np.argmax(areas))
    centers = contour.centroid(points)
    if len(points) == 2:
        contact = shapely.get_coordinates(shapely.intersection(*[p.boundary for p in polygons]))
        if len(contact) >= 2:
            gaps = np.linalg.norm(contact[:, None] - contact[None], axis=-1)
            a, b = np.unravel_index(np.argmax(gaps), gaps.shape)
            chord = contact[b] - contact[a]
            if np.linalg.norm(chord) > 0:
                return _unit(np.array([-chord[1], chord[0]]))
    others = np.delete(np.arange(len(points)), largest)
    rest = np.average(centers[others], axis=0, weights=areas[others])
    direction = rest - centers[largest]
    if np.linalg.norm(direction) <= 1e-12 * np.sqrt(areas[largest]):
        return axes[largest]
    if shapely.contains(polygons[largest], shapely.union_all(polygons[others])):
        return axes[largest]
    return _unit(direction)


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / np.linalg.norm(vector)
