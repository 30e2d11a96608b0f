"""Bubble meshes: the paper's sizes, and flawless on every frame, merges included."""

import dataclasses
from pathlib import Path

import numpy as np
import pymeshlab
import pytest
import trimesh
from bubble_sets import BUBBLE_SETS

from bubble_render.scene import Simulation
from bubble_render.scene_file import load_scene
from bubble_render.sim import quality, simulate
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.mesh import build_meshes, level_of_detail, star_surface
from bubble_render.sim.ply import write_ply
from bubble_render.sim.simulate import Simulator

ROOT = Path(__file__).resolve().parents[1]


def _frame(name: str, steps: int, rng) -> Bubbles:
    centers, radii = BUBBLE_SETS[name]
    bubbles = Bubbles.circles(centers, radii, 90)
    simulator = Simulator(Simulation(), 24.0, rng)
    for _ in range(steps):
        bubbles = simulator.step(bubbles)
    return bubbles


def _assert_flawless(mesh, volume, bound=quality.TOLERANCES.dihedral_degrees):
    surface = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    assert surface.is_watertight and surface.is_winding_consistent
    assert surface.euler_number == 2 and surface.body_count == 1  # one closed genus-0 surface
    assert surface.volume > 0  # outward
    assert surface.volume == pytest.approx(volume, rel=1e-4)
    assert quality.max_dihedral_degrees(mesh.vertices, mesh.faces) < bound
    agree = np.einsum("ij,ij->i", mesh.normals, surface.vertex_normals)
    assert (agree > 0.9).all()
    checker = pymeshlab.MeshSet()
    checker.add_mesh(pymeshlab.Mesh(mesh.vertices.astype(np.float64), mesh.faces))
    checker.compute_selection_by_self_intersections_per_face()
    assert checker.current_mesh().selected_face_number() == 0


@pytest.mark.parametrize(
    ("name", "steps"),
    [
        ("one", 0),
        ("two_apart", 3),
        ("two_touching", 1),
        ("three_in_a_row", 1),
        ("one_inside_another", 1),
        ("two_touching", 15),
    ],
)
def test_meshes_are_flawless_and_of_the_paper_size(name, steps, rng):
    bubbles = _frame(name, steps, rng)
    meshes = build_meshes(bubbles, 45, 36)
    assert [m.bubble_id for m in meshes] == bubbles.ids.tolist()
    for mesh, volume in zip(meshes, bubbles.volumes, strict=True):
        assert mesh.vertices.shape == (1622, 3) and mesh.faces.shape == (3240, 3)
        _assert_flawless(mesh, volume)


@pytest.mark.slow
@pytest.mark.parametrize("path", ["default.yaml", "paper/3.3b-five-variable.yaml"])
def test_every_mesh_of_a_shipped_scene_is_flawless_and_smooth(path):
    scene = load_scene(ROOT / "scenes" / path)
    for _, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed)):
        for mesh, volume in zip(build_meshes(bubbles, 45, 36), bubbles.volumes, strict=True):
            _assert_flawless(mesh, volume, bound=20.0)  # README: under 20 degrees here


def test_a_crowd_right_after_merging_still_gets_sound_meshes(rng):
    centers = rng.uniform(-3, 3, (40, 2))
    bubbles = Bubbles.circles(centers, rng.uniform(0.1, 0.7, 40), 90)
    simulator = Simulator(Simulation(), 24.0, rng)
    for _ in range(2):
        bubbles = simulator.step(bubbles)
    assert any(len(parents) >= 3 for parents in bubbles.parents)  # three-way merges
    for mesh, volume in zip(build_meshes(bubbles, 45, 36), bubbles.volumes, strict=True):
        _assert_flawless(mesh, volume, bound=90.0)


def test_star_surface_of_a_circle_is_a_sphere():
    angle = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    curve = 0.5 * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    vertices, faces, embedded = star_surface(curve, np.zeros(2), 45, 36)
    assert embedded
    assert vertices.shape == (1622, 3) and faces.shape == (3240, 3)
    radius = np.linalg.norm(vertices, axis=1)
    assert np.ptp(radius) < 1e-3 and quality.signed_volume(vertices, faces) > 0


def test_round_bubble_mesh_is_a_sphere_of_its_volume(rng):
    bubbles = _frame("one", 0, rng)
    mesh = build_meshes(bubbles, 45, 36)[0]
    radius = np.linalg.norm(mesh.vertices - mesh.vertices.mean(axis=0), axis=1)
    assert np.ptp(radius) / radius.mean() < 5e-3  # Taubin moves the poles a little
    # vertices sit just outside the sphere so that the polyhedron holds the sphere's volume
    assert 0.5 < radius.mean() < 0.5 * 1.005


def test_resolution_is_configurable(rng):
    mesh = build_meshes(_frame("one", 0, rng), 10, 8)[0]
    assert mesh.vertices.shape == (82, 3) and mesh.faces.shape == (160, 3)


def test_level_of_detail_shrinks_small_bubbles_only():
    assert level_of_detail(200.0, 45, 36) == (45, 36)
    assert level_of_detail(32.0, 45, 36) == (22, 18)
    assert level_of_detail(4.0, 45, 36) == (6, 8)
    assert level_of_detail(1.0, 45, 36) == (4, 6)  # no pixel sees its facets


def test_the_coarsest_meshes_pass_every_check(rng):
    for name, steps in (("one", 0), ("two_touching", 1), ("three_in_a_row", 1)):
        bubbles = _frame(name, steps, rng)
        for mesh, volume in zip(build_meshes(bubbles, 4, 6), bubbles.volumes, strict=True):
            _assert_flawless(mesh, volume, bound=90.0)


def test_ply_round_trip_in_trimesh_and_meshlab(tmp_path, rng):
    meshes = build_meshes(_frame("two_apart", 0, rng), 45, 36)
    path = tmp_path / "frame.0001.ply"
    write_ply(path, meshes)
    assert path.read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")
    loaded = trimesh.load(path, process=False)
    np.testing.assert_allclose(loaded.vertices, np.vstack([m.vertices for m in meshes]))
    ids = loaded.metadata["_ply_raw"]["face"]["data"]["bubble_id"].ravel()
    assert ids.tolist() == [0] * 3240 + [1] * 3240
    # per vertex too: Blender's importer keeps vertex properties and drops face ones
    vertex_ids = loaded.metadata["_ply_raw"]["vertex"]["data"]["bubble_id"].ravel()
    assert vertex_ids.tolist() == [0] * len(meshes[0].vertices) + [1] * len(meshes[1].vertices)
    meshlab = pymeshlab.MeshSet()
    meshlab.load_new_mesh(str(path))
    assert meshlab.current_mesh().face_number() == 6480
    assert not list(tmp_path.glob(".*partial"))


def test_cache_reuses_the_mesh_of_a_bubble_that_only_moved(rng):
    bubbles = _frame("two_apart", 0, rng)
    simulator = Simulator(Simulation(swing_sigma=0.3), 24.0, rng)
    cache: dict = {}
    build_meshes(bubbles, 45, 36, cache=cache)
    entries = dict(cache)
    moved = simulator.step(bubbles)
    reused = build_meshes(moved, 45, 36, cache=cache)
    assert all(cache[i] is entries[i] for i in (0, 1))  # the circles only moved
    fresh = build_meshes(moved, 45, 36)
    for a, b in zip(reused, fresh, strict=True):  # bit for bit: a run may start at any frame
        assert np.array_equal(a.vertices, b.vertices)
        assert np.array_equal(a.normals, b.normals)
        assert np.array_equal(a.faces, b.faces)
    merged = Simulator(Simulation(), 24.0, rng).step(_frame("two_touching", 0, rng))
    build_meshes(merged, 45, 36, cache=cache)
    assert set(cache) == {int(merged.ids[0])}  # departed bubbles leave the cache


def test_a_crowd_of_round_bubbles_shares_one_mesh_scaled_to_each_volume(rng):
    centers = rng.uniform(-20, 20, (200, 2))
    radii = rng.uniform(0.05, 0.4, 200)
    bubbles = Bubbles.circles(centers, radii, 48)
    meshes = build_meshes(bubbles, 12, 16)
    for mesh, volume in zip(meshes[:20], bubbles.volumes[:20], strict=True):
        _assert_flawless(mesh, volume)
    # each is one template, moved to its centre and scaled: the same shape to float32 rounding
    shapes = [
        (mesh.vertices - mesh.vertices.mean(axis=0)) / np.cbrt(v)
        for mesh, v in zip(meshes, bubbles.volumes, strict=True)
    ]
    assert all(np.allclose(shape, shapes[0], atol=1e-4) for shape in shapes)
    assert all(np.array_equal(mesh.faces, meshes[0].faces) for mesh in meshes)


def test_a_merged_bubble_is_meshed_from_its_own_contour(rng):
    merged = _frame("two_touching", 1, rng)
    mesh = build_meshes(merged, 45, 36)[0]
    radius = np.linalg.norm(mesh.vertices - mesh.vertices.mean(axis=0), axis=1)
    assert np.ptp(radius) / radius.mean() > 0.05  # not a sphere: the merged outline's shape
    _assert_flawless(mesh, merged.volumes[0], bound=90.0)


def test_a_mesh_that_fails_its_checks_is_a_mesh_error_naming_the_bubble(rng, monkeypatch):
    from bubble_render.errors import MeshError

    merged = _frame("two_touching", 1, rng)  # not round: revolved, then checked
    monkeypatch.setattr(quality, "defects", lambda *args, **kwargs: ["open (2 boundary edges)"])
    with pytest.raises(MeshError, match=rf"bubble {merged.ids[0]}: its mesh is open"):
        build_meshes(merged, 45, 36)


def test_the_renderer_takes_meshes_without_loading_the_mesher():
    import subprocess
    import sys

    code = "import sys, bubble_render.render.sequence; print('pymeshlab' in sys.modules)"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert loaded.stdout.strip() == "False", loaded.stderr


@pytest.mark.parametrize("flattened", ["flat", "inside out"])
def test_a_contour_that_encloses_no_area_is_a_mesh_error_naming_that_bubble(flattened):
    from bubble_render.errors import MeshError

    # three bubbles with ids 7, 8, 9 (not their indices); only the middle one is broken, so
    # naming the first bubble, or the broken one's index, gives the wrong id
    centers, radii = BUBBLE_SETS["three_in_a_row"]
    bubbles = Bubbles.circles(centers, radii, 90, first_id=7)
    points = bubbles.control_points.copy()
    if flattened == "flat":
        points[1, :, 1] = points[1, :, 1].mean()  # every point on one horizontal line
    else:
        points[1] = points[1, ::-1]  # clockwise
    broken = dataclasses.replace(bubbles, control_points=points)
    named = rf"^bubble {bubbles.ids[1]}: its contour encloses no area"
    with pytest.raises(MeshError, match=named) as raised:
        build_meshes(broken, 45, 36)
    assert f"bubble {bubbles.ids[0]}" not in str(raised.value)
