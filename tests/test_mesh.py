"""Revolved bubble meshes: the paper's sizes, closed, outward, and a PLY others can read."""

import numpy as np
import pytest
import trimesh
from bubble_render.scene import Simulation
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.mesh import build_meshes, signed_volume, write_ply
from bubble_render.sim.simulate import Simulator
from bubble_sets import BUBBLE_SETS


def _frame(name: str, steps: int, rng) -> Bubbles:
    centers, radii = BUBBLE_SETS[name]
    bubbles = Bubbles.circles(centers, radii, 90)
    simulator = Simulator(Simulation(), 24.0, rng)
    for _ in range(steps):
        bubbles = simulator.step(bubbles)
    return bubbles


@pytest.mark.parametrize(
    ("name", "steps"),
    [
        ("one", 0),
        ("two_apart", 3),
        ("two_touching", 1),
        ("three_in_a_row", 1),
        ("two_touching", 15),
    ],
)
def test_meshes_are_closed_outward_and_of_the_paper_size(name, steps, rng):
    bubbles = _frame(name, steps, rng)
    meshes = build_meshes(bubbles, 45, 36)
    assert [m.bubble_id for m in meshes] == bubbles.ids.tolist()
    for mesh in meshes:
        assert mesh.vertices.shape == (1622, 3) and mesh.faces.shape == (3240, 3)
        surface = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        assert surface.is_watertight and surface.is_winding_consistent
        assert surface.euler_number == 2  # genus 0
        assert signed_volume(mesh.vertices.astype(float), mesh.faces) > 0
        agree = np.einsum("ij,ij->i", mesh.normals, surface.vertex_normals)
        assert (agree > 0.9).all()


def test_round_bubble_mesh_is_a_sphere_of_its_radius(rng):
    meshes = build_meshes(_frame("one", 0, rng), 45, 36)
    radius = np.linalg.norm(meshes[0].vertices - meshes[0].vertices.mean(axis=0), axis=1)
    assert np.ptp(radius) / radius.mean() < 1e-3
    assert radius.mean() == pytest.approx(0.5, rel=1e-3)


def test_resolution_is_configurable(rng):
    mesh = build_meshes(_frame("one", 0, rng), 10, 8)[0]
    assert mesh.vertices.shape == (82, 3) and mesh.faces.shape == (160, 3)


def test_ply_round_trip_keeps_geometry_and_bubble_ids(tmp_path, rng):
    meshes = build_meshes(_frame("two_apart", 0, rng), 45, 36)
    path = tmp_path / "frame.0001.ply"
    write_ply(path, meshes)
    assert path.read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")
    loaded = trimesh.load(path, process=False)
    np.testing.assert_allclose(loaded.vertices, np.vstack([m.vertices for m in meshes]))
    ids = loaded.metadata["_ply_raw"]["face"]["data"]["bubble_id"].ravel()
    assert ids.tolist() == [0] * 3240 + [1] * 3240
    assert not list(tmp_path.glob(".*partial"))
