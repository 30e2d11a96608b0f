"""The Python API's own functions: a scene's simulation and its rendered frames, each usable
alone (`bubble_render` re-exports them with the scene loader and the mesher)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from bubble_render.pipeline import prepare
from bubble_render.render.passes import FrameImages
from bubble_render.scene import Scene
from bubble_render.sim.bubbles import Bubbles
from bubble_render.stages import FrameDone

__all__ = ["render_frames", "render_frames_iter", "render_images", "simulate"]


def simulate(scene: Scene) -> Iterator[tuple[int, Bubbles]]:
    """The scene's frames, from 1, with their bubbles: simulated from the scene's own seed, as
    every run of the scene simulates them.

    Raises
    ------
    SimulationError
        When a contour stops being finite, naming the frame and the bubble.
    """
    from bubble_render.sim import simulate as simulation

    return simulation.frames(scene, np.random.default_rng(scene.seed))


def render_frames(
    scene: Scene,
    frames: list[int] | None = None,
    variant: str = "auto",
    overwrite: bool = False,
) -> list[FrameDone]:
    """Simulate and render `frames` (default: all) into ``scene.output.directory`` now, as
    ``bubble-render SCENE`` does; each frame's `FrameDone` (its files, its timings), in order.

    Parameters
    ----------
    frames : list of int, optional
        Frames of the sequence, from 1.
    variant : str
        A Mitsuba variant, or ``auto``: ``llvm_ad_rgb`` where a working libLLVM is found, else
        ``scalar_rgb``.
    overwrite : bool
        Render the frames the output folder's manifest has whole too (they are skipped
        otherwise, each a `FrameDone` with ``skipped``).

    Raises
    ------
    SceneError
        Frames outside the sequence, or outputs that cannot be written where they would go.
    RenderError
        A variant this machine cannot run, or a render that failed.
    """
    return list(render_frames_iter(scene, frames, variant, overwrite))


def render_frames_iter(
    scene: Scene,
    frames: list[int] | None = None,
    variant: str = "auto",
    overwrite: bool = False,
) -> Iterator[FrameDone]:
    """`render_frames` as an iterator: the run is checked at once (a refusal raises here), and
    each frame renders as the iterator is advanced, its `FrameDone` yielded once its files are
    on disk; a loop left early renders no more."""
    prepared = prepare(scene, _frames(scene, frames), "all")
    return prepared.run(_variant(variant), overwrite)


def render_images(
    scene: Scene, frames: list[int] | None = None, variant: str = "auto"
) -> Iterator[FrameImages]:
    """Simulate and render `frames` (default: all) into memory: each frame's `FrameImages`
    (its element, composite and passes as numpy arrays), yielded as it is rendered. No file is
    read or written (no image, manifest, simulation file or USD stage; ``output.distortion``,
    which the files carry, is not applied, and the plate is taken as it is). The run is checked
    at once.

    Raises
    ------
    SceneError
        Frames outside the sequence, or a camera inside a bubble or in too deep a water.
    RenderError
        A variant this machine cannot run, or a render that failed.
    """
    prepared = prepare(scene, _frames(scene, frames), "all", writes=False)
    return prepared.images(_variant(variant))


def _frames(scene: Scene, frames: list[int] | None) -> list[int]:
    return list(range(1, scene.frames.count + 1)) if frames is None else list(frames)


def _variant(variant: str) -> str:
    from bubble_render.render.variant import choose_variant

    return choose_variant(variant).variant
