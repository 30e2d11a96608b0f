"""The whole run: validated scene -> simulation -> meshes -> Mitsuba -> files, frame by frame.

Simulation is sequential (frame N needs N-1), so it always runs from the first step; only the
requested frames are meshed and rendered. Every file is written under a temporary name and
renamed, so an interrupted run leaves whole frames or none.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from bubble_render import __version__
from bubble_render.errors import SceneError
from bubble_render.frames import expand_template
from bubble_render.scene import BUILTIN_BACKGROUND, Scene
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes, write_ply

__all__ = ["FrameDone", "check_frames", "frame_paths", "render_scene"]


@dataclass(frozen=True)
class FrameDone:
    """A finished frame: its number, the wall seconds it took, and the files it wrote."""

    frame: int
    seconds: float
    bubbles: int
    paths: tuple[Path, ...]


def check_frames(scene: Scene, frames: list[int]) -> list[int]:
    """The requested frames, refused unless all lie within the scene's ``frames.count``."""
    outside = [frame for frame in frames if not 1 <= frame <= scene.frames.count]
    if not frames or outside:
        raise SceneError(
            f"frames {outside or frames} are outside 1-{scene.frames.count} (frames.count)",
            source="command line",
            key="--frames",
        )
    return sorted(set(frames))


def frame_paths(scene: Scene, frame: int) -> dict[str, Path]:
    """Where a frame's files go: one per output format, plus ``mesh`` when meshes are kept."""
    directory = Path(scene.output.directory)
    name = expand_template(scene.output.name, frame)
    paths = {fmt: directory / f"{name}.{fmt}" for fmt in scene.output.formats}
    if scene.output.meshes:
        paths["mesh"] = directory / "meshes" / f"frame.{frame:04d}.ply"
    return paths


def render_seed(scene: Scene, frame: int) -> int:
    """Mitsuba's sample seed: a function of the scene seed and the frame only."""
    return (scene.seed * 1_000_003 + frame) % (1 << 32)


def render_scene(scene: Scene, frames: list[int], variant: str) -> Iterator[FrameDone]:
    """Simulate, mesh, render and write the requested frames, yielding each one when done."""
    from bubble_render.render.images import bubble_element, over, write_exr, write_png
    from bubble_render.render.plate import load_plate, underwater_plate, underwater_sky
    from bubble_render.render.sequence import SequenceRenderer

    frames = check_frames(scene, frames)
    width, height = scene.render.resolution
    if scene.render.background == BUILTIN_BACKGROUND:
        plate = underwater_plate(width, height)
    else:
        plate = load_plate(scene.resolve_input(scene.render.background), width, height)
    sky = underwater_sky()
    wanted, last = set(frames), frames[-1]
    renderer = None
    rng = np.random.default_rng(scene.seed)
    for frame, bubbles in simulate.frames(scene, rng):
        if frame > last:
            break
        if frame not in wanted:
            continue
        start = time.perf_counter()
        meshes = build_meshes(bubbles, scene.mesh.profile_points, scene.mesh.segments)
        if renderer is None:
            renderer = SequenceRenderer(scene.render, plate, sky, meshes, variant)
        paths = frame_paths(scene, frame)
        for path in paths.values():
            path.parent.mkdir(parents=True, exist_ok=True)
        if "mesh" in paths:
            write_ply(paths["mesh"], meshes)
        seed = render_seed(scene, frame)
        beauty, coverage = renderer.render(meshes, seed=seed)
        element = bubble_element(beauty, coverage, plate)
        if "exr" in paths:
            attributes = {
                "frame": frame,
                "framesPerSecond": float(scene.frames.fps),
                "spp": scene.render.spp,
                "seed": seed,
                "variant": variant,
                "version": __version__,
            }
            write_exr(paths["exr"], element, attributes)
        if "png" in paths:
            write_png(paths["png"], over(element, plate))
        yield FrameDone(frame, time.perf_counter() - start, len(bubbles), tuple(paths.values()))
