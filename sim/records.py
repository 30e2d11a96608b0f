"""The simulation's per-frame files, ``sim/frame.####.json``: what the render stage can run from.

Format (version 4)::

    {"format": "bubble-render-simulation", "version": 4,
     "frame": 12, "step": 11, "time": 0.458, "mode": "paper", "dimension": 3,
     "contour_points": 90, "simulation_hash": "9f86d081...",
     "bubbles": [{"id": 7, "parents": [0, 1], "center": [x, y],
                  "control_points": [[x, y], ...], "area": A, "volume": V,
                  "axis": [ax, ay], "depth": z, "born": 0,
                  "backward": [dx, dy, dz], "forward": [dx, dy, dz]}, ...]}

``control_points`` are the counter-clockwise contour points the closed cubic B-spline passes
through, in scene units (metres in realistic mode); ``axis`` is the unit direction of the axis of
revolution through ``center`` (the area centroid); ``depth`` is the bubble's offset along z out of
the simulation plane; ``born`` the step it appeared at (0, its release by a source, or its merge);
``backward`` and ``forward`` are the bubble's motion (x, y, z) from the
previous frame and to the next (`trajectory.frame_motion`); ``time`` is in steps (paper mode) or
seconds (realistic mode); ``simulation_hash`` is the SHA-256 (hex) of the scene settings that decide
the motion (`hashes.simulation_hash`: the seed, frames, bubbles and simulation sections), so a
file stays good for a scene whose look changed, and only for one. Floats are written so that
they read back bit for bit. Version 3 added ``simulation_hash``, version 4 ``born``; files of
an older version are refused.

`read_frame` trusts nothing in the file, and refuses with a `SceneError` that names the file and
the field (``bubbles[3].control_points``):

- a regular file (not a FIFO, a device or a folder) of at most `MAX_BYTES`, of UTF-8 JSON;
- the header: ``format`` and ``version`` exactly these; ``frame`` >= 1; ``step`` >= 0; ``time``
  finite and >= 0; ``mode`` paper or realistic; ``dimension`` 2 or 3; ``contour_points`` from
  8 to 4096; ``simulation_hash`` 64 lowercase hex digits or empty;
- each bubble: exactly the keys above; ``id`` an integer in [0, 2**63), unique in the frame;
  ``parents`` a list of such integers; ``born`` such an integer; ``control_points`` exactly
  ``contour_points`` [x, y] pairs; ``center`` 2 numbers and ``axis`` a unit vector of 2;
  ``backward`` and ``forward`` 3 numbers; ``area`` and ``volume`` > 0; every number finite; no
  type converted (``"3"`` or ``true`` is not a number).
"""

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, NamedTuple

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError
from pydantic.types import FailFast
from pydantic_core import ErrorDetails

from bubble_render.errors import SceneError
from bubble_render.files import write_bytes
from bubble_render.scene_file import key_path
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.trajectory import FrameMotion

__all__ = [
    "FORMAT",
    "MAX_BYTES",
    "VERSION",
    "Expected",
    "FrameRecord",
    "read_frame",
    "write_frame",
]

FORMAT = "bubble-render-simulation"
VERSION = 4
#: larger files are refused unread: 10,000 bubbles of 90 points make about 40 MB
MAX_BYTES = 256 * 2**20
#: how far from 1 a written axis's length may be: rounding, not a different axis
_UNIT_TOLERANCE = 1e-9
_REMAKE = "run --stage sim or all to remake it"


def _unit(axis: list[float]) -> list[float]:
    length = math.hypot(*axis)
    if abs(length - 1.0) > _UNIT_TOLERANCE:
        raise ValueError(f"must be a unit vector, not of length {length:.6g}")
    return axis


Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Id = Annotated[int, Field(ge=0, lt=2**63)]  # an int64
# FailFast: a hostile file of millions of bad numbers gives one error, not millions
Pair = Annotated[list[Finite], Field(min_length=2, max_length=2), FailFast()]
Triple = Annotated[list[Finite], Field(min_length=3, max_length=3), FailFast()]


class _Schema(BaseModel):
    # strict: the files are machine-written, so "3" or true where a number belongs is damage
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class _Bubble(_Schema):
    id: Id
    parents: Annotated[list[Id], FailFast()]
    center: Pair
    control_points: Annotated[list[Pair], FailFast()]
    area: Positive
    volume: Positive
    axis: Annotated[Pair, AfterValidator(_unit)]
    depth: Finite
    born: Annotated[int, Field(ge=0, lt=2**63)]
    backward: Triple
    forward: Triple


class _Frame(_Schema):
    format: str
    version: int
    frame: Annotated[int, Field(ge=1, lt=2**63)]
    step: Annotated[int, Field(ge=0, lt=2**63)]
    time: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    mode: Literal["paper", "realistic"]
    dimension: Annotated[int, Field(ge=2, le=3)]
    # the scene's own limits on simulation.contour_points
    contour_points: Annotated[int, Field(ge=8, le=4096)]
    simulation_hash: Annotated[str, Field(pattern=r"^([0-9a-f]{64})?$")]
    bubbles: Annotated[list[_Bubble], FailFast()]


class FrameRecord(NamedTuple):
    """What a frame file holds: its header fields, its bubbles and how they move."""

    header: dict
    bubbles: Bubbles
    motion: FrameMotion


def write_frame(
    path: str | Path,
    frame: int,
    step: int,
    time: float,
    mode: str,
    dimension: int,
    bubbles: Bubbles,
    motion: FrameMotion,
    *,
    simulation_hash: str = "",
) -> None:
    """Write one frame's bubbles (through a temporary name, then renamed).

    Parameters
    ----------
    simulation_hash : str
        SHA-256 (hex) of the scene settings that made the frame (``""``: not known), by which
        `read_frame` refuses it for another scene.
    """
    centers = bubbles.centers
    record = {
        "format": FORMAT,
        "version": VERSION,
        "frame": frame,
        "step": step,
        "time": time,
        "mode": mode,
        "dimension": dimension,
        "contour_points": int(bubbles.control_points.shape[1]),
        "simulation_hash": simulation_hash,
        "bubbles": [
            {
                "id": int(bubbles.ids[i]),
                "parents": list(bubbles.parents[i]),
                "center": centers[i].tolist(),
                "control_points": bubbles.control_points[i].tolist(),
                "area": float(bubbles.areas[i]),
                "volume": float(bubbles.volumes[i]),
                "axis": bubbles.axes[i].tolist(),
                "depth": float(bubbles.depths[i]),
                "born": int(bubbles.born[i]),
                "backward": motion.backward[i].tolist(),
                "forward": motion.forward[i].tolist(),
            }
            for i in range(len(bubbles))
        ],
    }
    write_bytes(path, json.dumps(record, separators=(",", ":")).encode("utf-8"))


@dataclass(frozen=True)
class Expected:
    """What the scene that renders a frame file knows of it before reading it.

    Attributes
    ----------
    frame : int
        The frame the file must hold (a file copied under another frame's name is refused).
    simulation_hash : str
        `write_frame`'s hash of the scene's settings: a file simulated with others is refused.
    bubbles : int
        The most bubbles a frame can hold: those the scene releases (merges only lower it).
    contour_points : int
        The scene's points per contour.
    """

    frame: int
    simulation_hash: str
    bubbles: int
    contour_points: int

    @property
    def max_bytes(self) -> int:
        """The largest file such a frame makes: a float is at most 24 characters in JSON."""
        per_bubble = self.contour_points * 52 + 1024 + 24 * self.bubbles  # points, rest, parents
        return min(MAX_BYTES, 4096 + self.bubbles * per_bubble)


def read_frame(path: str | Path, expected: Expected | None = None) -> FrameRecord:
    """A frame file's header fields, its bubbles and their motion, all checked first.

    Parameters
    ----------
    path : str or Path
        The ``sim/frame.####.json`` file.
    expected : Expected or None
        What the scene rendering it knows of the frame (the file is refused unless it matches,
        and is not read at all when larger than such a frame makes); None reads any frame file.

    Raises
    ------
    SceneError
        When the file is missing, unreadable, not a regular file, too large (`MAX_BYTES`, or
        `Expected.max_bytes`), not JSON, not this format and version, breaks a rule of the
        schema (the module's docstring), or does not match `expected`; its ``key`` names the
        field.
    """
    name = str(path)
    limit = MAX_BYTES if expected is None else expected.max_bytes
    record = _parsed(_contents(Path(path), limit), name)
    _check_kind(record, name)
    checked = _validated(record, name)
    if expected is not None:
        _check_expected(checked, expected, name)
    return _frame_record(checked)


def _check_expected(checked: _Frame, expected: Expected, name: str) -> None:
    problems = {
        "frame": (checked.frame != expected.frame)
        and f"holds frame {checked.frame}, not {expected.frame}",
        "simulation_hash": (checked.simulation_hash != expected.simulation_hash)
        and "was simulated with other settings (seed, frames, bubbles or simulation)",
        "contour_points": (checked.contour_points != expected.contour_points)
        and f"is {checked.contour_points}, the scene's is {expected.contour_points}",
        "bubbles": (len(checked.bubbles) > expected.bubbles)
        and f"holds {len(checked.bubbles)}, more than the {expected.bubbles} the scene releases",
    }
    for key, problem in problems.items():
        if problem:
            raise SceneError(f"{problem}: {_REMAKE}", source=name, key=key)


def _contents(path: Path, limit: int) -> bytes:
    """The bytes of `path`, read only when it is a regular file of at most `limit` bytes."""
    name = str(path)
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused once open
        handle = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise SceneError("does not exist: run the simulation first (--stage sim)", name) from None
    except OSError as error:
        raise SceneError(f"cannot be read: {error.strerror}", name) from None
    try:
        info = os.fstat(handle)
        if not stat.S_ISREG(info.st_mode):
            raise SceneError("is not a regular file (a simulation frame is one)", name)
        if info.st_size > limit:
            raise SceneError(_too_large(info.st_size, limit), name)
        with os.fdopen(handle, "rb", closefd=False) as stream:
            data = stream.read(limit + 1)  # one byte more: it may have grown since
    except OSError as error:
        raise SceneError(f"cannot be read: {error.strerror}", name) from None
    finally:
        os.close(handle)
    if len(data) > limit:
        raise SceneError(_too_large(len(data), limit), name)
    return data


def _too_large(size: int, limit: int) -> str:
    return f"is {size} bytes, more than such a frame file can be ({limit} bytes)"


def _parsed(data: bytes, name: str) -> Any:
    """The JSON value of a file's bytes, which must be UTF-8 text."""
    try:
        return json.loads(data.decode("utf-8"))
    except json.JSONDecodeError as error:
        raise SceneError(f"is not JSON: {error.msg}", name, error.lineno, error.colno) from None
    except UnicodeDecodeError as error:
        raise SceneError(f"is not UTF-8 text (byte {error.start})", name) from None
    except ValueError as error:  # an integer of thousands of digits
        raise SceneError(f"is not a simulation frame: {error}", name) from None
    except RecursionError:
        raise SceneError("is not a simulation frame: nested too deeply", name) from None


def _check_kind(record: Any, name: str) -> None:
    """Refuse what is not a frame file, or one of another version, before its fields."""
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        raise SceneError(f"is not a {FORMAT} file: {_REMAKE}", name, key="format")
    version = record.get("version")
    if type(version) is not int or version != VERSION:  # not 4.0, nor true
        older = type(version) is int and 1 <= version < VERSION
        written = f"of version {version}, an older one" if older else "not of a known version"
        raise SceneError(
            f"is {written}; this bubble-render reads version {VERSION}: {_REMAKE}",
            name,
            key="version",
        )


def _validated(record: dict, name: str) -> _Frame:
    """`record` checked against the schema, and its bubbles against the header and each other."""
    try:
        frame = _Frame.model_validate(record)
    except ValidationError as error:
        first = error.errors()[0]
        raise SceneError(_message(first), name, key=key_path(first["loc"])) from None
    seen: dict[int, int] = {}
    for index, bubble in enumerate(frame.bubbles):
        count = len(bubble.control_points)
        if count != frame.contour_points:
            raise SceneError(
                f"has {count} points, not the header's contour_points ({frame.contour_points})",
                name,
                key=f"bubbles[{index}].control_points",
            )
        if bubble.id in seen:
            raise SceneError(
                f"{bubble.id} is the id of bubbles[{seen[bubble.id]}] too (ids are unique)",
                name,
                key=f"bubbles[{index}].id",
            )
        seen[bubble.id] = index
    return frame


def _message(error: ErrorDetails) -> str:
    """A pydantic error's message, in the words of this file's rules."""
    if error["type"] == "missing":
        return "missing"
    if error["type"] == "extra_forbidden":
        return f"unknown key (not in a version {VERSION} file)"
    return error["msg"].removeprefix("Value error, ")


def _frame_record(frame: _Frame) -> FrameRecord:
    """A checked frame as the arrays the render stage uses."""
    entries = frame.bubbles
    count = len(entries)

    def stacked(field: str, *shape: int) -> np.ndarray:
        # the header's counts keep a frame where every bubble has burst the right shape
        values = [getattr(entry, field) for entry in entries]
        return np.array(values, dtype=np.float64).reshape(count, *shape)

    bubbles = Bubbles(
        ids=np.array([entry.id for entry in entries], dtype=np.int64),
        parents=tuple(tuple(entry.parents) for entry in entries),
        control_points=stacked("control_points", frame.contour_points, 2),
        axes=stacked("axis", 2),
        areas=stacked("area"),
        volumes=stacked("volume"),
        depths=stacked("depth"),
        # the oscillation, rise and rest state drives only the simulation, not the render stage
        phases=np.zeros(count),
        turns=np.zeros(count),
        speeds=np.zeros(count),
        wobble_phases=np.zeros(count),
        born=np.array([entry.born for entry in entries], dtype=np.int64),
        surfaced=np.full(count, np.inf),
    )
    motion = FrameMotion(stacked("backward", 3), stacked("forward", 3))
    return FrameRecord(frame.model_dump(exclude={"bubbles"}), bubbles, motion)
