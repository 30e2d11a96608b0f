"""The stages of a run (``--stage``), the one place that knows them (`STAGES`), and what a stage
reports of each frame it finishes (`FrameDone`).

``sim`` simulates and writes ``sim/frame.####.json``; ``render`` renders from those files
without simulating; ``all`` does both; ``keyframes`` draws the requested frames' contours into
``keyframes.png``; ``preview`` makes the review of the rendered frames. The last two write one
set of files for the whole run, made here.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bubble_render.errors import SceneError
from bubble_render.frame_states import simulated
from bubble_render.manifest import read_manifest
from bubble_render.output import KEYFRAMES_FILE, PREVIEW, frame_paths
from bubble_render.scene import Scene

if TYPE_CHECKING:
    from bubble_render.render.passes import FrameImages

__all__ = [
    "KEYFRAMES",
    "STAGES",
    "FrameDone",
    "Stage",
    "keyframe_frames",
    "simulation_stage",
    "stage_named",
]


@dataclass(frozen=True)
class Stage:
    """What a stage of a run does: the one place that knows the stages (`STAGES`)."""

    name: str
    #: it renders frames: it needs a Mitsuba variant, writes the images, the manifest and the
    #: USD stage, and skips the frames the manifest has whole
    renders: bool = False
    #: it writes the simulation files
    records: bool = False
    #: it renders from the simulation files instead of simulating
    reads_records: bool = False
    #: the files it writes for all its frames (relative to the output folder), if it writes
    #: no files per frame, and what writes them from the scene and the frames
    run_files: tuple[str, ...] = ()
    writes_run: Callable[[Scene, list[int]], Generator[FrameDone]] | None = None
    #: what it checks of its own inputs, before anything is written (`preflight`)
    checks_inputs: Callable[[Scene, list[int]], None] | None = None
    #: with no frames asked for, it takes the key frames rather than the whole sequence
    keyframes_by_default: bool = False

    def __post_init__(self):
        if bool(self.run_files) != (self.writes_run is not None):
            raise ValueError(f"stage {self.name!r}: run_files and writes_run go together")
        if self.writes_run is None and not (self.renders or self.records):
            raise ValueError(f"stage {self.name!r} writes nothing")

    @property
    def whole_run(self) -> bool:
        """Whether it writes one set of files for all its frames."""
        return self.writes_run is not None

    def default_frames(self, scene: Scene) -> list[int]:
        """The frames it takes when none are asked for."""
        if self.keyframes_by_default:
            return keyframe_frames(scene)
        return list(range(1, scene.frames.count + 1))


#: key frames drawn when none are asked for, as in the paper's figures
KEYFRAMES = 10


@dataclass(frozen=True)
class FrameDone:
    """A finished frame: its number, the wall seconds it took, and the files it wrote.

    `seconds` is the wall time since the previous frame was done. `timings` gives the seconds of
    a rendered frame's stages, which overlap: ``mesh`` (revolve, clean, check), ``render``
    (the geometry update and Mitsuba), ``mitsuba`` (the ``mi.render`` call alone) and ``write``
    (denoise, layers, images and meshes).
    """

    frame: int
    seconds: float
    bubbles: int
    paths: tuple[Path, ...]
    timings: dict[str, float] = field(default_factory=dict)
    #: the manifest had the frame whole already: nothing was rendered (``bubbles`` is 0)
    skipped: bool = False
    #: its pixels, where the frame was rendered into memory (`Prepared.images`) instead of files
    images: FrameImages | None = None


def keyframe_frames(scene: Scene) -> list[int]:
    """`KEYFRAMES` frames spread evenly over the sequence, the first and the last included."""
    count = scene.frames.count
    return sorted({round(float(f)) for f in np.linspace(1, count, min(KEYFRAMES, count))})


def simulation_stage(scene: Scene, source) -> Generator[FrameDone]:
    start = time.perf_counter()
    for frame, bubbles, _ in source:
        path = frame_paths(scene, frame)["sim"]
        yield FrameDone(frame, time.perf_counter() - start, len(bubbles), (path,))
        start = time.perf_counter()


def _keyframes(scene: Scene, frames: list[int]) -> Generator[FrameDone]:
    start = time.perf_counter()
    path = Path(scene.output.directory) / KEYFRAMES_FILE
    count = _draw_keyframes(scene, frames, path)
    yield FrameDone(frames[-1], time.perf_counter() - start, count, (path,))


def _draw_keyframes(scene: Scene, frames: list[int], path: Path) -> int:
    """The contours of `frames` (simulated) drawn into `path`; the bubbles of the last."""
    from bubble_render.render.keyframes import draw_keyframes
    from bubble_render.sim import bspline

    contours = [bspline.dense(b.control_points, 4) for _, b, _ in simulated(scene, frames)]
    draw_keyframes(contours, path)
    return len(contours[-1])


def _preview(scene: Scene, frames: list[int]) -> Generator[FrameDone]:
    """The review of the rendered `frames` (those whose PNG is there): movie, contact sheet,
    key frames' contours and the page that shows them with the timings and EXR headers."""
    from bubble_render.render import preview

    start = time.perf_counter()
    directory = Path(scene.output.directory)
    present = _previewed(scene, frames)
    images = {frame: preview.read_display(frame_paths(scene, frame)["png"]) for frame in present}
    paths = {name: directory / relative for name, relative in PREVIEW.items()}
    preview.write_movie(paths["movie"], [images[frame] for frame in present], scene.frames.fps)
    sheet = preview.contact_sheet([images[frame] for frame in preview.spread(present)])
    preview.write_display_png(paths["sheet"], sheet)
    _draw_keyframes(scene, keyframe_frames(scene), paths["keyframes"])
    entries = read_manifest(directory)
    seconds = {frame: entries[frame]["seconds"] for frame in present if frame in entries}
    exrs = {frame: frame_paths(scene, frame).get("exr") for frame in present}
    headers = {
        frame: preview.exr_header(exr) for frame, exr in exrs.items() if exr and exr.is_file()
    }
    name = scene.source.name if scene.source else "scene"
    title = f"bubble-render: {name}, frames {present[0]}-{present[-1]}"
    file_names = {key: Path(relative).name for key, relative in PREVIEW.items()}
    preview.review_page(
        paths["page"],
        title,
        file_names["movie"],
        file_names["sheet"],
        file_names["keyframes"],
        seconds,
        headers,
    )
    yield FrameDone(present[-1], time.perf_counter() - start, 0, tuple(paths.values()))


def _previewed(scene: Scene, frames: list[int]) -> list[int]:
    """The frames of `frames` whose PNG is there."""
    return [frame for frame in frames if frame_paths(scene, frame)["png"].is_file()]


def _check_preview(scene: Scene, frames: list[int]) -> None:
    """Refuse a preview of a scene that writes no PNG, of frames none of which is rendered, or
    of a PNG frame that is damaged or of another size: before the first file of the review."""
    from bubble_render.preflight import image_problem

    if "png" not in scene.output.formats:
        raise SceneError(
            "--stage preview shows the PNG frames, and the scene writes none: add png",
            source=scene.source_name,
            key="output.formats",
        )
    present = _previewed(scene, frames)
    if not present:
        raise SceneError(
            "no rendered PNG frames to preview among those asked for: render them first",
            source="command line",
            key="--frames",
        )
    for frame in present:
        png = frame_paths(scene, frame)["png"]
        problem = image_problem(png) or _size_problem(png, scene.render.resolution)
        if problem:
            raise SceneError(
                f"frame {frame}'s PNG: {problem}: render it again (--overwrite)",
                source="command line",
                key="--frames",
            )


def _size_problem(path: Path, size: tuple[int, int]) -> str:
    """Why the image at `path` (one `image_problem` passed) is not a frame of `size`, or ''."""
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(str(path))
    assert image is not None, "image_problem opened it"
    spec = image.spec()
    image.close()
    if (spec.width, spec.height) != tuple(size):
        return f"{spec.width}x{spec.height} pixels, the scene renders {size[0]}x{size[1]}"
    return ""


#: the stages by name (``--stage``)
STAGES = {
    stage.name: stage
    for stage in (
        Stage("all", renders=True, records=True),
        Stage("sim", records=True),
        Stage("render", renders=True, reads_records=True),
        Stage(
            "keyframes",
            run_files=(KEYFRAMES_FILE,),
            writes_run=_keyframes,
            keyframes_by_default=True,
        ),
        Stage(
            "preview",
            run_files=tuple(PREVIEW.values()),
            writes_run=_preview,
            checks_inputs=_check_preview,
        ),
    )
}


def stage_named(stage: str) -> Stage:
    """The stage of that name."""
    if stage not in STAGES:
        raise ValueError(f"{stage!r} is not a valid option, must be one of {', '.join(STAGES)}")
    return STAGES[stage]
