"""The simulation state: every live bubble of one step, as arrays sharing one contour size."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from bubble_render.sim import contour, revolution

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
        Ids a bubble was merged from (empty for an initial bubble): its lineage.
    control_points : (N, n, 2) float64
        Counter-clockwise contour points on a closed cubic B-spline, even in arc length.
    axes : (N, 2) float64
        Unit direction of each bubble's axis of revolution (through its centroid): vertical for
        a bubble that never merged, the perpendicular bisector of the contact chord after a merge.
    areas : (N,) float64
        Contour areas; held exactly in 2D mode (the parents' sum after a merge, (3)).
    volumes : (N,) float64
        Volumes of revolution (`revolution.revolved_volume`); held exactly in 3D mode (4).
    depths : (N,) float64
        Offset of each bubble out of the simulation plane (z), from a spiralling path.
    phases : (N,) float64
        Phase of each bubble's path oscillation (realistic mode), radians: advanced each step by
        ``2 pi f dt``, so that a change of frequency never makes the path jump.
    turns : (N,) float64
        Path oscillation periods since each bubble appeared (realistic mode): it starts to
        spiral after ``spiral_after`` of them.
    speeds : (N,) float64
        Rise speed of each bubble (realistic mode), m/s: 0 when released, then accelerating
        towards its terminal velocity; a merged bubble's is its parents' mean, weighted by their
        held measure (their momentum is kept).
    wobble_phases : (N,) float64
        Phase of each bubble's shape oscillation (realistic mode), radians, advanced each step
        by its natural angular frequency times the step.
    born : (N,) int64
        The step each bubble appeared at: 0 for the first state, its release for a source's
        bubble, its merge for a merged one.
    surfaced : (N,) float64
        Realistic mode with `simulation.surface_lifetime`: the simulation time, seconds, at
        which each bubble came to rest at the surface (a merged bubble: its first parent's);
        inf while it has not.
    """

    ids: np.ndarray
    parents: tuple[tuple[int, ...], ...]
    control_points: np.ndarray
    axes: np.ndarray
    areas: np.ndarray
    volumes: np.ndarray
    depths: np.ndarray
    phases: np.ndarray
    turns: np.ndarray
    speeds: np.ndarray
    wobble_phases: np.ndarray
    born: np.ndarray
    surfaced: np.ndarray

    def __len__(self) -> int:
        return self.ids.size

    @property
    def centers(self) -> np.ndarray:
        """(N, 2) area centroids."""
        return contour.centroid(self.control_points)

    def equivalent_radii(self, dimension: int) -> np.ndarray:
        """(N,) radius of the circle (2) or sphere (3) of the same area or volume."""
        if dimension == 2:
            return np.sqrt(self.areas / np.pi)
        return np.cbrt(3.0 * self.volumes / (4.0 * np.pi))

    def select(self, keep: np.ndarray) -> Bubbles:
        """The bubbles where the boolean mask `keep` is true."""
        arrays = {name: getattr(self, name)[keep] for name in _PER_BUBBLE}
        parents = tuple(p for p, k in zip(self.parents, keep, strict=True) if k)
        return Bubbles(parents=parents, **arrays)

    def with_points(self, control_points: np.ndarray, **changes) -> Bubbles:
        """The same bubbles with new contours (and any other fields given)."""
        return replace(self, control_points=control_points, **changes)

    @classmethod
    def circles(
        cls,
        centers: np.ndarray,
        radii: np.ndarray,
        contour_points: int,
        dimension: int = 3,
        phases: np.ndarray | None = None,
        wobble_phases: np.ndarray | None = None,
        first_id: int = 0,
        born: int = 0,
        depths: np.ndarray | None = None,
    ) -> Bubbles:
        """Round bubbles at rest, with vertical axes and ids ``first_id ..``, appearing at step
        `born`.

        The polygon is scaled so that the held measure is exact: area ``pi r^2`` in 2D mode,
        volume ``4/3 pi r^3`` in 3D mode.

        Parameters
        ----------
        centers : (N, 2) float
        radii : (N,) float
        contour_points : int
        dimension : {2, 3}
        phases, wobble_phases : (N,) float, optional
            Initial phases of the path and shape oscillations (default 0).
        depths : (N,) float, optional
            Their z (default 0: the simulation plane).
        """
        centers = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
        radii = np.asarray(radii, dtype=np.float64).reshape(-1)
        count = radii.size
        points = contour.circle(centers, radii, contour_points)
        axes = np.tile(VERTICAL, (count, 1))
        if dimension == 3 and count:
            volume = revolution.revolved_volume(points, centers, axes)
            scale = np.cbrt(4.0 / 3.0 * np.pi * radii**3 / volume)
            points = contour.scaled_about(points, centers, scale)
        return cls(
            ids=np.arange(first_id, first_id + count, dtype=np.int64),
            parents=((),) * count,
            control_points=points,
            axes=axes,
            areas=contour.signed_area(points),
            volumes=revolution.revolved_volume(points, centers, axes),
            depths=_or_zeros(depths, count),
            phases=_or_zeros(phases, count),
            turns=np.zeros(count),
            speeds=np.zeros(count),
            wobble_phases=_or_zeros(wobble_phases, count),
            born=np.full(count, born, dtype=np.int64),
            surfaced=np.full(count, np.inf),
        )

    def joined(self, other: Bubbles) -> Bubbles:
        """These bubbles and `other`'s (whose ids are all larger), in one state."""
        arrays = {
            name: np.concatenate([getattr(self, name), getattr(other, name)])
            for name in _PER_BUBBLE
        }
        return Bubbles(parents=self.parents + other.parents, **arrays)


#: the array fields, one entry per bubble
_PER_BUBBLE = tuple(field.name for field in fields(Bubbles) if field.name != "parents")


def _or_zeros(values: np.ndarray | None, count: int) -> np.ndarray:
    return np.zeros(count) if values is None else np.asarray(values, dtype=np.float64)
