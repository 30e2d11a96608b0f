"""The whole run: validated scene -> simulation -> meshes -> Mitsuba -> files, frame by frame.

Stages: ``sim`` simulates and writes ``sim/frame.####.json``; ``render`` renders from those
files without simulating; ``all`` does both; ``keyframes`` draws the requested frames' contours
into ``keyframes.png``. Simulation is sequential (frame N needs N-1), so it always runs from the
first step; only the requested frames are written, meshed and rendered. Every file is written
under a temporary name and renamed, so an interrupted run leaves whole frames or none.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bubble_render import __version__
from bubble_render.errors import SceneError
from bubble_render.frames import expand_template
from bubble_render.scene import BUILTIN_BACKGROUND, Camera, Scene
from bubble_render.sim import bspline, records, simulate
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.mesh import build_meshes, level_of_detail
from bubble_render.sim.ply import write_ply

__all__ = [
    "STAGES",
    "FrameDone",
    "check_frames",
    "default_camera",
    "frame_paths",
    "keyframe_frames",
    "run",
    "scene_hash",
]

STAGES = ("all", "sim", "render", "keyframes")
#: key frames drawn when none are asked for, as in the paper's figures
KEYFRAMES = 10


@dataclass(frozen=True)
class FrameDone:
    """A finished frame: its number, the wall seconds it took, and the files it wrote.

    `timings` splits the seconds of a rendered frame: ``simulate``, ``mesh`` (revolve, clean,
    check), ``render`` (both Mitsuba passes) and ``write`` (images and meshes).
    """

    frame: int
    seconds: float
    bubbles: int
    paths: tuple[Path, ...]
    timings: dict[str, float] = field(default_factory=dict)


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


def keyframe_frames(scene: Scene) -> list[int]:
    """`KEYFRAMES` frames spread evenly over the sequence, the first and the last included."""
    count = scene.frames.count
    return sorted({round(float(f)) for f in np.linspace(1, count, min(KEYFRAMES, count))})


def frame_paths(scene: Scene, frame: int) -> dict[str, Path]:
    """Where a frame's files go: one per output format, ``mesh`` when meshes are kept, ``sim``."""
    directory = Path(scene.output.directory)
    name = expand_template(scene.output.name, frame)
    paths = {fmt: directory / f"{name}.{fmt}" for fmt in scene.output.formats}
    if scene.output.meshes:
        paths["mesh"] = directory / "meshes" / f"frame.{frame:04d}.ply"
    paths["sim"] = directory / "sim" / f"frame.{frame:04d}.json"
    return paths


def render_seed(scene: Scene, frame: int) -> int:
    """Mitsuba's sample seed: a function of the scene seed and the frame only."""
    return (scene.seed * 1_000_003 + frame) % (1 << 32)


def _simulated(scene: Scene, frames: list[int]) -> Iterator[tuple[int, Bubbles]]:
    """The requested frames' bubbles, simulated, each written to its ``sim`` file."""
    wanted, last = set(frames), frames[-1]
    parameters = scene.simulation
    for frame, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed)):
        if frame > last:
            return
        if frame in wanted:
            path = frame_paths(scene, frame)["sim"]
            path.parent.mkdir(parents=True, exist_ok=True)
            step = (frame - 1) * parameters.steps_per_frame
            clock = step / (scene.frames.fps * parameters.steps_per_frame)
            records.write_frame(
                path,
                frame,
                step,
                clock if parameters.mode == "realistic" else float(step),
                parameters.mode,
                parameters.dimension,
                bubbles,
            )
            yield frame, bubbles


def _recorded(scene: Scene, frames: list[int]) -> Iterator[tuple[int, Bubbles]]:
    """The requested frames' bubbles, read back from their ``sim`` files."""
    for frame in frames:
        _, bubbles = records.read_frame(frame_paths(scene, frame)["sim"])
        yield frame, bubbles


def _plate(scene: Scene) -> np.ndarray:
    from bubble_render.render.plate import load_plate, underwater_plate

    width, height = scene.render.resolution
    if scene.render.background == BUILTIN_BACKGROUND:
        return underwater_plate(width, height)
    return load_plate(scene.resolve_input(scene.render.background), width, height)


def run(scene: Scene, frames: list[int], stage: str, variant: str = "") -> Iterator[FrameDone]:
    """Run a stage over the requested frames, yielding each one when done.

    `variant` (a Mitsuba variant) is needed by the stages that render, ``all`` and ``render``.
    """
    if stage not in STAGES:
        raise ValueError(f"{stage!r} is not a valid option, must be one of {', '.join(STAGES)}")
    frames = check_frames(scene, frames)
    if stage == "keyframes":
        yield from _keyframes(scene, frames)
        return
    source = _recorded(scene, frames) if stage == "render" else _simulated(scene, frames)
    if stage == "sim":
        start = time.perf_counter()
        for frame, bubbles in source:
            path = frame_paths(scene, frame)["sim"]
            yield FrameDone(frame, time.perf_counter() - start, len(bubbles), (path,))
            start = time.perf_counter()
        return
    yield from _render(scene, source, variant)


def default_camera(scene: Scene, bubbles_per_frame: list[Bubbles]) -> Camera:
    """A camera that frames the region the bubbles cover over the frames, at the plate's aspect.

    It looks along -z at the centre of that region, from as far as the horizontal field of view
    needs to show the region with a tenth of its size to spare on each side.
    """
    fov = Camera().fov
    points = [b.control_points.reshape(-1, 2) for b in bubbles_per_frame if len(b)]
    if not points:
        return Camera()
    every = np.concatenate(points)
    low, high = every.min(axis=0), every.max(axis=0)
    center = (low + high) / 2
    half = (high - low) / 2 * 1.2 + 1e-9
    width, height = scene.render.resolution
    tangent = np.tan(np.radians(fov) / 2)
    distance = max(half[0] / tangent, half[1] * width / height / tangent)
    target = (float(center[0]), float(center[1]), 0.0)
    return Camera(fov=fov, position=(target[0], target[1], float(distance)), target=target)


def scene_hash(scene: Scene) -> str:
    """SHA-256 of the scene file's bytes ('' for a scene not read from a file)."""
    if scene.source is None:
        return ""
    return hashlib.sha256(Path(scene.source).read_bytes()).hexdigest()


def _render(scene: Scene, source, variant: str) -> Iterator[FrameDone]:
    from bubble_render.render.images import bubble_element, denoise, over, write_exr, write_png
    from bubble_render.render.lighting import environment_pixels
    from bubble_render.render.sequence import SequenceRenderer

    camera = scene.render.camera
    if camera is None:  # the framing needs every frame's bubbles first
        source = list(source)
        camera = default_camera(scene, [bubbles for _, bubbles in source])
    plate, sky = _plate(scene), environment_pixels(scene)
    output = scene.output
    digest = scene_hash(scene)
    renderer = None
    start = time.perf_counter()
    for frame, bubbles in source:
        mesh_start = time.perf_counter()
        meshes = build_meshes(
            bubbles,
            scene.mesh.profile_points,
            scene.mesh.segments,
            resolutions=_levels_of_detail(scene, camera, bubbles),
        )
        render_start = time.perf_counter()
        if renderer is None:
            renderer = SequenceRenderer(scene, camera, plate, sky, meshes, variant)
        seed = render_seed(scene, frame)
        result = renderer.render(meshes, seed=seed)
        beauty = denoise(result.beauty) if scene.render.denoise else result.beauty
        write_start = time.perf_counter()
        paths = frame_paths(scene, frame)
        images = {key: path for key, path in paths.items() if key != "sim"}
        for path in images.values():
            path.parent.mkdir(parents=True, exist_ok=True)
        if "mesh" in images:
            write_ply(images["mesh"], meshes)
        element = bubble_element(beauty, result.coverage, plate)
        if "exr" in images:
            layers = {
                "Z": result.depth,
                "N.X": result.normals[..., 0],
                "N.Y": result.normals[..., 1],
                "N.Z": result.normals[..., 2],
                "particleid": result.ids,
            }
            attributes = {
                "frame": frame,
                "framesPerSecond": float(scene.frames.fps),
                "spp": scene.render.spp,
                "seed": seed,
                "sceneHash": digest,
                "renderSeconds": float(result.seconds),
                "variant": variant,
                "version": __version__,
            }
            write_exr(images["exr"], element, layers, attributes, output.compression)
        if "png" in images:
            if output.png_alpha:
                write_png(
                    images["png"], element[..., :3], element[..., 3], output.display, output.view
                )
            else:
                write_png(images["png"], over(element, plate), None, output.display, output.view)
        end = time.perf_counter()
        timings = {
            "simulate": mesh_start - start,
            "mesh": render_start - mesh_start,
            "render": write_start - render_start,
            "write": end - write_start,
        }
        yield FrameDone(frame, end - start, len(bubbles), tuple(images.values()), timings)
        start = time.perf_counter()


def _levels_of_detail(
    scene: Scene, camera: Camera, bubbles: Bubbles
) -> list[tuple[int, int]] | None:
    """Per-bubble mesh resolutions from their size on screen, when the scene asks for them."""
    if not scene.mesh.level_of_detail:
        return None
    from bubble_render.render.camera import pixels_across

    centers = np.column_stack([bubbles.centers, bubbles.depths])
    radii = bubbles.equivalent_radii(scene.simulation.dimension)
    across = pixels_across(centers, radii, camera, scene.render.resolution[0])
    return [level_of_detail(d, scene.mesh.profile_points, scene.mesh.segments) for d in across]


def _keyframes(scene: Scene, frames: list[int]) -> Iterator[FrameDone]:
    from bubble_render.render.keyframes import draw_keyframes

    start = time.perf_counter()
    contours = [bspline.dense(b.control_points, 4) for _, b in _simulated(scene, frames)]
    path = Path(scene.output.directory) / "keyframes.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    draw_keyframes(contours, path)
    yield FrameDone(frames[-1], time.perf_counter() - start, len(contours[-1]), (path,))
