"""Solids the bubbles rise against (`world.obstacles`): a bubble that would pass into one stops
at its surface and goes on along it.

Each step, a bubble's centre moves from where it was to where its motion takes it. Where that
segment meets an obstacle's surface, the centre stops there; then any centre nearer a surface
than the bubble's radius is pushed out along the line from the nearest surface point, which
takes away the part of its motion into the surface and keeps the part along it. So a bubble
under a slope slides up it and leaves at its edge, one under an overhang gathers there, and no
bubble ever crosses: the segment test holds however far a step moves it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["ObstacleError", "Obstacles", "read_obstacle"]

#: rounds of pushing centres out, for a bubble in a corner between faces
ROUNDS = 3
#: the largest obstacle file read (a mesh of some millions of triangles)
MAX_OBSTACLE_BYTES = 256 << 20


class ObstacleError(ValueError):
    """An obstacle file that is not a readable, closed triangle mesh."""


def read_obstacle(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(V, 3) vertices and (F, 3) faces of the closed triangle mesh in `path` (PLY, OBJ), read
    once while the file stays as it is (preflight, the simulation and the holdout all ask for
    it).

    Raises
    ------
    ObstacleError
        Naming what is wrong: unreadable, no faces, or open (a boundary edge).
    """
    import os

    from bubble_render.files import regular_file

    try:
        status = regular_file(path, MAX_OBSTACLE_BYTES)
    except ValueError as error:
        raise ObstacleError(str(error)) from None
    return _read_mesh(os.path.realpath(path), status.st_size, status.st_mtime_ns)


@functools.lru_cache(maxsize=16)
def _read_mesh(path: str, size: int, mtime_ns: int) -> tuple[np.ndarray, np.ndarray]:
    """`read_obstacle`'s mesh of the file at `path` with this size and modification time."""
    import pymeshlab

    meshes = pymeshlab.MeshSet()
    try:
        meshes.load_new_mesh(str(path))
    except pymeshlab.PyMeshLabException as error:
        raise ObstacleError(f"cannot be read as a mesh: {str(error).strip()[:120]}") from None
    mesh = meshes.current_mesh()
    vertices = np.asarray(mesh.vertex_matrix(), dtype=np.float64)
    faces = np.asarray(mesh.face_matrix(), dtype=np.int64)
    if len(faces) == 0:
        raise ObstacleError("holds no triangle")
    edges = np.sort(faces[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    if (counts != 2).any():
        raise ObstacleError(
            f"is not closed: {int((counts == 1).sum())} edges border one face "
            "(a solid's surface has each edge between two)"
        )
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return vertices, faces


@dataclass(frozen=True)
class Obstacles:
    """The triangles of every obstacle, and a k-d tree of their centroids.

    Attributes
    ----------
    triangles : (F, 3, 3) float
    reach : float
        The largest distance from a triangle's centroid to its corners.
    """

    triangles: np.ndarray
    reach: float
    tree: cKDTree

    @classmethod
    def of(cls, meshes: list[tuple[np.ndarray, np.ndarray]]) -> Obstacles:
        """From (vertices, faces) meshes (`read_obstacle`)."""
        triangles = np.concatenate([vertices[faces] for vertices, faces in meshes])
        # a triangle with no area (two corners in one place) bounds nothing and has no nearest
        # point of its own: its neighbours hold the surface
        areas = np.linalg.norm(
            np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1
        )
        triangles = triangles[areas > 1e-12 * max(float(areas.max()), 1e-300)]
        centroids = triangles.mean(axis=1)
        reach = float(np.linalg.norm(triangles - centroids[:, None], axis=-1).max())
        return cls(triangles, reach, cKDTree(centroids))

    def stopped(self, before: np.ndarray, after: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(N, 3) where centres moving from `before` to `after` ((N, 3) each) end, each of
        radius `radii` ((N,)): stopped where the move meets a surface, then pushed out to
        their radius from it."""
        ended = np.array(after, dtype=np.float64)
        moves = ended - before
        length = np.linalg.norm(moves, axis=1)
        crossing = self._first_crossing(before, moves, length)
        hit = np.isfinite(crossing)
        # just short of the surface: the push below takes the centre out to its radius
        ended[hit] = before[hit] + moves[hit] * (crossing[hit, None] * (1.0 - 1e-9))
        for _ in range(ROUNDS):
            ended = self._pushed_out(ended, radii, before)
        return ended

    def inside(self, points: np.ndarray) -> np.ndarray:
        """(N,) whether each of `points` ((N, 3)) lies inside an obstacle: a ray from it (along
        an odd direction, to miss edges) crosses the surfaces an odd number of times."""
        direction = np.array([0.5773, 0.5774, 0.5775])
        far = 4.0 * (np.ptp(self.triangles.reshape(-1, 3), axis=0).max() + self.reach) + 1.0
        span = np.linalg.norm(points - self.triangles.reshape(-1, 3).mean(axis=0), axis=1)
        move = direction * (far + span.max(initial=0.0))
        return np.array(
            [_segment_hits(point, move, self.triangles).size % 2 == 1 for point in points],
            dtype=bool,
        )

    def _candidates(self, points: np.ndarray, radius: np.ndarray) -> list[list[int]]:
        return self.tree.query_ball_point(points, radius + self.reach)

    def _first_crossing(self, starts, moves, lengths) -> np.ndarray:
        """(N,) the fraction of each move at which it first meets a triangle (inf: none)."""
        crossing = np.full(len(starts), np.inf)
        middles = starts + moves / 2
        for index, near in enumerate(self._candidates(middles, lengths / 2)):
            if not near or lengths[index] == 0:
                continue
            found = _segment_hits(starts[index], moves[index], self.triangles[near])
            if found.size:
                crossing[index] = found.min()
        return crossing

    def _pushed_out(self, centres, radii, before) -> np.ndarray:
        """`centres` nearer a surface than their radius moved out along the line from the
        nearest point of it (towards where they came from, for one on the surface)."""
        moved = centres.copy()
        for index, near in enumerate(self._candidates(centres, radii)):
            if not near:
                continue
            closest = _closest_points(centres[index], self.triangles[near])
            offsets = centres[index] - closest
            distances = np.linalg.norm(offsets, axis=1)
            nearest = int(np.argmin(distances))
            distance = distances[nearest]
            if distance >= radii[index]:
                continue
            if distance > 1e-12:
                away = offsets[nearest] / distance
            else:  # on the surface: back the way it came, off the face
                corner, *others = self.triangles[near][nearest]
                normal = np.cross(others[0] - corner, others[1] - corner)
                normal /= np.linalg.norm(normal)
                away = normal if np.dot(before[index] - closest[nearest], normal) >= 0 else -normal
            moved[index] = closest[nearest] + away * radii[index]
        return moved


def _segment_hits(start: np.ndarray, move: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """The fractions (0-1] of `move` from `start` at which it crosses `triangles` ((k, 3, 3)),
    Möller and Trumbore's test."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    edge1, edge2 = b - a, c - a
    across = np.cross(move, edge2)
    determinant = np.einsum("ij,ij->i", edge1, across)
    usable = np.abs(determinant) > 1e-18
    inverse = np.where(usable, 1.0 / np.where(usable, determinant, 1.0), 0.0)
    to_start = start - a
    u = np.einsum("ij,ij->i", to_start, across) * inverse
    towards = np.cross(to_start, edge1)
    v = (towards @ move) * inverse
    t = np.einsum("ij,ij->i", edge2, towards) * inverse
    inside = usable & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t <= 1)
    return t[inside]


def _closest_points(point: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(k, 3) the point of each of `triangles` ((k, 3, 3)) nearest `point` (Ericson, Real-Time
    Collision Detection, 5.1.5)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    ab, ac, ap = b - a, c - a, point - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = point - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = point - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denominator = 1.0 / (va + vb + vc)
        face = a + ab * (vb * denominator)[:, None] + ac * (vc * denominator)[:, None]
        on_ab = a + ab * (d1 / (d1 - d3))[:, None]
        on_ac = a + ac * (d2 / (d2 - d6))[:, None]
        on_bc = b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None]
    # the Voronoi regions of the corners, then the edges, then the face; each holds alone
    result = np.where(((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0))[:, None], on_bc, face)
    result = np.where(((vb <= 0) & (d2 >= 0) & (d6 <= 0))[:, None], on_ac, result)
    result = np.where(((vc <= 0) & (d1 >= 0) & (d3 <= 0))[:, None], on_ab, result)
    result = np.where(((d6 >= 0) & (d5 <= d6))[:, None], c, result)
    result = np.where(((d3 >= 0) & (d4 <= d3))[:, None], b, result)
    result = np.where(((d1 <= 0) & (d2 <= 0))[:, None], a, result)
    return result
