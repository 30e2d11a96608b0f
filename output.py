"""Where a run's files go, and what a frame's EXR holds: its layers and its header.

`frame_paths` names every file of a frame (the images, the meshes, the simulation), `usd_path`
the sequence's USD stage, `PREVIEW` the review's files; `write_element` assembles the EXR of a
rendered frame: the element, every pass, the standard and Cryptomatte header attributes and
bubble-render's own, and the data window.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from bubble_render import __version__
from bubble_render.frames import expand_template
from bubble_render.scene import Scene

__all__ = ["KEYFRAMES_FILE", "PREVIEW", "frame_files", "frame_paths", "usd_path", "write_element"]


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
    number, ``.usd``."""
    name = re.sub(r"[._-]?(#+|%0?\d*d)", "", scene.output.name) or "bubbles"
    return Path(scene.output.directory) / f"{name}.usd"


def frame_files(scene: Scene, frame: int) -> dict[str, Path]:
    """The files a rendered frame is made of (its manifest entry lists them)."""
    return {key: path for key, path in frame_paths(scene, frame).items() if key != "sim"}


#: the layers a distorted EXR takes from the nearest pixel: identifiers, depths (a blend of a
#: bubble's and the plate's would be a depth where nothing is) and the STMap pass (0 where no
#: path reached the plate, which a blend would take for a place on it)
NEAREST_LAYERS = ("Z", "depth.Z", "particleid", "stmap.u", "stmap.v")


def write_element(
    path, scene, frame, result, element, seed, variant, scene_hash, source=None
) -> None:
    """The frame's EXR: the element and every pass, its data window the bubbles' box; with
    `source` (a `distortion` source map), the element and every pass distorted through it,
    the plate's frame only."""
    from bubble_render.render import cryptomatte
    from bubble_render.render.colour import CHROMATICITIES, colour_space
    from bubble_render.render.distortion import distorted
    from bubble_render.render.images import data_window, write_exr

    depth = result.bubble_depth
    layers = {
        "Z": result.depth,
        "N.X": result.normals[..., 0],
        "N.Y": result.normals[..., 1],
        "N.Z": result.normals[..., 2],
        "particleid": result.ids,
        # Nuke's depth convention, 1/z, so that no bubble (and outside the data window) is 0,
        # infinitely far
        "depth.Z": np.where(depth > 0, 1.0 / np.where(depth > 0, depth, 1.0), 0.0),
    }
    for index, name in enumerate(("forward.u", "forward.v", "backward.u", "backward.v")):
        layers[name] = result.vectors[..., index]
    margin = scene.render.overscan
    reached = result.transmit.sum(axis=-1) > 0  # the pixels whose paths reached the plate
    for index, (axis, size) in enumerate(zip("uv", scene.render.resolution, strict=True)):
        # 0-1 across the plate's frame, which the overscan lies outside
        across = result.stmap[..., index]
        if margin:
            across = np.where(reached, (across * (size + 2 * margin) - margin) / size, 0.0)
        layers[f"stmap.{axis}"] = across
    colours = {}
    for name in ("reflect", "transmit"):
        for index, channel in enumerate("RGB"):
            colours[f"{name}.{channel}"] = getattr(result, name)[..., index]
    layers.update(colours)
    layers.update(cryptomatte.layers(result.slots, result.slot_coverage, result.bubble_ids))
    attributes = {
        "frame": frame,
        "framesPerSecond": float(scene.frames.fps),
        "spp": result.spp,
        "seed": seed,
        "sceneHash": scene_hash,
        "variant": variant,
        "version": __version__,
    }
    working = scene.output.colorspace
    header: dict[str, object] = {
        "chromaticities": CHROMATICITIES[working],
        "oiio:ColorSpace": colour_space(working),
        **cryptomatte.header(result.bubble_ids),
    }
    coverage = result.coverage
    if source is not None:
        element = distorted(element, source)
        layers = {
            name: distorted(
                np.asarray(layer),
                source,
                nearest=name in NEAREST_LAYERS or name.startswith(cryptomatte.LAYER),
            )
            for name, layer in layers.items()
        }
        coverage, margin = element[..., 3], 0
    write_exr(
        path,
        element,
        {name: np.asarray(layer, dtype=np.float32) for name, layer in layers.items()},
        attributes,
        scene.output.compression,
        half_layers=tuple(colours),
        header=header,
        window=data_window(coverage),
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
