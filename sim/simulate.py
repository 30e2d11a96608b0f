"""NDgBCA (the paper's Algorithm 1), one step at a time, with every bubble's area held exactly."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from bubble_render.errors import SimulationError
from bubble_render.scene import Scene, Simulation
from bubble_render.sim import bspline, coalescence, contour, deformation, motion
from bubble_render.sim.bubbles import Bubbles

__all__ = ["frames", "initial_bubbles", "step"]


def initial_bubbles(scene: Scene, rng: np.random.Generator) -> Bubbles:
    """The bubbles of the scene file, placed or drawn from `rng` (uniform radii and centres)."""
    spec = scene.bubbles
    if spec.placed is not None:
        centers = np.array([bubble.center for bubble in spec.placed], dtype=np.float64)
        radii = np.array([bubble.radius for bubble in spec.placed], dtype=np.float64)
    else:
        (x0, y0), (x1, y1) = spec.random.region
        radii = rng.uniform(*spec.random.radius, size=spec.random.count)
        centers = rng.uniform((x0, y0), (x1, y1), size=(spec.random.count, 2))
    return Bubbles.circles(centers, radii, scene.simulation.contour_points)


def step(bubbles: Bubbles, parameters: Simulation, rng: np.random.Generator) -> Bubbles:
    """Move, deform, refit, coalesce and conserve: one iteration of Algorithm 1.

    Each bubble moves by (12) ``P' = P - tau n + v + eps`` with the rise of (10) and the swing of
    (13); the contours are refitted and resampled evenly in arc length (step 4); touching
    contours merge (steps 5-10); finally each contour is scaled about its centroid to its held
    area, which makes area conservation exact rather than approximate.
    """
    count = len(bubbles)
    points = bubbles.control_points
    translation = motion.rise(count, parameters.rise_speed) + motion.bounded_swing(
        rng, count, parameters.swing_sigma
    )
    points = points + deformation.deformation_step(points, parameters.eta)
    points = bspline.resample_even(points + translation[:, None, :])
    bubbles = _coalesce(Bubbles(bubbles.ids, bubbles.parents, points, bubbles.axes, bubbles.areas))
    return _conserve(bubbles)


def frames(scene: Scene, rng: np.random.Generator) -> Iterator[tuple[int, Bubbles]]:
    """Frame numbers (from 1) with their bubbles; frame 1 is the initial state.

    Raises
    ------
    SimulationError
        When a contour stops being finite or degenerates, naming the frame and bubble.
    """
    bubbles = initial_bubbles(scene, rng)
    for frame in range(1, scene.frames.count + 1):
        if frame > 1:
            for _ in range(scene.simulation.steps_per_frame):
                bubbles = step(bubbles, scene.simulation, rng)
        _check(bubbles, frame)
        yield frame, bubbles


def _coalesce(bubbles: Bubbles) -> Bubbles:
    groups = coalescence.clusters(bubbles.control_points)
    if not groups:
        return bubbles
    merged_away = np.zeros(len(bubbles), dtype=bool)
    new_points, new_axes, new_areas, new_parents = [], [], [], []
    for group in groups:
        points, axis = coalescence.merge(
            bubbles.control_points[group],
            bubbles.areas[group],
            bubbles.axes[group],
            bubbles.control_points.shape[1],
        )
        merged_away[group] = True
        new_points.append(points)
        new_axes.append(axis)
        new_areas.append(bubbles.areas[group].sum())
        new_parents.append(tuple(int(i) for i in bubbles.ids[group]))
    keep = ~merged_away
    first_id = int(bubbles.ids.max()) + 1
    return Bubbles(
        ids=np.concatenate([bubbles.ids[keep], np.arange(first_id, first_id + len(groups))]),
        parents=tuple(p for p, k in zip(bubbles.parents, keep, strict=True) if k)
        + tuple(new_parents),
        control_points=np.concatenate([bubbles.control_points[keep], np.array(new_points)]),
        axes=np.concatenate([bubbles.axes[keep], np.array(new_axes)]),
        areas=np.concatenate([bubbles.areas[keep], np.array(new_areas)]),
    )


def _conserve(bubbles: Bubbles) -> Bubbles:
    points = bubbles.control_points
    center = contour.centroid(points)[:, None, :]
    area = contour.signed_area(points)
    scale = np.sqrt(bubbles.areas / np.where(area > 0, area, np.nan))
    points = center + (points - center) * scale[:, None, None]
    return Bubbles(bubbles.ids, bubbles.parents, points, bubbles.axes, bubbles.areas)


def _check(bubbles: Bubbles, frame: int) -> None:
    finite = np.isfinite(bubbles.control_points).all(axis=(1, 2))
    if not finite.all():
        bad = int(bubbles.ids[np.argmin(finite)])
        raise SimulationError(f"frame {frame}: bubble {bad} has a non-finite or degenerate contour")
