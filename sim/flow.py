"""The water's own motion (`world.flow`): how far it carries a bubble over a step.

The bubbles rise and zigzag relative to the water as they would in still water (their drag is
taken relative to it), so the water's displacement over the step is added to theirs: a uniform
current's velocity times the step, a vortex's exact turn about its vertical axis by its
angle a step, so that a bubble on a circle about the axis stays on it, and turbulence's
velocity where the bubble is, at the step's start, times the step, and a grid's likewise
(`read_flow_grid`: trilinear between its nodes, its nearest side's beyond its box).

Turbulence is curl noise (Bridson, Hourihan and Nordenstam, "Curl-noise for procedural fluid
flow", SIGGRAPH 2007): the velocity is the curl of a vector potential, so it is divergence-free
and the water neither gathers nor thins. The potential here is a sum of `MODES` sinusoids
``a_m sin(k_m . x + phi_m + w t)`` with wave vectors of one length ``2 pi / scale`` in random
directions; its curl is ``sum cos(k_m . x + phi_m + w t) (k_m x a_m)`` in closed form, each
term divergence-free on its own (``k . (k x a) = 0``). The amplitudes are scaled so that the
root-mean-square speed is `speed`, and ``w = 2 pi speed / scale``: an eddy turns over in the
time the water crosses it.

Wakes (``wakes: true``) are the laminar far wake of a body that the fluid drags with force
``F`` (Landau and Lifshitz, "Fluid Mechanics", 2nd ed. 1987, section 21): at a distance ``x``
behind it and ``r`` from its path the fluid follows it at ``F / (4 pi rho nu x) exp(-U r^2 /
(4 nu x))``. A bubble rising at its terminal speed ``U`` is dragged by its buoyancy, ``F = rho g
V``, so its wake lifts the water below it at ``g V / (4 pi nu x) exp(-U r^2 / (4 nu x))``: a
narrow column (a millimetre across a few centimetres below a 2 mm bubble) that carries the
bubbles in line behind it faster, as bubble chains are seen to be. The formula holds far
behind (``x`` much more than the diameter) in laminar flow; nearer than `WAKE_NEAR` diameters
it is held at its value there, no wake is faster than the bubble making it, and the wakes of
the bubbles above one add, up to the fastest of them.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np

from bubble_render.files import regular_file
from bubble_render.scene import Flow, Turbulence

__all__ = [
    "MAX_GRID_BYTES",
    "MODES",
    "FlowGridError",
    "carried",
    "grid_velocity",
    "read_flow_grid",
    "turbulent_velocity",
    "wake_velocity",
]

#: the largest velocity grid file read (a 256^3 grid of float32 velocities is 200 MB)
MAX_GRID_BYTES = 256 << 20

#: sinusoidal modes of the turbulence's potential
MODES = 16
#: diameters behind a bubble nearer than which its wake is held at its value there (the far
#: wake's formula grows without bound as x goes to 0)
WAKE_NEAR = 2.0
#: bubbles a block of the wakes' pairwise sums takes (its arrays are this times the count)
WAKE_BLOCK = 256


def carried(
    flow: Flow,
    centers: np.ndarray,
    depths: np.ndarray,
    seconds: float,
    time: float = 0.0,
    grid: np.ndarray | None = None,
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
    grid : (nx, ny, nz, 3) float, optional
        ``flow.grid``'s velocities (`read_flow_grid`), where it has one.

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
    points = np.column_stack([centers, depths])
    if flow.turbulence is not None:
        moved += turbulent_velocity(flow.turbulence, points, time) * seconds
    if flow.grid is not None and grid is not None:
        moved += grid_velocity(grid, flow.grid.low, flow.grid.high, points) * seconds
    return moved


class FlowGridError(ValueError):
    """A velocity grid file that cannot be read as one."""


def read_flow_grid(path: Path) -> np.ndarray:
    """The (nx, ny, nz, 3) float64 velocities of the `.npy` grid file at `path`, read once
    while the file stays as it is (preflight and the simulation both ask for it).

    Raises
    ------
    FlowGridError
        Naming what is wrong: unreadable, no regular file, too large, not a NumPy array of
        numbers of that shape with at least 2 nodes along each axis, or not finite.
    """
    try:
        status = regular_file(path, MAX_GRID_BYTES)
    except ValueError as error:
        raise FlowGridError(str(error)) from None
    return _read_grid(os.path.realpath(path), status.st_size, status.st_mtime_ns)


@functools.lru_cache(maxsize=4)
def _read_grid(path: str, size: int, mtime_ns: int) -> np.ndarray:
    """`read_flow_grid`'s velocities of the file at `path` with this size and modification
    time."""
    try:
        # no pickles: a .npy of objects could run code
        values = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as error:
        raise FlowGridError(f"cannot be read as a NumPy array: {str(error)[:120]}") from None
    if not isinstance(values, np.ndarray) or values.dtype.kind not in "fiu":
        raise FlowGridError("does not hold an array of numbers")
    if values.ndim != 4 or values.shape[3] != 3 or min(values.shape[:3]) < 2:
        raise FlowGridError(
            f"holds an array of shape {values.shape}, not (nx, ny, nz, 3) with nx, ny, nz >= 2"
        )
    values = values.astype(np.float64)
    if not np.isfinite(values).all():
        raise FlowGridError("holds a velocity that is not finite")
    values.flags.writeable = False  # shared by every caller of the cache
    return values


def grid_velocity(grid: np.ndarray, low, high, points: np.ndarray) -> np.ndarray:
    """(N, 3) the velocity of the (nx, ny, nz, 3) `grid` over the box from `low` to `high` at
    (N, 3) `points`: trilinear between its nodes, its nearest side's beyond the box.

    Examples
    --------
    >>> shear = np.zeros((2, 2, 2, 3))
    >>> shear[:, 1, :, 0] = 1.0  # 1 m/s across at the top, still at the bottom
    >>> grid_velocity(shear, (0, 0, 0), (1, 1, 1), np.array([[0.5, 0.25, 0.5], [0, 3, 0]]))
    array([[0.25, 0.  , 0.  ],
           [1.  , 0.  , 0.  ]])
    """
    nodes = np.asarray(grid.shape[:3]) - 1
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    place = np.clip((np.asarray(points, dtype=np.float64) - low) / (high - low), 0.0, 1.0) * nodes
    below = np.minimum(np.floor(place).astype(np.int64), nodes - 1)
    weight = place - below
    velocity = np.zeros((len(place), 3))
    for corner in np.ndindex(2, 2, 2):
        offset = np.asarray(corner)
        share = np.prod(np.where(offset, weight, 1.0 - weight), axis=1)
        index = below + offset
        velocity += share[:, None] * grid[index[:, 0], index[:, 1], index[:, 2]]
    return velocity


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


def wake_velocity(
    positions: np.ndarray, speeds: np.ndarray, volumes: np.ndarray, diameters: np.ndarray
) -> np.ndarray:
    """(N,) the upward speed, metres per second, at which the wakes of the bubbles above each
    of N bubbles lift the water where it is (module docstring).

    Parameters
    ----------
    positions : (N, 3) float
        The bubbles' centres, metres (x, y up, z).
    speeds : (N,) float
        Their rise speeds through the water, metres per second.
    volumes, diameters : (N,) float
        Their volumes (cubic metres) and equivalent diameters (metres).

    Examples
    --------
    >>> above = np.array([[0.0, 0.03, 0.0], [0.0, 0.0, 0.0]])  # 3 cm above the second
    >>> volume = 4 / 3 * np.pi * 0.001**3
    >>> lift = wake_velocity(above, np.array([0.2, 0.2]), np.full(2, volume), np.full(2, 0.002))
    >>> bool(lift[0] == 0.0), round(float(lift[1]), 4)  # g V / (4 pi nu x)
    (True, 0.1088)
    """
    from bubble_render.sim.physics import GRAVITY, VISCOSITY, WATER_DENSITY

    count = len(positions)
    kinematic = VISCOSITY / WATER_DENSITY
    lift = np.zeros(count)
    for start in range(0, count, WAKE_BLOCK):
        rows = slice(start, start + WAKE_BLOCK)
        # each bubble of the block (rows) in the wake of every bubble (columns)
        behind = positions[None, :, 1] - positions[rows, None, 1]
        distance = np.maximum(behind, WAKE_NEAR * diameters[None, :])
        across = (positions[None, :, 0] - positions[rows, None, 0]) ** 2
        across += (positions[None, :, 2] - positions[rows, None, 2]) ** 2
        wake = GRAVITY * volumes[None, :] / (4.0 * np.pi * kinematic * distance)
        wake *= np.exp(-speeds[None, :] * across / (4.0 * kinematic * distance))
        leaders = np.where(behind > 0, speeds[None, :], 0.0)  # the speeds of those above
        wake = np.minimum(wake, leaders)
        lift[rows] = np.minimum(wake.sum(axis=1), leaders.max(axis=1, initial=0.0))
    return lift
