"""Motion blur and scene scale: what one frame hands Mitsuba across its shutter.

A frame is the average of `steps` sub-frame states, at times spread evenly over a shutter
centred on the frame, so a streak's centre is where the simulation put the bubble at the frame
(the data layers, like the colour, are averaged over the streak). Within the shutter each bubble
moves in a straight line along its own motion: backwards to the previous frame before the
centre, forwards to the next after it. Each state gets an equal share of the samples.
"""

from __future__ import annotations

import numpy as np

from bubble_render.scene import Scene

__all__ = ["mitsuba_scale", "shutter_times", "state_offsets", "state_seed", "to_mitsuba"]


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


def state_offsets(time: float, backward: np.ndarray, forward: np.ndarray) -> np.ndarray:
    """(N, 3) displacement of each bubble at sub-frame `time` (frame intervals from the frame).

    Parameters
    ----------
    time : float
    backward, forward : (N, 3) float
        Each bubble's motion from the previous frame to this one, and from this one to the
        next, in scene units.
    """
    return time * (backward if time < 0 else forward)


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
