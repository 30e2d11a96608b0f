"""Bubbles in a 3D world (realistic mode): contact in depth, crowds that fill a volume.

Two bodies of revolution about vertical axes touch if and only if their sections by the
vertical plane through both axes do; that is what these tests hold the simulator to, with
expected values from the bubbles' own placement (the test's geometry), not from the simulator.
"""

import numpy as np
import pytest

from bubble_render.scene_file import parse_scene
from bubble_render.sim import contour, simulate

SCENE = """\
version: 1
seed: 4
frames: {{count: {count}, fps: {fps}}}
bubbles:
  placed:
    - {{center: [0.0, 0.0, 0.0], radius: {large}}}
    - {{center: [{x}, {y}, {z}], radius: {small}}}
simulation:
  mode: realistic
  water: contaminated
  contact_time: 0
"""


def _states(x: float, z: float, y=0.006, radii=(0.0025, 0.001), count=150, fps=250.0):
    """The bubbles of each frame: a large bubble rising fast under a small one (`radii`), `x`
    across, `y` up and `z` apart in depth (metres)."""
    large, small = radii
    text = SCENE.format(count=count, fps=fps, x=x, y=y, z=z, large=large, small=small)
    scene = parse_scene(text)
    return [bubbles for _, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed))]


def test_two_bubbles_on_one_vertical_line_at_different_depths_pass_each_other():
    """1 cm apart in depth (their radii sum to 3.5 mm), the large one overtakes the small one
    through the same place on screen, and neither merges."""
    states = _states(0.0, 0.01)
    assert all(len(bubbles) == 2 and not any(bubbles.parents) for bubbles in states)
    heights = [contour.centroid(bubbles.control_points)[:, 1] for bubbles in states]
    large, small = np.array([[h[0], h[1]] for h in heights]).T
    assert large[0] < small[0] and large[-1] > small[-1]  # it went past


def test_the_same_pair_at_one_depth_merges():
    states = _states(0.0, 0.0)
    assert len(states[-1]) == 1 and len(states[-1].parents[0]) == 2


@pytest.mark.parametrize("z, merges", [(0.0005, True), (-0.0005, True), (0.0015, False)])
def test_a_pair_overlapping_on_screen_merges_only_if_it_touches_in_depth(z, merges):
    """0.9 and 0.5 mm bubbles 1.03 mm apart on screen (their radii sum to 1.4 mm), `z` apart in
    depth, in 0.05 ms steps from rest (they barely move): 1.14 mm apart in 3D they merge in
    the first step, and the merged bubble stands on the chord between their centres, nearer
    the larger; 1.82 mm apart they stay two."""
    states = _states(0.0005, z, y=0.0009, radii=(0.0009, 0.0005), count=2, fps=20000.0)
    before, after = states
    assert len(after) == (1 if merges else 2)
    if not merges:
        return
    # each bubble's place across the screen and in depth
    places = np.column_stack([contour.centroid(before.control_points)[:, 0], before.depths])
    place = np.array([contour.centroid(after.control_points)[0, 0], after.depths[0]])
    chord = places[1] - places[0]
    along = float(np.dot(place - places[0], chord) / np.dot(chord, chord))
    across = np.linalg.norm(place - places[0] - along * chord)
    assert 0.0 < along < 0.5
    assert across < 0.02 * np.linalg.norm(chord)


def test_a_random_crowd_fills_its_depth_and_one_in_a_plane_draws_as_before():
    """`bubbles.random.z` spreads the centres over its range; a crowd without it is the same
    crowd, drawn from the same random stream, as one with `z: [0, 0]`."""
    text = """\
version: 1
seed: 5
frames: {{count: 1}}
bubbles:
  random: {{count: 400, radius: [0.5, 1.0], region: [[-40, -40], [40, 40]]{z}}}
"""
    deep = simulate.initial_bubbles(
        parse_scene(text.format(z=", z: [-30, 10]")), np.random.default_rng(5)
    )
    assert deep.depths.min() >= -30 and deep.depths.max() <= 10
    assert np.ptp(deep.depths) > 35  # uniform over 40 units: 400 draws reach near both ends
    flat, zero = (
        simulate.initial_bubbles(parse_scene(text.format(z=extra)), np.random.default_rng(5))
        for extra in ("", ", z: [0, 0]")
    )
    np.testing.assert_array_equal(flat.control_points, zero.control_points)
    assert not flat.depths.any()


def test_the_default_camera_frames_a_crowd_that_fills_a_volume():
    """A crowd 90 units deep: the default camera stands in front of its nearest bubble and sees
    every bubble, near or far, inside the frame (the test's own pinhole projection)."""
    from bubble_render.render.camera import default_camera

    text = """\
version: 1
seed: 5
frames: {count: 1}
render: {resolution: [160, 90]}
bubbles:
  random: {count: 300, radius: [0.5, 1.0], region: [[-40, -20], [40, 20]], z: [-30, 60]}
"""
    scene = parse_scene(text)
    bubbles = simulate.initial_bubbles(scene, np.random.default_rng(5))
    camera = default_camera(scene, [bubbles])
    assert camera.position[2] > bubbles.depths.max() + 1.0  # in front of the nearest
    centres = contour.centroid(bubbles.control_points)
    ahead = camera.position[2] - bubbles.depths
    tangent = np.tan(np.radians(camera.fov) / 2)
    across = (centres[:, 0] - camera.position[0]) / ahead / tangent
    up = (centres[:, 1] - camera.position[1]) / ahead / (tangent * 90 / 160)
    assert np.abs(across).max() < 1 and np.abs(up).max() < 1


FLOW_SCENE = """\
version: 1
seed: 4
frames: {{count: 49, fps: 24}}
bubbles:
  placed: [{{center: [{x}, -0.2, {z}], radius: 0.0005}}]
simulation: {{mode: realistic, water: contaminated}}
world: {{flow: {flow}}}
"""


def _path(flow: str, x: float = 0.0, z: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(frames, 3) a 1 mm bubble's x, y and z over two seconds in `flow`, and the times."""
    scene = parse_scene(FLOW_SCENE.format(flow=flow, x=x, z=z))
    states = [bubbles for _, bubbles in simulate.frames(scene, np.random.default_rng(4))]
    path = np.array(
        [[*contour.centroid(bubbles.control_points)[0], bubbles.depths[0]] for bubbles in states]
    )
    return path, np.arange(len(states)) / scene.frames.fps


def test_a_bubble_in_a_uniform_current_drifts_with_it_and_rises_as_in_still_water():
    """A current of 5 cm/s across and 2 cm/s in depth: the bubble (below the zigzag's onset:
    it rises straight) is carried exactly that far, and rises as it does in still water."""
    still, _ = _path("{}")
    carried, times = _path("{uniform: [0.05, 0, 0.02]}")
    np.testing.assert_allclose(carried[:, 0] - still[:, 0], 0.05 * times, atol=1e-12)
    np.testing.assert_allclose(carried[:, 2] - still[:, 2], 0.02 * times, atol=1e-12)
    np.testing.assert_allclose(carried[:, 1], still[:, 1], atol=1e-12)


def test_a_bubble_in_a_vortex_circles_its_axis_at_its_angular_speed():
    """1 cm from the axis of water turning at 2 rad/s: the bubble stays 1 cm from it and its
    angle about it (counter-clockwise seen from above) advances 2 rad a second."""
    path, times = _path("{vortex: {center: [0.01, 0.0], angular_speed: 2.0}}", x=0.02)
    across, deep = path[:, 0] - 0.01, path[:, 2]
    np.testing.assert_allclose(np.hypot(across, deep), 0.01, rtol=1e-9)
    angle = np.unwrap(np.arctan2(-deep, across))  # x turning towards -z
    np.testing.assert_allclose(angle, 2.0 * times, atol=1e-9)
