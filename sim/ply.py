"""The per-frame mesh cache, ``meshes/frame.####.ply``.

Binary little-endian PLY 1.0 holding every bubble of the frame: ``element vertex`` with float
``x y z nx ny nz`` (scene units, outward unit normals) and ``int bubble_id``, and ``element
face`` with ``list uchar int vertex_indices`` (counter-clockwise seen from outside) and ``int
bubble_id``, the simulation's stable bubble id: standard PLY with one extra property on each
element, which trimesh and MeshLab read (both in the tests); Blender's PLY importer keeps the
vertex one (as a vertex attribute) and drops the face one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bubble_render.files import atomic_stream
from bubble_render.sim.bubble_mesh import BubbleMesh

__all__ = ["write_ply"]


def write_ply(path: str | Path, meshes: list[BubbleMesh]) -> None:
    """All bubbles of one frame as one binary little-endian PLY with a ``bubble_id`` per face
    and per vertex.

    Written atomically (`files.atomic_stream`): a reader never sees half a file.
    """
    path = Path(path)
    offsets = np.cumsum([0] + [len(mesh.vertices) for mesh in meshes])
    vertex_count, face_count = int(offsets[-1]), sum(len(mesh.faces) for mesh in meshes)
    vertex = np.empty(
        vertex_count,
        dtype=[*((n, "<f4") for n in ("x", "y", "z", "nx", "ny", "nz")), ("bubble_id", "<i4")],
    )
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
        vertex["bubble_id"] = np.concatenate(
            [np.full(len(m.vertices), m.bubble_id) for m in meshes]
        )
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment bubble-render frame meshes\n"
        f"element vertex {vertex_count}\n"
        + "".join(f"property float {n}\n" for n in ("x", "y", "z", "nx", "ny", "nz"))
        + "property int bubble_id\n"
        + f"element face {face_count}\n"
        "property list uchar int vertex_indices\nproperty int bubble_id\nend_header\n"
    )
    with atomic_stream(path) as stream:
        stream.write(header.encode("ascii"))
        stream.write(vertex.tobytes())
        stream.write(face.tobytes())
