"""The NDgBCA simulation: deterministic, conserving, merging touching bubbles into one."""

import numpy as np
import pytest
from bubble_render.scene import Simulation, parse_scene
from bubble_render.sim import contour, simulate
from bubble_render.sim.bubbles import Bubbles
from bubble_sets import BUBBLE_SETS

RANDOM_SCENE = """\
version: 1
seed: SEED
frames: {count: 30}
bubbles:
  random: {count: 12, radius: [0.3, 0.7], region: [[-3, -3], [3, -1]]}
"""


def _run(text: str):
    scene = parse_scene(text)
    return list(simulate.frames(scene, np.random.default_rng(scene.seed)))


def test_same_seed_same_result_bit_for_bit():
    first = _run(RANDOM_SCENE.replace("SEED", "11"))
    second = _run(RANDOM_SCENE.replace("SEED", "11"))
    for (_, a), (_, b) in zip(first, second, strict=True):
        assert np.array_equal(a.ids, b.ids)
        assert a.control_points.tobytes() == b.control_points.tobytes()


def test_other_seed_other_result():
    first = _run(RANDOM_SCENE.replace("SEED", "11"))[-1][1]
    second = _run(RANDOM_SCENE.replace("SEED", "12"))[-1][1]
    assert first.control_points.shape != second.control_points.shape or not np.array_equal(
        first.control_points, second.control_points
    )


def _bubbles(name: str) -> Bubbles:
    centers, radii = BUBBLE_SETS[name]
    return Bubbles.circles(centers, radii, 90)


@pytest.mark.parametrize(
    ("name", "after"),
    [
        ("one", 1),
        ("two_touching", 1),
        ("two_apart", 2),
        ("three_in_a_row", 1),
        ("one_inside_another", 1),
    ],
)
def test_touching_bubbles_become_one(name, after, rng):
    bubbles = _bubbles(name)
    merged = simulate.step(bubbles, Simulation(swing_sigma=0.0), rng)
    assert len(merged) == after
    if after == 1 and len(bubbles) > 1:
        assert merged.parents == (tuple(int(i) for i in bubbles.ids),)
        assert merged.ids[0] > bubbles.ids.max()
        np.testing.assert_allclose(merged.areas, bubbles.areas.sum(), rtol=1e-12)


def test_area_is_held_every_step(rng):
    bubbles = _bubbles("two_touching")
    initial = bubbles.areas.sum()
    for _ in range(40):
        bubbles = simulate.step(bubbles, Simulation(), rng)
        area = contour.signed_area(bubbles.control_points)
        np.testing.assert_allclose(area, bubbles.areas, rtol=1e-9)
    assert bubbles.areas.sum() == pytest.approx(initial, rel=1e-12)


def test_merged_pair_relaxes_towards_a_circle(rng):
    bubbles = simulate.step(_bubbles("two_touching"), Simulation(swing_sigma=0), rng)
    start = contour.circularity(bubbles.control_points)[0]
    for _ in range(60):
        bubbles = simulate.step(bubbles, Simulation(swing_sigma=0), rng)
    end = contour.circularity(bubbles.control_points)[0]
    assert start < 0.9 and end > 0.999


def test_horizontal_pair_merges_about_the_line_through_both_centres(rng):
    merged = simulate.step(_bubbles("two_touching"), Simulation(swing_sigma=0), rng)
    assert abs(merged.axes[0] @ [1.0, 0.0]) == pytest.approx(1.0, abs=1e-6)


def test_rise_moves_every_bubble_up(rng):
    bubbles = _bubbles("two_apart")
    moved = simulate.step(bubbles, Simulation(rise_speed=0.25, swing_sigma=0), rng)
    np.testing.assert_allclose(moved.centers - bubbles.centers, [[0, 0.25]] * 2, atol=1e-9)


def test_frame_one_is_the_initial_state():
    scene = parse_scene(RANDOM_SCENE.replace("SEED", "3"))
    frame, bubbles = next(simulate.frames(scene, np.random.default_rng(3)))
    assert frame == 1 and len(bubbles) == 12
    np.testing.assert_allclose(bubbles.equivalent_radii, np.sqrt(bubbles.areas / np.pi))
    assert (bubbles.equivalent_radii >= 0.3).all() and (bubbles.equivalent_radii <= 0.7).all()
