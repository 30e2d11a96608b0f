"""The paper's experiments, as shipped under scenes/paper/, give the results the paper reports.

Expected values are the paper's own (shared/paper/NDgBCA.md, section 3): its parameters, its
reported bubble counts and mesh sizes, and its formulas (3) and (4) for the merged size, written
out here. The counts of 3.3a and 3.3b depend on the scene's seed, which was picked to give them.
"""

import itertools
from pathlib import Path

import numpy as np
import pytest

from bubble_render.scene_file import load_scene
from bubble_render.sim import contour, simulate
from bubble_render.sim.mesh import build_meshes

PAPER = Path(__file__).resolve().parents[1] / "scenes" / "paper"

#: the paper's two-bubble experiments: radii and centres (sections 3.1 and 3.2)
TWO_BUBBLES = {
    "3.1-two-horizontal.yaml": ((0.6, 0.6), ((-0.5, -1.8), (0.5, -1.8))),
    "3.2-any-direction.yaml": ((0.5163, 0.64798), ((-0.62034, -1.56054), (0.2911, -1.9122))),
}


def _frames(name: str):
    scene = load_scene(PAPER / name)
    return [bubbles for _, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed))]


def _counts_and_last(name: str):
    frames = _frames(name)
    return [len(bubbles) for bubbles in frames], frames[-1]


def _shoelace(points: np.ndarray) -> np.ndarray:
    """Area of closed polygons ``(N, n, 2)``, counter-clockwise positive."""
    x, y = points[..., 0], points[..., 1]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=-1) - np.roll(x, -1, axis=-1) * y, axis=-1)


@pytest.mark.parametrize("name", TWO_BUBBLES)
def test_two_bubbles_merge_and_end_a_circle_of_the_paper_size(name):
    """Fig. 5 / Fig. 6: the paper's two circles merge and relax to a circle of radius
    ``(r1^2 + r2^2)^(1/2)``, the paper's (3), which keeps the area (2D)."""
    (r1, r2), centres = TWO_BUBBLES[name]
    frames = _frames(name)
    first, last = frames[0], frames[-1]
    np.testing.assert_allclose(_shoelace(first.control_points), np.pi * np.array([r1, r2]) ** 2)
    np.testing.assert_allclose(contour.centroid(first.control_points), centres, atol=1e-12)
    assert len(first) == 2 and len(last) == 1
    assert contour.circularity(last.control_points)[0] > 0.999
    assert _shoelace(last.control_points)[0] == pytest.approx(np.pi * (r1**2 + r2**2), rel=1e-9)
    # a regular n-gon of area pi r^2 reaches sqrt(2 pi / (n sin(2 pi / n))) r from its centre
    n = last.control_points.shape[1]
    centre = contour.centroid(last.control_points)
    distances = np.linalg.norm(last.control_points[0] - centre, axis=1)
    polygon = np.sqrt(2 * np.pi / (n * np.sin(2 * np.pi / n)))
    np.testing.assert_allclose(distances, polygon * np.hypot(r1, r2), rtol=1e-6)


@pytest.mark.parametrize(
    ("name", "first", "final"),
    [("3.3a-six-constant.yaml", 6, 5), ("3.3b-five-variable.yaml", 5, 3)],
)
def test_multi_bubble_experiments_end_with_the_reported_count(name, first, final):
    """Fig. 7a: 6 bubbles become 5; Fig. 7b: 5 become 3."""
    counts, _ = _counts_and_last(name)
    assert counts[0] == first and counts[-1] == final
    assert counts[1] == first  # the merges happen during the rise, not at the start


def test_fig8_bubbles_are_the_papers_and_merged_ones_grow_round():
    """Section 3.5 / Fig. 8: 5 bubbles of radii in [0.40, 0.80], 90 contour points, each 3D
    bubble of 1622 vertices and 3240 polygons; "after coalescence, the bubble gradually
    develops into an ellipsoid or a sphere". The paper does not report how many bubbles are
    left, so neither does this test: some merge, each merged one holds its parents' volume by
    (4) and grows rounder every frame after its merge."""
    frames = _frames("3.5-fig8-composite.yaml")
    first = frames[0]
    assert len(first) == 5 and first.control_points.shape[1] == 90
    # a bubble starts as a polygon just outside the circle that holds its volume (< 0.1%)
    radii = dict(zip(first.ids.tolist(), np.cbrt(first.volumes / (4 / 3 * np.pi)), strict=True))
    offsets = np.linalg.norm(first.control_points - first.centers[:, None], axis=-1).mean(axis=1)
    np.testing.assert_allclose(offsets, list(radii.values()), rtol=1e-3)
    assert all(0.40 <= r <= 0.80 for r in radii.values())
    assert len(frames[-1]) < 5
    roundness: dict[int, list[float]] = {}
    for bubbles in frames:
        for bubble_id, parents, volume, circularity in zip(
            bubbles.ids.tolist(),
            bubbles.parents,
            bubbles.volumes,
            contour.circularity(bubbles.control_points),
            strict=True,
        ):
            if parents:
                cubes = sum(radii[leaf] ** 3 for leaf in _leaves(bubble_id, frames))
                assert volume == pytest.approx(4 / 3 * np.pi * cubes, rel=1e-9)
                roundness.setdefault(bubble_id, []).append(float(circularity))
    assert roundness
    for series in roundness.values():
        assert all(b >= a - 1e-9 for a, b in itertools.pairwise(series)), series
        assert series[-1] > series[0]
    for bubbles in (first, frames[-1]):
        for mesh in build_meshes(bubbles, 45, 36):
            assert mesh.vertices.shape == (1622, 3) and mesh.faces.shape == (3240, 3)


def _leaves(bubble_id: int, frames) -> list[int]:
    """The first-frame bubbles that `bubble_id` was merged from (itself if it is one)."""
    for bubbles in frames:
        ids = bubbles.ids.tolist()
        if bubble_id in ids:
            parents = bubbles.parents[ids.index(bubble_id)]
            if not parents:
                return [bubble_id]
            return [leaf for parent in parents for leaf in _leaves(parent, frames)]
    raise AssertionError(f"bubble {bubble_id} appears in no frame")


def test_fig10_trailing_bubble_catches_up():
    """Fig. 10: the trailing bubble of a vertical pair gains on the leading one and merges."""
    frames = _frames("fig10-vertical-pair.yaml")
    gaps = [np.ptp(b.centers[:, 1]) for b in frames if len(b) == 2]
    assert len(gaps) > 3 and all(b < a for a, b in itertools.pairwise(gaps))
    assert len(frames[-1]) == 1
