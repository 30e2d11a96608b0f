"""Bubble sources: streams that keep coming, deterministic, in their own random streams."""

from __future__ import annotations

import numpy as np
import pytest

from bubble_render.scene import Scene
from bubble_render.scene_file import with_overrides
from bubble_render.sim import bspline, simulate
from bubble_render.sim.sources import most_bubbles

#: a source low in tall water, so that nothing bursts in the frames the tests look at
AIRSTONE = {
    "name": "airstone",
    "shape": "box",
    "center": [0.0, -3.0],
    "size": [3.0, 0.6],
    "rate": 0.5,
    "burst": 3,
    "radius": {"distribution": "uniform", "range": [0.08, 0.12]},
}
LEAK = {
    "name": "leak",
    "shape": "point",
    "center": [6.0, -3.0],
    "rate": 0.25,
    "start": 4,
    "radius": {"distribution": "lognormal", "mean": 0.1, "spread": 0.3},
}


def _scene(*sources, **changes) -> Scene:
    """A paper-mode scene of `sources` alone (rates per step), built from data."""
    data = {
        "version": 1,
        "seed": 9,
        "frames": {"count": 16},
        "bubbles": {"sources": list(sources)},
        "simulation": {"contour_points": 24, "bottom": -4.0, "surface": 40.0},
    }
    return with_overrides(Scene.model_validate(data), changes)


def _states(scene: Scene) -> list:
    return [bubbles for _, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed))]


def _births(states, near=None) -> dict[int, tuple]:
    """Each source-born bubble (no parents) by id: the step it was born at, its centre and
    volume in the state of its birth; only those born within 2 units of `near` when given."""
    births = {}
    for step, bubbles in enumerate(states):
        for index, bubble_id in enumerate(bubbles.ids.tolist()):
            if bubble_id in births or bubbles.parents[index] or bubbles.born[index] != step:
                continue
            center = bubbles.centers[index]
            if near is None or np.hypot(*(center - near)) < 2.0:
                births[bubble_id] = (step, tuple(center), float(bubbles.volumes[index]))
    return births


def test_a_source_releases_the_same_bubbles_for_a_seed():
    first, second = _states(_scene(AIRSTONE)), _states(_scene(AIRSTONE))
    assert _births(first) == _births(second) and len(_births(first)) > 5
    other = _states(_scene(AIRSTONE, seed=10))
    assert _births(other) != _births(first)


def test_the_bubbles_released_follow_the_rate_and_the_burst():
    states = _states(_scene(AIRSTONE))
    born_by = np.array(
        [sum(1 for step, *_ in _births(states).values() if step <= k) for k in range(len(states))]
    )
    # the burst at the first step, then half a bubble a step: floor(0.5 (k + 1))
    expected = 3 + np.floor(0.5 * (np.arange(len(states)) + 1))
    np.testing.assert_array_equal(born_by, expected)
    assert born_by[-1] <= most_bubbles(_scene(AIRSTONE))


def test_a_bubble_is_born_clear_of_every_other():
    states = _states(_scene(AIRSTONE, **{"bubbles.sources": [{**AIRSTONE, "rate": 3.0}]}))
    for step, bubbles in enumerate(states):
        newborn = np.flatnonzero(bubbles.born == step)
        if step == 0 or not len(newborn):
            continue
        centers, radii = bubbles.centers, bubbles.equivalent_radii(3)
        for index in newborn:
            gaps = np.hypot(*(centers - centers[index]).T) - radii - radii[index]
            gaps[index] = np.inf
            assert gaps.min() > 0, f"step {step}: bubble {bubbles.ids[index]} born touching"


def test_released_bubbles_carry_their_lineage_and_ids_are_never_reused():
    states = _states(_scene(AIRSTONE, LEAK))
    seen: dict[int, int] = {}
    for bubbles in states:
        for index, bubble_id in enumerate(bubbles.ids.tolist()):
            assert seen.setdefault(bubble_id, int(bubbles.born[index])) == bubbles.born[index]
        assert np.all(np.diff(bubbles.ids) > 0)  # sorted by id, each once
    leak = _births(states, near=np.array(LEAK["center"]))
    # a quarter of a bubble a step from its start (frame 4, step 3): its first in its 4th step
    assert min(step for step, *_ in leak.values()) == LEAK["start"] - 1 + 3
    assert all(np.allclose(center, LEAK["center"], atol=1e-9) for _, center, _ in leak.values())


def test_adding_a_source_changes_the_births_of_no_other():
    alone = _births(_states(_scene(AIRSTONE)), near=np.array(AIRSTONE["center"]))
    beside = _births(_states(_scene(AIRSTONE, LEAK)), near=np.array(AIRSTONE["center"]))
    # ids differ (the other source's bubbles take some); the births themselves do not
    assert sorted(alone.values()) == sorted(beside.values())


def test_placed_bubbles_and_sources_combine():
    scene = _scene(LEAK, **{"bubbles.placed": [{"center": [-2.0, -3.0], "radius": 0.3}]})
    first = _states(scene)[0]
    assert first.ids.tolist() == [0] and first.born.tolist() == [0]
    assert len(_states(scene)[-1]) > 1
    assert most_bubbles(scene) == 1 + int(np.floor(0.25 * (15 - 3 + 1)))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"rate": 0.0}, "give a rate, a burst or both"),
        ({"shape": "disc"}, "size is for a disc"),
        ({"start": 5, "stop": 2}, "stop must not come before start"),
    ],
)
def test_a_source_that_cannot_release_is_refused(change, message):
    from bubble_render.errors import SceneError

    with pytest.raises(SceneError, match=message) as refusal:
        _scene(LEAK, **{"bubbles.sources": [{**LEAK, **change}]})
    assert refusal.value.key.startswith("bubbles.sources[0]")


@pytest.mark.slow
def test_a_stream_of_200_frames_renders_with_one_tracer_kernel(jit_variant, tmp_path):
    import drjit as dr

    from bubble_render.pipeline import run

    stream = {**AIRSTONE, "rate": 0.4, "center": [0.0, -1.5]}
    scene = _scene(
        stream,
        **{
            "frames.count": 200,
            "simulation.surface": 1.5,
            "render.resolution": [32, 20],
            "render.spp": 2,
            "render.camera": {"position": [0, 0, 9], "target": [0, 0, 0]},
            "output.directory": str(tmp_path),
            "output.formats": ["exr"],
            "output.meshes": False,
        },
    )
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()  # clear
        live = [done.bubbles for done in run(scene, list(range(1, 201)), "all", jit_variant)]
        tracers = {
            kernel["hash"]
            for kernel in dr.kernel_history()
            if kernel["type"] == dr.KernelType.JIT and kernel["operation_count"] > 500
        }
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert max(live) > 2 * live[0]  # the stream grew while it rendered
    assert len(tracers) == 1


def test_a_source_stops_releasing_after_its_stop_frame():
    """`stop` is the last frame a source releases in (README: "released evenly from frame
    `start` to `stop`"): its births by each step follow the rate to that frame, then none."""
    stop = 6
    states = _states(_scene({**AIRSTONE, "stop": stop}))
    born_by = np.array(
        [sum(1 for step, *_ in _births(states).values() if step <= k) for k in range(len(states))]
    )
    # paper mode, one step a frame: the burst, then half a bubble a step through frame `stop`
    steps = np.minimum(np.arange(len(states)), stop - 1)
    np.testing.assert_array_equal(born_by, 3 + np.floor(0.5 * (steps + 1)))


def test_a_realistic_source_releases_its_rate_a_second_whatever_the_steps_a_frame():
    """In realistic mode `rate` is bubbles a second: 48 a second over twelve frames at 24 a
    second is 22 to 24 bubbles, however many steps a frame simulates (read as bubbles a step,
    it would be 48 a step)."""
    data = {
        "version": 1,
        "seed": 4,
        "frames": {"count": 12, "fps": 24},
        "bubbles": {
            "sources": [
                {
                    "name": "stone",
                    "shape": "box",
                    "center": [0.0, -0.08],
                    "size": [0.06, 0.01],
                    "rate": 48,
                    "radius": {"distribution": "uniform", "range": [0.0008, 0.001]},
                }
            ]
        },
        "simulation": {"mode": "realistic", "contour_points": 24, "bottom": -0.1, "surface": 0.5},
    }
    for steps in (1, 4):
        changed = {**data, "simulation": {**data["simulation"], "steps_per_frame": steps}}
        states = _states(Scene.model_validate(changed))
        # every bubble without parents seen in some frame (none reaches the surface so soon)
        released = len(
            {
                bubble_id
                for bubbles in states
                for bubble_id, parents in zip(bubbles.ids.tolist(), bubbles.parents, strict=True)
                if not parents
            }
        )
        # 48 a second over the 11/24 s from the first frame to the twelfth is 22, and up to a
        # frame's (2) more as a step releases what its whole interval is owed at its start
        assert 22 <= released <= 24, (steps, released)


def test_a_burst_larger_than_its_source_fills_it_without_an_overlap_and_the_rest_wait():
    """A box that holds some hundreds of bubbles given a burst of 20 000: its first step
    places bubbles until the box is full, none overlapping another, and tries no more than a
    full source needs (the others wait, untried): a step's work follows what it places."""
    from bubble_render.sim import sources

    flood = {**AIRSTONE, "burst": 20_000, "rate": 0.0, "size": [6.0, 2.0]}
    scene = _scene(flood)
    releases = sources.Releases(scene)
    tries = []
    free = sources._Occupancy.free

    def counted(self, *args):
        tries.append(1)
        return free(self, *args)

    sources._Occupancy.free = counted
    try:
        empty = simulate.initial_bubbles(scene, np.random.default_rng(0))
        born = releases.at(0, empty, first_id=1)
    finally:
        sources._Occupancy.free = free
    box = flood["size"][0] * flood["size"][1]
    smallest, largest = flood["radius"]["range"]
    # full, as random placement fills a plane (about half its area), and not overfull
    assert 0.3 * box / (np.pi * largest**2) < len(born) < box / (np.pi * smallest**2)
    distances = np.hypot(*(born.centers[:, None] - born.centers[None]).transpose(2, 0, 1))
    # each placed as a circle of its drawn radius, which its contour (a B-spline of the volume
    # of that sphere) passes by a few tenths of a per cent: the radius of the contour's area
    x, y = np.moveaxis(bspline.dense(born.control_points, 8), -1, 0)
    area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))
    radius = np.sqrt(area / np.pi)
    apart = distances >= (radius[:, None] + radius[None]) * (1 - 1e-2)
    np.fill_diagonal(apart, True)
    assert apart.all()
    # each placed bubble tried at most PLACES places, and the source gave up after CROWDED
    # failures in a row: far fewer tries than one per waiting bubble
    assert len(tries) <= sources.PLACES * (len(born) + sources.CROWDED) * 2
    assert len(releases._waiting[0]) == 20_000 - len(born)


def test_the_occupancy_grid_answers_as_a_check_against_every_circle():
    """The grid a source looks for free places in says what a check of a new circle against
    every circle there would say, a circle far larger than the cells included."""
    from bubble_render.sim import sources

    rng = np.random.default_rng(5)
    centers = rng.uniform(-3, 3, (300, 2))
    # the last two span many cells: the one filed under them, the other checked every time
    radii = np.r_[rng.uniform(0.01, 0.2, 298), 1.7, 3.0]
    occupied = sources._Occupancy(centers, radii, cell=0.25)
    for x, y, radius in rng.uniform([-4, -4, 0.01], [4, 4, 0.3], (2000, 3)):
        everything = not np.any(np.hypot(*(centers - (x, y)).T) < radii + radius)
        assert occupied.free(x, y, radius) == everything
