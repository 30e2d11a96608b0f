"""Coalescence: touching contours become one (the paper's steps 5-10).

A broad phase on bounding circles (a k-d tree) leaves few candidate pairs, so the cost grows
about linearly with the number of bubbles instead of the paper's all-pairs ``O(N^2)``; shapely
decides which candidates really touch (tangent contact and containment included); union-find
groups them into clusters, so three or more bubbles touching in one step become one. The union of
a cluster's polygons stands for the paper's intersection points and inner-point removal; its
outline is refitted with the closed B-spline by the caller (step 9).

In depth (realistic mode), bubbles that overlap on screen may pass each other: each pair is
judged, and each cluster merged, in the vertical plane through the centres (`depth_shifts`),
where two bodies of revolution about vertical axes touch if they touch anywhere. The paper's
bubbles all lie in one plane, where that plane is the screen's.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial import cKDTree

from bubble_render.sim import contour

__all__ = [
    "candidate_pairs",
    "clusters",
    "contact_tolerance",
    "depth_shifts",
    "merge_outline",
    "merged_axis",
    "touching_pairs",
]


def contact_tolerance(points: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """(N,) how far inside its smooth curve a contour's polygon can lie: the sagitta of its
    chords, ``r (1 - cos(pi / n))``. Two contours this close are touching curves."""
    offsets = points - centers[:, None, :]
    reach = np.sqrt(np.max(np.sum(offsets * offsets, axis=-1), axis=1))
    return reach * (1.0 - np.cos(np.pi / points.shape[1]))


def candidate_pairs(points: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """Pairs whose bounding circles (about the centroids) meet, ``(k, 2)`` int, ``i < j``."""
    if len(points) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    offsets = points - centers[:, None, :]
    reach = np.sqrt(np.max(np.sum(offsets * offsets, axis=-1), axis=1))
    reach = reach + contact_tolerance(points, centers)
    pairs = cKDTree(centers).query_pairs(2.0 * reach.max(), output_type="ndarray")
    if len(pairs) == 0:
        return pairs.reshape(0, 2)
    gap = np.linalg.norm(centers[pairs[:, 0]] - centers[pairs[:, 1]], axis=1)
    return pairs[gap <= reach[pairs[:, 0]] + reach[pairs[:, 1]]]


def touching_pairs(
    points: np.ndarray, pairs: np.ndarray, shifts: np.ndarray | None = None
) -> np.ndarray:
    """The candidate pairs whose contours touch or overlap (one inside the other counts); with
    `shifts` ((k,) float), each pair's second contour moved that far along x first
    (`depth_shifts`).

    Tangent curves touch: their polygons count as touching within `contact_tolerance`.
    """
    if len(pairs) == 0:
        return pairs
    involved = np.unique(pairs)
    polygons = np.empty(len(points), dtype=object)
    polygons[involved] = shapely.polygons(points[involved])
    tolerance = np.zeros(len(points))
    tolerance[involved] = contact_tolerance(points[involved], contour.centroid(points[involved]))
    a, b = pairs[:, 0], pairs[:, 1]
    seconds = polygons[b]
    if shifts is not None:
        seconds = shapely.polygons(points[b] + np.stack([shifts, 0 * shifts], axis=-1)[:, None])
    return pairs[shapely.dwithin(polygons[a], seconds, tolerance[a] + tolerance[b])]


def depth_shifts(centers: np.ndarray, depths: np.ndarray, first: np.ndarray, others: np.ndarray):
    """How far along x each of `others` moves to stand as far from `first` as it is in the
    horizontal plane, ``sign(dx) hypot(dx, dz) - dx``: the bubbles seen in the vertical plane
    through both centres instead of the screen's (0 for bubbles at one depth).

    Parameters
    ----------
    centers : (N, 2) float
    depths : (N,) float
    first, others : (k,) int
        Indices: each of `others` is moved against its `first`.
    """
    dx = centers[others, 0] - centers[first, 0]
    reach = np.hypot(dx, depths[others] - depths[first])
    return np.where(dx < 0, -reach, reach) - dx


def clusters(pairs: np.ndarray) -> list[list[int]]:
    """Connected groups of the touching pairs, each sorted, in order of their first member."""
    root: dict[int, int] = {}

    def find(i: int) -> int:
        root.setdefault(i, i)
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i

    for a, b in pairs.tolist():
        ra, rb = find(a), find(b)
        if ra != rb:
            root[max(ra, rb)] = min(ra, rb)
    groups: dict[int, list[int]] = {}
    for i in sorted(root):
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values())


#: radius of the neck that rounds the crease where merged contours meet, as a fraction of the
#: smallest merged bubble's radius
NECK = 0.5


def merge_outline(points: np.ndarray, count: int) -> np.ndarray:
    """The outline of a cluster's union, ``(k, n, 2) -> (count, 2)``, even along the polyline.

    The creases where the contours meet (the paper's points A and B) are rounded by a neck of
    radius `NECK` times the smallest bubble's radius (a morphological closing), as the paper's
    B-spline fit of the remaining points rounds them, and as the neck of real coalescing bubbles
    is round. Holes (a ring of bubbles closing on water) are filled; of a union in pieces, which
    touching polygons cannot give, the largest is kept.
    """
    polygons = shapely.make_valid(shapely.polygons(points))
    union = shapely.union_all(polygons)
    if len(points) > 1:
        neck = NECK * np.sqrt(np.min(shapely.area(polygons)) / np.pi)
        union = union.buffer(neck, quad_segs=16).buffer(-neck, quad_segs=16)
    if union.geom_type != "Polygon":
        union = max(getattr(union, "geoms", [union]), key=lambda part: part.area)
    outline = shapely.get_coordinates(shapely.geometry.polygon.orient(union, 1.0).exterior)[:-1]
    return even_polyline(outline, count)


def even_polyline(outline: np.ndarray, count: int) -> np.ndarray:
    """(count, 2) points evenly spaced along a closed polyline, starting at its lowest point."""
    ring = np.roll(outline, -int(np.argmin(outline[:, 1])), axis=0)
    closed = np.vstack([ring, ring[:1]])
    steps = np.sqrt(np.sum(np.diff(closed, axis=0) ** 2, axis=1))
    cumulative = np.concatenate([[0.0], np.cumsum(steps)])
    targets = np.arange(count) / count * cumulative[-1]
    return np.stack([np.interp(targets, cumulative, closed[:, k]) for k in range(2)], axis=-1)


def merged_axis(points: np.ndarray, sizes: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Axis of revolution of a merged cluster, ``(2,)`` unit.

    Two bubbles: perpendicular to the contact chord AB (the line through both centres for two
    circles). Larger clusters, or two whose boundaries do not cross (tangent): the line from the
    largest bubble's centre to the others' size-weighted centre. A bubble that swallows the rest
    keeps its own axis.

    Parameters
    ----------
    points : (k, n, 2) float
    sizes : (k,) float
        The held measure (area or volume) of each bubble.
    axes : (k, 2) float
    """
    polygons = shapely.make_valid(shapely.polygons(points))
    largest = int(np.argmax(sizes))
    others = np.delete(np.arange(len(points)), largest)
    if shapely.contains(polygons[largest], shapely.union_all(polygons[others])):
        return axes[largest]
    if len(points) == 2:
        contact = shapely.get_coordinates(
            shapely.intersection(polygons[0].boundary, polygons[1].boundary)
        )
        if len(contact) >= 2:
            gaps = np.linalg.norm(contact[:, None] - contact[None], axis=-1)
            a, b = np.unravel_index(np.argmax(gaps), gaps.shape)
            chord = contact[b] - contact[a]
            if np.linalg.norm(chord) > 1e-12 * np.sqrt(polygons[largest].area):
                return _unit(np.array([-chord[1], chord[0]]))
    centers = contour.centroid(points)
    direction = np.average(centers[others], axis=0, weights=sizes[others]) - centers[largest]
    if np.linalg.norm(direction) <= 1e-12 * np.sqrt(polygons[largest].area):
        return axes[largest]
    return _unit(direction)


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / np.linalg.norm(vector)
