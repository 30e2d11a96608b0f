"""Bubble sources (``bubbles.sources``): emitters that release bubbles as the sequence runs.

A source releases ``burst`` bubbles in its ``start`` frame, then ``rate`` bubbles a second
(realistic mode) or a step (paper mode) until its ``stop`` frame, evenly: by the end of step k of
its life it has released ``floor(rate_per_step * k)`` of them, so a column of bubbles from an air
stone is as steady as its rate. Each bubble is born round and at rest, at a point of the
source's shape (a point; a disc, horizontal, spread over x and the depth z; or a box in the
simulation plane), with a radius from its distribution (uniform, or log-normal by its mean and
the standard deviation of its log, as real bubble sizes are, kept within a quarter and four
times the mean). A bubble is born only where it overlaps no bubble in the plane (coalescence
would merge it at once; a bubble reaches as far as its contour's farthest point): one that
finds no free place in `PLACES` tries waits for the next step, so births are never lost, only
delayed while the source is crowded; once `CROWDED` in a row find none, the source is full for
the step and the rest wait untried. Free places are looked up in a grid of cells a new bubble
across (`_Occupancy`), so a step's work follows the bubbles it places, not their square: a
burst of 32 000 into a box that holds a few thousand takes 3 s, 8 000 took 13 s before.

Every source draws from its own random stream, seeded by the scene's seed and its name: adding
or removing a source changes the births of no other (their motion, which the bubbles share,
may change). Releases are deterministic for a seed.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace

import numpy as np

from bubble_render.scene import Scene, Source
from bubble_render.sim.bubbles import Bubbles

__all__ = ["PLACES", "Releases", "most_bubbles", "starting_bubbles", "steps_of"]

#: positions tried for a bubble in a step before it waits for the next
PLACES = 12
#: bubbles in a row that find no place before a source counts as full for the step: the rest
#: of its waiting bubbles wait for the next step untried (a burst of a million into a full
#: source would otherwise try them all, every step)
CROWDED = 32
#: a circle wider than this many cells of the placement grid is checked against every new
#: bubble rather than filed under the cells it covers (a rock-sized bubble over a source of
#: fine ones would take millions)
LARGE_CELLS = 8
#: log-normal radii are kept within this factor of their mean
RADIUS_FACTOR = 4.0


def steps_of(scene: Scene, source: Source) -> tuple[int, int, float]:
    """A source's first and last step (of the states frames show) and the bubbles it releases
    a step, besides its burst."""
    per_frame = scene.simulation.steps_per_frame
    last_step = (scene.frames.count - 1) * per_frame
    first = (source.start - 1) * per_frame
    stop = source.stop if source.stop is not None else scene.frames.count
    last = min(last_step, (stop - 1) * per_frame + per_frame - 1)
    per_step = source.rate
    if scene.simulation.mode == "realistic":
        per_step = source.rate / (scene.frames.fps * per_frame)
    return first, last, per_step


def starting_bubbles(scene: Scene) -> int:
    """The bubbles `scene` starts with: those placed and those drawn at random."""
    spec = scene.bubbles
    count = len(spec.placed) if spec.placed is not None else 0
    return count + (spec.random.count if spec.random is not None else 0)


def most_bubbles(scene: Scene) -> int:
    """The most bubbles a frame of `scene` can hold: those it starts with and all its sources
    release (merges and bursts only lower it)."""
    spec = scene.bubbles
    count = starting_bubbles(scene)
    for source in spec.sources:
        first, last, per_step = steps_of(scene, source)
        if last >= first:
            count += source.burst + math.floor(per_step * (last - first + 1))
    return count


class Releases:
    """The bubbles `scene`'s sources release, step by step.

    Parameters
    ----------
    scene : Scene
    """

    def __init__(self, scene: Scene):
        self.scene = scene
        self._sources = [
            (source, *steps_of(scene, source), _stream(scene.seed, source.name))
            for source in scene.bubbles.sources
        ]
        #: radii waiting for a free place, per source
        self._waiting: list[list[float]] = [[] for _ in self._sources]
        #: the side of the grid's cells that free places are looked up in: a new bubble's
        #: largest diameter
        self._cell = 2.0 * max(
            (_largest_radius(source) for source in scene.bubbles.sources), default=1.0
        )

    def at(self, step: int, bubbles: Bubbles, first_id: int) -> Bubbles:
        """The bubbles released at `step` (ids from `first_id`, born `step`), placed where they
        overlap none of `bubbles` nor each other."""
        parameters = self.scene.simulation
        centers: list[tuple[float, float]] = []
        radii: list[float] = []
        depths: list[float] = []
        phases: list[np.ndarray] = []
        occupied = None  # filed once a bubble is to be placed: most steps place none
        for index, (source, first, last, per_step, stream) in enumerate(self._sources):
            waiting = self._waiting[index]
            if first <= step <= last:
                count = math.floor(per_step * (step - first + 1))
                count -= math.floor(per_step * (step - first))
                count += source.burst if step == first else 0
                waiting.extend(_radii(source, stream, count))
            still: list[float] = []
            failures = 0  # one after another
            for number, radius in enumerate(waiting):
                if failures == CROWDED:  # the source is full: the rest wait for the next step
                    still.extend(waiting[number:])
                    break
                if occupied is None:
                    occupied = _Occupancy(*_reaches(bubbles), self._cell)
                place = _free_place(source, stream, radius, occupied)
                if place is None:
                    still.append(radius)
                    failures += 1
                    continue
                failures = 0
                (x, y, z) = place
                occupied.add(x, y, radius)
                centers.append((x, y))
                radii.append(radius)
                depths.append(z)
                phases.append(stream.uniform(0, 2 * np.pi, 2))
            self._waiting[index] = still
        phase, wobble_phase = np.array(phases).reshape(-1, 2).T
        realistic = parameters.mode == "realistic"
        born = Bubbles.circles(
            np.array(centers).reshape(-1, 2),
            np.array(radii),
            parameters.contour_points,
            parameters.dimension,
            phase if realistic else None,
            wobble_phase if realistic else None,
            first_id=first_id,
            born=step,
        )
        return replace(born, depths=np.array(depths, dtype=np.float64))


def _reaches(bubbles: Bubbles) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) the bubbles' centres and (N,) how far each reaches from it: its contour's
    farthest point (a bubble may not be round)."""
    centers = bubbles.centers
    reach = np.linalg.norm(bubbles.control_points - centers[:, None, :], axis=2)
    return centers, reach.max(axis=1) if len(bubbles) else np.zeros(0)


def _stream(seed: int, name: str) -> np.random.Generator:
    """The source's own random numbers: from the scene's seed and the source's name."""
    key = int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:8], "little")
    return np.random.default_rng([seed, key])


def _radii(source: Source, stream: np.random.Generator, count: int) -> list[float]:
    law = source.radius
    if law.distribution == "uniform":
        return stream.uniform(*law.range, size=count).tolist()
    # the mean of a log-normal is exp(mu + sigma^2 / 2)
    mu = math.log(law.mean) - law.spread**2 / 2
    radii = stream.lognormal(mu, law.spread, size=count)
    return np.clip(radii, law.mean / RADIUS_FACTOR, law.mean * RADIUS_FACTOR).tolist()


def _largest_radius(source: Source) -> float:
    """The largest radius `source` releases (`_radii`)."""
    law = source.radius
    return law.range[1] if law.distribution == "uniform" else law.mean * RADIUS_FACTOR


def _free_place(source, stream, radius, occupied: _Occupancy):
    """A point (x, y, depth) of the source's shape where a bubble of `radius` overlaps none of
    the circles `occupied` holds; None after `PLACES` tries."""
    cx, cy = source.center
    for _ in range(PLACES if source.shape != "point" else 1):
        if source.shape == "point":
            x, y, z = cx, cy, 0.0
        elif source.shape == "disc":
            distance = source.size[0] * math.sqrt(stream.uniform())
            angle = stream.uniform(0, 2 * np.pi)
            x, y, z = cx + distance * math.cos(angle), cy, distance * math.sin(angle)
        else:
            width, height = source.size
            x = cx + stream.uniform(-width / 2, width / 2)
            y, z = cy + stream.uniform(-height / 2, height / 2), 0.0
        if occupied.free(x, y, radius):
            return x, y, z
    return None


class _Occupancy:
    """Circles in the plane (the bubbles there and those placed this step), each filed under
    every cell of a square grid its bounding square touches: two circles that overlap share a
    cell, so a new one is checked against the few filed where it would lie, and placing n
    bubbles costs some n checks, not n squared.

    Parameters
    ----------
    centers : (N, 2) float
    radii : (N,) float
        How far each reaches from its centre.
    cell : float
        The grid's cell side (about a new bubble's diameter).
    """

    def __init__(self, centers: np.ndarray, radii: np.ndarray, cell: float):
        self._cell = cell
        self._cells: dict[tuple[int, int], list[int]] = {}
        self._centers: list[tuple[float, float]] = []
        self._radii: list[float] = []
        #: the circles too large to file by cell (each would take some hundreds): checked
        #: every time, few as they are
        self._large: list[int] = []
        for (x, y), radius in zip(centers.tolist(), radii.tolist(), strict=True):
            self.add(x, y, radius)

    def _span(self, x: float, y: float, radius: float):
        """The cells the square about (x, y) of half side `radius` touches."""
        low_i, high_i = math.floor((x - radius) / self._cell), math.floor((x + radius) / self._cell)
        low_j, high_j = math.floor((y - radius) / self._cell), math.floor((y + radius) / self._cell)
        return ((i, j) for i in range(low_i, high_i + 1) for j in range(low_j, high_j + 1))

    def add(self, x: float, y: float, radius: float) -> None:
        """File the circle about (x, y) of `radius`."""
        index = len(self._radii)
        self._centers.append((x, y))
        self._radii.append(radius)
        if radius > LARGE_CELLS * self._cell:
            self._large.append(index)
            return
        for key in self._span(x, y, radius):
            self._cells.setdefault(key, []).append(index)

    def free(self, x: float, y: float, radius: float) -> bool:
        """Whether a circle about (x, y) of `radius` overlaps none of those filed."""
        near = {index for key in self._span(x, y, radius) for index in self._cells.get(key, ())}
        near.update(self._large)
        if not near:
            return True
        chosen = sorted(near)
        centers = np.array([self._centers[index] for index in chosen])
        radii = np.array([self._radii[index] for index in chosen])
        return not np.any(np.hypot(*(centers - (x, y)).T) < radii + radius)
