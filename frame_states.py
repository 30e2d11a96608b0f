"""A run's simulation states, frame by frame: simulated, written to the simulation files as they
pass, or read back from them.

A frame's state is its number, its bubbles and their motion about it (`FrameState`). Simulation
is sequential (frame N needs N-1), so it always runs from the first step; only the requested
frames come out.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from bubble_render import stopping
from bubble_render.errors import SimulationError
from bubble_render.hashes import simulation_hash
from bubble_render.output import frame_paths
from bubble_render.scene import Scene
from bubble_render.sim import records, trajectory
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.trajectory import FrameMotion

__all__ = ["FrameState", "recorded", "recording", "simulated"]

#: one frame's simulated state: its number, its bubbles and their motion about it
FrameState = tuple[int, Bubbles, FrameMotion]


def simulated(scene: Scene, frames: list[int]) -> Iterator[FrameState]:
    """The requested frames' bubbles and their motion, simulated (one frame past the last, for
    the motion).

    When a step fails, the frame before it still comes (its motion to the next taken from the
    previous), and the failure is raised only if it is in a requested frame. A stop asked for
    (`stopping`) stops it at a frame on the way to one requested.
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
        elif current is not None:  # simulated on the way to a frame asked for: long, at times
            stopping.check()
        if frame is None or frame > last:
            return
        previous, current = (current[1] if current else None), (frame, following)


def _with_motion(item, previous, following):
    """One simulated frame and its motion."""
    frame, bubbles = item
    return frame, bubbles, trajectory.frame_motion(bubbles, previous, following)


def recording(scene: Scene, source) -> Iterator[FrameState]:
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


def recorded(scene: Scene, frames: list[int]) -> list[FrameState]:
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
