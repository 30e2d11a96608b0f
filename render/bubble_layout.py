"""The bubbles of a frame as the one mesh shape Mitsuba holds: its vertices, normals and faces,
with room to spare in sizes that only grow by powers of two (a new size builds new small
kernels), and where each bubble's vertices are; and a bubble's change of shape towards another
frame's mesh. Pure numpy: `sequence.SequenceRenderer` hands the arrays to Mitsuba.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bubble_render.sim.bubble_mesh import BubbleMesh

__all__ = ["SHAPE_CHANGE_LIMIT", "BubbleLayout", "bounding", "lay_out", "shape_changes"]


@dataclass(frozen=True)
class BubbleLayout:
    """A frame's bubbles as one mesh, spare room included (`lay_out`).

    Attributes
    ----------
    capacity : (2,) int
        The vertices and faces the mesh holds room for.
    vertices, normals : (capacity[0], 3) float
        Scene units; the spare vertices wait on the park point, facing it.
    faces : (capacity[1], 3) uint32
        The spare faces have no area (on the first spare vertex).
    vertex_owner : (capacity[0],) int
        Each vertex's bubble (its row of a frame's offsets), the spare ones the row past the last.
    face_slots : (capacity[1],) float32
        Each face's bubble as slot + 1, 0 for the spare faces.
    bubble_ids : (N,) float
        The bubble id of each slot.
    starts : (N,) int
        Each bubble's first vertex.
    used_vertices : int
        The vertices the bubbles use (the rest are spare).
    bounds : ((N, 3), (N, 3)) float
        Each bubble's bounding box, lows and highs, scene units.
    radii : (N,) float
        Each bubble's bounding sphere about the box's centre.
    """

    capacity: tuple[int, int]
    vertices: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    vertex_owner: np.ndarray
    face_slots: np.ndarray
    bubble_ids: np.ndarray
    starts: np.ndarray
    used_vertices: int
    bounds: tuple[np.ndarray, np.ndarray]
    radii: np.ndarray


def lay_out(
    meshes: list[BubbleMesh],
    capacity: tuple[int, int],
    park_point: np.ndarray,
    park_normal: np.ndarray,
) -> BubbleLayout:
    """`meshes` as one mesh with room for at least `capacity` (vertices, faces), grown to the
    next power of two where they need more; spare vertices on `park_point` (where no camera
    ray meets them), facing `park_normal`."""
    counts = [len(mesh.vertices) for mesh in meshes]
    starts = np.cumsum([0, *counts])
    used_vertices, used_faces = int(starts[-1]), sum(len(mesh.faces) for mesh in meshes)
    # sizes only ever grow, by powers of two: Mitsuba builds a kernel for each new size
    vertex_room = max(capacity[0], _power_of_two(used_vertices + 1))
    face_room = max(capacity[1], _power_of_two(used_faces + 1))
    spare_vertices, spare_faces = vertex_room - used_vertices, face_room - used_faces
    vertices = np.concatenate(
        [*(mesh.vertices for mesh in meshes), np.tile(park_point, (spare_vertices, 1))]
    )
    normals = np.concatenate(
        [*(mesh.normals for mesh in meshes), np.tile(park_normal, (spare_vertices, 1))]
    )
    faces = np.concatenate(
        [
            *(mesh.faces + start for mesh, start in zip(meshes, starts[:-1], strict=True)),
            np.full((spare_faces, 3), used_vertices),
        ]
    )
    owner = np.repeat(np.arange(len(meshes) + 1), [*counts, spare_vertices])
    slots = np.repeat(np.arange(1, len(meshes) + 1), [len(mesh.faces) for mesh in meshes])
    bounds, radii = bounding(vertices[:used_vertices], starts[:-1])
    return BubbleLayout(
        capacity=(vertex_room, face_room),
        vertices=vertices,
        normals=normals,
        faces=faces.astype(np.uint32),
        vertex_owner=owner,
        face_slots=np.concatenate([slots, np.zeros(spare_faces)]).astype(np.float32),
        bubble_ids=np.array([mesh.bubble_id for mesh in meshes], dtype=np.float64),
        starts=starts[:-1],
        used_vertices=used_vertices,
        bounds=bounds,
        radii=radii,
    )


#: the largest change of shape, over the bubble's radius, that is taken for one: beyond it the
#: two meshes are not the same bubble's vertex for vertex (its axis of revolution turned)
SHAPE_CHANGE_LIMIT = 0.4


def shape_changes(meshes: list[BubbleMesh], others: list[BubbleMesh]) -> np.ndarray:
    """(V, 3): how far each vertex of `meshes` moves, about its bubble's centre, to take the
    shape of the same bubble in `others` (another frame's meshes); 0 for a bubble that `others`
    lacks, meshes with other vertices (another level of detail), or vertices more than
    `SHAPE_CHANGE_LIMIT` of its radius apart on average.

    Examples
    --------
    >>> square = np.array([[1.0, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], np.float32)
    >>> here = BubbleMesh(7, square, np.zeros((0, 3), np.int32), square)
    >>> there = BubbleMesh(7, square * [1.2, 0.8, 1.0] + 5, here.faces, square)
    >>> shape_changes([here], [there])[:2].round(2).tolist()
    [[0.2, 0.0, 0.0], [0.0, -0.2, 0.0]]
    """
    others_by_id = {other.bubble_id: other for other in others}
    changes = []
    for mesh in meshes:
        change = np.zeros((len(mesh.vertices), 3))
        other = others_by_id.get(mesh.bubble_id)
        if other is not None and len(other.vertices) == len(mesh.vertices):
            own = mesh.vertices - mesh.vertices.mean(axis=0)
            theirs = other.vertices - other.vertices.mean(axis=0)
            radius = float(np.linalg.norm(own, axis=1).max())
            difference = theirs - own
            if np.linalg.norm(difference, axis=1).mean() <= SHAPE_CHANGE_LIMIT * radius:
                change = difference
        changes.append(change)
    return np.vstack(changes) if changes else np.zeros((0, 3))


def bounding(
    vertices: np.ndarray, starts: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray]:
    """The bounding box of each bubble's vertices, ((N, 3) lows, (N, 3) highs), and the radius
    (N,) of the sphere about the box's centre that holds them: bubble `k`'s are the (V, 3)
    `vertices` from `starts[k]` to the next start (a mesh has vertices: starts ascend)."""
    if not len(starts):
        return (np.zeros((0, 3)), np.zeros((0, 3))), np.zeros(0)
    lows = np.minimum.reduceat(vertices, starts, axis=0)
    highs = np.maximum.reduceat(vertices, starts, axis=0)
    owner = np.repeat(np.arange(len(starts)), np.diff([*starts, len(vertices)]))
    reach = np.linalg.norm(vertices - ((lows + highs) / 2)[owner], axis=1)
    return (lows, highs), np.maximum.reduceat(reach, starts)


def _power_of_two(count: int) -> int:
    """The least power of two >= `count`."""
    return 1 << max(0, count - 1).bit_length()
