"""Scene file format, version 1: the frozen pydantic models a scene file is validated by.

Each model checks its own values: every number has a physical range, every path its form (a
leading ``~`` is expanded; ``$VARIABLES`` are refused, not expanded: that is the shell's job).
Relative input paths (a background image) are resolved against the scene file's folder; the
output directory is resolved against the working directory, like ``--out``. Reading the file
(YAML, ``extends``, overrides) is `scene_file`'s; checks against this machine (memory, colour
spaces, the images it reads) are `preflight`'s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainValidator,
    PrivateAttr,
    Strict,
    model_validator,
)

from bubble_render.errors import quoted
from bubble_render.frames import expand_template, has_frame_number

__all__ = [
    "BUILTIN_BACKGROUND",
    "DAYLIGHT_ENVIRONMENT",
    "MODE_DEFAULTS",
    "PLAIN_DISPLAY",
    "PLATE_ENVIRONMENT",
    "WATER_TYPES",
    "Scene",
    "expand_home",
    "path_problem",
]

BUILTIN_BACKGROUND = "builtin:underwater"
#: `render.environment.image` that derives the light from the plate itself
PLATE_ENVIRONMENT = "plate"
#: `render.environment.image` of daylight under water: Snell's window, the sun, scattered light
DAYLIGHT_ENVIRONMENT = "daylight"
#: Jerlov's water types (oceanic I to III, coastal 1C to 9C), `render.water.type`
WaterType = Literal["I", "IA", "IB", "II", "III", "1C", "3C", "5C", "7C", "9C"]
WATER_TYPES: tuple[str, ...] = get_args(WaterType)
#: the display and view of `output.display: clip`: the plain sRGB curve, clipped per channel
PLAIN_DISPLAY = "clip"
Variant = Literal["auto", "scalar_rgb", "llvm_ad_rgb", "cuda_ad_rgb"]
VARIANTS: tuple[str, ...] = get_args(Variant)

#: scene units. Mitsuba works in units of the typical bubble radius
#: (`render.shutter.mitsuba_scale`), so a scene spans at most 2e10 of them: their cube (1e31)
#: stays far inside float32 (3.4e38)
MAX_COORDINATE = 1e5
MIN_LENGTH = 1e-5
#: the most a light, the environment or a colour channel multiplies radiance by, and the
#: exposure's range in stops: together at most 1e12 * 2**30, about 1e21, inside float32
MAX_INTENSITY = 1e6
MAX_EXPOSURE = 30.0
#: bytes of one path component and of a whole path (Linux's NAME_MAX and PATH_MAX)
MAX_COMPONENT_BYTES = 255
MAX_PATH_BYTES = 4095
#: ``$NAME`` or ``${NAME}``: an environment variable, which this program does not expand
_VARIABLE = re.compile(r"\$\{?[A-Za-z_]")
#: control characters, which would split the one-line progress report of a frame's file
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def _not_boolean(value: Any) -> Any:
    """Refuse YAML's ``true`` and ``false`` where a number is expected (Python's bool is an int)."""
    if isinstance(value, bool):
        raise ValueError("Input should be a number, not true or false")
    return value


def _seconds_or_auto(value: Any) -> float | str:
    """`simulation.contact_time`: seconds from 0 to 1e6, or ``auto``."""
    if value == "auto":
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError("Input should be a number of seconds or 'auto'")
    if not 0 <= value <= 1e6:
        raise ValueError("Input should be from 0 to 1e6 seconds, or 'auto'")
    return float(value)


def _not_tiny(length: float) -> float:
    """Refuse a positive length below `MIN_LENGTH`, so that the scene's extent over its
    lengths stays within float32 (`MAX_COORDINATE`)."""
    if length < MIN_LENGTH:
        raise ValueError(f"Input should be {MIN_LENGTH:g} or more")
    return length


# Strict: YAML's `true` is not taken for 1 (an int still passes as a float)
Integer = Annotated[int, Strict()]
# Strict: a switch is YAML's true or false, not "yes" or 1 (which a typo gives as easily)
Switch = Annotated[bool, Strict()]
Real = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Coordinate = Annotated[Real, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Length = Annotated[Real, Field(gt=0, le=MAX_COORDINATE), AfterValidator(_not_tiny)]
Extent = Annotated[Real, Field(ge=0, le=MAX_COORDINATE)]  # a length that may be 0
Intensity = Annotated[Real, Field(ge=0, le=MAX_INTENSITY)]
Fraction = Annotated[Real, Field(ge=0, le=1)]
Point2 = tuple[Coordinate, Coordinate]
Point3 = tuple[Coordinate, Coordinate, Coordinate]


def path_problem(text: str) -> str:
    """Why `text` cannot name a file on this system, or '' when it can."""
    if "\0" in text:
        return "a path cannot hold a NUL character"
    if _VARIABLE.search(text):
        return "environment variables are not expanded; let the shell expand them"
    size = len(text.encode("utf-8"))  # pydantic refuses a lone surrogate before
    if size > MAX_PATH_BYTES:
        return f"the path is {size} bytes long, the most is {MAX_PATH_BYTES}"
    longest = max(len(part.encode("utf-8")) for part in text.split("/"))
    if longest > MAX_COMPONENT_BYTES:
        return f"a name in the path is {longest} bytes long, the most is {MAX_COMPONENT_BYTES}"
    return ""


def expand_home(text: str) -> str:
    """`text` with a leading ``~`` or ``~user`` expanded."""
    try:
        return str(Path(text).expanduser())
    except RuntimeError:
        raise ValueError(f"cannot expand {text.split('/')[0]!r}: no such user's home") from None


def _input_path(text: str) -> str:
    """An image path as written (resolved later against the scene file's folder), checked."""
    problem = path_problem(text)
    if problem:
        raise ValueError(problem)
    expand_home(text)
    return text


_CONTROL_PROBLEM = "control characters (NUL, a newline, a tab) are not allowed in output paths"


def _output_directory(text: str) -> str:
    """`output.directory`, checked, a leading ``~`` expanded."""
    problem = _CONTROL_PROBLEM if _CONTROL.search(text) else path_problem(text)
    if problem:
        raise ValueError(problem)
    return expand_home(text)


def _output_name(text: str) -> str:
    """`output.name`: a relative path that stays inside `output.directory`."""
    parts = text.split("/")
    if text.startswith("/"):
        problem = "must be relative: the files go inside output.directory"
    elif "" in parts:
        problem = "has an empty path component ('//' or a trailing '/')"
    elif ".." in parts:
        problem = "cannot contain '..': the files must stay inside output.directory"
    elif parts[0].startswith("~"):
        problem = "lies inside output.directory, where '~' is not expanded"
    elif _CONTROL.search(text):
        problem = _CONTROL_PROBLEM
    else:
        problem = path_problem(text)
    if problem:
        raise ValueError(problem)
    return text


InputPath = Annotated[str, Field(min_length=1), AfterValidator(_input_path)]


@dataclass(frozen=True)
class ModeDefaults:
    """Defaults that depend on `simulation.mode` (scene units, and how a shot is filmed)."""

    plate_distance: float  # render.background_distance
    metres_per_unit: float  # render.water.metres_per_unit
    shutter: float  # render.motion_blur.shutter
    water_type: str  # render.water.type
    environment: str  # render.environment.image
    display: str  # output.display
    view: str | None  # output.view


#: paper mode is in the paper's abstract units, shown as a still element; realistic mode is in
#: metres, filmed like footage: a 180-degree shutter, a tank's back wall half a metre behind,
#: daylight through Snell's window, highlights rolling off as a camera's do (ACES 2.0's SDR view).
#: Paper mode's water is Jerlov's type II, whose scattered light is the built-in plate's teal;
#: realistic mode's the clear oceanic IB
MODE_DEFAULTS = {
    "paper": ModeDefaults(
        plate_distance=6.0,
        metres_per_unit=0.01,
        shutter=0.0,
        water_type="II",
        environment=BUILTIN_BACKGROUND,
        display=PLAIN_DISPLAY,
        view=None,
    ),
    "realistic": ModeDefaults(
        plate_distance=0.5,
        metres_per_unit=1.0,
        shutter=0.5,
        water_type="IB",
        environment=DAYLIGHT_ENVIRONMENT,
        display="sRGB - Display",
        view="ACES 2.0 - SDR 100 nits (Rec.709)",
    ),
}


class _Model(BaseModel):
    """A part of the scene file.

    README's table of the file's keys is written from these models by
    ``docs/make_scene_keys.py``: a field typed as a model is a heading, whose fields are rows;
    any other field is a row, its meaning the field's ``description`` and its default the
    field's default. Marks in ``json_schema_extra`` say what a field cannot:

    - ``readme_default``: the default column's text;
    - ``readme_mode_default``: the `ModeDefaults` field that a none stands for, in each mode;
    - ``readme_also``: fields after it that its row names too, sharing its meaning;
    - ``readme_field_rows``: fields of its model with rows of their own after its row, whose
      meaning describes the others.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class Frames(_Model):
    count: Integer = Field(
        48,
        ge=1,
        le=100_000,
        description="frames in the sequence; frame 1 is the initial state",
    )
    fps: Real = Field(24.0, ge=1e-3, le=1e6, description="frame rate, written into the EXR header")
    shot_start: Integer = Field(
        1,
        ge=0,
        le=1_000_000,
        description="the shot's frame number of frame 1: a plate sequence's files and a camera "
        "track are numbered in the shot's frames (`1001`: frame 1 renders over plate 1001 with "
        "the track's frame 1001)",
    )


class PlacedBubble(_Model):
    center: Point2 | Point3
    radius: Length


class RandomBubbles(_Model):
    count: Integer = Field(ge=1, le=1_000_000)
    radius: tuple[Length, Length] = Field(description="smallest and largest radius")
    region: tuple[Point2, Point2] = Field(description="lower-left and upper-right corner")
    z: tuple[Coordinate, Coordinate] = Field(
        (0.0, 0.0),
        description="the range `[back, front]` the centres' z (towards the camera) is drawn "
        "from, uniform: a crowd that fills a volume; `[0, 0]`, all in one plane",
    )

    @model_validator(mode="after")
    def _ordered(self) -> RandomBubbles:
        if self.radius[0] > self.radius[1]:
            raise ValueError("radius must be [smallest, largest]")
        (x0, y0), (x1, y1) = self.region
        if x0 >= x1 or y0 >= y1:
            raise ValueError("region must be [[left, bottom], [right, top]] with left < right")
        if self.z[0] > self.z[1]:
            raise ValueError("z must be [back, front]")
        return self


class UniformRadius(_Model):
    distribution: Literal["uniform"]
    range: tuple[Length, Length] = Field(description="smallest and largest radius")

    @model_validator(mode="after")
    def _ordered(self) -> UniformRadius:
        if self.range[0] > self.range[1]:
            raise ValueError("range must be [smallest, largest]")
        return self


class LogNormalRadius(_Model):
    distribution: Literal["lognormal"]
    mean: Length = Field(description="the radii's mean")
    spread: Real = Field(
        0.3, gt=0, le=2, description="standard deviation of the radius' natural log"
    )


class Source(_Model):
    name: str = Field(
        pattern=r"^[A-Za-z0-9_.-]{1,64}$",
        description="names the source's own random stream: adding a source changes no other's",
    )
    shape: Literal["point", "disc", "box"] = "point"
    center: Point2
    size: tuple[Length, Length] | None = Field(
        None, description="disc: [radius, radius]; box: [width, height]; point: none"
    )
    rate: Real = Field(
        0.0, ge=0, le=1e6, description="bubbles per second (realistic) or per step (paper)"
    )
    burst: Integer = Field(0, ge=0, le=1_000_000, description="bubbles released at start")
    start: Integer = Field(1, ge=1, description="first frame it releases bubbles in")
    stop: Integer | None = Field(None, ge=1, description="last frame (none: to the end)")
    radius: UniformRadius | LogNormalRadius = Field(discriminator="distribution")

    @model_validator(mode="after")
    def _consistent(self) -> Source:
        if (self.shape == "point") != (self.size is None):
            raise ValueError("size is for a disc ([radius, radius]) or a box ([width, height])")
        if self.stop is not None and self.stop < self.start:
            raise ValueError("stop must not come before start")
        if self.rate == 0 and self.burst == 0:
            raise ValueError("a source releases bubbles: give a rate, a burst or both")
        return self


class Bubbles(_Model):
    # no default shown for placed and random: a scene gives one of them, or sources
    placed: list[PlacedBubble] | None = Field(
        None,
        description="a list of `{center: [x, y], radius: r}`; a centre `[x, y, z]` also "
        "places it in depth (z towards the camera)",
        json_schema_extra={"readme_default": ""},
    )
    random: RandomBubbles | None = Field(
        None,
        description="`{count, radius: [min, max], region: [[left, bottom], [right, top]], z: "
        "[back, front]}`, uniform; give `placed` or `random` (or neither, with sources)",
        json_schema_extra={"readme_default": ""},
    )
    sources: list[Source] = Field(
        default_factory=list,
        max_length=64,
        description="emitters that release bubbles as the sequence runs (an air stone, a leak, an "
        "exhale), each `{name, shape, center, size, rate, burst, start, stop, radius}`: `name` "
        "(letters, digits, `_.-`) seeds its own random stream, so adding a source changes no "
        "other's births; `shape` `point` (default), `disc` (horizontal, `size: [r, r]`, spread "
        "over x and the depth) or `box` (`size: [width, height]` in the plane); `rate` bubbles a "
        "second (realistic mode) or a step (paper mode), released evenly from frame `start` "
        "(default 1) to `stop` (default: the last), and `burst` more at once at `start`; `radius` "
        "`{distribution: uniform, range: [min, max]}` or `{distribution: lognormal, mean: m, "
        "spread: s}` (`s` the standard deviation of the log, default 0.3; kept within m/4 to 4m). "
        "A bubble is born round, at rest, where it overlaps no other; one with no free place waits "
        "for the next step (`sim/sources.py`). Combines with `placed` or `random`",
    )

    @model_validator(mode="after")
    def _one_kind(self) -> Bubbles:
        if self.placed is not None and self.random is not None:
            raise ValueError("give at most one of 'placed' (a list) or 'random'")
        if self.placed is None and self.random is None and not self.sources:
            raise ValueError("give 'placed' (a list), 'random' or 'sources'")
        names = [source.name for source in self.sources]
        if len(set(names)) != len(names):
            raise ValueError("each source needs a name of its own")
        return self


class Simulation(_Model):
    mode: Literal["paper", "realistic"] = Field(
        "paper",
        description="`paper`: the paper's formulas in scene units per step; `realistic`: metres "
        "and seconds, physics below",
    )
    dimension: Literal[2, 3] = Field(
        3,
        description="`2`: hold each bubble's area, merge by (3) `r = (r1^2 + r2^2)^(1/2)`; `3`: "
        "hold its volume of revolution, merge by (4) `r = (r1^3 + r2^3)^(1/3)`",
    )
    contour_points: Integer = Field(
        90, ge=8, le=4096, description="control points per contour (8 or more)"
    )
    steps_per_frame: Integer = Field(
        1, ge=1, le=1000, description="simulation steps between two frames"
    )
    eta: Real = Field(
        0.05,
        gt=0,
        le=MAX_COORDINATE,
        description="deformation speed of (6): the most a contour point moves towards the mean "
        "distance per step (paper mode)",
    )
    rise: Literal["constant", "variable"] = Field(
        "constant",
        description="`constant`: (10) `v = H/f`; `variable`: (14) "
        "`v = (H/f)(1 + zeta (1 - H_o/H))`",
    )
    rise_speed: Coordinate = Field(0.1, description="`H/f`, the rise per step")
    zeta: Real = Field(0.5, gt=0, le=1000, description="zeta of (14)")
    swing: Literal["bounded", "normal"] = Field(
        "bounded",
        description="`bounded`: (13) moves each bubble by `0.1 clip(N(0,1), -sigma, sigma)` in x; "
        "`normal`: (11) by `N(0, sigma^2)` in x and y",
    )
    swing_sigma: Extent = Field(0.8, description="sigma of (13) or (11)")
    surface: Coordinate = Field(
        100.0,
        description="height of the water surface: bubbles must start below it and burst when their "
        "centre reaches it (or rest there first: `simulation.surface_lifetime`); `H_o` of (14) is "
        "measured to it",
    )
    surface_lifetime: Real = Field(
        0.0,
        ge=0,
        le=3600,
        description="realistic mode: seconds a bubble rests at the surface before it bursts. `0` "
        "bursts it once its centre reaches the surface; above 0 it rises until its top touches "
        "the surface and stays there, its top held at it, drifting with `world.flow` alone (no "
        "rise, no zigzag), rounding as a bubble at rest does, merging with those that arrive "
        "under it, and bursts that long after it arrived (a merged bubble: after its first "
        "parent arrived)",
    )
    bottom: Coordinate = Field(
        -100.0,
        description="height of the bottom; bubbles start above it; `H = surface - bottom` in (14)",
    )
    water: Literal["clean", "contaminated"] = Field(
        "clean",
        description="realistic mode: `clean` or `contaminated` water for the rise speed and the "
        "shape (Wellek's two aspect-ratio curves)",
    )
    strouhal: Real = Field(
        0.12,
        gt=0,
        le=1,
        description="realistic mode: path oscillation frequency `f = St U / d`",
    )
    spiral_after: Real = Field(
        4.0,
        ge=0,
        le=1e6,
        description="realistic mode, 3D: zigzag periods before the path turns into a spiral",
    )
    contact_time: Annotated[float | Literal["auto"], PlainValidator(_seconds_or_auto)] = Field(
        0.0,
        description="realistic mode: seconds two bubbles touch before they merge, or `auto` (film "
        "drainage)",
    )

    @model_validator(mode="after")
    def _water_column(self) -> Simulation:
        if self.bottom >= self.surface:
            raise ValueError("bottom must lie below surface")
        return self


class Vortex(_Model):
    center: Point2 = Field(description="where its vertical axis stands: `[x, z]`, metres")
    angular_speed: Annotated[Real, Field(ge=-1000, le=1000)] = Field(
        description="radians per second, counter-clockwise seen from above (+y)"
    )


class Turbulence(_Model):
    speed: Annotated[Real, Field(gt=0, le=10)] = Field(
        description="the water's root-mean-square speed, metres per second"
    )
    scale: Annotated[Real, Field(gt=0, le=1000)] = Field(
        description="the size of its eddies, metres: the wavelength of its modes"
    )
    seed: Annotated[Integer, Field(ge=0, lt=2**32)] = Field(
        0, description="which eddies: another seed, other directions and phases"
    )


class FlowGrid(_Model):
    file: InputPath = Field(
        description="a NumPy `.npy` array of shape `(nx, ny, nz, 3)`: the water's velocity, "
        "metres per second, at the nodes of a regular grid over the box: `grid[i, j, k]` at "
        "`low + [i, j, k] / ([nx, ny, nz] - 1) * (high - low)`"
    )
    low: Point3 = Field(description="the box's corner the grid's first node stands at, metres")
    high: Point3 = Field(description="the box's opposite corner, its last node's, metres")

    @model_validator(mode="after")
    def _box(self) -> FlowGrid:
        if not all(a < b for a, b in zip(self.low, self.high, strict=True)):
            raise ValueError("high must lie above low on every axis")
        return self


class Flow(_Model):
    uniform: Point3 = Field(
        (0.0, 0.0, 0.0),
        description="a current, `[x, y, z]` metres per second, the same everywhere",
    )
    vortex: Vortex | None = Field(
        None,
        description="water turning about a vertical axis at one angular speed, as a rigid "
        "body does: `{center: [x, z], angular_speed}`",
    )
    turbulence: Turbulence | None = Field(
        None,
        description="curl-noise turbulence, `{speed, scale, seed}`: the curl of a sum of "
        "sinusoidal modes of one wavelength in random directions (`sim/flow.py`), so the water "
        "neither gathers nor thins anywhere (divergence-free), each mode turning over once in "
        "the time the water crosses an eddy at `speed`",
    )

    grid: FlowGrid | None = Field(
        None,
        description="a velocity field from a file, `{file, low, high}` (a simulation's or a "
        "measurement's, resampled to a regular grid), interpolated trilinearly between its "
        "nodes; beyond the box the velocity at its nearest side carries on",
    )
    wakes: bool = Field(
        False,
        description="each bubble's wake lifts the water below it, so bubbles in line behind it "
        "rise faster and catch up: the laminar far wake of Landau and Lifshitz (Fluid Mechanics, "
        "section 21), `g V / (4 pi nu x) exp(-U r^2 / (4 nu x))` at `x` below a bubble of volume "
        "`V` rising at `U` and `r` from its path (`sim/flow.py`)",
    )

    @property
    def moves(self) -> bool:
        """Whether the water moves at all."""
        fields = (self.vortex, self.turbulence, self.grid)
        return any(self.uniform) or self.wakes or any(field is not None for field in fields)


class Obstacle(_Model):
    file: InputPath = Field(
        description="a closed triangle mesh, PLY or OBJ, in scene units and the scene's axes (y up)"
    )


class World(_Model):
    obstacles: list[Obstacle] = Field(
        default_factory=list,
        max_length=16,
        description="solids the bubbles rise against (realistic mode): a rock overhang, a hull, a "
        "mask's edge, each `{file}`. A bubble that would pass into one stops at its surface "
        "and goes on along it, so it slides up a slope, leaves at the edge and gathers under an "
        "overhang; no bubble crosses one. Not rendered, but held out: a bubble behind one from "
        "the camera is not in the element there (whole pixels), and the plate, which shows the "
        "real one, is",
    )
    flow: Flow = Field(
        Flow(),
        description="the water's own motion (realistic mode), which carries the bubbles: they "
        "rise and zigzag relative to the water as in still water (their drag is the water's "
        "relative to them), and the water's motion over each step is added, exactly (a vortex "
        "turns them about its axis by its angle a step); `{uniform, vortex}`, both at once if "
        "given",
    )


class Mesh(_Model):
    profile_points: Integer = Field(
        45, ge=3, le=1000, description="rings between the two poles of a revolved bubble"
    )
    segments: Integer = Field(
        36,
        ge=3,
        le=1000,
        description="vertices per ring; the defaults give the paper's 1622 vertices and 3240 faces",
    )
    level_of_detail: Switch = Field(
        False, description="fewer triangles for bubbles under 64 pixels across on screen"
    )


def _check_apart(position: tuple[float, ...], target: tuple[float, ...]) -> None:
    """Refuse a position and target too close to give a direction in float32."""
    if math.dist(position, target) < MIN_LENGTH:
        raise ValueError(f"position and target must differ (by {MIN_LENGTH:g} or more)")


#: sensor width and height in mm of common cameras (`render.camera.filmback`), from their
#: makers' data sheets; the width sets the field of view
FILMBACKS: dict[str, tuple[float, float]] = {
    "full-frame": (36.0, 24.0),
    "super-35": (24.89, 18.66),  # 4-perf full aperture
    "alexa-mini-lf": (36.70, 25.54),  # open gate
    "alexa-35": (27.99, 19.22),  # open gate
    "micro-four-thirds": (17.3, 13.0),
}
Filmback = Literal["full-frame", "super-35", "alexa-mini-lf", "alexa-35", "micro-four-thirds"]
#: what a camera with neither `fov` nor `focal_length` sees, degrees across
DEFAULT_FOV = 40.0
#: where a camera with neither a place nor keys nor a track stands, and what it looks at
DEFAULT_POSITION = (0.0, 0.0, 14.0)
DEFAULT_TARGET = (0.0, 0.0, 0.0)
#: Euler orders a Nuke ``.chan`` file's rotations may be in (`render.camera.track_rotation_order`)
RotationOrder = Literal["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


class CameraKey(_Model):
    frame: Annotated[Integer, Field(ge=1, le=100_000)]
    position: Point3
    target: Point3
    roll: Annotated[Real, Field(ge=-360, le=360)] = 0.0
    focal_length: Annotated[Real, Field(gt=0, le=10_000)] | None = None
    focus_distance: Length | None = None

    @model_validator(mode="after")
    def _apart(self) -> CameraKey:
        _check_apart(self.position, self.target)
        return self


class Camera(_Model):
    fov: Real | None = Field(
        None,
        gt=1,
        lt=179,
        description="horizontal field of view, degrees; or give `focal_length`",
        json_schema_extra={"readme_default": f"{DEFAULT_FOV:g}"},
    )
    focal_length: Annotated[Real, Field(gt=0, le=10_000)] | None = Field(
        None,
        description="the lens' focal length, mm: the horizontal field of view is "
        "`2 atan(sensor_width / (2 focal_length))` (the sensor's width sets it, as Nuke's and "
        "USD's cameras do; the render's aspect ratio gives the height). Refused with `fov`",
    )
    sensor_width: Annotated[Real, Field(gt=0, le=1000)] | None = Field(
        None,
        description="the filmback's width, mm (with `focal_length`); or a `filmback`",
        json_schema_extra={"readme_default": "36"},
    )
    filmback: Filmback | None = Field(
        None,
        description="a common camera's sensor: `full-frame` (36 x 24 mm), `super-35` "
        "(24.89 x 18.66), `alexa-mini-lf` (36.70 x 25.54, open gate), `alexa-35` (27.99 x 19.22, "
        "open gate), `micro-four-thirds` (17.3 x 13.0); refused with `sensor_width`",
    )
    position: Point3 | None = Field(None, json_schema_extra={"readme_default": "[0, 0, 14]"})
    target: Point3 | None = Field(None, json_schema_extra={"readme_default": "[0, 0, 0]"})
    aperture: Extent | None = Field(
        None,
        description="depth of field: the radius of a thin lens, in scene units (`0`: a pinhole, "
        "everything sharp); or give `f_stop`. The plate stays as sharp as the footage it is; the "
        "bubbles, and what they refract, blur",
        json_schema_extra={"readme_default": "0"},
    )
    f_stop: Annotated[Real, Field(ge=0.5, le=1000)] | None = Field(
        None,
        description="depth of field from the lens' f-number N (with `focal_length`, the scene's "
        "or a USD track's): a lens "
        "radius of `focal_length / (2 N)`, in metres converted to scene units "
        "(`render.water.metres_per_unit`). Refused with `aperture`",
    )
    focus_distance: Length | None = Field(
        None,
        description="distance from the camera that is in focus, scene units",
        json_schema_extra={"readme_default": "(the target's)"},
    )
    keys: list[CameraKey] = Field(
        default_factory=list,
        max_length=100_000,
        description="an animated camera: `[{frame, position, target, roll, focal_length, "
        "focus_distance}, ...]`, at each "
        "key's `frame` standing at its `position`, looking at its `target` and turned by its "
        "`roll` about the view (degrees, 0 by default: up is +y; positive turns the camera's up "
        "towards its left, as Nuke's rotation about z does a camera looking along -z); between "
        "the keys a natural cubic spline through them (each coordinate, and the roll), held "
        "before the first key and after the last. A zoom: `focal_length` (mm, on the camera's "
        "`sensor_width` or `filmback`) on every key, none for the camera; a focus pull: "
        "`focus_distance` (scene units) on every key, none for the camera; both go between the "
        "keys by a monotone cubic (PCHIP: no overshoot past a key), and an `f_stop` gives each "
        "frame's lens radius from its focal length. Refused with `position`, `target` or `track`",
    )
    track: InputPath | None = Field(
        None,
        description="a matchmoved camera from a file: a USD stage (`.usd`, `.usda`, `.usdc`, "
        "`.usdz`) holding one `UsdGeom.Camera` (its transform, `focalLength`, "
        "`horizontalAperture`, `focusDistance` and `fStop` by time sample, the time codes being "
        "the shot's frames), or a Nuke `.chan` file (columns: frame, translation x y z, "
        "rotation x y z in degrees, vertical field of view in degrees). Both: y up, the camera "
        "looking along its -z. It must cover every frame (`frames.shot_start` on). Refused "
        "with `position`, `target`, `keys`",
    )
    track_metres_per_unit: Annotated[Real, Field(ge=1e-6, le=1e3)] | None = Field(
        None,
        description="metres per unit of the track's positions; the scene's own unit "
        "(`render.water.metres_per_unit`) converts them. Left out: a USD stage's "
        "`metersPerUnit`, and the scene's own unit for a `.chan` file",
    )
    track_rotation_order: RotationOrder = Field(
        "ZXY",
        description="the order a `.chan` file's rotations apply in, first to last about the "
        "fixed axes (Nuke's default `ZXY`: the matrix is Ry Rx Rz)",
    )

    @model_validator(mode="after")
    def _apart(self) -> Camera:
        given = {name for name, value in self if value not in (None, [])}
        placed = sorted(given & {"position", "target"})
        animated = [name for name in ("keys", "track") if name in given]
        if len(animated) > 1 or (animated and placed):
            raise ValueError(
                f"give one of position and target, keys or track, not {placed + animated}"
            )
        refused = [
            ("fov", "focal_length"),
            ("sensor_width", "filmback"),
            ("aperture", "f_stop"),
        ]
        for first, second in refused:
            if first in given and second in given:
                raise ValueError(f"give {first} or {second}, not both")
        keyed = {
            name
            for name in ("focal_length", "focus_distance")
            for key in self.keys
            if getattr(key, name) is not None
        }
        for name in sorted(keyed):
            if any(getattr(key, name) is None for key in self.keys):
                raise ValueError(f"keys: give {name} on every key or on none")
            held = sorted(given & ({"fov", name} if name == "focal_length" else {name}))
            if held:
                raise ValueError(f"give {name} on the keys or {held[0]} for the camera, not both")
        if "focus_distance" in keyed and not given & {"aperture", "f_stop"}:
            raise ValueError("keys: a focus pull needs a lens: give aperture or f_stop")
        if self.focal_length is None and "focal_length" not in keyed:
            for needs in ("sensor_width", "filmback"):
                if needs in given:
                    raise ValueError(f"{needs} needs a focal_length")
            if self.f_stop is not None and self.track is None:
                raise ValueError("f_stop needs a focal_length (or a track that gives one)")
        if self.keys:
            frames = [key.frame for key in self.keys]
            if frames != sorted(set(frames)):
                raise ValueError("keys must be in order of frame, one a frame")
        _check_apart(self.placed_position, self.placed_target)
        return self

    @property
    def placed_position(self) -> tuple[float, float, float]:
        """Where a camera without keys or a track stands: `position`, or on +z."""
        return self.position if self.position is not None else DEFAULT_POSITION

    @property
    def placed_target(self) -> tuple[float, float, float]:
        """What a camera without keys or a track looks at: `target`, or the origin."""
        return self.target if self.target is not None else DEFAULT_TARGET

    @property
    def lens_fov(self) -> float | None:
        """The horizontal field of view the scene gives (`fov`, or from `focal_length`), in
        degrees; None where a track's or the keys' own lens decides."""
        if self.focal_length is not None:
            return self.fov_of(self.focal_length)
        if self.fov is not None:
            return self.fov
        if self.keys and self.keys[0].focal_length is not None:
            return None  # each key's own
        return None if self.track else DEFAULT_FOV

    def fov_of(self, focal_length: float) -> float:
        """The horizontal field of view, degrees, of `focal_length` mm on this filmback."""
        return math.degrees(2 * math.atan(self.filmback_width / (2 * focal_length)))

    @property
    def filmback_width(self) -> float:
        """The sensor's width, mm: `sensor_width`, the `filmback`'s, or full frame's."""
        if self.sensor_width is not None:
            return self.sensor_width
        return FILMBACKS[self.filmback or "full-frame"][0]


class Environment(_Model):
    image: InputPath | None = Field(
        None,
        description="light for reflections and refraction: `daylight` (daylight under water, "
        '"Light" below: the sky and the sun through Snell\'s window, attenuated by '
        "`render.water.depth` of `render.water.type`, and the water's scattered light, in the "
        "plate's colours when there is a plate), the built-in underwater sky "
        "(`builtin:underwater`, and `daylight` over the built-in plate: the same daylight in the "
        "water type's own colour whatever the plate, as bright at the horizon as the built-in "
        "plate, turned by `rotation`), `plate` "
        "(light made from the "
        "plate itself: the plate behind the bubbles, a gradient of its colours elsewhere, "
        "brightest overhead in Snell's window, so swapping the plate alone relights the rims), "
        "or an equirectangular image. "
        "`plate`, and `daylight` over a plate, are laid out from the camera's view and take no "
        "`rotation`",
        json_schema_extra={"readme_mode_default": "environment"},
    )
    rotation: Real = Field(0.0, ge=-360, le=360, description="degrees about the vertical axis")
    intensity: Intensity = Field(1.0, description="multiplies the environment")
    sun_elevation: Annotated[Real, Field(gt=0, le=90)] = Field(
        60.0,
        description="`daylight` and `builtin:underwater`: the sun's height above the horizon in "
        "air, degrees (over 0, at most 90); under water it shows refracted towards the zenith (30 "
        "degrees in air is 40.5 from the zenith)",
    )
    sun_azimuth: Annotated[Real, Field(ge=-360, le=360)] = Field(
        30.0,
        description="`daylight` and `builtin:underwater`: the sun's direction about the vertical, "
        "degrees from -z (ahead of a camera looking along -z) towards +x",
    )
    sun_from_plate: Switch = Field(
        False,
        description="`daylight` and `builtin:underwater`: take the sun's azimuth from the plate's "
        "brightest region (and its elevation too where that region lies inside Snell's window), "
        "instead of `sun_azimuth` and `sun_elevation`",
    )
    sky_brightness: Intensity = Field(
        1.0,
        description="`daylight` and `builtin:underwater`: multiplies the window and the sun "
        "against the water's scattered light (the plate's, with a plate)",
    )


DELTA_LIGHTS = ("point", "directional", "spot")
Colour = tuple[Intensity, Intensity, Intensity]


class Light(_Model):
    type: str = Field(description="disc or rectangle: an area light")
    position: Point3
    target: Point3 = (0.0, 0.0, 0.0)
    size: Length = Field(1.0, description="radius of a disc, half the side of a rectangle")
    color: Colour = (1.0, 0.97, 0.9)
    intensity: Intensity = 10.0

    @model_validator(mode="after")
    def _area_light(self) -> Light:
        if self.type in DELTA_LIGHTS:
            raise ValueError(
                f"a {self.type} light is a delta light, and smooth dielectric bubbles lit only by "
                "delta lights render black in Mitsuba (they can never be seen through or in the "
                "bubbles): use type disc or rectangle (an area light), or the environment"
            )
        if self.type not in ("disc", "rectangle"):
            raise ValueError(
                f"{quoted(self.type)} is not a valid option, must be one of 'disc', 'rectangle'"
            )
        _check_apart(self.position, self.target)
        return self


class Water(_Model):
    absorption: Switch = Field(
        False,
        description="light is absorbed in the water around the bubbles (Pope and Fry: 0.34, "
        "0.0325, 0.0114 per metre at 650, 510, 475 nm); the plate is emitted brighter by the "
        "inverse of its own path's absorption, so that it still shows as itself",
    )
    metres_per_unit: Annotated[Real, Field(ge=1e-6, le=1e3)] | None = Field(
        None,
        description="the scene's scale for the absorption; realistic mode is in metres already",
        json_schema_extra={"readme_mode_default": "metres_per_unit"},
    )
    depth: Annotated[Real, Field(ge=0, le=200)] = Field(
        2.0,
        description="`daylight` and `builtin:underwater`: metres of water between the surface and "
        "the bubbles (0 to 200), which daylight crosses on its way down",
    )
    type: WaterType | None = Field(
        None,
        description="`daylight` and `builtin:underwater`: Jerlov's water type, `I`, `IA`, `IB`, "
        "`II`, `III` (oceanic, clearest first) or `1C`, `3C`, `5C`, `7C`, `9C` (coastal, murkiest "
        "last): its diffuse attenuation per colour (Jerlov, Marine Optics, 1976, Table XXVII, at "
        "611, 549 and 464 nm)",
        json_schema_extra={"readme_mode_default": "water_type"},
    )
    attenuation: tuple[Intensity, Intensity, Intensity] | None = Field(
        None,
        description="`daylight` and `builtin:underwater`: the water's own diffuse attenuation per "
        "metre in red, green and blue (measured K_d), instead of a `type`",
    )

    @model_validator(mode="after")
    def _one_water(self) -> Water:
        if self.type is not None and self.attenuation is not None:
            raise ValueError("give a water type or its attenuation, not both")
        return self


class MotionBlur(_Model):
    shutter: Fraction | None = Field(
        None,
        description="how long the shutter is open, as a fraction of the frame interval: `0.5` is a "
        "180-degree shutter, `0` no motion blur. The shutter is centred on the frame. At 24 fps a "
        "2 mm bubble rising at 29 cm/s travels six diameters a frame: real footage of it is "
        "blurred",
        json_schema_extra={"readme_mode_default": "shutter"},
    )
    steps: Integer = Field(
        8,
        ge=1,
        le=64,
        description="sub-frame states across the shutter: each moves every bubble to its place at "
        "that time, on the smooth curve through where the simulation put it at the previous frame, "
        "this one and the next, its shape changed towards the previous or the next frame's, and "
        "renders an equal share of the samples. In the JIT variants "
        "each sample also takes its own time within its state's share of the shutter (its ray "
        "follows the bubble it sees), so a highlight draws a continuous streak even with one step; "
        "more steps follow a curving path more closely. The JIT variants lay every state's "
        "bubbles apart in one mesh and trace them all in one kernel launch over one build of its "
        "ray-tracing structure, which takes every state's triangles: a step costs its share of "
        "that build (see `mesh.level_of_detail`). The scalar variant renders each state at its "
        "own time only: give it about one step per two pixels of travel",
    )


class BackgroundFraming(_Model):
    offset: tuple[Annotated[Real, Field(ge=-1, le=1)], Annotated[Real, Field(ge=-1, le=1)]] = Field(
        (0.0, 0.0),
        description="which part of a plate of another aspect ratio the view shows: where the crop "
        "sits in the room the plate leaves it, across and up, from `-1` (left, bottom edge) "
        "through `0` (centred) to `1` (right, top edge). A portrait plate in a landscape view: "
        "`[0, 1]` keeps its top, `[0, -1]` its bottom",
    )
    scale: Real = Field(
        1.0,
        ge=1,
        le=100,
        description="`1`: the largest crop of the view's aspect; `2` zooms in to half its width "
        "and height (1 to 100)",
    )


class Render(_Model):
    resolution: tuple[
        Annotated[Integer, Field(ge=8, le=16384)], Annotated[Integer, Field(ge=8, le=16384)]
    ] = Field((640, 360), description="width and height in pixels")
    spp: Integer = Field(
        64,
        ge=1,
        le=1 << 20,
        description="samples per pixel of a frame, shared between its sub-frame states "
        "(`render.motion_blur`) in equal shares, rounded up, in the pixels a bubble can reach "
        '(all others are the plate: see "Where the time goes"; a pixel that a state\'s bubbles '
        "cannot reach takes no samples of that state: it sees the plate then); in every "
        "variant the `multijitter` sampler rounds a state's share up to a product of two "
        "near-equal numbers (32: 5 x 7 = 35): the EXR header's `spp` is what was rendered",
    )
    noise: Real | None = Field(
        None,
        gt=0,
        le=1,
        description="adaptive sampling (JIT variants): each pixel's target noise, the standard "
        "error of its mean luminance relative to the luminance (absolute under 0.05), e.g. `0.02`. "
        "A pixel takes rounds of 32 stratified samples, at least 2, until the spread of its rounds "
        "says it is there, or it has `render.spp` (which needs to be 64 or more in each motion "
        "blur state: with fewer every pixel takes them all, and the run says so). Deterministic: a "
        "frame re-renders identically. The default scene sets `0.03` (at most 128): its pixels "
        "take about 70 samples on average, more at the edges and the sun's glints where the noise "
        "is: RMSE 0.029, 0.016 and 0.022 on frames 1, 26 and 48 against a fixed 64 spp's 0.042, "
        "0.026 and 0.021, in 1.07-1.18x its time (`benchmarks/rendering.py`)",
    )
    max_depth: Integer = Field(
        17,
        ge=2,
        le=256,
        description="longest light path, the emitter hit included (16 bounces); total internal "
        "reflection needs depth",
    )
    variant: Variant = Field(
        "auto", description="`auto`, `scalar_rgb`, `llvm_ad_rgb` or `cuda_ad_rgb`"
    )
    sampler: Literal["independent", "multijitter"] = Field(
        "multijitter",
        description="`independent` or `multijitter` (correlated multi-jittered, Kensler 2013: "
        "stratified in every dimension); each pixel's samples depend on the seed and the pixel "
        "only. Measured on the default scene (`benchmarks/rendering.py`), `multijitter` reaches a "
        "given noise in about an eighth of the time of `independent` (0.22 s against 1.63 s on "
        "frame 26: the noise the tracer leaves is at edges, which stratified positions resolve)",
    )
    background: InputPath = Field(
        BUILTIN_BACKGROUND,
        description="the plate: `builtin:underwater` (generated, the same display values "
        "everywhere) or any image OpenImageIO reads (PNG, JPEG, EXR, HDR; 8-bit files are taken "
        "as display-referred, linearised through the inverse of the PNG's display transform, "
        "`output.display`, so that the PNG shows them as they were; float files as linear); "
        "cropped to the render's aspect ratio as `render.background_framing` "
        "says. Directly seen pixels are the plate itself. A plate sequence is a name with the "
        "frame number as `####` or `%04d` (`plates/shot.####.exr`), numbered in the shot's frames "
        "(`frames.shot_start`): each frame renders over its own plate, and light made from the "
        "plate follows it; every frame's plate is checked (there, readable, one size) before "
        "anything renders",
    )
    background_distance: Length | None = Field(
        None,
        description="how far behind the camera target the plate stands, scene units; refraction "
        "shows it. Realistic mode is in metres: a tank's back wall half a metre behind the bubbles",
        json_schema_extra={"readme_mode_default": "plate_distance"},
    )
    background_framing: BackgroundFraming = BackgroundFraming()
    overscan: Annotated[Integer, Field(ge=0, le=4096)] = Field(
        0,
        description="pixels rendered beyond the plate's frame on each side, the field of view "
        "widened to match, so that the element can be distorted to the plate's lens: the EXR's "
        "display window stays the plate's frame, `render.resolution`, and its data window "
        "reaches into the overscan (as Nuke reads it); the PNG shows the plate's frame. The "
        "plate's edge pixels stand in for it beyond its frame",
    )
    camera: Camera | None = Field(
        None,
        description="`{fov, position, target, aperture, focus_distance}`: horizontal field of view "
        "in degrees (default 40), camera position, the point it looks at (up is +y); the rows "
        "below give a real lens, an animated camera (`keys`) or a matchmoved one (`track`). Left "
        "out: the camera looks along -z at the region the bubbles cover over the rendered frames, "
        "from as far as it takes to show it all at the plate's aspect, with a tenth to spare on "
        "each side",
        json_schema_extra={
            "readme_default": "(framing)",
            "readme_field_rows": [
                "focal_length",
                "sensor_width",
                "filmback",
                "aperture",
                "f_stop",
                "focus_distance",
                "keys",
                "track",
                "track_metres_per_unit",
                "track_rotation_order",
            ],
        },
    )
    environment: Environment = Environment()
    lights: list[Light] = Field(
        default_factory=list,
        description="area lights, each `{type: disc | rectangle, position, target, size, color, "
        "intensity}` (a soft disc above stands for the sun); `size` is the disc's radius or half "
        "the rectangle's side. `point`, `directional` and `spot` are refused: a smooth dielectric "
        "lit only by delta lights renders black in Mitsuba",
    )
    exposure: Real = Field(
        0.0,
        ge=-MAX_EXPOSURE,
        le=MAX_EXPOSURE,
        description="stops on the environment and the lights (not on the plate, which is footage)",
    )
    roughness: Fraction = Field(
        0.0,
        description="bubble surface roughness (GGX alpha); 0 is a smooth dielectric, air inside, "
        "water outside",
    )
    water: Water = Water()
    motion_blur: MotionBlur = MotionBlur()
    denoise: Switch = Field(
        False,
        description="Intel Open Image Denoise (pyoidn, CPU) on the beauty before compositing, for "
        "quick low-spp looks; needs `.venv/bin/pip install '.[denoise]'` (`./setup.sh --dev` "
        "installs it)",
    )


#: the largest radial-tangential coefficient taken: lenses have |k1| well under 1
MAX_DISTORTION = 10.0
Coefficient = Annotated[Real, Field(ge=-MAX_DISTORTION, le=MAX_DISTORTION)]


class Distortion(_Model):
    stmap: InputPath | None = Field(
        None,
        description="an STMap that distorts, as Nuke's LensDistortion writes one (u and v in red "
        "and green: for each pixel of the plate's frame, where its light is in the undistorted "
        "frame, 0-1 across it, v up; outside 0-1 reaches into `render.overscan`), of the size "
        "`render.resolution`; or the coefficients",
    )
    k1: Coefficient = Field(
        0.0,
        description="the radial-tangential (Brown-Conrady) model as OpenCV writes it: radial "
        "`k1`, `k2`, `k3` and tangential `p1`, `p2`, on the image plane at unit focal length "
        "about the frame's centre, x right and y down (the camera's focal length in pixels "
        "scales it); a model that folds the frame over itself is refused",
        json_schema_extra={"readme_also": ["k2", "k3", "p1", "p2"]},
    )
    k2: Coefficient = 0.0
    k3: Coefficient = 0.0
    p1: Coefficient = 0.0
    p2: Coefficient = 0.0

    @model_validator(mode="after")
    def _one_kind(self) -> Distortion:
        given = [name for name in ("k1", "k2", "k3", "p1", "p2") if getattr(self, name)]
        if self.stmap is not None and given:
            raise ValueError(f"give an stmap or coefficients, not both (stmap and {given[0]})")
        if self.stmap is None and not given:
            raise ValueError("give an stmap or some coefficient (k1, k2, k3, p1, p2)")
        return self

    @property
    def coefficients(self) -> tuple[float, float, float, float, float]:
        return self.k1, self.k2, self.k3, self.p1, self.p2


class Output(_Model):
    directory: Annotated[str, Field(min_length=1), AfterValidator(_output_directory)] = Field(
        "renders", description="where the frames go (no control characters)"
    )
    name: Annotated[str, Field(min_length=1), AfterValidator(_output_name)] = Field(
        "bubbles.####",
        description="file name template without extension, inside `output.directory`: `####` or "
        "`%04d`; relative, without `..`, empty components, a leading `~` or control characters; "
        "each component at most 255 bytes, a file name with its frame number and extension at most "
        "200 bytes",
    )
    formats: list[Literal["exr", "png"]] = Field(
        ["exr", "png"], min_length=1, description="which images to write"
    )
    meshes: Switch = Field(True, description="also write `meshes/frame.####.ply`")
    compression: Literal["zip", "piz"] = Field(
        "zip", description="EXR compression: `zip` or `piz` (lossless)"
    )
    display: str | None = Field(
        None,
        description="how the PNG shows the scene-linear render: `clip` (the plain sRGB curve, each "
        "channel clipped at 1) or an OpenColorIO display and view (for example `sRGB - Display` "
        "and `ACES 2.0 - SDR 100 nits (Rec.709)`, whose highlights roll off towards white), from "
        "the config `$OCIO` names, else OpenImageIO's built-in one; the render is `Linear Rec.709 "
        "(sRGB)` (`ACEScg` with `output.colorspace: acescg`). The EXR stays scene-linear",
        json_schema_extra={
            "readme_default": "`clip` (paper); `sRGB - Display` and `ACES 2.0 - SDR 100 nits "
            "(Rec.709)` (realistic)",
            "readme_also": ["view"],
        },
    )
    view: str | None = Field(
        None,
        description="OpenColorIO view for the PNG",
        json_schema_extra={"readme_mode_default": "view"},
    )
    png_alpha: Switch = Field(
        False,
        description="write the bubble element with unassociated alpha (the coverage) to the PNG "
        "instead of the composite",
    )
    colorspace: Literal["rec709", "acescg"] = Field(
        "rec709",
        description="the working colour space of the render and the EXR: `rec709` (linear Rec.709) "
        "or `acescg` (ACEScg). With `acescg` the plate and the environment are converted into "
        "ACEScg on the way in, through OpenColorIO with the config `$OCIO` names (it must name "
        "`ACEScg` and a linear Rec.709 space, as the ACES and CG configs do), else OpenImageIO's "
        "built-in one (OpenColorIO's CG config); the PNG is converted for display. Water "
        "absorption (`render.water`) stays in the numbers given",
    )
    usd: Switch = Field(
        False,
        description="also write `bubbles.usd`, one USD stage of the sequence's meshes (see "
        "Outputs); needs `usd-core`: `.venv/bin/pip install 'bubble-render[usd]'` (the test set-up "
        "installs it)",
    )

    distortion: Distortion | None = Field(
        None,
        description="`{stmap}` or `{k1, k2, k3, p1, p2}`: the plate's lens. A plate file is "
        "laid out undistorted behind the bubbles (so they refract the scene as the pinhole sees "
        "it) and under the undistorted PNG; each frame is also written distorted as the lens "
        "distorts, into `distorted/` of `output.directory` (the EXR with every pass distorted "
        "alike, colours and vectors blended between pixels, identifiers and depths taken from "
        "the nearest; the PNG over the plate as filmed). Give `render.overscan` for what a "
        "barrel distortion pulls in from beyond the frame",
        json_schema_extra={"readme_field_rows": ["stmap", "k1"]},
    )

    @model_validator(mode="after")
    def _display_and_view(self) -> Output:
        if self.display == PLAIN_DISPLAY and self.view is not None:
            raise ValueError(f"display {PLAIN_DISPLAY!r} is the plain sRGB curve: leave view out")
        if self.display not in (None, PLAIN_DISPLAY) and self.view is None:
            raise ValueError("an OpenColorIO display needs a view: give both display and view")
        if self.display is None and self.view is not None:
            raise ValueError("a view needs its OpenColorIO display: give both display and view")
        return self


class Scene(_Model):
    version: Annotated[Literal[1], BeforeValidator(_not_boolean)] = Field(description="`1`")
    seed: Integer = Field(
        0,
        ge=0,
        lt=2**63,
        description="seed of the simulation's one random generator; render noise is seeded from it "
        "and the frame number, so any frame re-renders identically",
    )
    frames: Frames = Frames()
    bubbles: Bubbles
    simulation: Simulation = Simulation()
    world: World = World()
    mesh: Mesh = Mesh()
    render: Render = Render()
    output: Output = Output()
    # set by load_scene, refused as a key of the file: no row in README's table
    source: Path | None = Field(None, exclude=True, description="the file it was read from")
    # where errors found after reading point (`locate`, `where`)
    _origin: str = PrivateAttr("")
    _places: dict[tuple[str | int, ...], tuple[int, int]] = PrivateAttr(default_factory=dict)
    _overridden: dict[tuple[str | int, ...], str] = PrivateAttr(default_factory=dict)

    @property
    def background_distance(self) -> float:
        """`render.background_distance`, or the mode's default."""
        given = self.render.background_distance
        return given if given is not None else MODE_DEFAULTS[self.simulation.mode].plate_distance

    @property
    def metres_per_unit(self) -> float:
        """`render.water.metres_per_unit`, or the mode's default."""
        given = self.render.water.metres_per_unit
        return given if given is not None else MODE_DEFAULTS[self.simulation.mode].metres_per_unit

    @property
    def shutter(self) -> float:
        """`render.motion_blur.shutter`, or the mode's default."""
        given = self.render.motion_blur.shutter
        return given if given is not None else MODE_DEFAULTS[self.simulation.mode].shutter

    @property
    def water_type(self) -> str:
        """`render.water.type`, or the mode's default (unused where `attenuation` is given)."""
        given = self.render.water.type
        return given if given is not None else MODE_DEFAULTS[self.simulation.mode].water_type

    @property
    def environment_image(self) -> str:
        """`render.environment.image`, or the mode's default."""
        given = self.render.environment.image
        return given if given is not None else MODE_DEFAULTS[self.simulation.mode].environment

    @property
    def display_transform(self) -> tuple[str, str] | None:
        """The OpenColorIO (display, view) of the PNG (`output.display` and `output.view`, or
        the mode's default), or None for the plain sRGB curve."""
        output = self.output
        if output.display is None:
            defaults = MODE_DEFAULTS[self.simulation.mode]
            display, view = defaults.display, defaults.view
        else:
            display, view = output.display, output.view
        if display == PLAIN_DISPLAY or view is None:
            return None
        return display, view

    @property
    def canvas_size(self) -> tuple[int, int]:
        """Width and height of what renders: `render.resolution` and `render.overscan` on each
        side."""
        width, height = self.render.resolution
        margin = 2 * self.render.overscan
        return width + margin, height + margin

    @property
    def source_name(self) -> str:
        """The scene file's path as errors name it ('' for a scene not read from a file)."""
        return "" if self.source is None else str(self.source)

    def locate(self, origin: str, places: dict[tuple[str | int, ...], tuple[int, int]]) -> None:
        """Keep where the scene came from, for errors found after it was read (`where`): the
        name errors give it (its file) and the line and column of each key the file holds
        (`scene_file.parse_scene`)."""
        self._origin, self._places = origin, places

    def locate_overrides(self, base: Scene, keys: set[tuple[str, ...]], where: str) -> None:
        """Keep `base`'s places (`locate`), the `keys` (paths of keys) that `where` overrode in
        it excepted: errors name `where` for those and for any key below them."""
        self._origin, self._places = base._origin, base._places
        self._overridden = {**base._overridden, **dict.fromkeys(keys, where)}

    def where(self, loc: tuple[str | int, ...]) -> tuple[str, int, int]:
        """What errors name as the source of `loc` (a key's path) and its line and column in
        the scene file: the deepest part of `loc` that the file holds, (0, 0) with no file; for
        an overridden key, what overrode it, (0, 0)."""
        for depth in range(len(loc), 0, -1):
            if loc[:depth] in self._overridden:
                return (self._overridden[loc[:depth]], 0, 0)
        for depth in range(len(loc), 0, -1):
            if loc[:depth] in self._places:
                return (self._origin, *self._places[loc[:depth]])
        return (self._origin, 1, 1) if self._places else (self._origin, 0, 0)

    def shot_frame(self, frame: int) -> int:
        """The shot's number of `frame` (`frames.shot_start` for frame 1)."""
        return frame - 1 + self.frames.shot_start

    def plate_file(self, frame: int) -> Path:
        """The plate file of `frame`: `render.background` resolved, its frame number put in
        when it names a sequence (not for the built-in plate)."""
        background = self.render.background
        if has_frame_number(background):
            background = expand_template(background, self.shot_frame(frame))
        return self.resolve_input(background)

    def resolve_input(self, path: str) -> Path:
        """An input path as written in the scene (``~`` expanded), resolved against the scene
        file's folder."""
        base = self.source.parent if self.source is not None else Path.cwd()
        return base / Path(path).expanduser()
