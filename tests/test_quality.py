"""The mesh checks handed broken meshes: each defect is named, and a sound mesh has none.

The meshes come from trimesh (an icosphere, a torus), not from the mesher under test, and are
broken by hand, one defect each."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from bubble_render.sim import bspline, contour, quality
from bubble_render.sim.mesh import revolve


def _sphere(radius: float = 1.0, offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    surface = trimesh.creation.icosphere(subdivisions=3, radius=radius)
    return surface.vertices + np.asarray(offset), surface.faces.astype(np.int64)


def _volume(vertices, faces) -> float:
    return float(trimesh.Trimesh(vertices, faces, process=False).volume)


def test_a_sound_sphere_has_no_defect():
    vertices, faces = _sphere()
    assert quality.defects(vertices, faces, _volume(vertices, faces)) == []


def _open():
    vertices, faces = _sphere()
    return vertices, faces[1:], _volume(*_sphere())


def _not_manifold():
    vertices, faces = _sphere()
    # a fin: one more face on an edge that two faces already share
    apex = len(vertices)
    fin = np.array([[faces[0][0], faces[0][1], apex]])
    return np.vstack([vertices, [[0.0, 0.0, 3.0]]]), np.vstack([faces, fin]), 4.19


def _flipped_face():
    vertices, faces = _sphere()
    faces = faces.copy()
    faces[0] = faces[0][::-1]
    return vertices, faces, _volume(*_sphere())


def _inside_out():
    vertices, faces = _sphere()
    return vertices, faces[:, ::-1].copy(), _volume(vertices, faces)


def _two_pieces():
    first, second = _sphere(), _sphere(offset=(5.0, 0.0, 0.0))
    vertices = np.vstack([first[0], second[0]])
    faces = np.vstack([first[1], second[1] + len(first[0])])
    return vertices, faces, 2 * _volume(*first)


def _torus():
    surface = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3)
    return surface.vertices, surface.faces.astype(np.int64), float(surface.volume)


def _too_large():
    vertices, faces = _sphere(radius=1.01)
    return vertices, faces, _volume(*_sphere())


@pytest.mark.parametrize(
    ("broken", "named"),
    [
        (_open, "open (3 boundary edges)"),
        (_not_manifold, "not 2-manifold"),
        (_flipped_face, "not coherently oriented"),
        (_inside_out, "inside out"),
        (_two_pieces, "not a sphere (2 pieces, Euler characteristic 4)"),
        (_torus, "not a sphere (1 pieces, Euler characteristic 0)"),
        (_too_large, "of volume"),
    ],
    ids=lambda case: getattr(case, "__name__", "")[1:] or None,
)
def test_each_defect_is_named(broken, named):
    found = quality.defects(*broken())
    assert any(problem.startswith(named) for problem in found), found


def test_a_profile_that_folds_back_along_its_axis_is_refused():
    # a C-shaped outline: revolved about its vertical axis, its meridians fold back and the
    # surface crosses itself, which `revolve` reports as not embedded
    angles = np.linspace(0.25 * np.pi, 1.75 * np.pi, 60, endpoint=False)
    outer = np.column_stack([np.cos(angles), np.sin(angles)])
    inner = 0.5 * outer[::-1]
    points = np.vstack([outer, inner])
    curve = bspline.dense(points[None], 8)[0]
    center = contour.centroid(points[None])[0]
    vertices, faces, embedded = revolve(curve, center, np.array([0.0, 1.0]), 20, 16)
    assert not embedded
    assert quality.defects(vertices, faces, _volume(vertices, faces), embedded)
    # a closed, outward surface that its construction cannot rule crossing is refused too
    sphere = _sphere()
    found = quality.defects(*sphere, _volume(*sphere), embedded=False)
    assert found == ["possibly self-intersecting (a profile folds back along its axis)"]
