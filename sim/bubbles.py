"""The simulation state: every live bubble of one step, as arrays sharing one contour size."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from bubble_render.sim import contour

__all__ = ["VERTICAL", "Bubbles"]

VERTICAL = np.array([0.0, 1.0])


@dataclass(frozen=True)
class Bubbles:
    """Live bubbles, sorted by id.

    Attributes
    ----------
    ids : (N,) int64
        Stable ids; a merge gives the new bubble an id larger than any before it.
    parents : tuple of tuple of int
        Ids a bubble was merged from (empty for an initial bubble).
    control_points : (N, n, 2) float64
        Counter-clockwise contour points, evenly spaced in arc length.
    axes : (N, 2) float64
        Unit direction of each bubble's axis of revolution (through its centre).
    areas : (N,) float64
        Area each contour is held to: the initial ``pi r^2``, after a merge the parents' sum.
    """

    ids: np.ndarray
    parents: tuple[tuple[int, ...], ...]
    control_points: np.ndarray
    axes: np.ndarray
    areas: np.ndarray

    def __len__(self) -> int:
        return self.ids.size

    @property
    def centers(self) -> np.ndarray:
        """(N, 2) area centroids."""
        return contour.centroid(self.control_points)

    @property
    def equivalent_radii(self) -> np.ndarray:
        """(N,) radius of the circle of the same area: (3) after a merge."""
        return np.sqrt(self.areas / np.pi)

    @classmethod
    def circles(cls, centers: np.ndarray, radii: np.ndarray, contour_points: int) -> Bubbles:
        """Initial round bubbles with vertical axes and ids ``0 .. N-1``.

        Parameters
        ----------
        centers : (N, 2) float
        radii : (N,) float
        contour_points : int
        """
        centers = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
        radii = np.asarray(radii, dtype=np.float64).reshape(-1)
        count = radii.size
        return cls(
            ids=np.arange(count, dtype=np.int64),
            parents=((),) * count,
            control_points=contour.circle(centers, radii, contour_points),
            axes=np.tile(VERTICAL, (count, 1)),
            areas=np.pi * radii**2,
        )
