"""3D bubbles: each contour revolved about its own axis, cleaned with pymeshlab, written as PLY.

The simulation plane is ``z = 0`` of the 3D scene (x right, y up). A contour that is not
symmetric about its axis is revolved as two profiles: the axis splits it at its two poles into
halves ``a`` and ``b``; at the angle ``phi`` about the axis, each ring blends them as
``w = (1 + cos phi) / 2``, ``r = w r_a + (1 - w) r_b`` (and the same for the axial position), so the
surface is closed and smooth and its section in the simulation plane is the contour itself.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pymeshlab
from bubble_render.sim import bspline, contour, revolution
from bubble_render.sim.bubbles import Bubbles

__all__ = ["BubbleMesh", "build_meshes", "revolve", "signed_volume", "write_ply"]

#: dense curve samples per contour span used to place the profile rings
PROFILE_OVERSAMPLE = 8


@dataclass(frozen=True)
class BubbleMesh:
    """One bubble's closed triangle mesh.

    Attributes
    ----------
    bubble_id : int
    vertices : (v, 3) float32
    faces : (f, 3) int32
        Counter-clockwise seen from outside (outward normals, positive signed volume).
    normals : (v, 3) float32
        Unit vertex normals, pointing out.
    """

    bubble_id: int
    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray


def revolve(
    curve: np.ndarray, center: np.ndarray, axis: np.ndarray, profile_points: int, segments: int
) -> tuple[np.ndarray, np.ndarray]:
    """Closed surface of revolution of a contour.

    Parameters
    ----------
    curve : (m, 2) float
        Densely sampled closed contour, counter-clockwise.
    center : (2,) float
        A point of the axis (the contour's centroid).
    axis : (2,) float
        Unit direction of the axis in the simulation plane.
    profile_points : int
        Rings between the two poles.
    segments : int
        Vertices per ring.

    Returns
    -------
    vertices : (profile_points * segments + 2, 3) float64
    faces : (2 * profile_points * segments, 3) int64
        Outward.
    """
    across = np.array([-axis[1], axis[0]])
    half_a, half_b = revolution.split_at_poles(curve, center, axis)
    t = np.arange(1, profile_points + 1) / (profile_points + 1)
    ring_a, ring_b = revolution.along_arc(half_a, t), revolution.along_arc(half_b, t)
    s_a, s_b = (ring_a - center) @ axis, (ring_b - center) @ axis
    r_a, r_b = (ring_a - center) @ across, -((ring_b - center) @ across)
    phi = 2.0 * np.pi * np.arange(segments) / segments
    w = 0.5 * (1.0 + np.cos(phi))
    s = np.outer(s_a, w) + np.outer(s_b, 1.0 - w)
    r = np.outer(r_a, w) + np.outer(r_b, 1.0 - w)
    axis3 = np.array([axis[0], axis[1], 0.0])
    across3 = np.array([across[0], across[1], 0.0])
    center3 = np.array([center[0], center[1], 0.0])
    rings = (
        center3
        + s[..., None] * axis3
        + (r * np.cos(phi))[..., None] * across3
        + (r * np.sin(phi))[..., None] * np.array([0.0, 0.0, 1.0])
    )
    poles = center3 + np.outer(
        [half_a[0] @ axis - center @ axis, half_a[-1] @ axis - center @ axis], axis3
    )
    vertices = np.vstack([poles[:1], rings.reshape(-1, 3), poles[1:]])
    faces = _sphere_topology(profile_points, segments)
    if signed_volume(vertices, faces) < 0:
        faces = faces[:, ::-1]
    return vertices, faces


def _sphere_topology(rings: int, segments: int) -> np.ndarray:
    """Faces of a UV sphere: pole 0, ``rings x segments`` ring vertices, then the last pole."""
    k = np.arange(segments)
    k1 = (k + 1) % segments
    last = rings * segments + 1
    cap_start = np.stack([np.zeros(segments, int), 1 + k1, 1 + k], axis=1)
    ring = np.arange(rings - 1)[:, None] * segments + 1
    a, b = ring + k, ring + k1
    c, d = a + segments, b + segments
    quads = np.concatenate(
        [np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)]
    )
    top = (rings - 1) * segments + 1
    cap_end = np.stack([np.full(segments, last), top + k, top + k1], axis=1)
    return np.concatenate([cap_start, quads, cap_end])


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Enclosed volume by the divergence theorem, positive for outward faces."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def clean(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge close vertices, drop degenerate and duplicate faces, orient, compute normals.

    Returns
    -------
    vertices : (v, 3) float64
    faces : (f, 3) int64
        Outward.
    normals : (v, 3) float64
    """
    meshes = pymeshlab.MeshSet()
    meshes.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices, face_matrix=faces))
    meshes.meshing_merge_close_vertices(threshold=pymeshlab.PercentageValue(1e-4))
    meshes.meshing_remove_duplicate_faces()
    meshes.meshing_remove_null_faces()
    meshes.meshing_remove_unreferenced_vertices()
    meshes.meshing_re_orient_faces_coherently()
    meshes.compute_normal_per_vertex(weightmode="By Angle")
    mesh = meshes.current_mesh()
    vertices, faces = mesh.vertex_matrix(), mesh.face_matrix()
    normals = mesh.vertex_normal_matrix()
    if signed_volume(vertices, faces) < 0:
        faces, normals = faces[:, ::-1], -normals
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    return vertices, faces, normals


def build_meshes(
    bubbles: Bubbles,
    profile_points: int,
    segments: int,
    timings: dict[str, float] | None = None,
) -> list[BubbleMesh]:
    """The cleaned mesh of every bubble of one step, in id order.

    `timings`, when given, gathers the wall seconds spent revolving and cleaning.
    """
    start = time.perf_counter()
    curves = bspline.dense(bubbles.control_points, PROFILE_OVERSAMPLE)
    centers = contour.centroid(bubbles.control_points)
    surfaces = [
        revolve(curve, center, axis, profile_points, segments)
        for curve, center, axis in zip(curves, centers, bubbles.axes, strict=True)
    ]
    middle = time.perf_counter()
    meshes = []
    for bubble_id, depth, surface in zip(bubbles.ids, bubbles.depths, surfaces, strict=True):
        vertices, faces, normals = clean(*surface)
        vertices[:, 2] += depth
        meshes.append(
            BubbleMesh(
                int(bubble_id),
                vertices.astype(np.float32),
                faces.astype(np.int32),
                normals.astype(np.float32),
            )
        )
    if timings is not None:
        timings["revolve"] = timings.get("revolve", 0.0) + middle - start
        timings["clean"] = timings.get("clean", 0.0) + time.perf_counter() - middle
    return meshes


def write_ply(path: str | Path, meshes: list[BubbleMesh]) -> None:
    """All bubbles of one frame as one binary little-endian PLY with a ``bubble_id`` per face.

    Written to a temporary name and renamed, so a reader never sees half a file.
    """
    path = Path(path)
    offsets = np.cumsum([0] + [len(mesh.vertices) for mesh in meshes])
    vertex_count, face_count = int(offsets[-1]), sum(len(mesh.faces) for mesh in meshes)
    vertex = np.empty(vertex_count, dtype=[(n, "<f4") for n in ("x", "y", "z", "nx", "ny", "nz")])
    face = np.empty(face_count, dtype=[("n", "u1"), ("v", "<i4", 3), ("bubble_id", "<i4")])
    if meshes:
        positions = np.vstack([mesh.vertices for mesh in meshes])
        normals = np.vstack([mesh.normals for mesh in meshes])
        for k, name in enumerate(("x", "y", "z")):
            vertex[name], vertex["n" + name] = positions[:, k], normals[:, k]
        face["n"] = 3
        face["v"] = np.vstack(
            [mesh.faces + offset for mesh, offset in zip(meshes, offsets, strict=False)]
        )
        face["bubble_id"] = np.concatenate([np.full(len(m.faces), m.bubble_id) for m in meshes])
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment bubble-render frame meshes\n"
        f"element vertex {vertex_count}\n"
        + "".join(f"property float {n}\n" for n in ("x", "y", "z", "nx", "ny", "nz"))
        + f"element face {face_count}\n"
        "property list uchar int vertex_indices\nproperty int bubble_id\nend_header\n"
    )
    partial = path.with_name(f".{path.name}.partial")
    with open(partial, "wb") as stream:
        stream.write(header.encode("ascii"))
        stream.write(vertex.tobytes())
        stream.write(face.tobytes())
    os.replace(partial, path)
