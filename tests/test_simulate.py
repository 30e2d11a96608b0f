"""The NDgBCA simulation: deterministic, conserving, merging whatever touches into one."""

import itertools

import numpy as np
import pytest
import shapely
from bubble_sets import BUBBLE_SETS
from published import tomiyama

from bubble_render.scene import Scene, Simulation
from bubble_render.sim import coalescence, contour, simulate
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.revolution import revolved_volume
from bubble_render.sim.simulate import Simulator

RANDOM_SCENE = {
    "version": 1,
    "frames": {"count": 30},
    "bubbles": {"random": {"count": 40, "radius": [0.3, 0.7], "region": [[-4, -4], [4, -1]]}},
}


def _run(seed: int, dimension: int = 3):
    data = {**RANDOM_SCENE, "seed": seed, "simulation": {"dimension": dimension}}
    scene = Scene.model_validate(data)
    return list(simulate.frames(scene, np.random.default_rng(scene.seed)))


def _bubbles(name: str, dimension: int = 3) -> Bubbles:
    centers, radii = BUBBLE_SETS[name]
    return Bubbles.circles(centers, radii, 90, dimension)


def _simulator(rng, **parameters) -> Simulator:
    return Simulator(Simulation(**parameters), 24.0, rng)


def test_same_seed_same_result_bit_for_bit():
    for (_, a), (_, b) in zip(_run(11), _run(11), strict=True):
        assert np.array_equal(a.ids, b.ids) and a.parents == b.parents
        assert a.control_points.tobytes() == b.control_points.tobytes()


def test_other_seed_other_result():
    first, second = _run(11)[-1][1], _run(12)[-1][1]
    assert first.control_points.shape != second.control_points.shape or not np.array_equal(
        first.control_points, second.control_points
    )


@pytest.mark.parametrize("dimension", [2, 3])
def test_held_measure_is_exact_every_step_through_merges(dimension):
    frames = _run(5, dimension)
    merged = 0
    for (_, before), (_, after) in itertools.pairwise(frames):
        held = (lambda b: b.areas) if dimension == 2 else (lambda b: b.volumes)
        total = dict(zip(before.ids.tolist(), held(before), strict=True))
        for bubble_id, parents, value in zip(after.ids, after.parents, held(after), strict=True):
            if bubble_id in total:
                assert value == pytest.approx(total[bubble_id], rel=1e-9)
            else:
                merged += 1
                assert value == pytest.approx(sum(total[p] for p in parents), rel=1e-9)
        centers = contour.centroid(after.control_points)
        measured = (
            contour.signed_area(after.control_points)
            if dimension == 2
            else revolved_volume(after.control_points, centers, after.axes)
        )
        np.testing.assert_allclose(measured, held(after), rtol=1e-9)
    assert merged >= 3


def test_contours_never_cross_themselves():
    for _, bubbles in _run(7):
        assert shapely.is_simple(shapely.linearrings(bubbles.control_points)).all()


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
    merged = _simulator(rng, swing_sigma=0.0).step(bubbles)
    assert len(merged) == after
    if after == 1 and len(bubbles) > 1:
        assert merged.parents == (tuple(int(i) for i in bubbles.ids),)
        assert merged.ids[0] > bubbles.ids.max()
        # the paper's (4), dbar = (r1^3 + r2^3)^(1/3), summed over the cluster: from the radii
        # the set was made of, not from the volumes the bubbles carry
        radii = BUBBLE_SETS[name][1]
        np.testing.assert_allclose(merged.volumes, 4 / 3 * np.pi * np.sum(radii**3), rtol=1e-9)


@pytest.mark.parametrize("angle", np.radians([0, 30, 90, 135, 250]))
@pytest.mark.parametrize("ratio", [1.0, 0.4, 0.1])
@pytest.mark.parametrize("gap", [-0.05, 0.0])  # overlapping, and exactly tangent circles
def test_any_direction_size_ratio_and_tangent_contact_merge(angle, ratio, gap, rng):
    r1, r2 = 0.6, 0.6 * ratio
    offset = (r1 + r2 + gap) * np.array([np.cos(angle), np.sin(angle)])
    bubbles = Bubbles.circles(np.array([[0.0, 0.0], offset]), np.array([r1, r2]), 90)
    merged = _simulator(rng, swing_sigma=0.0).step(bubbles)
    assert len(merged) == 1
    assert merged.volumes[0] == pytest.approx(4 / 3 * np.pi * (r1**3 + r2**3), rel=1e-9)
    assert shapely.is_simple(shapely.linearrings(merged.control_points)).all()
    if ratio == 1.0:  # two equal circles: the axis is the line through both centres
        assert abs(merged.axes[0] @ offset / np.linalg.norm(offset)) == pytest.approx(1, abs=1e-3)


def test_many_merges_in_one_step(rng):
    centers = np.array(
        [[x + dx, y] for x in range(0, 40, 4) for y in range(0, 40, 4) for dx in (0, 0.9)]
    )
    bubbles = Bubbles.circles(centers, np.full(len(centers), 0.5), 90)
    merged = _simulator(rng, swing_sigma=0.0).step(bubbles)
    assert len(merged) == len(centers) // 2
    assert all(len(parents) == 2 for parents in merged.parents)


def test_broad_phase_finds_every_touching_pair(rng):
    centers = rng.uniform(0, 30, (300, 2))
    points = contour.circle(centers, rng.uniform(0.3, 1.2, 300), 32)
    every_pair = np.array([(i, j) for i in range(300) for j in range(i + 1, 300)])
    brute = {tuple(p) for p in coalescence.touching_pairs(points, every_pair).tolist()}
    candidates = coalescence.candidate_pairs(points, contour.centroid(points))
    found = {tuple(p) for p in coalescence.touching_pairs(points, candidates).tolist()}
    assert found == brute and len(brute) > 10 and len(candidates) < 300 * 299 / 2 / 10


def test_a_circle_stays_a_circle(rng):
    bubbles = _bubbles("one")
    simulator = _simulator(rng, swing_sigma=0.0, rise_speed=0.37)
    initial = bubbles.control_points - bubbles.centers[:, None]
    for _ in range(200):
        bubbles = simulator.step(bubbles)
    distance = np.linalg.norm(bubbles.control_points - bubbles.centers[:, None], axis=-1)
    radius = np.linalg.norm(initial, axis=-1)
    assert np.abs(distance - radius).max() / radius.mean() < 1e-12


@pytest.mark.parametrize("eta", [0.02, 0.05, 0.2])
def test_merged_pair_relaxes_within_the_steps_the_docs_give(eta, rng):
    simulator = _simulator(rng, swing_sigma=0.0, eta=eta)
    bubbles = simulator.step(_bubbles("two_touching"))
    distance = np.linalg.norm(bubbles.control_points - bubbles.centers[:, None], axis=-1)
    budget = int(np.ceil(2 * np.ptp(distance) / eta))  # README: about (dmax - dmin) / eta steps
    assert contour.circularity(bubbles.control_points)[0] < 0.9
    for _ in range(budget):
        bubbles = simulator.step(bubbles)
    assert contour.circularity(bubbles.control_points)[0] >= 0.99


def test_axes_vertical_until_merged_then_along_the_centres(rng):
    simulator = _simulator(rng, swing_sigma=0.0)
    apart = simulator.step(_bubbles("two_apart"))
    np.testing.assert_allclose(apart.axes, [[0, 1], [0, 1]])
    merged = simulator.step(_bubbles("two_touching"))
    assert abs(merged.axes[0] @ [1.0, 0.0]) == pytest.approx(1.0, abs=1e-6)


def test_constant_rise_and_no_swing_moves_every_bubble_straight_up(rng):
    bubbles = _bubbles("two_apart")
    moved = _simulator(rng, rise_speed=0.25, swing_sigma=0).step(bubbles)
    np.testing.assert_allclose(moved.centers - bubbles.centers, [[0, 0.25]] * 2, atol=1e-9)


def test_variable_rise_speeds_up_towards_the_surface(rng):
    low_high = Bubbles.circles(np.array([[-3.0, -8.0], [3.0, 8.0]]), np.array([0.5, 0.5]), 90)
    simulator = _simulator(
        rng, rise="variable", rise_speed=0.1, zeta=1.0, swing_sigma=0, surface=10, bottom=-10
    )
    moved = simulator.step(low_high)
    rise = (moved.centers - low_high.centers)[:, 1]
    # (14): v = 0.1 (1 + zeta (1 - H_o / H)), H_o = 18 and 2, H = 20
    np.testing.assert_allclose(rise, [0.1 * (1 + 0.1), 0.1 * (1 + 0.9)], rtol=1e-9)


def test_bounded_swing_stays_within_a_tenth_of_sigma(rng):
    simulator = _simulator(rng, rise_speed=0.0, swing_sigma=0.3)
    bubbles = _bubbles("one")
    for _ in range(50):
        moved = simulator.step(bubbles)
        shift = moved.centers - bubbles.centers
        assert abs(shift[0, 0]) <= 0.03 + 1e-12 and abs(shift[0, 1]) < 1e-12
        bubbles = moved


def test_normal_swing_moves_both_ways(rng):
    shift = _simulator(rng, rise_speed=0.0, swing="normal", swing_sigma=0.1).step(_bubbles("one"))
    assert (np.abs(shift.centers[0]) > 1e-6).all()


def test_bubbles_burst_at_the_surface(rng):
    simulator = _simulator(rng, rise_speed=0.5, swing_sigma=0, surface=1.0, bottom=-5)
    bubbles = _bubbles("two_apart")
    for _ in range(3):
        bubbles = simulator.step(bubbles)
    assert len(bubbles) == 0


def _realistic(rng, **parameters):
    return Simulator(Simulation(mode="realistic", **parameters), 240.0, rng)


def test_realistic_rise_follows_tomiyama(rng):
    """Once at speed, each step rises by Tomiyama's U_t dt (the notes' formula, solved in
    tests/published.py):
    a 1 mm bubble straight up, a 2 mm one, zigzagging, by the same height."""
    radii = np.array([0.5e-3, 1e-3])
    bubbles = Bubbles.circles(np.array([[0.0, 0.0], [0.01, 0.0]]), radii, 90, phases=np.zeros(2))
    simulator = _realistic(rng)
    for _ in range(60):  # 0.25 s: released from rest, they reach their terminal speed in ~40 ms
        bubbles = simulator.step(bubbles)
    moved = simulator.step(bubbles)
    rise = (moved.centers - bubbles.centers)[:, 1]
    expected = np.array([tomiyama(2 * r, "clean") for r in radii]) / 240.0
    np.testing.assert_allclose(rise, expected, rtol=1e-6)
    assert abs((moved.centers - bubbles.centers)[0, 0]) < 1e-12  # 1 mm: straight up
    assert abs((moved.centers - bubbles.centers)[1, 0]) > 1e-6  # 2 mm: it zigzags


def test_realistic_zigzag_above_one_and_a_half_millimetres(rng):
    """A 3 mm bubble zigzags at the scene's Strouhal number (0.12, README) and the README's
    amplitude of 0.75 d: both measured from its own path, the frequency against the rise speed
    measured from its centre (not from the package's terminal velocity). Whether these lie in
    the published ranges is tests/test_published_physics.py's."""
    diameter, fps = 3e-3, 240.0
    bubble = Bubbles.circles(np.zeros((1, 2)), np.array([diameter / 2]), 90, phases=np.zeros(1))
    simulator = _realistic(rng)
    xs, ys, depths = [], [], []
    for _ in range(480):
        bubble = simulator.step(bubble)
        xs.append(bubble.centers[0, 0])
        ys.append(bubble.centers[0, 1])
        depths.append(bubble.depths[0])
    settled = round(0.25 * fps)  # at speed after ~40 ms
    x, y = np.array(xs[settled:]), np.array(ys[settled:])
    speed = (y[-1] - y[0]) * fps / (len(y) - 1)
    crossings = np.flatnonzero(np.diff(np.sign(x - x.mean())) != 0)
    period = 2 * (crossings[-1] - crossings[0]) / (len(crossings) - 1) / fps
    assert len(crossings) > 20
    # the crossings are whole steps: 1 step over 20+ half periods of ~12 steps is under 0.5%
    assert diameter / (period * speed) == pytest.approx(0.12, rel=0.01)
    assert np.ptp(xs) / 2 == pytest.approx(0.75 * diameter, rel=0.01)
    assert np.ptp(depths[:90]) == 0 and np.ptp(depths) > 0  # spirals after the zigzag


def test_contact_time_delays_the_merge(rng):
    pair = Bubbles.circles(np.array([[0.0, 0.0], [1.9e-3, 0.0]]), np.array([1e-3, 1e-3]), 90)
    simulator = _realistic(rng, contact_time=0.02)
    steps = 0
    while len(pair) == 2:
        pair = simulator.step(pair)
        steps += 1
    assert steps == pytest.approx(0.02 * 240, abs=1)


def test_frame_one_is_the_initial_state():
    frame, bubbles = _run(3)[0]
    assert frame == 1 and len(bubbles) == 40
    # measured from the contours themselves: round, of the scene's radii, each holding the
    # volume of its sphere (the polygon sits a hair outside the circle that holds it exactly)
    offsets = bubbles.control_points - bubbles.centers[:, None, :]
    distances = np.hypot(offsets[..., 0], offsets[..., 1])
    assert np.ptp(distances, axis=1).max() < 1e-9
    measured = distances.mean(axis=1)
    assert (measured >= 0.3).all() and (measured <= 0.7 * 1.001).all()
    np.testing.assert_allclose(bubbles.volumes, 4 / 3 * np.pi * measured**3, rtol=3e-3)
