"""The water's own motion (`world.flow`): how far it carries a bubble over a step.

The bubbles rise and zigzag relative to the water as they would in still water (their drag is
taken relative to it), so the water's displacement over the step is added to theirs: a uniform
current's velocity times the step, a vortex's exact turn about its vertical axis by its
angle a step, so that a bubble on a circle about the axis stays on it, and turbulence's
velocity where the bubble is, at the step's start, times the step.

Turbulence is curl noise (Bridson, Hourihan and Nordenstam, "Curl-noise for procedural fluid
flow", SIGGRAPH 2007): the velocity is the curl of a vector potential, so it is divergence-free
and the water neither gathers nor thins. The potential here is a sum of `MODES` sinusoids
``a_m sin(k_m . x + phi_m + w t)`` with wave vectors of one length ``2 pi / scale`` in random
directions; its curl is ``sum cos(k_m . x + phi_m + w t) (k_m x a_m)`` in closed form, each
term divergence-free on its own (``k . (k x a) = 0``). The amplitudes are scaled so that the
root-mean-square speed is `speed`, and ``w = 2 pi speed / scale``: an eddy turns over in the
time the water crosses it.
"""

from __future__ import annotations

import numpy as np

from bubble_render.scene import Flow, Turbulence

__all__ = ["MODES", "carried", "turbulent_velocity"]

#: sinusoidal modes of the turbulence's potential
MODES = 16


def carried(
    flow: Flow, centers: np.ndarray, depths: np.ndarray, seconds: float, time: float = 0.0
) -> np.ndarray:
    """(N, 3) how far the water moves each bubble over the `seconds` from `time`: x, y and z.

    Parameters
    ----------
    flow : Flow
    centers : (N, 2) float
        The bubbles' x and y, metres.
    depths : (N,) float
        Their z, metres.
    seconds : float
        The step.
    time : float
        The simulation's time at the step's start, seconds (turbulence changes with it).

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
    if flow.turbulence is not None:
        points = np.column_stack([centers, depths])
        moved += turbulent_velocity(flow.turbulence, points, time) * seconds
    return moved


def turbulent_velocity(turbulence: Turbulence, points: np.ndarray, time: float) -> np.ndarray:
    """(N, 3) the turbulence's velocity at (N, 3) `points` (x, y, z metres) at `time`, m/s.

    Examples
    --------
    >>> field = Turbulence(speed=0.05, scale=0.02)
    >>> velocity = turbulent_velocity(field, np.random.default_rng(0).uniform(0, 1, (4000, 3)), 0)
    >>> round(float(np.sqrt((velocity**2).sum(axis=1).mean())), 2)
    0.05
    """
    wave_vectors, curls, phases = _modes(turbulence)
    angular = 2.0 * np.pi * turbulence.speed / turbulence.scale
    arguments = np.asarray(points, dtype=np.float64) @ wave_vectors.T + phases + angular * time
    return np.cos(arguments) @ curls


def _modes(turbulence: Turbulence) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The turbulence's (MODES, 3) wave vectors, the (MODES, 3) curls ``k x a`` of its
    amplitudes, scaled to its speed, and its (MODES,) phases: from its own seed alone."""
    rng = np.random.default_rng(turbulence.seed)
    directions = rng.normal(size=(MODES, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    wave_vectors = directions * (2.0 * np.pi / turbulence.scale)
    curls = np.cross(wave_vectors, rng.normal(size=(MODES, 3)))
    # the mean of cos^2 is a half: the sum of the modes' squared curls over 2 is the mean square
    curls *= turbulence.speed / np.sqrt((curls**2).sum() / 2.0)
    return wave_vectors, curls, rng.uniform(0.0, 2.0 * np.pi, MODES)
