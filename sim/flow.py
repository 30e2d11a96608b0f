"""The water's own motion (`world.flow`): how far it carries a bubble over a step.

The bubbles rise and zigzag relative to the water as they would in still water (their drag is
taken relative to it), so the water's displacement over the step is added to theirs: a uniform
current's velocity times the step, and a vortex's exact turn about its vertical axis by its
angle a step, so that a bubble on a circle about the axis stays on it.
"""

from __future__ import annotations

import numpy as np

from bubble_render.scene import Flow

__all__ = ["carried"]


def carried(flow: Flow, centers: np.ndarray, depths: np.ndarray, seconds: float) -> np.ndarray:
    """(N, 3) how far the water moves each bubble over `seconds`: x, y and z.

    Parameters
    ----------
    flow : Flow
    centers : (N, 2) float
        The bubbles' x and y, metres.
    depths : (N,) float
        Their z, metres.
    seconds : float
        The step.

    Examples
    --------
    >>> from bubble_render.scene import Vortex
    >>> turning = Flow(vortex=Vortex(center=(0.0, 0.0), angular_speed=np.pi / 2))
    >>> np.round(carried(turning, np.array([[1.0, 0.0]]), np.array([0.0]), 1.0), 12).tolist()
    [[-1.0, 0.0, -1.0]]
    """
    moved = np.tile(np.asarray(flow.uniform, dtype=np.float64) * seconds, (len(centers), 1))
    if flow.vortex is not None:
        axis = np.asarray(flow.vortex.center, dtype=np.float64)
        # counter-clockwise seen from above (+y): x turns towards -z
        turn = flow.vortex.angular_speed * seconds
        cosine, sine = np.cos(turn), np.sin(turn)
        across = centers[:, 0] - axis[0]
        deep = depths - axis[1]
        moved[:, 0] += cosine * across + sine * deep - across
        moved[:, 2] += -sine * across + cosine * deep - deep
    return moved
