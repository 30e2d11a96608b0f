"""A bubble's finished mesh as plain arrays: what the renderer and the writers take, without
the mesher (pymeshlab) that makes it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BubbleMesh"]


@dataclass(frozen=True)
class BubbleMesh:
    """One bubble's closed triangle mesh.

    Attributes
    ----------
    bubble_id : int
    vertices : (v, 3) float32
    faces : (f, 3) int32
        Counter-clockwise seen from outside (outward normals, positive signed volume).
    normals : (v, 3) float32
        Unit vertex normals, pointing out.
    """

    bubble_id: int
    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
