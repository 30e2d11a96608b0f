"""The whole run: validated scene -> simulation -> meshes -> Mitsuba -> files, frame by frame.

Stages: ``sim`` simulates and writes ``sim/frame.####.json``; ``render`` renders from those
files without simulating; ``all`` does both; ``keyframes`` draws the requested frames' contours
into ``keyframes.png``. Simulation is sequential (frame N needs N-1), so it always runs from the
first step; only the requested frames are written, meshed and rendered. A frame's files are
written under temporary names, then renamed into place with the frame's entry in the output
folder's manifest (`manifest.commit`), so an interrupted run leaves whole frames or none; a
rerun skips the frames the manifest has whole for the same scene and variant.
"""

from __future__ import annotations

import atexit
import hashlib
import time
from collections import deque
from collections.abc import Callable, Generator, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bubble_render.errors import SceneError, SimulationError
from bubble_render.files import remove_stale
from bubble_render.hashes import render_hash, render_seed, simulation_hash
from bubble_render.manifest import done, read_manifest
from bubble_render.output import (
    KEYFRAMES_FILE,
    PREVIEW,
    RenderedFrame,
    frame_files,
    frame_paths,
    usd_path,
    write_frame,
)
from bubble_render.preflight import check_machine, check_render, preflight
from bubble_render.scene import (
    Scene,
)
from bubble_render.sim import records, trajectory
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.trajectory import FrameMotion

if TYPE_CHECKING:  # the render stage's modules load only when a run renders
    from bubble_render.render.camera import FrameCamera
    from bubble_render.render.passes import FrameImages
    from bubble_render.render.shot import Shot
    from bubble_render.sim.bubble_mesh import BubbleMesh

#: one frame's simulated state: its number, its bubbles and their motion about it
FrameState = tuple[int, Bubbles, FrameMotion]

# The simulation, the mesher and Mitsuba (scipy, shapely, pymeshlab, drjit) are imported where
# they run: a run refused by `prepare` loads none of them, and stays quick and small.

__all__ = [
    "STAGES",
    "FrameDone",
    "FrameState",
    "Prepared",
    "Stage",
    "adaptive_sampling_warning",
    "check_frames",
    "draft_scene",
    "keyframe_frames",
    "mesh_resolutions",
    "prepare",
    "run",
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


def check_frames(scene: Scene, frames: list[int]) -> list[int]:
    """The requested frames, refused unless all lie within the scene's ``frames.count``."""
    outside = [frame for frame in frames if not 1 <= frame <= scene.frames.count]
    if not frames or outside:
        named = ", ".join(map(str, outside[:5])) + (", ..." if len(outside) > 5 else "")
        raise SceneError(
            f"frames {named or '(none)'} are outside 1-{scene.frames.count} (frames.count)",
            key="frames",
        )
    return sorted(set(frames))


def keyframe_frames(scene: Scene) -> list[int]:
    """`KEYFRAMES` frames spread evenly over the sequence, the first and the last included."""
    count = scene.frames.count
    return sorted({round(float(f)) for f in np.linspace(1, count, min(KEYFRAMES, count))})


#: a draft's samples per pixel, and its share of the resolution
DRAFT_SPP, DRAFT_SCALE = 8, 4


def draft_scene(scene: Scene) -> Scene:
    """`scene` as a quick look (``--draft``): a quarter of its resolution and overscan (its
    aspect kept, and 16 pixels at least),
    `DRAFT_SPP` samples, denoised when the denoiser is installed, one motion blur state in
    four (two at least), into ``draft/`` of its output folder, so the final frames stay."""
    import importlib.util

    from bubble_render.scene_file import with_overrides

    width, height = scene.render.resolution
    shrink = max(1.0, min(DRAFT_SCALE, min(width, height) / 16))  # the aspect kept
    steps = scene.render.motion_blur.steps
    return with_overrides(
        scene,
        {
            "render.resolution": [round(width / shrink), round(height / shrink)],
            "render.overscan": round(scene.render.overscan / shrink),
            "output.distortion": None,  # a quick look: its STMap is of the final frame's size
            "render.spp": min(scene.render.spp, DRAFT_SPP),
            "render.noise": None,
            "render.denoise": importlib.util.find_spec("pyoidn") is not None,
            "render.motion_blur.steps": max(2, steps // DRAFT_SCALE) if steps > 1 else steps,
            "output.directory": str(Path(scene.output.directory) / "draft"),
        },
    )


def _simulated(scene: Scene, frames: list[int]) -> Iterator[FrameState]:
    """The requested frames' bubbles and their motion, simulated (one frame past the last, for
    the motion).

    When a step fails, the frame before it still comes (its motion to the next taken from the
    previous), and the failure is raised only if it is in a requested frame.
    """
    wanted, last = set(frames), frames[-1]
    from bubble_render.sim import simulate

    states = simulate.frames(scene, np.random.default_rng(scene.seed))
    previous = current = None
    while True:
        try:
            frame, following = next(states, (None, None))
        except SimulationError:
            if current is not None and current[0] in wanted:
                yield _with_motion(current, previous, None)
            if current is not None and current[0] >= last:
                return  # only the look-ahead failed
            raise
        if current is not None and current[0] in wanted:
            yield _with_motion(current, previous, following)
        if frame is None or frame > last:
            return
        previous, current = (current[1] if current else None), (frame, following)


def _with_motion(item, previous, following):
    """One simulated frame and its motion."""
    frame, bubbles = item
    return frame, bubbles, trajectory.frame_motion(bubbles, previous, following)


def _recording(scene: Scene, source) -> Iterator[FrameState]:
    """The frames of `source`, each written to its ``sim`` file as it passes."""
    parameters, digest = scene.simulation, simulation_hash(scene)
    for frame, bubbles, motion in source:
        step = (frame - 1) * parameters.steps_per_frame
        clock = step / (scene.frames.fps * parameters.steps_per_frame)
        records.write_frame(
            frame_paths(scene, frame)["sim"],
            frame,
            step,
            clock if parameters.mode == "realistic" else float(step),
            parameters.mode,
            parameters.dimension,
            bubbles,
            motion,
            simulation_hash=digest,
        )
        yield frame, bubbles, motion


def _recorded(scene: Scene, frames: list[int]) -> list[FrameState]:
    """The requested frames' bubbles and motion, read back from their ``sim`` files, all of
    them checked (against the scene file too) before the first frame renders."""
    digest = simulation_hash(scene)
    from bubble_render.sim.sources import most_bubbles

    released = most_bubbles(scene)
    recorded = []
    for frame in frames:
        expected = records.Expected(frame, digest, released, scene.simulation.contour_points)
        record = records.read_frame(frame_paths(scene, frame)["sim"], expected)
        recorded.append((frame, record.bubbles, record.motion))
    return recorded


@dataclass(frozen=True)
class Prepared:
    """A run whose frames, inputs and outputs have been checked (`prepare`): nothing written."""

    scene: Scene
    frames: list[int]
    stage: Stage
    #: the frames' bubbles and motion where `prepare` has them: read from their files
    #: (``render`` stage), or simulated to check a moving camera against them; else None
    states: list[FrameState] | None
    #: the scene camera at each frame rendered, its neighbours and frame 1 (`frame_cameras`);
    #: None for the default framing or a stage that does not render
    cameras: dict[int, FrameCamera] | None = None

    def run(self, variant: str = "", overwrite: bool = False) -> Generator[FrameDone]:
        """The frames, each yielded when done; `variant` (a Mitsuba variant) is needed by the
        stages that render (`Stage.renders`). Those skip the frames the output folder's
        manifest has whole for this scene and variant (first, each a `FrameDone` with
        ``skipped``), unless `overwrite`."""
        scene, frames, stage = self.scene, self.frames, self.stage
        if stage.writes_run is not None:
            return stage.writes_run(scene, frames)
        if not stage.renders:  # it records (`Stage` checks): the simulation files alone
            return _simulation_stage(scene, _recording(scene, _simulated(scene, frames)))
        remove_stale(scene.output.directory)
        skipped, todo = ([], frames) if overwrite else _up_to_date(scene, frames, variant)
        # the USD stage holds every frame of the run, skipped or not
        rendered = self._rendered(set(todo), variant) if todo or scene.output.usd else ()
        return _chain(skipped, rendered)

    def images(self, variant: str) -> Generator[FrameImages]:
        """The frames rendered into memory, each yielded when done (`variant`, a Mitsuba
        variant): no file is read or written, neither images, the manifest, simulation files nor
        the USD stage (`prepare` it with ``writes=False``, which checks no output folder)."""
        assert self.stage.renders and not self.stage.reads_records, "a stage that renders"
        for rendered in self._rendered(set(self.frames), variant, writes=False):
            assert rendered.images is not None, "rendered into memory"
            yield rendered.images

    def simulated(self) -> Prepared:
        """This run as another process renders it: the ``render`` stage, its frames' states at
        hand (simulated once here and written to the simulation files where the stage records
        them, or read by `prepare`) and every frame's camera (the default camera's framing
        included), so that a part of it (`chunk`) renders without being prepared again."""
        scene = self.scene
        states = self.states
        if states is None or self.stage.records:
            source = (
                states
                if states is not None
                else _simulated(scene, _states_needed(scene, self.frames))
            )
            if self.stage.records:
                source = _recording(scene, source)
            states = list(source)
        cameras = self.cameras or _default_cameras(scene, states, self.frames)
        return replace(self, stage=STAGES["render"], states=states, cameras=cameras)

    def chunk(self, frames: list[int]) -> Prepared:
        """`frames` of this `simulated` run, with their states alone."""
        assert self.states is not None and self.cameras is not None, "a simulated run"
        chosen = set(frames)
        return replace(
            self, frames=frames, states=[item for item in self.states if item[0] in chosen]
        )

    def _rendered(self, todo: set[int], variant: str, writes: bool = True) -> Generator[FrameDone]:
        """The `todo` frames rendered, into their files, or into memory without `writes` (of
        the run's, the others meshed for the USD stage)."""
        from bubble_render.render.shot import Shot

        scene, stage, wanted = self.scene, self.stage, set(self.frames)
        source: Iterable[FrameState]
        if self.states is not None:
            source = self.states
        else:
            assert not stage.reads_records, "prepare reads the simulation files"
            source = _simulated(scene, _states_needed(scene, self.frames))
        cameras = self.cameras
        if cameras is None:  # the default camera, framing the states of every frame
            source = list(source)
            cameras = _default_cameras(scene, source, self.frames)
        source = (item for item in source if item[0] in wanted)
        if stage.records and writes:
            source = _recording(scene, source)
        usd = scene.output.usd and writes
        if not usd:
            source = (item for item in source if item[0] in todo)
        finish = _written if writes else _held
        return _render(scene, source, Shot(scene, cameras), variant, todo, finish, usd)


def _states_needed(scene: Scene, frames: list[int]) -> list[int]:
    """The frames whose states a run of `frames` needs: its own, or with the default camera
    every frame of the sequence, which it frames whichever frames a run renders."""
    return frames if scene.render.camera is not None else list(range(1, scene.frames.count + 1))


def _default_cameras(
    scene: Scene, states: list[FrameState], frames: list[int]
) -> dict[int, FrameCamera]:
    """The default camera (`camera.default_camera`, framing every state's bubbles) at each of
    `frames`, their neighbours and frame 1, its water checked as `preflight` checks a placed
    camera's: before anything is written, over the canvas."""
    from bubble_render.render.camera import default_camera
    from bubble_render.render.shot import canvas_scene, widened
    from bubble_render.render.water import check_water

    framing = default_camera(scene, [bubbles for _, bubbles, _ in states])
    check_water(canvas_scene(scene), widened(framing, scene))
    return dict.fromkeys(_with_neighbours(frames), framing)


def _with_neighbours(frames: Iterable[int]) -> list[int]:
    """`frames`, the frames either side of each (their motion) and frame 1 (the reference
    camera's)."""
    return sorted({1} | {frame + step for frame in frames for step in (-1, 0, 1)})


def _check_camera_outside(scene: Scene, states: list[FrameState], cameras: dict) -> None:
    """Refuse a moving camera that stands inside a bubble at some frame (it would see the
    bubble's inside only)."""
    for frame, bubbles, _ in states:
        if not len(bubbles):
            continue
        centres = np.column_stack([bubbles.centers, bubbles.depths])
        reach = np.linalg.norm(bubbles.control_points - bubbles.centers[:, None], axis=2).max(1)
        distance = np.linalg.norm(centres - np.asarray(cameras[frame].position), axis=1)
        inside = np.flatnonzero(distance <= reach)
        if len(inside):
            raise SceneError(
                f"at frame {frame} the camera stands inside bubble {bubbles.ids[inside[0]]} "
                f"(at {np.round(centres[inside[0]], 4).tolist()}): move the camera or the bubbles",
                source=scene.source_name,
                key="render.camera",
            )


def _chain(*parts) -> Generator:
    """The items of `parts` in turn, as a generator: closing it closes the part it is in."""
    for part in parts:
        yield from part


def _up_to_date(scene: Scene, frames: list[int], variant: str) -> tuple[list[FrameDone], list]:
    """The `frames` whose files the output folder's manifest has whole for this scene and
    variant, as skipped `FrameDone`s, and the others."""
    directory = Path(scene.output.directory)
    entries = read_manifest(directory)
    digest = render_hash(scene, variant)
    skipped, todo = [], []
    for frame in frames:
        start = time.perf_counter()
        paths = list(frame_files(scene, frame).values())
        if done(directory, entries.get(frame), digest, paths):
            seconds = time.perf_counter() - start
            skipped.append(FrameDone(frame, seconds, 0, tuple(paths), skipped=True))
        else:
            todo.append(frame)
    return skipped, todo


def prepare(scene: Scene, frames: list[int], stage: str, writes: bool = True) -> Prepared:
    """Check a run before anything is written: the frames (`check_frames`), every simulation
    file the ``render`` stage reads, then the outputs (`preflight`); without `writes` (a run
    into memory, `Prepared.images`), what the render needs alone."""
    named = _named(stage)
    frames = check_frames(scene, frames)
    states = None
    camera = scene.render.camera
    if named.reads_records:  # inputs first
        states = _recorded(scene, _states_needed(scene, frames))
    cameras = None
    if named.renders and camera is not None:
        from bubble_render.render.camera import frame_cameras

        cameras = frame_cameras(scene, _with_neighbours(frames))  # a track read once, here
    check_machine(scene)
    if writes:
        preflight(scene, frames, named, cameras)
    elif named.renders:
        check_render(scene, cameras)
    if cameras is not None and len(set(cameras.values())) > 1:
        # a moving camera may fly into a bubble: each frame is checked before any is written
        states = states if states is not None else list(_simulated(scene, frames))
        _check_camera_outside(scene, states, cameras)
    return Prepared(scene, frames, named, states, cameras)


def _named(stage: str) -> Stage:
    """The stage of that name."""
    if stage not in STAGES:
        raise ValueError(f"{stage!r} is not a valid option, must be one of {', '.join(STAGES)}")
    return STAGES[stage]


def run(
    scene: Scene, frames: list[int], stage: str, variant: str = "", overwrite: bool = False
) -> Generator[FrameDone]:
    """Run a stage over the requested frames: `prepare` it, then its frames as they are done
    (`Prepared.run`)."""
    return prepare(scene, frames, stage).run(variant, overwrite)


def _simulation_stage(scene: Scene, source) -> Generator[FrameDone]:
    start = time.perf_counter()
    for frame, bubbles, _ in source:
        path = frame_paths(scene, frame)["sim"]
        yield FrameDone(frame, time.perf_counter() - start, len(bubbles), (path,))
        start = time.perf_counter()


def _render(
    scene: Scene,
    source,
    shot: Shot,
    variant: str,
    todo: set[int],
    finish: Callable[[RenderedFrame], FrameDone],
    usd: bool,
) -> Generator[FrameDone]:
    """Render the `todo` frames of `source`, three stages deep, each handed to `finish` (it
    writes the frame's files, or keeps its pixels); the others of `source` are meshed for the
    USD stage only (`usd`: the run writes one).

    While Mitsuba renders frame N (it releases the GIL) in a worker of its own, one worker
    builds frame N+1's meshes (pymeshlab releases it too) and reads its plate, and another
    writes frame N-1's files, so a frame costs little more than its render. A frame is reported
    done as soon as its files are on disk, while the next one renders.
    """
    from bubble_render.render.shot import meshes_in_view, motion_in_view
    from bubble_render.render.shutter import shutter_times
    from bubble_render.render.variant import with_jit_flags
    from bubble_render.sim.mesh import build_meshes

    frames = iter(source)
    renderer = None
    usd_stage = None
    if usd:
        from bubble_render.sim.usd import UsdSequence

        usd_stage = UsdSequence(float(scene.frames.fps), scene.metres_per_unit)
    cache: dict = {}  # the mesher's own: unchanged bubbles keep their meshes

    def meshed(item):
        if item is None:
            return None
        frame, bubbles, motion = item
        start = time.perf_counter()
        resolutions = mesh_resolutions(shot.canvas, shot.cameras[frame], bubbles)
        meshes = build_meshes(
            bubbles,
            scene.mesh.profile_points,
            scene.mesh.segments,
            resolutions=resolutions,
            cache=cache,
        )
        # a plate sequence's frame, and a moving camera's light, read and made here too
        inputs = shot.inputs(frame) if shot.changes and frame in todo else None
        return frame, bubbles, motion, meshes, inputs, time.perf_counter() - start

    try:
        with (
            ThreadPoolExecutor(max_workers=1) as mesher,
            ThreadPoolExecutor(max_workers=1) as tracer,
            ThreadPoolExecutor(max_workers=1) as writer,
        ):
            # an open shutter changes each bubble's shape towards the next frame's: its meshes
            # are wanted before the frame renders, so the mesher works two frames ahead
            states = len(shutter_times(scene.shutter, scene.render.motion_blur.steps))
            ahead = 2 if states > 1 else 1
            upcoming: deque = deque()

            def look_ahead() -> None:
                while len(upcoming) < ahead:
                    upcoming.append(mesher.submit(meshed, next(frames, None)))

            look_ahead()
            pending = None
            # the frame before's meshes, for the shapes across the shutter
            previous_meshes: list[BubbleMesh] | None = None
            plate = np.zeros((0, 0, 3), np.float32)  # the renderer's, once it is made
            distortion = shot.distortion_source()
            start = time.perf_counter()
            while (current := upcoming.popleft().result()) is not None:
                frame, bubbles, motion, meshes, inputs, mesh_seconds = current
                look_ahead()
                before, previous_meshes = previous_meshes, meshes
                if frame not in todo:  # only meshed, for the USD stage
                    if usd_stage is not None:
                        usd_stage.add_frame(frame, meshes, list(bubbles.parents), motion.forward)
                    continue
                render_start = time.perf_counter()
                if renderer is None:
                    plate, sky = shot.first(frame)
                    renderer = _renderer(shot.canvas, shot.reference, plate, sky, variant)
                    if renderer.moved and not shot.changes:  # kept from a run that moved it
                        renderer.restore(plate, sky)
                if inputs is not None:
                    plate = inputs.plate
                    if shot.plate_sequence:
                        renderer.set_plate(plate)
                    rotation, translation = inputs.view or (np.eye(3), np.zeros(3))
                    renderer.set_view(inputs.sky, rotation, translation)
                seed = render_seed(scene, frame)
                views = (shot.view(frame - 1), shot.view(frame), shot.view(frame + 1))
                neighbours = None
                if ahead > 1:
                    following = upcoming[0].result()  # built while the frame before rendered
                    neighbours = (
                        None if before is None else meshes_in_view(before, views[0]),
                        None if following is None else meshes_in_view(following[3], views[2]),
                    )
                centres = trajectory.positions(bubbles)
                rendering = tracer.submit(
                    _finished,
                    with_jit_flags(renderer.render),
                    meshes_in_view(meshes, views[1]),
                    seed=seed,
                    motion=motion_in_view(centres, motion, views),
                    neighbours=neighbours,
                )
                if pending is not None:  # the frame before, reported as soon as it is written
                    yield replace(pending.result(), seconds=time.perf_counter() - start)
                    start = time.perf_counter()
                    pending = None
                result, rendered_at = rendering.result()
                if usd_stage is not None:
                    usd_stage.add_frame(frame, meshes, list(bubbles.parents), motion.forward)
                timings = {
                    "mesh": mesh_seconds,
                    "render": rendered_at - render_start,
                    "mitsuba": result.seconds,
                }
                job = RenderedFrame(
                    scene,
                    frame,
                    len(bubbles),
                    meshes,
                    result,
                    plate,
                    seed,
                    variant,
                    timings,
                    distortion,
                )
                pending = writer.submit(finish, job)
            if pending is not None:
                yield replace(pending.result(), seconds=time.perf_counter() - start)
    finally:
        # the frames rendered so far, even when the run stops early
        if usd_stage is not None and usd_stage.frames:
            usd_stage.save(usd_path(scene))


def _written(job: RenderedFrame) -> FrameDone:
    """The frame's files written (`output.write_frame`)."""
    paths, timings = write_frame(job)
    return FrameDone(job.frame, 0.0, job.count, paths, timings)


def _held(job: RenderedFrame) -> FrameDone:
    """The frame's pixels, in memory (`passes.frame_images`)."""
    from bubble_render.render.passes import frame_images

    images = frame_images(job.scene, job.frame, job.result, job.plate)
    return FrameDone(job.frame, 0.0, job.count, (), job.timings, images=images)


def _finished(call: Callable, *args, **kwargs) -> tuple:
    """`call`'s result and the moment it returned (`time.perf_counter`)."""
    result = call(*args, **kwargs)
    return result, time.perf_counter()


#: the process's one Mitsuba scene, kept from run to run (a Dask worker renders many chunks):
#: loading one costs a second, and Mitsuba keeps some memory of every scene it loads
_KEPT: dict = {}
# let go of it before drjit shuts down at exit (a Dask worker's would crash the process)
atexit.register(_KEPT.clear)


def _renderer(scene: Scene, camera: FrameCamera, plate: np.ndarray, sky: np.ndarray, variant: str):
    """The `SequenceRenderer` of this scene, camera, plate, environment and variant: the one
    kept from an earlier run when it is of them, else a new one, kept in its place."""
    from bubble_render.render.sequence import SequenceRenderer

    key = (
        render_hash(scene, variant),
        repr(camera),
        hashlib.sha256(plate.tobytes() + sky.tobytes()).hexdigest(),
    )
    if key not in _KEPT:
        _KEPT.clear()
        _KEPT[key] = SequenceRenderer(scene, camera, plate, sky, variant)
    return _KEPT[key]


def adaptive_sampling_warning(scene: Scene, variant: str) -> str | None:
    """Why `scene`'s ``render.noise`` does not apply in the JIT `variant`: a sub-frame state has
    fewer samples than adaptive sampling's fewest rounds, so it takes a fixed count. None where
    it applies, where the scene asks for a fixed count, and in scalar_rgb (where it never
    applies, as the scene key says)."""
    from bubble_render.render.integrator import FEWEST_ROUNDS, ROUND
    from bubble_render.render.shutter import shutter_times

    settings = scene.render
    if settings.noise is None or variant.startswith("scalar"):
        return None
    fewest = FEWEST_ROUNDS * ROUND
    states = len(shutter_times(scene.shutter, settings.motion_blur.steps))
    share = -(-settings.spp // states)  # as the renderer shares them, rounding up
    if share >= fewest:
        return None
    if states == 1:
        short = f"needs {fewest} or more samples a pixel, and render.spp is {settings.spp}"
    else:
        short = (
            f"needs {fewest} or more samples a pixel in each motion blur state, and render.spp "
            f"{settings.spp} over {states} states gives {share}"
        )
    return (
        f"render.noise is not used: adaptive sampling {short}; every pixel takes {share} "
        "(raise render.spp, or set render.noise to null)"
    )


def mesh_resolutions(
    scene: Scene, camera: FrameCamera, bubbles: Bubbles
) -> list[tuple[int, int]] | None:
    """Per-bubble mesh resolutions from their size on screen, when the scene asks for them."""
    if not scene.mesh.level_of_detail:
        return None
    from bubble_render.render.camera import pixels_across
    from bubble_render.sim.mesh import level_of_detail

    centers = np.column_stack([bubbles.centers, bubbles.depths])
    radii = bubbles.equivalent_radii(scene.simulation.dimension)
    across = pixels_across(centers, radii, camera, scene.render.resolution[0])
    return [level_of_detail(d, scene.mesh.profile_points, scene.mesh.segments) for d in across]


def _keyframes(scene: Scene, frames: list[int]) -> Generator[FrameDone]:
    start = time.perf_counter()
    path = Path(scene.output.directory) / KEYFRAMES_FILE
    count = _draw_keyframes(scene, frames, path)
    yield FrameDone(frames[-1], time.perf_counter() - start, count, (path,))


def _draw_keyframes(scene: Scene, frames: list[int], path: Path) -> int:
    """The contours of `frames` (simulated) drawn into `path`; the bubbles of the last."""
    from bubble_render.render.keyframes import draw_keyframes
    from bubble_render.sim import bspline

    contours = [bspline.dense(b.control_points, 4) for _, b, _ in _simulated(scene, frames)]
    draw_keyframes(contours, path)
    return len(contours[-1])


def _preview(scene: Scene, frames: list[int]) -> Generator[FrameDone]:
    """The review of the rendered `frames` (those whose PNG is there): movie, contact sheet,
    key frames' contours and the page that shows them with the timings and EXR headers."""
    from bubble_render.render import preview

    start = time.perf_counter()
    directory = Path(scene.output.directory)
    present = [frame for frame in frames if frame_paths(scene, frame)["png"].is_file()]
    if not present:
        raise SceneError(
            "no rendered PNG frames to preview among those asked for: render them first",
            source="command line",
            key="--frames",
        )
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
        Stage("preview", run_files=tuple(PREVIEW.values()), writes_run=_preview),
    )
}
