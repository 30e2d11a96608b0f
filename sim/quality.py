"""The checks every bubble mesh passes on every frame (and the tests assert)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = [
    "TOLERANCES",
    "Tolerances",
    "defects",
    "face_normals",
    "max_dihedral_degrees",
    "signed_volume",
]


@dataclass(frozen=True)
class Tolerances:
    volume: float = 1e-4  # largest relative difference from the simulation's volume
    # Largest angle between the normals of two faces that share an edge, at the default
    # resolution (45 x 36): 10 degrees between the segments of a sphere, more where a merged
    # bubble's waist curves sharply in its first steps.
    dihedral_degrees: float = 45.0


TOLERANCES = Tolerances()


def _edges(faces: np.ndarray) -> np.ndarray:
    """Directed edges of every face, ``(3 f, 2)``."""
    return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Enclosed volume by the divergence theorem, positive for outward faces."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(f, 3) unit normals of the faces."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    return normal / np.linalg.norm(normal, axis=1, keepdims=True)


def max_dihedral_degrees(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Largest angle between the normals of faces sharing an edge (of a closed, oriented mesh)."""
    directed = _edges(faces)
    owner = np.tile(np.arange(len(faces)), 3)
    order = np.lexsort((directed[:, 1], directed[:, 0]))
    reverse = np.lexsort((directed[:, 0], directed[:, 1]))
    # the i-th edge in (a, b) order is shared with the i-th edge in (b, a) order
    normals = face_normals(vertices.astype(np.float64), faces)
    cosine = np.einsum("ij,ij->i", normals[owner[order]], normals[owner[reverse]])
    return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))).max())


def defects(
    vertices: np.ndarray,
    faces: np.ndarray,
    volume: float,
    embedded: bool = True,
    tolerances: Tolerances = TOLERANCES,
) -> list[str]:
    """What is wrong with a bubble mesh; empty when it is watertight, 2-manifold, genus 0,
    outward, free of self-intersections and of the right volume (smoothness is measured on its
    own, by `max_dihedral_degrees`).

    Parameters
    ----------
    vertices : (v, 3) float
    faces : (f, 3) int
    volume : float
        The simulation's volume of the bubble.
    embedded : bool
        Whether its construction rules out self-intersections (see `mesh.revolve`); the
        tests confirm it with pymeshlab's face-face intersection search.
    """
    found = []
    directed = _edges(faces).astype(np.int64)
    count = np.int64(len(vertices))
    # edges as single integers: unique() on 1D keys is many times faster than on rows
    undirected = np.minimum(directed[:, 0], directed[:, 1]) * count + directed.max(axis=1)
    _, uses = np.unique(undirected, return_counts=True)
    if (uses == 1).any():
        found.append(f"open ({int((uses == 1).sum())} boundary edges)")
    if (uses > 2).any():
        found.append("not 2-manifold (an edge shared by more than two faces)")
    if len(np.unique(directed[:, 0] * count + directed[:, 1])) != len(directed):
        found.append("not coherently oriented")
    if found:
        return found
    graph = coo_matrix(
        (np.ones(len(directed)), (directed[:, 0], directed[:, 1])), shape=(len(vertices),) * 2
    )
    pieces, _ = connected_components(graph, directed=False)
    euler = len(vertices) - len(uses) + len(faces)
    if pieces != 1 or euler != 2:
        found.append(f"not a sphere ({pieces} pieces, Euler characteristic {euler})")
    enclosed = signed_volume(np.asarray(vertices, np.float64), faces)
    if enclosed <= 0:
        found.append("inside out")
    elif abs(enclosed - volume) > tolerances.volume * volume:
        found.append(f"of volume {enclosed:.6g} instead of {volume:.6g}")
    if not embedded:
        found.append("possibly self-intersecting (a profile folds back along its axis)")
    return found
