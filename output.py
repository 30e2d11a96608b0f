"""Where a run's files go, and what a frame's EXR holds: its layers and its header.

`frame_paths` names every file of a frame (the images, the meshes, the simulation), `usd_path`
the sequence's USD stage, `PREVIEW` the review's files; `write_frame` writes a rendered frame's
files: its EXR (the element, every pass, the standard and Cryptomatte header attributes and
bubble-render's own, and the data window), its PNG, their distorted copies and its meshes.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bubble_render import __version__
from bubble_render.files import staged_path
from bubble_render.frames import expand_template
from bubble_render.hashes import render_hash, scene_hash
from bubble_render.manifest import commit
from bubble_render.scene import Scene

if TYPE_CHECKING:
    from bubble_render.render.frame_render import FrameRender
    from bubble_render.render.images import StillBackdrop

__all__ = [
    "KEYFRAMES_FILE",
    "PREVIEW",
    "RenderedFrame",
    "frame_files",
    "frame_paths",
    "usd_path",
    "write_frame",
]


#: the folder of `output.directory` that a distorted frame's files go into
DISTORTED = "distorted"


def frame_paths(scene: Scene, frame: int) -> dict[str, Path]:
    """Where a frame's files go: one per output format (and ``distorted exr`` and ``distorted
    png`` with `output.distortion`), ``mesh`` when meshes are kept, ``sim``."""
    directory = Path(scene.output.directory)
    name = expand_template(scene.output.name, frame)
    paths: dict[str, Path] = {fmt: directory / f"{name}.{fmt}" for fmt in scene.output.formats}
    if scene.output.distortion is not None:
        for fmt in scene.output.formats:
            paths[f"distorted {fmt}"] = directory / DISTORTED / f"{name}.{fmt}"
    if scene.output.meshes:
        paths["mesh"] = directory / "meshes" / f"frame.{frame:04d}.ply"
    paths["sim"] = directory / "sim" / f"frame.{frame:04d}.json"
    return paths


def usd_path(scene: Scene) -> Path:
    """Where `output.usd` writes the sequence's stage: `output.name` without its frame
    number, ``.usd`` (``bubbles.usd`` where the name is the number alone), in its folder."""
    folder, _, stem = re.sub(r"[._-]?(#+|%0?\d*d)", "", scene.output.name).rpartition("/")
    return Path(scene.output.directory) / folder / f"{stem or 'bubbles'}.usd"


def frame_files(scene: Scene, frame: int) -> dict[str, Path]:
    """The files a rendered frame is made of (its manifest entry lists them)."""
    return {key: path for key, path in frame_paths(scene, frame).items() if key != "sim"}


#: the layers a distorted EXR takes from the nearest pixel: identifiers, depths (a blend of a
#: bubble's and the plate's would be a depth where nothing is) and the STMap pass (0 where no
#: path reached the plate, which a blend would take for a place on it)
NEAREST_LAYERS = ("Z", "depth.Z", "particleid", "stmap.u", "stmap.v", "stmapblur.size")


@dataclass(frozen=True)
class RenderedFrame:
    """A frame the renderer is done with, for the writer: what its files are made from."""

    scene: Scene
    frame: int
    #: the live bubbles
    count: int
    meshes: list
    result: FrameRender
    #: (h, w, 3) the plate as the camera sees it, in the working colour space
    plate: np.ndarray
    seed: int
    variant: str
    #: the seconds of its stages so far
    timings: dict[str, float]
    #: where each pixel of the distorted frame takes its light from (`Shot.distortion_source`)
    distortion: np.ndarray | None = None
    #: (h, w, 3) with a distortion, the plate as filmed (`Shot.filmed_plate`)
    filmed_plate: np.ndarray | None = None
    #: a still plate's display encoding, kept from frame to frame of a run
    backdrop: StillBackdrop | None = None
    #: (h - 2 overscan, w - 2 overscan, 3) a plate sequence's frame's plate through the PNG's
    #: display transform, where its palette made it (`FrameInputs.shown`)
    plate_shown: np.ndarray | None = None


def write_frame(job: RenderedFrame) -> tuple[tuple[Path, ...], dict[str, float]]:
    """Write one frame's files (`frame_files`: its EXR, PNG, their distorted copies and its
    meshes), committed together with its manifest entry (`manifest.commit`); the files, and the
    job's timings with the seconds the writing took (``write``).

    Raises
    ------
    RenderError
        A frame with non-finite pixels (`passes.frame_images`): nothing is written for it.
    """
    from bubble_render.render.distortion import distorted
    from bubble_render.render.images import inside_overscan, over, write_png
    from bubble_render.render.passes import frame_images
    from bubble_render.sim.ply import write_ply

    scene, frame, result = job.scene, job.frame, job.result
    start = time.perf_counter()
    output = scene.output
    images = frame_images(scene, frame, result, job.plate)
    files = frame_files(scene, frame)
    margin = scene.render.overscan
    staged = {}
    try:
        for path in files.values():
            staged[path] = staged_path(path)
        if "mesh" in files:
            write_ply(staged[files["mesh"]], job.meshes)
        for prefix, distortion in (("", None), ("distorted ", job.distortion)):
            if f"{prefix}exr" in files:
                attributes = {"seed": job.seed, "variant": job.variant}
                path = staged[files[f"{prefix}exr"]]
                _write_exr(path, scene, images, result.bubble_ids, attributes, distortion)
            if f"{prefix}png" in files:
                element = images.element
                if distortion is None:  # the plate's frame of the canvas
                    seen = inside_overscan(element, margin)
                else:
                    seen = distorted(element, distortion)
                alpha: np.ndarray | None = None
                if output.png_alpha:  # the element with its unassociated alpha
                    colour, alpha = seen[..., :3], seen[..., 3]
                elif distortion is None:
                    colour = images.composite
                else:  # the composite, over the plate as filmed
                    assert job.filmed_plate is not None, "a distorted frame's plate"
                    colour = over(seen, job.filmed_plate)
                display, view = scene.display_transform or (None, None)
                backdrop = None
                if display is not None and colour is images.composite:
                    if job.plate_shown is not None:
                        backdrop = inside_overscan(job.plate, margin), job.plate_shown
                    elif job.backdrop is not None:
                        backdrop = job.backdrop.of(
                            job.plate, margin, display, view or "", output.colorspace
                        )
                png = staged[files[f"{prefix}png"]]
                write_png(png, colour, alpha, display, view, output.colorspace, backdrop)
        timings = {**job.timings, "write": time.perf_counter() - start}
        seconds = timings["render"] + timings["write"]
        commit(Path(output.directory), frame, render_hash(scene, job.variant), seconds, staged)
    finally:
        for temporary in staged.values():
            temporary.unlink(missing_ok=True)
    return tuple(files.values()), timings


def _write_exr(path, scene, images, bubble_ids, attributes, source=None) -> None:
    """The frame's EXR: the element and every pass, its data window the bubbles' box, the
    standard and Cryptomatte header attributes and bubble-render's own (`attributes` and the
    frame's); with `source` (a `distortion` source map), the element and every pass distorted
    through it, the plate's frame only."""
    from bubble_render.render import cryptomatte
    from bubble_render.render.colour import CHROMATICITIES, colour_space
    from bubble_render.render.distortion import distorted
    from bubble_render.render.images import data_window, write_exr
    from bubble_render.render.passes import COLOUR_PASSES

    attributes = {
        "frame": images.frame,
        "framesPerSecond": float(scene.frames.fps),
        "spp": images.spp,
        "sceneHash": scene_hash(scene),
        "version": __version__,
        **attributes,
    }
    working = scene.output.colorspace
    header: dict[str, object] = {
        "chromaticities": CHROMATICITIES[working],
        "oiio:ColorSpace": colour_space(working),
        **cryptomatte.header(bubble_ids),
    }
    element, layers, margin = images.element, images.passes, scene.render.overscan
    if source is not None:
        element = distorted(element, source)
        layers = {
            name: distorted(
                layer,
                source,
                nearest=name in NEAREST_LAYERS or name.startswith(cryptomatte.LAYER),
            )
            for name, layer in layers.items()
        }
        margin = 0
    write_exr(
        path,
        element,
        {name: np.asarray(layer, dtype=np.float32) for name, layer in layers.items()},
        attributes,
        scene.output.compression,
        half_layers=COLOUR_PASSES,
        header=header,
        window=data_window(element[..., 3]),
        overscan=margin,
    )


#: what ``--stage keyframes`` writes, under the output folder
KEYFRAMES_FILE = "keyframes.png"
#: what ``--stage preview`` writes, under the output folder
PREVIEW = {
    "movie": "preview/movie.mp4",
    "sheet": "preview/contact-sheet.png",
    "keyframes": "preview/keyframes.png",
    "page": "preview/index.html",
}
