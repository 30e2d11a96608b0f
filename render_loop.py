"""A sequence's frames rendered three stages deep: while Mitsuba renders frame N in a worker
of its own, another builds frame N+1's meshes and reads its plate, and a third writes frame
N-1's files (or keeps its pixels); and the one Mitsuba scene a process keeps between runs.
"""

from __future__ import annotations

import atexit
import hashlib
import time
from collections import deque
from collections.abc import Callable, Generator, Iterable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from bubble_render.hashes import render_hash, render_seed
from bubble_render.output import RenderedFrame, usd_path, write_frame
from bubble_render.scene import Scene
from bubble_render.sim import trajectory
from bubble_render.sim.bubbles import Bubbles
from bubble_render.stages import FrameDone

if TYPE_CHECKING:  # the render stage's modules load only when a run renders
    from bubble_render.render.camera import FrameCamera
    from bubble_render.render.shot import Shot
    from bubble_render.sim.bubble_mesh import BubbleMesh

__all__ = [
    "IN_USE",
    "KEPT",
    "mesh_resolutions",
    "meshed_frames",
    "render_loop",
    "shapes_change_in_the_shutter",
]


def shapes_change_in_the_shutter(scene: Scene) -> bool:
    """Whether `scene`'s shutter has sub-frame states (open, more than one step), whose bubbles
    change their shapes towards the frames either side."""
    from bubble_render.render.shutter import shutter_times

    return len(shutter_times(scene.shutter, scene.render.motion_blur.steps)) > 1


def _either_side(frames: Iterable[int], count: int) -> list[int]:
    """`frames` and the frames either side of each, within a sequence of `count`.

    Examples
    --------
    >>> _either_side([1, 5], 5)
    [1, 2, 4, 5]
    """
    wanted = {frame + step for frame in frames for step in (-1, 0, 1)}
    return sorted(frame for frame in wanted if 1 <= frame <= count)


def meshed_frames(scene: Scene, frames: Iterable[int]) -> list[int]:
    """The frames a render of `frames` meshes: its own and, where the shutter changes the
    bubbles' shapes (`shapes_change_in_the_shutter`), those either side too, so that a frame
    renders alike in any run: alone, first or last of a chunk, in a stepped range, on a worker
    or after a resume.

    Examples
    --------
    >>> from bubble_render.scene_file import parse_scene, with_overrides
    >>> text = "version: 1\\nframes: {count: 9}\\nsimulation: {mode: realistic}\\n"
    >>> blurred = parse_scene(text + "bubbles: {placed: [{center: [0, 0], radius: 0.001}]}")
    >>> sharp = with_overrides(blurred, {"render.motion_blur.shutter": 0.0})
    >>> meshed_frames(blurred, [1, 5]), meshed_frames(sharp, [1, 5])
    ([1, 2, 4, 5, 6], [1, 5])
    """
    if shapes_change_in_the_shutter(scene):
        return _either_side(frames, scene.frames.count)
    return sorted(set(frames))


def render_loop(
    scene: Scene,
    source,
    shot: Shot,
    variant: str,
    todo: set[int],
    writes: bool = True,
    usd_frames: frozenset[int] = frozenset(),
) -> Generator[FrameDone]:
    """Render the `todo` frames of `source`, three stages deep, each written to its files
    (`_written`), or with `writes` off kept in memory (`_held`: no file, no distorted copy, no
    USD stage); the others of `source` are meshed only: for the shapes of their neighbours'
    shutters (`meshed_frames`), and those of `usd_frames` (the run's) for the USD stage.

    While Mitsuba renders frame N (it releases the GIL) in a worker of its own, one worker
    builds frame N+1's meshes (pymeshlab releases it too) and reads its plate, and another
    writes frame N-1's files, so a frame costs little more than its render. A frame is reported
    done as soon as its files are on disk, while the next one renders.
    """
    from bubble_render.render.images import StillBackdrop
    from bubble_render.render.shot import meshes_in_view, motion_in_view
    from bubble_render.render.variant import with_jit_flags
    from bubble_render.sim.mesh import build_meshes

    frames = iter(source)
    renderer = None
    finish = _written if writes else _held
    usd_stage = None
    if writes and scene.output.usd:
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
        # a plate sequence's frame, a moving camera's light and the obstacles' holdout, read
        # and made here too
        inputs = shot.inputs(frame) if shot.changes and frame in todo else None
        holdout = shot.holdout(frame) if frame in todo else None
        return frame, bubbles, motion, meshes, inputs, holdout, time.perf_counter() - start

    try:
        with (
            ThreadPoolExecutor(max_workers=1) as mesher,
            ThreadPoolExecutor(max_workers=1) as tracer,
            ThreadPoolExecutor(max_workers=1) as writer,
        ):
            # an open shutter changes each bubble's shape towards the next frame's: its meshes
            # are wanted before the frame renders, so the mesher works two frames ahead
            ahead = 2 if shapes_change_in_the_shutter(scene) else 1
            upcoming: deque = deque()

            def look_ahead() -> None:
                while len(upcoming) < ahead:
                    upcoming.append(mesher.submit(meshed, next(frames, None)))

            look_ahead()
            pending = None
            # the frame before's number and meshes, for the shapes across the shutter
            previous: tuple[int, list[BubbleMesh]] | None = None
            plate = np.zeros((0, 0, 3), np.float32)  # the renderer's, once it is made
            # the distorted copies are files: a frame kept in memory is the plate's frame alone
            distortion = shot.distortion_source() if writes else None
            backdrop = None if shot.plate_sequence else StillBackdrop()
            start = time.perf_counter()
            while (current := upcoming.popleft().result()) is not None:
                frame, bubbles, motion, meshes, inputs, holdout, mesh_seconds = current
                look_ahead()
                before = previous[1] if previous is not None and previous[0] == frame - 1 else None
                previous = frame, meshes
                if frame not in todo:  # only meshed
                    if usd_stage is not None and frame in usd_frames:
                        usd_stage.add_frame(frame, meshes, list(bubbles.parents), motion.forward)
                    continue
                render_start = time.perf_counter()
                if renderer is None:
                    plate, sky = shot.first(frame)
                    renderer = _renderer(shot, plate, sky, variant)
                    IN_USE.add(id(renderer))
                    if renderer.moved and not shot.changes:  # kept from a run that moved it
                        renderer.restore(plate, sky)
                if inputs is not None:
                    plate = inputs.plate
                    if shot.plate_sequence:
                        renderer.set_plate(plate)
                    rotation, translation = inputs.view or (np.eye(3), np.zeros(3))
                    renderer.set_view(inputs.sky, rotation, translation)
                    renderer.set_lens(shot.cameras[frame])
                filmed = None  # the plate a distorted frame is composited over
                if distortion is not None:
                    filmed = shot.filmed_plate(frame) if inputs is None else inputs.filmed
                seed = render_seed(scene, frame)
                views = (shot.view(frame - 1), shot.view(frame), shot.view(frame + 1))
                neighbours = None
                if ahead > 1:
                    following = upcoming[0].result()  # built while the frame before rendered
                    if following is not None and following[0] != frame + 1:
                        following = None  # a stepped range's next frame: not this one's next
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
                if holdout is not None:
                    from bubble_render.render.holdout import held_out

                    held_out(result, holdout, plate)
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
                    filmed,
                    backdrop,
                    None if inputs is None else inputs.shown,
                )
                pending = writer.submit(finish, job)
            if pending is not None:
                yield replace(pending.result(), seconds=time.perf_counter() - start)
    finally:
        if renderer is not None:
            IN_USE.discard(id(renderer))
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


#: the renderers a render loop of this process is using now (by id)
IN_USE: set[int] = set()
#: the process's one Mitsuba scene, kept from run to run (a Dask worker renders many chunks):
#: loading one costs a second, and Mitsuba keeps some memory of every scene it loads
KEPT: dict = {}
# let go of it before drjit shuts down at exit (a Dask worker's would crash the process)


atexit.register(KEPT.clear)


def _renderer(shot: Shot, plate: np.ndarray, sky: np.ndarray, variant: str):
    """The `SequenceRenderer` of this shot (its scene, reference camera and lenses), plate,
    environment and variant: the one kept from an earlier run when it is of them and no loop
    uses it now (`IN_USE`: a run left suspended has its next frame rendering), else a new one,
    kept in its place if none is."""
    from bubble_render.render.sequence import SequenceRenderer

    lenses = shot.lenses
    key = (
        render_hash(shot.canvas, variant),
        repr(shot.reference),
        repr([camera.lens() for camera in lenses]),
        hashlib.sha256(plate.tobytes() + sky.tobytes()).hexdigest(),
    )
    kept = KEPT.get(key)
    if kept is not None and id(kept) not in IN_USE:
        return kept
    renderer = SequenceRenderer(shot.canvas, shot.reference, plate, sky, variant, lenses)
    if kept is None:
        KEPT.clear()
        KEPT[key] = renderer
    return renderer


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
