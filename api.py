"""The Python API's own functions: a scene's simulation and its rendered frames, each usable
alone (`bubble_render` re-exports them with the scene loader and the mesher)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from bubble_render.pipeline import FrameDone, run
from bubble_render.scene import Scene
from bubble_render.sim.bubbles import Bubbles

__all__ = ["render_frames", "simulate"]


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
) -> Iterator[FrameDone]:
    """Simulate and render `frames` (default: all) into ``scene.output.directory``, each
    yielded once its files are on disk, as ``bubble-render SCENE`` does.

    Parameters
    ----------
    variant : str
        A Mitsuba variant, or ``auto``: ``llvm_ad_rgb`` where a working libLLVM is found, else
        ``scalar_rgb``.
    overwrite : bool
        Render the frames the output folder's manifest has whole too (they are skipped
        otherwise).

    Raises
    ------
    SceneError
        Frames outside the sequence, or outputs that cannot be written where they would go.
    RenderError
        A variant this machine cannot run, or a render that failed.
    """
    from bubble_render.render.variant import choose_variant

    chosen = choose_variant(variant).variant
    every = frames if frames is not None else list(range(1, scene.frames.count + 1))
    return run(scene, every, "all", chosen, overwrite)
