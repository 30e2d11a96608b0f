"""Motion blur and scene scale: what one frame hands Mitsuba across its shutter.

A frame is the average of `steps` sub-frame states, at times spread evenly over a shutter
centred on the frame, so a streak's centre is where the simulation put the bubble at the frame
(the data layers, like the colour, are averaged over the streak). Within the shutter each bubble
moves along the parabola through where the simulation put it at the previous frame, this one
and the next (`state_offsets`): a smooth curve through its own path, without a kink at the
frame. Each state gets an equal share of the samples, and each of its samples its own time
within the state's share of the shutter (`state_spread`): the JIT tracer carries the sample's
camera ray into the state's geometry by the motion of the bubble the pixel sees
(`state_velocities` over the time between them), so a highlight draws a continuous line, not a
row of dots, whatever the number of states.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bubble_render.scene import Scene

__all__ = [
    "Copies",
    "apart",
    "mitsuba_scale",
    "shutter_times",
    "state_offsets",
    "state_seed",
    "state_spread",
    "state_velocities",
    "to_mitsuba",
]


def shutter_times(shutter: float, steps: int) -> np.ndarray:
    """(k,) sub-frame times in frame intervals, relative to the frame: centred, evenly spread.

    A closed shutter (0) gives the frame alone, whatever `steps` says.

    Examples
    --------
    >>> shutter_times(0.5, 4).tolist()
    [-0.1875, -0.0625, 0.0625, 0.1875]
    >>> shutter_times(0.0, 8).tolist()
    [0.0]
    """
    if shutter == 0:
        return np.zeros(1)
    return shutter * ((np.arange(steps) + 0.5) / steps - 0.5)


def state_spread(shutter: float, steps: int) -> float:
    """The time each sub-frame state's samples spread over, frame intervals: its share of the
    shutter (0 when it is closed).

    Examples
    --------
    >>> state_spread(0.5, 4), state_spread(0.0, 8)
    (0.125, 0.0)
    """
    return shutter / steps if shutter > 0 else 0.0


def state_offsets(time: float, backward: np.ndarray, forward: np.ndarray) -> np.ndarray:
    """(N, 3) displacement of each bubble at sub-frame `time` (frame intervals from the frame):
    on the parabola through its places at the previous frame (``-backward``), this one (0) and
    the next (``forward``).

    Parameters
    ----------
    time : float
    backward, forward : (N, 3) float
        Each bubble's motion from the previous frame to this one, and from this one to the
        next, in scene units.

    Examples
    --------
    >>> back, ahead = np.array([[1.0, 0, 0]]), np.array([[3.0, 0, 0]])
    >>> [float(state_offsets(t, back, ahead)[0, 0]) for t in (-1.0, 0.0, 1.0)]
    [-1.0, 0.0, 3.0]
    """
    return time * (backward + forward) / 2 + time * time * (forward - backward) / 2


def state_velocities(time: float, backward: np.ndarray, forward: np.ndarray) -> np.ndarray:
    """(N, 3) each bubble's velocity at sub-frame `time`, scene units per frame interval: the
    derivative of `state_offsets`' parabola.

    Examples
    --------
    >>> back, ahead = np.array([[1.0, 0, 0]]), np.array([[3.0, 0, 0]])
    >>> [float(state_velocities(t, back, ahead)[0, 0]) for t in (-0.5, 0.0, 0.5)]
    [1.0, 2.0, 3.0]
    """
    return (backward + forward) / 2 + time * (forward - backward)


def state_seed(seed: int, index: int) -> int:
    """The sample seed of sub-frame state `index`: the frame's own seed for the first, so a
    closed shutter renders exactly the frame it always did."""
    return (seed + index * 0x9E3779B9) % (1 << 32)


def mitsuba_scale(scene: Scene) -> float:
    """Mitsuba units per scene unit: bubbles of typical radius 1.

    Mitsuba offsets every new ray by about 1e-4 of its own units, which bends the rays of
    sub-millimetre bubbles measurably too little when the scene is in metres. The scale comes
    from the scene file's bubble sizes (the median of: the median placed radius or the geometric
    mean of the random range, and each source's mean radius or its range's geometric mean), so
    every frame and every chunk of a sequence gets the same one, and a scene
    with every length multiplied by 1000 hands Mitsuba the same numbers.
    """
    spec = scene.bubbles
    typical = []
    if spec.random is not None:
        typical.append(float(np.sqrt(spec.random.radius[0] * spec.random.radius[1])))
    elif spec.placed:
        typical.append(float(np.median([bubble.radius for bubble in spec.placed])))
    for source in spec.sources:
        law = source.radius
        typical.append(law.mean if law.distribution == "lognormal" else np.sqrt(np.prod(law.range)))
    return 1.0 / float(np.median(typical)) if typical else 1.0


def to_mitsuba(points, origin, scale: float) -> np.ndarray:
    """(..., 3) scene points in Mitsuba's frame: about `origin` (a point near the bubbles, where
    Mitsuba's ray offset is smallest), times `scale` (`mitsuba_scale`)."""
    return (np.asarray(points, dtype=np.float64) - origin) * scale


class Copies(NamedTuple):
    """A frame's sub-frame states laid apart in the one bubbles' mesh, so that one acceleration
    structure and one kernel launch hold them all: each state's bubbles are a copy of the
    frame's, moved to that state's time and then by its row of `offsets`, far enough that the
    copies' boxes do not meet. A sample takes its state from its time, and its rays, clipped to
    the box every state's bubbles lie in (`low`, `high`) and moved by its state's offset, meet
    that state's copy alone.

    offsets : (k, 3) float
        Where each state's copy lies from where its bubbles are, Mitsuba units.
    low, high : (3,) float
        The corners of a box holding every state's bubbles, and what they sweep through in
        their share of the shutter, where they are.
    """

    offsets: np.ndarray
    low: np.ndarray
    high: np.ndarray


def apart(spheres: list[tuple[np.ndarray, np.ndarray]]) -> Copies:
    """Copies of k sub-frame states whose bubbles lie in the (N, 3) centres and (N,) radii of
    `spheres` (one pair per state): laid on a grid as near a cube as k allows, about where they
    are (Mitsuba's ray offset grows with the distance from its origin), each step of the grid
    a little longer than the box that holds them all along its axis.

    Examples
    --------
    >>> one = (np.zeros((1, 3)), np.ones(1))
    >>> copies = apart([one, one])
    >>> np.round(copies.low, 4).tolist(), np.round(copies.high, 4).tolist()
    ([-1.0002, -1.0002, -1.0002], [1.0002, 1.0002, 1.0002])
    >>> np.round(copies.offsets, 3).tolist()
    [[-1.011, 0.0, 0.0], [1.011, 0.0, 0.0]]
    """
    centres = np.vstack([centre for centre, _ in spheres])
    radii = np.concatenate([radius for _, radius in spheres])[:, None]
    low, high = (centres - radii).min(axis=0), (centres + radii).max(axis=0)
    extent = high - low
    size = max(float(extent.max()), 1.0)
    step = 1.01 * extent + 1e-3 * size
    # a little room: a ray clipped to the box starts on its side, rounded, not inside a bubble
    low, high = low - 1e-4 * size, high + 1e-4 * size
    count = len(spheres)
    side = math.ceil(round(count ** (1 / 3), 9))
    index = np.arange(count)
    grid = np.stack([index % side, index // side % side, index // side**2], axis=1)
    grid = grid - grid.max(axis=0) / 2
    return Copies(grid * step, low, high)
