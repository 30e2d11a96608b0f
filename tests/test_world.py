"""Bubbles in a 3D world (realistic mode): contact in depth, crowds that fill a volume.

Two bodies of revolution about vertical axes touch if and only if their sections by the
vertical plane through both axes do; that is what these tests hold the simulator to, with
expected values from the bubbles' own placement (the test's geometry), not from the simulator.
"""

from pathlib import Path

import numpy as np
import pytest

from bubble_render.scene_file import load_scene, parse_scene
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
  random: {{count: 400, radius: [0.0005, 0.001], region: [[-0.04, -0.04], [0.04, 0.04]]{z}}}
simulation: {{mode: realistic}}
"""
    deep = simulate.initial_bubbles(
        parse_scene(text.format(z=", z: [-0.03, 0.01]")), np.random.default_rng(5)
    )
    assert deep.depths.min() >= -0.03 and deep.depths.max() <= 0.01
    assert np.ptp(deep.depths) > 0.035  # uniform over 4 cm: 400 draws reach near both ends
    held = simulate.initial_bubbles(
        parse_scene(text.format(z=", z: [0.02, 0.02]")), np.random.default_rng(5)
    )
    assert (held.depths == 0.02).all()  # a range of one value: all there
    flat, zero = (
        simulate.initial_bubbles(parse_scene(text.format(z=extra)), np.random.default_rng(5))
        for extra in ("", ", z: [0, 0]")
    )
    np.testing.assert_array_equal(flat.control_points, zero.control_points)
    assert not flat.depths.any()


def test_the_default_camera_frames_a_crowd_that_fills_a_volume():
    """A crowd 9 cm deep: the default camera stands in front of its nearest bubble and sees
    every bubble, near or far, inside the frame (the test's own pinhole projection), and the
    plate stands behind the farthest."""
    from bubble_render.render.camera import default_camera

    text = """\
version: 1
seed: 5
frames: {count: 1}
render: {resolution: [160, 90]}
bubbles:
  random:
    {count: 300, radius: [0.0005, 0.001], region: [[-0.04, -0.02], [0.04, 0.02]], z: [-0.03, 0.06]}
simulation: {mode: realistic, surface: 0.1, bottom: -0.1}
"""
    scene = parse_scene(text)
    bubbles = simulate.initial_bubbles(scene, np.random.default_rng(5))
    camera = default_camera(scene, [bubbles])
    assert camera.position[2] > bubbles.depths.max() + 0.001  # in front of the nearest
    assert camera.target[2] - scene.background_distance < bubbles.depths.min()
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


def _slab(path, half_width: float, thickness: float, centre_y: float, slope_degrees: float):
    """A closed box `thickness` thick, 2 `half_width` wide in x and z, its middle at height
    `centre_y`, tilted to rise along +x by `slope_degrees`: an OBJ file. Returns the tilt's
    unit normal of its underside (pointing down into the water below) and the slab's middle."""
    corners = np.array(
        [[x, y, z] for x in (-1, 1) for y in (-0.5, 0.5) for z in (-1, 1)], dtype=np.float64
    ) * [half_width, thickness, half_width]
    turn = np.radians(slope_degrees)
    rotation = np.array(
        [[np.cos(turn), -np.sin(turn), 0], [np.sin(turn), np.cos(turn), 0], [0, 0, 1]]
    )
    middle = np.array([0.0, centre_y, 0.0])
    _write_box(path, corners @ rotation.T + middle)
    return rotation @ [0.0, -1.0, 0.0], middle


#: the 12 triangles of a box whose 8 corners run x, then y, then z slowest to fastest,
#: counter-clockwise seen from outside
BOX_FACES = np.array([
    (0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
    (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3),
])  # fmt: skip


def _write_box(path, corners: np.ndarray) -> None:
    """An OBJ file of the box with (8, 3) `corners` (`BOX_FACES`' order)."""
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in corners]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in BOX_FACES]
    path.write_text("\n".join(lines) + "\n")


def test_a_bubble_under_a_slope_slides_up_it_and_leaves_at_the_edge(tmp_path):
    """A 1 mm bubble released under a slab tilted by 25 degrees: it rises to the slab, slides
    up along its underside (+x) without ever crossing it, leaves at its upper edge and rises
    on above it."""
    down, middle = _slab(tmp_path / "slab.obj", 0.01, 0.004, 0.03, 25.0)
    text = """\
version: 1
seed: 4
frames: {count: 72, fps: 24}
bubbles:
  placed: [{center: [0.0, 0.0, 0.0], radius: 0.001}]
simulation: {mode: realistic, water: contaminated, steps_per_frame: 4}
world: {obstacles: [{file: slab.obj}]}
"""
    (tmp_path / "scene.yaml").write_text(text)
    scene = load_scene(tmp_path / "scene.yaml")
    states = [bubbles for _, bubbles in simulate.frames(scene, np.random.default_rng(4))]
    path = np.array(
        [[*contour.centroid(bubbles.control_points)[0], bubbles.depths[0]] for bubbles in states]
    )
    radius = 0.001
    # the underside's plane: its points p have (p - middle) . down = thickness / 2
    below = (path - middle) @ down  # how far below the slab's middle, along its normal
    across = (path - middle) @ np.cross([0.0, 0.0, 1.0], down)  # along the slope, up it
    under = np.abs(across) < 0.01  # under the slab's span
    assert (below[under] >= 0.002 + radius - 1e-6).all()  # never into it
    touching = under & (below < 0.002 + radius + 1e-4)
    assert touching.sum() >= 3  # it rose to the slab and stayed against it a while
    slid = path[touching, 0]
    assert (np.diff(slid) > 0).all()  # sliding up the slope, to +x
    # it left at the upper edge (the slab reaches 10 mm cos 25 = 9.1 mm up the slope in x) and
    # rose on above the slab
    assert path[touching, 0].max() > 0.008 and path[-1, 1] > middle[1] + 0.01


@pytest.mark.parametrize("name", ["leak-overhang", "diver-mask"])
def test_a_showcase_gathers_its_bubbles_under_the_slab_and_spills_them_past_its_end(name):
    """The showcases as shipped (scenes/NAME.yaml and its obstacle): no bubble's centre ever
    enters the slab, bubbles lie against its underside for hundreds of bubble-frames, and some
    leave past its upper end and rise above it."""
    root = Path(__file__).resolve().parents[1] / "scenes"
    scene = load_scene(root / f"{name}.yaml")
    lines = (root / "obstacles" / f"{name}.obj").read_text().splitlines()
    corners = np.array([[float(v) for v in line.split()[1:]] for line in lines if line[:2] == "v "])
    # the slab's frame from its corners (x, then y, then z slowest to fastest): along its
    # slope, its normal, its depth
    middle = corners.mean(axis=0)
    edges = np.array([corners[4] - corners[0], corners[2] - corners[0], corners[1] - corners[0]])
    half = np.linalg.norm(edges, axis=1) / 2
    axes = edges / (2 * half[:, None])
    np.testing.assert_allclose(axes @ axes.T, np.eye(3), atol=1e-6)
    against = beyond = 0
    for _, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed)):
        centres = np.column_stack([contour.centroid(bubbles.control_points), bubbles.depths])
        local = (centres - middle) @ axes.T
        outside = np.abs(local) - half
        distance = np.linalg.norm(np.maximum(outside, 0.0), axis=1)  # 0 inside
        radii = bubbles.equivalent_radii(3)
        assert (outside.max(axis=1) > 0).all() if len(bubbles) else True  # never inside
        # a merged bubble stands at its parents' centre of mass, which may be nearer the slab
        # than its new, larger radius until its next step pushes it out
        assert (distance >= 0.5 * radii).all()
        against += int(((distance < 1.05 * radii) & (local[:, 1] < 0)).sum())
        beyond += int(((local[:, 0] > half[0]) & (local[:, 1] > 0)).sum())
    assert against > 200
    assert beyond > 10


def _wake_runs(wakes: bool) -> list:
    """The states, a millisecond apart, of a 1 mm bubble 2 cm above a 0.6 mm one in line with
    it, and of a 0.6 mm one 1.5 cm to the side of that, with or without `wakes`."""
    text = f"""\
version: 1
seed: 4
frames: {{count: 60, fps: 1000}}
bubbles:
  placed:
    - {{center: [0.0, 0.02, 0.0], radius: 0.001}}
    - {{center: [0.0, 0.0, 0.0], radius: 0.0006}}
    - {{center: [0.015, 0.0, 0.0], radius: 0.0006}}
simulation: {{mode: realistic, water: contaminated, steps_per_frame: 1}}
world: {{flow: {{wakes: {str(wakes).lower()}}}}}
"""
    scene = parse_scene(text)
    return [bubbles for _, bubbles in simulate.frames(scene, np.random.default_rng(4))]


def test_a_bubble_in_line_behind_another_rises_faster_by_its_wake_alone():
    """Landau and Lifshitz's laminar far wake, `g V / (4 pi nu x) exp(-U r^2 / (4 nu x))`,
    computed here from the states: the bubble in line behind rises each step by exactly that
    times the step more than in still water (its own rise depends on its own speed alone); the
    leader and the bubble far to the side move as without wakes."""
    woken, still = _wake_runs(True), _wake_runs(False)
    gravity, nu, step = 9.81, 1.0e-3 / 998.0, 1e-3
    lifted = 0
    for k in range(len(woken) - 1):
        now = woken[k]
        centres = contour.centroid(now.control_points)
        rises = [
            contour.centroid(run[k + 1].control_points)[:, 1]
            - contour.centroid(run[k].control_points)[:, 1]
            for run in (woken, still)
        ]
        behind = centres[0, 1] - centres[1, 1]
        leader_speed, volume = now.speeds[0], now.volumes[0]
        diameter = 2 * np.cbrt(3 * volume / (4 * np.pi))
        x = max(behind, 2 * diameter)
        across = (centres[0, 0] - centres[1, 0]) ** 2 + (now.depths[0] - now.depths[1]) ** 2
        wake = (
            gravity * volume / (4 * np.pi * nu * x) * np.exp(-leader_speed * across / (4 * nu * x))
        )
        expected = min(wake, leader_speed)
        assert rises[0][1] - rises[1][1] == pytest.approx(expected * step, rel=1e-6, abs=1e-12)
        lifted += expected > 0.01
        assert rises[0][0] == rises[1][0]  # nothing above the leader
        assert rises[0][2] == pytest.approx(rises[1][2], abs=1e-12)  # 1.5 cm aside: nothing
    assert lifted > 20  # the wake carried it once the leader was up to speed
    gap = [
        contour.centroid(run[-1].control_points)[0, 1]
        - contour.centroid(run[-1].control_points)[1, 1]
        for run in (woken, still)
    ]
    assert gap[0] < gap[1] - 0.002  # it caught up by millimetres


def test_a_wake_is_held_near_its_bubble_and_wakes_add_up_to_the_fastest_above():
    """The far wake's formula grows without bound behind a bubble: nearer than two diameters
    it is held at its value there; two saturated wakes in line add up to the faster of the two
    bubbles above, not to a fast bubble elsewhere."""
    from bubble_render.sim.flow import wake_velocity

    gravity, nu = 9.81, 1.0e-3 / 998.0
    radius = 1e-4
    volume, diameter = 4 / 3 * np.pi * radius**3, 2 * radius
    close = np.array([[0.0, 1e-4, 0.0], [0.0, 0.0, 0.0]])  # half a diameter below it
    lift = wake_velocity(close, np.array([0.05, 0.05]), np.full(2, volume), np.full(2, diameter))
    held = gravity * volume / (4 * np.pi * nu * 2 * diameter)
    assert lift[1] == pytest.approx(held, rel=1e-12) and held < 0.05
    # two slow 1 mm bubbles just above a third, each wake more than its speed; and a fast
    # bubble half a metre aside
    big = 4 / 3 * np.pi * 1e-3**3
    column = np.array([[0.0, 0.01, 0.0], [0.0, 0.005, 0.0], [0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    speeds = np.array([0.05, 0.04, 0.05, 0.3])
    lift = wake_velocity(column, speeds, np.full(4, big), np.full(4, 0.002))
    assert lift[2] == pytest.approx(0.05, rel=1e-12)  # 0.05 + 0.04, held to the faster above
    assert lift[3] == 0.0 and lift[0] == 0.0  # nothing above either


def _merged_first_step(placed: str):
    """The state after the first 0.05 ms step of realistic bubbles `placed` (YAML list) that
    touch: the merged bubble, and the parents as they stood."""
    text = f"""\
version: 1
seed: 4
frames: {{count: 2, fps: 20000}}
bubbles: {{placed: {placed}}}
simulation: {{mode: realistic, water: contaminated, contact_time: 0}}
"""
    scene = parse_scene(text)
    before, after = (b for _, b in simulate.frames(scene, np.random.default_rng(4)))
    return before, after


def test_a_cluster_at_several_depths_merges_at_its_centre_of_mass():
    """A 0.9 mm bubble and two 0.5 mm ones either side of it, 0.8 mm nearer the camera: one
    bubble, at the three's centre of mass across the screen and in depth."""
    before, after = _merged_first_step(
        "[{center: [0, 0, 0], radius: 0.0009}, {center: [0.0008, 0, 0.0008], radius: 0.0005},"
        " {center: [-0.0008, 0, 0.0008], radius: 0.0005}]"
    )
    assert len(after) == 1 and len(after.parents[0]) == 3
    weights = before.volumes
    expected = np.average(before.depths, weights=weights)
    assert after.depths[0] == pytest.approx(expected, rel=1e-9)
    x = contour.centroid(after.control_points)[0, 0]
    assert x == pytest.approx(
        np.average(contour.centroid(before.control_points)[:, 0], weights=weights), abs=2e-5
    )


def test_a_pair_one_behind_the_other_merges_no_wider_on_screen_than_its_widest():
    """Two 1 mm bubbles 1.5 mm apart in depth and 0.02 mm across: the merged bubble, seen from
    the camera, is about as wide as one of them (its length lies along the view), not the
    3.5 mm of their union laid across the screen."""
    before, after = _merged_first_step(
        "[{center: [0, 0, 0], radius: 0.001}, {center: [0.00002, 0, 0.0015], radius: 0.001}]"
    )
    assert len(after) == 1
    widest = np.ptp(before.control_points[..., 0], axis=1).max()
    merged = np.ptp(after.control_points[0, :, 0])
    # its volume is twice one parent's: a sphere of it is 2^(1/3) = 1.26 times as wide
    assert merged < 1.3 * widest


def test_an_obstacle_in_front_of_a_bubble_holds_it_out(tmp_path, variant):
    """A thin slab between the camera and a bubble, covering the right half of the view from
    the middle: the bubble's left half is in the element, its right half is not (alpha 0 and
    the plate in the composite there)."""
    from bubble_render.output import frame_paths
    from bubble_render.pipeline import run
    from bubble_render.render.images import read_exr

    corners = [(x, y, z) for x in (0.0, 0.01) for y in (-0.02, 0.02) for z in (0.03, 0.032)]
    _write_box(tmp_path / "slab.obj", np.array(corners))
    text = f"""\
version: 1
frames: {{count: 1}}
bubbles: {{placed: [{{center: [0.0, 0.0, 0.0], radius: 0.003}}]}}
simulation: {{mode: realistic}}
world: {{obstacles: [{{file: slab.obj}}]}}
render:
  resolution: [64, 36]
  spp: 8
  camera: {{position: [0, 0, 0.1], target: [0, 0, 0], fov: 20}}
output: {{directory: {tmp_path / "out"}, formats: [exr, png], meshes: false}}
"""
    (tmp_path / "scene.yaml").write_text(text)
    scene = load_scene(tmp_path / "scene.yaml")
    list(run(scene, [1], "all", variant))
    alpha = read_exr(frame_paths(scene, 1)["exr"])[1]["A"]
    left, right = alpha[:, :31], alpha[:, 33:]
    assert left.max() > 0.9  # the bubble's left half
    assert right.max() == 0.0  # held out behind the slab


def test_a_floor_reaching_behind_the_camera_is_held_out_where_it_is_seen():
    """A floor 1 unit below a camera, running from far ahead to behind it: it covers the lower
    part of the view, each pixel at the depth where its ray meets the floor (the test's own
    pinhole), though its triangles cross the camera's plane."""
    from bubble_render.render.camera import FrameCamera
    from bubble_render.render.holdout import obstacle_depths

    camera = FrameCamera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 60.0)
    corners = np.array([[-20, -1, -20], [20, -1, -20], [20, -1, 20], [-20, -1, 20]], float)
    floor = corners[[[0, 1, 2], [0, 2, 3]]]
    depths = obstacle_depths(floor, camera, 64, 36)
    focal = 64 / (2 * np.tan(np.radians(30)))
    rows = np.arange(36) + 0.5
    below = (rows - 18) / focal  # how far below the view's axis each row's ray runs, per unit
    for row in range(36):
        if below[row] > 1.0 / 20:  # its ray meets the floor within its far edge, 25 ahead
            np.testing.assert_allclose(depths[row], 1.0 / below[row], rtol=1e-6)
        elif below[row] < 0:
            assert np.isinf(depths[row]).all()  # above the horizon


def test_a_triangle_with_no_area_pushes_no_bubble_to_nan():
    """A mesh with a collapsed triangle (two corners in one place): a bubble pushed out by it
    stays finite."""
    from bubble_render.sim.obstacles import Obstacles

    box = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    collapsed = np.vstack([box, box[:1]])
    faces = np.vstack([BOX_FACES, [[0, 8, 1]]])  # corners 0 and 8 are one point
    obstacles = Obstacles.of([(collapsed, faces)])
    ended = obstacles.stopped(
        np.array([[0.0, -3.0, 0.0]]), np.array([[0.0, -1.2, 0.0]]), np.array([0.5])
    )
    assert np.isfinite(ended).all() and ended[0, 1] <= -1.5 + 1e-9


REST = """\
version: 1
seed: 2
frames: {{count: {count}, fps: 100}}
bubbles:
  placed: [{{center: [0.0, -0.01], radius: 0.001}}]
simulation:
  mode: realistic
  surface: 0.0
  bottom: -0.1
  surface_lifetime: {lifetime}
world:
  flow: {{uniform: [0.02, 0.0, 0.0]}}
"""


def _rest_states(lifetime: float, count: int = 100):
    scene = parse_scene(REST.format(count=count, lifetime=lifetime))
    return [bubbles for _, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed))]


def test_a_bubble_rests_at_the_surface_for_its_lifetime_then_bursts():
    """A 1 mm bubble released 1 cm under the surface reaches it in about 0.1 s (it rises at
    most 0.35 m/s); resting 0.3 s, its top stays at the surface, it drifts with the 2 cm/s
    current alone and rounds, and it is gone 0.3 s after it arrived (frames are 10 ms apart)."""
    states = _rest_states(0.3)
    tops = [b.control_points[0, :, 1].max() if len(b) else None for b in states]
    arrived = next(frame for frame, top in enumerate(tops) if top is not None and top > -1e-6)
    gone = next(frame for frame, top in enumerate(tops) if top is None)
    assert 5 <= arrived <= 20
    assert gone - arrived == pytest.approx(30, abs=1)
    resting = [states[frame] for frame in range(arrived + 1, gone)]
    for bubbles in resting:
        # within a thousandth of its radius (the frames it rounds, its contour is refitted)
        assert bubbles.control_points[0, :, 1].max() == pytest.approx(0.0, abs=1e-6)
    # across, only the current: 2 cm/s for 10 ms a frame
    drift = np.diff([contour.centroid(b.control_points)[0, 0] for b in resting])
    np.testing.assert_allclose(drift, 0.02 * 0.01, rtol=1e-6)
    width = np.ptp(resting[-1].control_points[0], axis=0)
    assert width[0] / width[1] == pytest.approx(1.0, abs=0.02)  # round again


def test_without_a_lifetime_a_bubble_bursts_when_its_centre_reaches_the_surface():
    states = _rest_states(0.0)
    gone = next(frame for frame, bubbles in enumerate(states) if not len(bubbles))
    last = states[gone - 1]
    centre = contour.centroid(last.control_points)[0, 1]
    # its last frame's centre is below the surface, within one frame's rise of it
    assert -0.35 * 0.01 < centre < 0.0


def test_turbulence_is_divergence_free_at_its_speed():
    """Curl noise: the water's velocity has no divergence (central differences, to their own
    error), and its root-mean-square speed over many eddies is the one asked for."""
    from bubble_render.scene import Turbulence
    from bubble_render.sim.flow import turbulent_velocity

    field = Turbulence(speed=0.03, scale=0.01, seed=7)
    points = np.random.default_rng(1).uniform(-0.05, 0.05, (2000, 3))
    step = 1e-6
    divergence = sum(
        (
            turbulent_velocity(field, points + step * np.eye(3)[axis], 0.4)[:, axis]
            - turbulent_velocity(field, points - step * np.eye(3)[axis], 0.4)[:, axis]
        )
        / (2 * step)
        for axis in range(3)
    )
    # against the size of any one derivative: speed times the wave number
    assert np.abs(divergence).max() < 1e-6 * 0.03 * 2 * np.pi / 0.01
    speeds = np.linalg.norm(turbulent_velocity(field, points * 10, 0.4), axis=1)
    assert np.sqrt((speeds**2).mean()) == pytest.approx(0.03, rel=0.1)
    # it changes in time, and another seed is another field
    later = turbulent_velocity(field, points, 0.5)
    other = turbulent_velocity(Turbulence(speed=0.03, scale=0.01, seed=8), points, 0.4)
    now = turbulent_velocity(field, points, 0.4)
    assert not np.allclose(later, now) and not np.allclose(other, now)


def test_a_bubble_in_turbulence_is_carried_by_the_water_where_it_is():
    """One step of a 0.5 mm bubble (no zigzag) with and without turbulence: the difference is
    the water's velocity at the bubble's centre times the step, across, up and in depth."""
    from bubble_render.scene import Turbulence
    from bubble_render.sim.flow import turbulent_velocity

    text = REST.format(count=2, lifetime=0).replace(
        "flow: {uniform: [0.02, 0.0, 0.0]}", "flow: {FLOW}"
    )
    text = text.replace("radius: 0.001", "radius: 0.0005")
    flows = ("{uniform: [0, 0, 0]}", "{turbulence: {speed: 0.05, scale: 0.004, seed: 3}}")
    still, stirred = (_first_step(text.replace("{FLOW}", flow)) for flow in flows)
    start = np.array([[0.0, -0.01, 0.0]])
    expected = turbulent_velocity(Turbulence(speed=0.05, scale=0.004, seed=3), start, 0.0) * 0.01
    moved = np.r_[contour.centroid(stirred.control_points)[0], stirred.depths[0]]
    alone = np.r_[contour.centroid(still.control_points)[0], still.depths[0]]
    np.testing.assert_allclose(moved - alone, expected[0], atol=1e-9)


def _first_step(text: str):
    """The bubbles of frame 2 of the scene `text` (one step after the first frame's)."""
    scene = parse_scene(text)
    frames = simulate.frames(scene, np.random.default_rng(scene.seed))
    return next(bubbles for number, bubbles in frames if number == 2)


def test_a_velocity_grid_from_a_file_carries_the_bubbles(tmp_path):
    """A grid holding one velocity everywhere moves a bubble as that uniform current does;
    the bubble starts outside the grid's box, where the nearest side's velocity carries on."""
    grid = np.zeros((3, 4, 2, 3))
    grid[...] = (0.05, 0.0, 0.02)
    np.save(tmp_path / "currents.npy", grid)
    current = "flow: {uniform: [0.02, 0.0, 0.0]}"
    base = REST.format(count=30, lifetime=0).replace(current, "flow: {FLOW}")
    box = "{grid: {file: currents.npy, low: [-0.01, 0.0, -0.01], high: [0.01, 0.05, 0.01]}}"
    paths = []
    for name, text in (("grid", box), ("uniform", "{uniform: [0.05, 0.0, 0.02]}")):
        paths.append(tmp_path / f"{name}.yaml")
        paths[-1].write_text(base.replace("{FLOW}", text).replace("surface: 0.0", "surface: 0.1"))
    carried, uniform = (
        [b for _, b in simulate.frames(scene, np.random.default_rng(scene.seed))]
        for scene in map(load_scene, paths)
    )
    for by_grid, by_current in zip(carried, uniform, strict=True):
        np.testing.assert_allclose(by_grid.control_points, by_current.control_points, atol=1e-12)
        np.testing.assert_allclose(by_grid.depths, by_current.depths, atol=1e-12)
    assert len(carried) == 30 and np.ptp([b.depths[0] for b in carried]) > 0.005  # it moved


def test_a_velocity_grid_is_interpolated_between_its_nodes():
    """Trilinear: exact for a velocity linear in x, y and z, from its nodes alone."""
    from bubble_render.sim.flow import grid_velocity

    low, high = np.array([0.0, -1.0, 2.0]), np.array([1.0, 1.0, 3.0])
    axes = [np.linspace(a, b, n) for a, b, n in zip(low, high, (3, 5, 2), strict=True)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    gradient = np.array([[0.1, -0.2, 0.3], [0.0, 0.5, 0.0], [-0.4, 0.0, 0.2]])
    grid = nodes @ gradient.T
    points = np.random.default_rng(2).uniform(low, high, (500, 3))
    np.testing.assert_allclose(grid_velocity(grid, low, high, points), points @ gradient.T)
