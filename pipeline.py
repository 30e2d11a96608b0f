"""The whole run: validated scene -> simulation -> meshes -> Mitsuba -> files, frame by frame.

`prepare` checks a run before anything is written (its frames, the simulation files it reads,
the machine and its outputs: `preflight`), and its `Prepared` runs it: a stage of `stages`,
over the simulation states of `frame_states`, rendered by `render_loop`. A frame's files are
written under temporary names, then renamed into place with the frame's entry in the output
folder's manifest (`manifest.commit`), so an interrupted run leaves whole frames or none; a
rerun skips the frames the manifest has whole for the same scene and variant.
"""

from __future__ import annotations

import time
from collections.abc import Generator, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bubble_render import stopping
from bubble_render.errors import SceneError
from bubble_render.files import remove_stale
from bubble_render.frame_states import FrameState, recorded, recording, simulated
from bubble_render.hashes import render_hash
from bubble_render.manifest import done, read_manifest
from bubble_render.output import frame_files
from bubble_render.preflight import check_machine, check_render, preflight
from bubble_render.render_loop import meshed_frames, render_loop
from bubble_render.scene import Scene
from bubble_render.stages import STAGES, FrameDone, Stage, simulation_stage, stage_named

if TYPE_CHECKING:  # the render stage's modules load only when a run renders
    from bubble_render.render.camera import FrameCamera
    from bubble_render.render.passes import FrameImages

# The simulation, the mesher and Mitsuba (scipy, shapely, pymeshlab, drjit) are imported where
# they run: a run refused by `prepare` loads none of them, and stays quick and small.

__all__ = ["Prepared", "check_frames", "draft_scene", "prepare", "run"]


def check_frames(scene: Scene, frames: list[int]) -> list[int]:
    """The requested frames, refused unless all lie within the scene's ``frames.count``."""
    not_whole = [frame for frame in frames if isinstance(frame, bool) or not isinstance(frame, int)]
    if not_whole:
        raise SceneError(f"frames are whole numbers, not {not_whole[0]!r}", key="frames")
    outside = [frame for frame in frames if not 1 <= frame <= scene.frames.count]
    if not frames or outside:
        named = ", ".join(map(str, outside[:5])) + (", ..." if len(outside) > 5 else "")
        raise SceneError(
            f"frames {named or '(none)'} are outside 1-{scene.frames.count} (frames.count)",
            key="frames",
        )
    return sorted(set(frames))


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
        where="--draft",
    )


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
    #: one camera for each lens of the whole shot (`render.camera.shot_lenses`), whichever frames
    #: a run renders: the renderer makes room for them all; None with `cameras`
    lenses: list[FrameCamera] | None = None

    def run(self, variant: str = "", overwrite: bool = False) -> Generator[FrameDone]:
        """The frames, each yielded when done; `variant` (a Mitsuba variant) is needed by the
        stages that render (`Stage.renders`). Those skip the frames the output folder's
        manifest has whole for this scene and variant (first, each a `FrameDone` with
        ``skipped``), unless `overwrite`."""
        scene, frames, stage = self.scene, self.frames, self.stage
        remove_stale(scene.output.directory)  # what a killed run of this host left, any stage's
        if stage.writes_run is not None:
            return stage.writes_run(scene, frames)
        if not stage.renders:  # it records (`Stage` checks): the simulation files alone
            return simulation_stage(scene, recording(scene, simulated(scene, frames)))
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
                else simulated(scene, _states_needed(scene, self.frames))
            )
            if self.stage.records:
                source = recording(scene, source)
            states = _every_state(source)
        cameras = self.cameras or _default_cameras(scene, states, self.frames)
        return replace(self, stage=STAGES["render"], states=states, cameras=cameras)

    def chunk(self, frames: list[int]) -> Prepared:
        """`frames` of this `simulated` run, with their states and those they mesh alone
        (`meshed_frames`)."""
        assert self.states is not None and self.cameras is not None, "a simulated run"
        chosen = set(meshed_frames(self.scene, frames))
        return replace(
            self, frames=frames, states=[item for item in self.states if item[0] in chosen]
        )

    def _rendered(self, todo: set[int], variant: str, writes: bool = True) -> Generator[FrameDone]:
        """The `todo` frames rendered, into their files, or into memory without `writes`
        (``output.distortion``, which the files carry, left out: the plate taken as it is); the
        frames either side meshed where the shutter reaches their shapes, the run's other frames
        for its USD stage, and the simulation files written where the stage records them."""
        from bubble_render.render.shot import Shot

        scene, stage, wanted = self.scene, self.stage, set(self.frames)
        if not writes and scene.output.distortion is not None:
            output = scene.output.model_copy(update={"distortion": None})
            scene = scene.model_copy(update={"output": output})
        source: Iterable[FrameState]
        if self.states is not None:
            source = self.states
        else:
            assert not stage.reads_records, "prepare reads the simulation files"
            source = simulated(scene, _states_needed(scene, self.frames))
        cameras = self.cameras
        if cameras is None:  # the default camera, framing the states of every frame
            source = _every_state(source)
            cameras = _default_cameras(scene, source, self.frames)
        # the frames rendered and their neighbours, whose shapes their shutters reach; and
        # every frame of the run for its USD stage, skipped or not
        usd_frames = frozenset(wanted if scene.output.usd and writes else ())
        meshed = set(meshed_frames(scene, todo)) | usd_frames
        records = stage.records and writes
        # the run's frames recorded, skipped or not, and the neighbours meshed with them
        kept = meshed | wanted if records else meshed
        source = (item for item in source if item[0] in kept)
        if records:
            source = recording(scene, source)
        source = (item for item in source if item[0] in meshed)
        shot = Shot(scene, cameras, self.lenses)
        return render_loop(scene, source, shot, variant, todo, writes, usd_frames)


def _every_state(source: Iterable[FrameState]) -> list[FrameState]:
    """The states of `source`, all of them before any frame renders (the default camera frames
    them all): a stop asked for (`stopping`) stops them between two."""
    states = []
    for state in source:
        stopping.check()
        states.append(state)
    return states


#: frames, from the first, that the default camera frames (100 s at 24 fps): the same framing
#: for every chunk of a sequence, and a long one's first frames render without all of it
#: simulated first
FRAMED_FRAMES = 2400


def _states_needed(scene: Scene, frames: list[int]) -> list[int]:
    """The frames whose states a run of `frames` needs: those it meshes (`meshed_frames`: the
    frames either side too, where the shutter reaches their shapes), and with the default
    camera every frame it frames too (`FRAMED_FRAMES`), whichever frames a run renders."""
    needed = meshed_frames(scene, frames)
    if scene.render.camera is not None:
        return needed
    framed = min(scene.frames.count, FRAMED_FRAMES)
    return sorted(set(range(1, framed + 1)) | set(needed))


def _default_cameras(
    scene: Scene, states: list[FrameState], frames: list[int]
) -> dict[int, FrameCamera]:
    """The default camera (`camera.default_camera`, framing the bubbles of the first
    `FRAMED_FRAMES` frames' states) at each of
    `frames`, their neighbours and frame 1, its water checked as `preflight` checks a placed
    camera's: before anything is written, over the canvas."""
    from bubble_render.render.camera import default_camera
    from bubble_render.render.shot import canvas_scene, widened
    from bubble_render.render.water import check_water

    framing = default_camera(
        scene, [bubbles for frame, bubbles, _ in states if frame <= FRAMED_FRAMES]
    )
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
    named = stage_named(stage)
    frames = check_frames(scene, frames)
    if named.records and not named.renders:
        # the simulation files a render of `frames` reads: the frames either side too, where
        # the shutter reaches their shapes
        frames = meshed_frames(scene, frames)
    states = None
    camera = scene.render.camera
    if named.reads_records:  # inputs first
        states = recorded(scene, _states_needed(scene, frames))
    cameras = lenses = None
    if named.renders and camera is not None:
        from bubble_render.render.camera import frame_cameras, shot_lenses

        # every frame's (a track read once, here): a zoom's lenses are the whole shot's
        wanted = _with_neighbours(frames)
        shot = range(1, scene.frames.count + 1)
        every = frame_cameras(scene, {*wanted, *shot})
        cameras = {frame: every[frame] for frame in wanted}
        lenses = shot_lenses(every[frame] for frame in shot)
    check_machine(scene)
    if writes:
        preflight(scene, frames, named, cameras, lenses)
    elif named.renders:
        check_render(scene, cameras)
    poses = {(c.position, c.target, c.up) for c in (cameras or {}).values()}
    if cameras is not None and len(poses) > 1:
        # a moving camera may fly into a bubble: each frame is checked before any is written
        states = (
            states if states is not None else list(simulated(scene, _states_needed(scene, frames)))
        )
        _check_camera_outside(scene, states, cameras)
    return Prepared(scene, frames, named, states, cameras, lenses)


def run(
    scene: Scene, frames: list[int], stage: str, variant: str = "", overwrite: bool = False
) -> Generator[FrameDone]:
    """Run a stage over the requested frames: `prepare` it, then its frames as they are done
    (`Prepared.run`)."""
    return prepare(scene, frames, stage).run(variant, overwrite)
