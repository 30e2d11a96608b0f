"""Matchmoved cameras from the files matchmove and DCC tools write: a USD stage's camera and a
Nuke ``.chan`` file, read into one form, a `Track`.

Both files' cameras have y up and look along their own -z, x to their right; positions are in
the file's units (`Track.metres_per_unit` says which, where the file does), angles in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Track", "TrackError", "euler_rotation", "read_chan", "read_track", "read_usd_camera"]

#: the file extensions a USD stage takes
USD_SUFFIXES = (".usd", ".usda", ".usdc", ".usdz")
#: the columns of a ``.chan`` line: frame, translation, rotation, and the optional vertical fov
CHAN_COLUMNS = 7


class TrackError(ValueError):
    """A camera track that cannot be read or used; its message names the file's problem."""


@dataclass(frozen=True)
class Track:
    """A camera's pose and lens at a run of the shot's frames.

    Attributes
    ----------
    frames : (n,) int
        The shot's frame numbers, increasing.
    positions : (n, 3) float
        The camera's centre, in the file's units.
    rotations : (n, 3, 3) float
        Camera to world: the columns are the camera's right, up and back (it looks along
        minus the third).
    fovs : (n,) float or None
        Horizontal field of view, degrees; None where the file gives none.
    focus_distances : (n,) float or None
        In the file's units; None where the file gives none.
    f_stops : (n,) float or None
    focal_lengths : (n,) float or None
        Millimetres, where the file gives a focal length (USD); for a lens radius with `f_stops`.
    metres_per_unit : float or None
        The file's own unit, where it says (a USD stage's ``metersPerUnit``).
    static : bool
        Whether the file holds one pose for all time (a USD camera without time samples).
    """

    frames: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    fovs: np.ndarray | None = None
    focus_distances: np.ndarray | None = None
    f_stops: np.ndarray | None = None
    focal_lengths: np.ndarray | None = None
    metres_per_unit: float | None = None
    static: bool = False

    def at(self, frame: int) -> int:
        """The row of shot frame `frame`: the nearest frame the track has, so that the frames
        just past its ends (the neighbours a shutter needs) hold its first or last pose."""
        if self.static:
            return 0
        return int(np.clip(np.searchsorted(self.frames, frame), 0, len(self.frames) - 1))

    def missing(self, frames: range) -> list[int]:
        """The shot `frames` the track lacks."""
        if self.static:
            return []
        have = set(self.frames.tolist())
        return [frame for frame in frames if frame not in have]


def euler_rotation(angles_degrees: np.ndarray, order: str) -> np.ndarray:
    """(n, 3, 3) rotations from (n, 3) angles about x, y and z, in degrees, applied in `order`
    (first to last, about the fixed axes: ``ZXY`` is Ry Rx Rz, Nuke's default).

    Examples
    --------
    >>> quarter = euler_rotation(np.array([[0.0, 90.0, 0.0]]), "ZXY")[0]
    >>> (quarter @ [0.0, 0.0, -1.0]).round(6).tolist()  # looking along -z, turned left
    [-1.0, 0.0, -0.0]
    """
    radians = np.radians(np.asarray(angles_degrees, dtype=np.float64).reshape(-1, 3))
    cos, sin = np.cos(radians), np.sin(radians)
    count = len(radians)

    def about(axis: int) -> np.ndarray:
        matrix = np.tile(np.eye(3), (count, 1, 1))
        first, second = [(1, 2), (2, 0), (0, 1)][axis]
        c, s = cos[:, axis], sin[:, axis]
        matrix[:, first, first], matrix[:, first, second] = c, -s
        matrix[:, second, first], matrix[:, second, second] = s, c
        return matrix

    rotation = np.tile(np.eye(3), (count, 1, 1))
    for letter in order:
        rotation = about("XYZ".index(letter)) @ rotation
    return rotation


def read_chan(path: Path, rotation_order: str, aspect: float) -> Track:
    """A Nuke ``.chan`` file: a line a frame of ``frame tx ty tz rx ry rz [vfov]``.

    The vertical field of view (Nuke's camera exports it last) becomes the horizontal one at
    the render's `aspect` (width / height); a file without it has no lens.

    Raises
    ------
    TrackError
        A line with too few or unreadable columns, frames out of order, no lines.
    """
    rows = []
    for number, line in enumerate(_text(path).splitlines(), start=1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        columns = text.split()
        if len(columns) < CHAN_COLUMNS:
            raise TrackError(
                f"line {number} has {len(columns)} columns, a .chan line has {CHAN_COLUMNS} "
                "(frame, translation x y z, rotation x y z) and an optional vertical field of view"
            )
        try:
            values = [float(column) for column in columns[: CHAN_COLUMNS + 1]]
        except ValueError:
            raise TrackError(f"line {number} holds a column that is not a number") from None
        if not all(math.isfinite(value) for value in values):
            raise TrackError(f"line {number} holds a number that is not finite")
        rows.append(values)
    if not rows:
        raise TrackError("holds no frames")
    widths = {len(row) for row in rows}
    if len(widths) > 1:
        raise TrackError("some lines have a field of view column and others not")
    table = np.array(rows)
    frames = table[:, 0]
    if not (np.all(frames == np.round(frames)) and np.all(np.diff(frames) > 0)):
        raise TrackError("its frames must be whole numbers, increasing, one line a frame")
    fovs = None
    if table.shape[1] > CHAN_COLUMNS:
        vertical = table[:, CHAN_COLUMNS]
        if np.any((vertical <= 0) | (vertical >= 180)):
            raise TrackError("its field of view column must be between 0 and 180 degrees")
        fovs = np.degrees(2 * np.arctan(np.tan(np.radians(vertical) / 2) * aspect))
    return Track(
        frames=frames.astype(np.int64),
        positions=table[:, 1:4],
        rotations=euler_rotation(table[:, 4:7], rotation_order),
        fovs=fovs,
    )


def read_usd_camera(path: Path, frames: range) -> Track:
    """The one ``UsdGeom.Camera`` of a USD stage at the shot's `frames` (its time codes), and
    one frame past each end where the stage has them.

    The lens: the horizontal field of view from ``focalLength`` and ``horizontalAperture``
    (both in tenths of the stage's unit, as USD keeps them), ``focusDistance`` (0: not given)
    and ``fStop`` (0: a pinhole). A stage whose up axis is z is turned to y up.

    Raises
    ------
    TrackError
        A stage that does not open, with no camera or more than one, whose time samples do not
        cover `frames`, or whose lens is unusable.
    """
    try:
        from pxr import Usd, UsdGeom
    except ImportError:
        raise TrackError(
            "reading a USD camera needs Pixar's USD: pip install 'bubble-render[usd]'"
        ) from None
    try:
        stage = Usd.Stage.Open(str(path))
    except Exception as error:  # pxr's Tf.ErrorException: a missing or malformed file
        raise TrackError(f"is not a USD stage that opens: {_first_line(error)}") from None
    if stage is None:
        raise TrackError("is not a USD stage that opens")
    cameras = [prim for prim in stage.Traverse() if prim.IsA(UsdGeom.Camera)]
    if len(cameras) != 1:
        found = ", ".join(str(prim.GetPath()) for prim in cameras) or "none"
        raise TrackError(f"must hold one UsdGeom.Camera, it holds {len(cameras)} ({found})")
    prim = cameras[0]
    camera = UsdGeom.Camera(prim)
    # the transform's own samples say which frames the track covers (a lens attribute
    # sampled wider would hide a transform that ends early); a still transform, the lens'
    times = sorted(set(_transform_times(prim, UsdGeom))) or sorted(
        {time for attribute in prim.GetAttributes() for time in attribute.GetTimeSamples()}
    )
    static = not times
    if not static and (frames.start < times[0] or frames.stop - 1 > times[-1]):
        raise TrackError(
            f"its camera {prim.GetPath()} has time samples {times[0]:g} to {times[-1]:g}, the "
            f"shot needs {frames.start} to {frames.stop - 1}"
        )
    wanted = [0] if static else [f for f in range(frames.start - 1, frames.stop + 1)]
    if not static:
        wanted = [f for f in wanted if times[0] <= f <= times[-1]]
    positions, rotations, lenses = [], [], []
    # a Z-up stage's world turned to y up: (x, y, z) to (x, z, -y)
    upright = np.eye(3)
    if UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z:
        upright = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    cache = UsdGeom.XformCache()
    for frame in wanted:
        time = Usd.TimeCode.Default() if static else Usd.TimeCode(frame)
        cache.SetTime(time)
        # USD multiplies row vectors: the rows of the upper 3x3 are the camera's axes
        matrix = np.array(cache.GetLocalToWorldTransform(prim), dtype=np.float64)
        axes = matrix[:3, :3]
        scale = np.linalg.norm(axes, axis=1)
        if np.any(scale < 1e-12):
            raise TrackError(f"its camera's transform at {frame} is singular")
        positions.append(upright @ matrix[3, :3])
        rotations.append(upright @ (axes / scale[:, None]).T)
        lens = camera.GetCamera(time)
        lenses.append((lens.focalLength, lens.horizontalAperture, lens.focusDistance, lens.fStop))
    focal, aperture, focus, f_stop = (
        np.array(column, dtype=np.float64) for column in np.array(lenses).T
    )
    if np.any(focal <= 0) or np.any(aperture <= 0):
        raise TrackError("its camera's focalLength and horizontalAperture must be over 0")
    metres_per_unit = float(UsdGeom.GetStageMetersPerUnit(stage))
    return Track(
        frames=np.array(wanted, dtype=np.int64),
        positions=np.array(positions),
        rotations=np.array(rotations),
        fovs=np.degrees(2 * np.arctan(aperture / (2 * focal))),
        focus_distances=focus if np.all(focus > 0) else None,
        f_stops=f_stop if np.all(f_stop > 0) else None,
        # USD's lens is in tenths of the stage's unit: millimetres on a stage in centimetres
        focal_lengths=focal * 100.0 * metres_per_unit,
        metres_per_unit=metres_per_unit,
        static=static,
    )


def _transform_times(prim, usd_geom) -> list[float]:
    """The time samples of the transforms of `prim` and of every prim above it."""
    times: list[float] = []
    while prim and prim.IsValid():
        if prim.IsA(usd_geom.Xformable):
            for operation in usd_geom.Xformable(prim).GetOrderedXformOps():
                times.extend(operation.GetTimeSamples())
        prim = prim.GetParent()
    return times


def read_track(path: Path, frames: range, rotation_order: str, aspect: float) -> Track:
    """The track in `path`, by its extension: a USD stage or a ``.chan`` file."""
    if path.suffix.lower() in USD_SUFFIXES:
        track = read_usd_camera(path, frames)
    elif path.suffix.lower() == ".chan":
        track = read_chan(path, rotation_order, aspect)
    else:
        raise TrackError(f"is neither a USD stage ({', '.join(USD_SUFFIXES)}) nor a .chan file")
    missing = track.missing(frames)
    if missing:
        raise TrackError(
            f"lacks {len(missing)} of the shot's frames {frames.start}-{frames.stop - 1} "
            f"(the first: {missing[0]}); it has {track.frames[0]} to {track.frames[-1]}"
        )
    return track


def _first_line(error: Exception) -> str:
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return lines[0][:200] if lines else type(error).__name__


def _text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TrackError("does not exist") from None
    except (OSError, UnicodeDecodeError) as error:
        raise TrackError(f"cannot be read: {error}") from None
