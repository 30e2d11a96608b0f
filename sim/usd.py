"""A sequence's meshes as one USD stage, for the 3D departments (Blender's Mesh Sequence Cache,
Maya, Houdini, usdview).

One ``UsdGeom.Mesh`` per bubble id under ``/Bubbles`` (``/Bubbles/bubble_<id>``, the name the
Cryptomatte layer picks it by), time-sampled at the frame numbers (time codes per second: the
frame rate): ``points`` and ``normals`` (vertex-interpolated, outward) as the PLY frames hold
them, ``faceVertexCounts`` and ``faceVertexIndices`` (counter-clockwise seen from outside, USD's
right-handed default), ``extent``, ``velocities`` (scene units per second, the simulation's
motion to the next frame, every vertex of a bubble alike) and ``visibility`` (invisible outside
the bubble's life). Outside its life a bubble's mesh is also empty (no points, no faces, from
the frame before its birth and the frame after its burst): importers that ignore a time-sampled
visibility (Blender's) then show nothing there rather than a frozen bubble. Each bubble carries
its id as the constant primvar ``bubble_id`` (shaders read primvars), and ``bubble:parents``
(the ids it merged from, empty for a released bubble), ``bubble:birthFrame`` and
``bubble:burstFrame`` (its first and last frame on the stage). The stage is Y-up in scene
units, ``metersPerUnit`` set, ``/Bubbles`` its default prim.

A prim holds one span of vertex correspondence: between two of its samples each vertex moves as
the bubble does (its velocity) and its shape changes, so that a renderer sampling between frames
(sub-frame motion blur) finds the bubble where it is. Where the mesher lays a bubble's vertices
out anew (a merged bubble relaxed round gets the round mesh: its vertices jump by about its
radius), or their count or faces change, the bubble goes on in a new prim,
``bubble_<id>_<k>`` for its k-th span, with the same ``bubble_id``; the one before is empty
from that frame, as after a burst.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bubble_render.errors import OutputError, one_line
from bubble_render.files import atomic_path
from bubble_render.sim.bubble_mesh import BubbleMesh

__all__ = ["SPAN_BREAK", "UsdSequence", "check_usd"]

#: a vertex further than this share of its bubble's radius from where the bubble's motion takes
#: it, from one frame to the next, breaks the span (the motion's own change of shape between two
#: frames is under a tenth)
SPAN_BREAK = 0.5


def check_usd() -> None:
    """Raise `ImportError` with the command that installs it unless ``pxr`` (usd-core) is
    importable."""
    import importlib.util

    if importlib.util.find_spec("pxr") is None:
        raise ImportError("output.usd needs usd-core: .venv/bin/pip install 'bubble-render[usd]'")


class UsdSequence:
    """A USD stage that frames are added to, written out by `save`.

    Parameters
    ----------
    fps : float
        Frames per second: the stage's time codes per second.
    metres_per_unit : float
        Metres per scene unit.
    """

    def __init__(self, fps: float, metres_per_unit: float):
        from pxr import Usd, UsdGeom

        self.stage = Usd.Stage.CreateInMemory()
        self.stage.SetTimeCodesPerSecond(fps)
        self.stage.SetFramesPerSecond(fps)
        UsdGeom.SetStageUpAxis(self.stage, UsdGeom.Tokens.y)
        UsdGeom.SetStageMetersPerUnit(self.stage, metres_per_unit)
        self.stage.SetDefaultPrim(UsdGeom.Xform.Define(self.stage, "/Bubbles").GetPrim())
        self.fps = fps
        #: each prim's frames on the stage (by path)
        self._frames: dict[str, list[int]] = {}
        #: the prims the last frame added showed
        self._shown: set[str] = set()
        #: each prim's extent at the last frame it showed: held where it is hidden, so that
        #: an extent interpolated up to its burst still holds its held points
        self._extents: dict[str, np.ndarray] = {}
        #: each bubble's span (0: its first prim) and its mesh and motion at the last frame
        self._spans: dict[int, int] = {}
        self._last: dict[int, tuple[BubbleMesh, np.ndarray]] = {}
        #: the frames added
        self.frames: list[int] = []

    def add_frame(
        self,
        frame: int,
        meshes: list[BubbleMesh],
        parents: list[tuple[int, ...]],
        motion: np.ndarray,
    ) -> None:
        """Time samples at `frame` for each of its `meshes`, with each bubble's `parents` and
        its (N, 3) `motion` to the next frame (scene units per frame)."""
        from pxr import UsdGeom, Vt

        shown = set()
        for mesh, ancestors, step in zip(meshes, parents, motion, strict=True):
            bubble_id = int(mesh.bubble_id)
            extent = np.array(
                [mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)], dtype=np.float32
            )
            path = _prim_path(bubble_id, self._spans.setdefault(bubble_id, 0))
            if path in self._shown and _breaks(*self._last[bubble_id], mesh):
                # this span ends (emptied below, as after a burst) and a new one begins
                self._spans[bubble_id] += 1
                path = _prim_path(bubble_id, self._spans[bubble_id])
            if path not in self._frames and self.frames:
                # born (or going on in a new span) after the stage's first frame: hidden, and
                # empty, until then
                _hide(self._mesh(path, bubble_id, ancestors), frame - 1, extent)
            geometry = self._mesh(path, bubble_id, ancestors)
            self._last[bubble_id] = mesh, np.asarray(step, dtype=np.float64)
            velocity = np.tile(
                np.asarray(step, dtype=np.float32) * self.fps, (len(mesh.vertices), 1)
            )
            faces = np.asarray(mesh.faces, dtype=np.int32)
            geometry.GetPointsAttr().Set(
                Vt.Vec3fArray.FromNumpy(mesh.vertices.astype(np.float32)), frame
            )
            geometry.GetNormalsAttr().Set(
                Vt.Vec3fArray.FromNumpy(mesh.normals.astype(np.float32)), frame
            )
            geometry.GetVelocitiesAttr().Set(Vt.Vec3fArray.FromNumpy(velocity), frame)
            geometry.GetFaceVertexCountsAttr().Set(
                Vt.IntArray.FromNumpy(np.full(len(faces), 3, np.int32)), frame
            )
            geometry.GetFaceVertexIndicesAttr().Set(Vt.IntArray.FromNumpy(faces.ravel()), frame)
            geometry.GetExtentAttr().Set(Vt.Vec3fArray.FromNumpy(extent), frame)
            self._extents[path] = extent
            geometry.GetVisibilityAttr().Set(UsdGeom.Tokens.inherited, frame)
            self._frames.setdefault(path, []).append(frame)
            shown.add(path)
        self.frames.append(frame)
        for path in self._frames.keys() - shown:
            geometry = UsdGeom.Mesh.Get(self.stage, path)
            if path in self._shown:  # burst, or gone on in a new span: empty from now on
                _hide(geometry, frame, self._extents[path])
            else:
                geometry.GetVisibilityAttr().Set(UsdGeom.Tokens.invisible, frame)
        self._shown = shown

    def _mesh(self, path: str, bubble_id: int, parents: tuple[int, ...]):
        """The mesh prim at `path` of a span of the bubble, made with its id and lineage the
        first time it is met."""
        from pxr import Sdf, UsdGeom, Vt

        existing = UsdGeom.Mesh.Get(self.stage, path)
        if existing:
            return existing
        geometry = UsdGeom.Mesh.Define(self.stage, path)
        geometry.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        geometry.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
        prim = geometry.GetPrim()
        UsdGeom.PrimvarsAPI(prim).CreatePrimvar(
            "bubble_id", Sdf.ValueTypeNames.Int, UsdGeom.Tokens.constant
        ).Set(bubble_id)
        prim.CreateAttribute("bubble:parents", Sdf.ValueTypeNames.IntArray).Set(
            Vt.IntArray([int(p) for p in parents])
        )
        return geometry

    def save(self, path: str | Path) -> None:
        """Write the stage to `path` (``.usd``: binary crate), atomically, with each bubble's
        birth and burst frames and the stage's time range.

        Raises
        ------
        OutputError
            USD could not write it (a full disk): one line, no temporary left.
        """
        from pxr import Sdf, Tf

        if self.frames:
            self.stage.SetStartTimeCode(min(self.frames))
            self.stage.SetEndTimeCode(max(self.frames))
        for prim_path, frames in self._frames.items():
            prim = self.stage.GetPrimAtPath(prim_path)
            prim.CreateAttribute("bubble:birthFrame", Sdf.ValueTypeNames.Int).Set(min(frames))
            prim.CreateAttribute("bubble:burstFrame", Sdf.ValueTypeNames.Int).Set(max(frames))
        with atomic_path(path) as temporary:
            try:
                written, reason = self.stage.GetRootLayer().Export(str(temporary)), "it failed"
            except Tf.ErrorException as error:  # a full disk, say: USD's own text, one line
                written, reason = False, one_line(str(error)).split(": ", 1)[-1].strip("'")
            if not written:
                raise OutputError(f"cannot write {str(path)!r}: USD says {reason}")


def _hide(geometry, frame: int, extent: np.ndarray) -> None:
    """`geometry` invisible and empty (no points or faces) at `frame`, its extent the (2, 3)
    `extent` of its nearest live frame: USD interpolates the extent, not the points of
    another count, so between a live and a hidden sample the extent must still hold the
    points held there."""
    from pxr import UsdGeom, Vt

    geometry.GetVisibilityAttr().Set(UsdGeom.Tokens.invisible, frame)
    for points in (
        geometry.GetPointsAttr(),
        geometry.GetNormalsAttr(),
        geometry.GetVelocitiesAttr(),
    ):
        points.Set(Vt.Vec3fArray(), frame)
    geometry.GetExtentAttr().Set(Vt.Vec3fArray.FromNumpy(extent), frame)
    geometry.GetFaceVertexCountsAttr().Set(Vt.IntArray(), frame)
    geometry.GetFaceVertexIndicesAttr().Set(Vt.IntArray(), frame)


def _breaks(before: BubbleMesh, step: np.ndarray, mesh: BubbleMesh) -> bool:
    """Whether `mesh` breaks the vertex correspondence of the bubble's mesh `before` (the frame
    before, moved on by its (3,) `step`): another count or faces, or a vertex further than
    `SPAN_BREAK` of the bubble's radius from where the motion takes it."""
    if len(mesh.vertices) != len(before.vertices) or not np.array_equal(mesh.faces, before.faces):
        return True
    radius = float(np.ptp(before.vertices, axis=0).max()) / 2
    moved = before.vertices + step
    return bool(np.abs(mesh.vertices - moved).max() > SPAN_BREAK * radius)


def _prim_path(bubble_id: int, span: int = 0) -> str:
    """``/Bubbles/bubble_<id>``, and ``bubble_<id>_<span>`` for its later spans."""
    return f"/Bubbles/bubble_{bubble_id}" + (f"_{span}" if span else "")
