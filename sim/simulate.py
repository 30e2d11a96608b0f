"""NDgBCA (the paper's Algorithm 1), one step at a time, with every bubble's area or volume held.

Each step follows the paper's (12), ``P' = P - tau n + v + eps``: the deformation (5)-(8), the rise
and the swing move the contour points; each contour is refitted and resampled evenly in arc
length (step 4); touching contours merge (steps 5-10); then each contour is scaled about its
centroid to its held measure, so that area (2D mode) or volume (3D mode) is kept exactly rather
than approximately. Bubbles whose centroid passes the water surface burst and leave the state,
or in realistic mode rest there first for `simulation.surface_lifetime` seconds.

In realistic mode the deformation relaxes each contour towards its bubble's oblate, wobbling
ellipse instead of the circle, and the motion is the bubble's rise, accelerating from rest, and
its oscillating path; the speeds and phases they need are per-bubble state in `Bubbles`.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from functools import partial

import numpy as np
import shapely

from bubble_render.errors import SceneError, SimulationError
from bubble_render.scene import Flow, Scene, Simulation
from bubble_render.sim import bspline, coalescence, contour, deformation, flow, motion, physics
from bubble_render.sim.bubbles import VERTICAL, Bubbles
from bubble_render.sim.obstacles import ObstacleError, Obstacles, read_obstacle
from bubble_render.sim.revolution import revolved_volume
from bubble_render.sim.sources import Releases

__all__ = ["PHASES", "Simulator", "frames", "initial_bubbles"]

#: the phases of a step, in the order they run, as the timings report them (the paper's Fig. 9)
PHASES = ("deformation", "motion", "spline fit", "broad phase", "union", "conservation")


def initial_bubbles(scene: Scene, rng: np.random.Generator) -> Bubbles:
    """The bubbles of the scene file at the start, placed or drawn from `rng` (uniform radii and
    centres); none for a scene of sources alone (`sources.Releases` adds theirs).

    In realistic mode their path and shape oscillations start at phases drawn from `rng`.
    """
    spec = scene.bubbles
    centers, radii = np.zeros((0, 2)), np.zeros(0)  # sources alone: none at the start
    depths = None
    if spec.placed is not None:
        centers = np.array([bubble.center[:2] for bubble in spec.placed], dtype=np.float64)
        radii = np.array([bubble.radius for bubble in spec.placed], dtype=np.float64)
        depths = np.array([(*bubble.center, 0.0)[2] for bubble in spec.placed])
    elif spec.random is not None:
        (x0, y0), (x1, y1) = spec.random.region
        radii = rng.uniform(*spec.random.radius, size=spec.random.count)
        centers = rng.uniform((x0, y0), (x1, y1), size=(spec.random.count, 2))
        back, front = spec.random.z
        if front > back:  # a crowd in one plane draws nothing more: its stream is unchanged
            depths = rng.uniform(back, front, size=spec.random.count)
        elif back:
            depths = np.full(spec.random.count, float(back))
    parameters = scene.simulation
    phases = wobble_phases = None
    if parameters.mode == "realistic":
        phases, wobble_phases = rng.uniform(0, 2 * np.pi, (2, len(radii)))
    return Bubbles.circles(
        centers,
        radii,
        parameters.contour_points,
        parameters.dimension,
        phases,
        wobble_phases,
        depths=depths,
    )


class Simulator:
    """Steps bubbles forward; holds the clock, the random generator and the contacts.

    Parameters
    ----------
    parameters : Simulation
    fps : float
        Frames per second: with ``steps_per_frame`` it sets the realistic mode's time step.
    rng : numpy.random.Generator
        The one source of randomness (swing; path and shape oscillation phases of merged
        bubbles).
    flow : Flow, optional
        The water's own motion (`world.flow`, realistic mode), which carries the bubbles.
    obstacles : Obstacles, optional
        The solids they rise against (`world.obstacles`, realistic mode).
    flow_grid : (nx, ny, nz, 3) float, optional
        ``world.flow.grid``'s velocities (`flow.read_flow_grid`), where it has one.
    """

    def __init__(
        self,
        parameters: Simulation,
        fps: float,
        rng: np.random.Generator,
        flow: Flow | None = None,
        obstacles: Obstacles | None = None,
        flow_grid: np.ndarray | None = None,
    ):
        self.parameters = parameters
        self.flow_grid = flow_grid
        self.flow = flow if flow is not None and flow.moves else None
        self.obstacles = obstacles
        self.rng = rng
        self.seconds = 1.0 / (fps * parameters.steps_per_frame)
        self.time = 0.0
        self.steps = 0
        #: no bubble has had an id from this one up: ids are never used twice, a burst bubble's
        #: included
        self.next_id = 0
        #: the sources' releases (none without ``bubbles.sources``)
        self.releases: Releases | None = None
        #: seconds each touching pair of ids has been in contact (realistic contact time)
        self.contacts: dict[tuple[int, int], float] = {}
        #: wall seconds spent in each of `PHASES`, summed over all steps
        self.timings: dict[str, float] = defaultdict(float)

    @contextmanager
    def _timed(self, phase: str):
        start = time.perf_counter()
        yield
        self.timings[phase] += time.perf_counter() - start

    def step(self, bubbles: Bubbles) -> Bubbles:
        """One iteration of Algorithm 1."""
        p = self.parameters
        points = bubbles.control_points
        with self._timed("deformation"):
            centers = contour.centroid(points)
            radii = bubbles.equivalent_radii(p.dimension)
            eta, target, shaped = self._relaxation(bubbles, radii)
            displacement, settled = _blockwise(
                deformation.deformation_step, points, eta, centers, *target
            )
            points = points + displacement
        with self._timed("motion"):
            translation, depth, moved = self._motion(bubbles, centers, radii)
            if p.surface_lifetime > 0:
                translation, depth, moved = self._resting(
                    bubbles, points, centers, translation, depth, moved
                )
            if self.obstacles is not None:
                before = np.column_stack([centers, bubbles.depths])
                after = before + np.column_stack([translation, depth])
                ended = self.obstacles.stopped(before, after, radii)
                translation, depth = ended[:, :2] - centers, ended[:, 2] - bubbles.depths
            points = points + translation[:, None, :]
        with self._timed("spline fit"):
            # A settled circle only moved rigidly: its points are still even on its spline, and
            # resampling would give them back, so only the others are refitted.
            changing = ~settled
            points[changing] = bspline.resample_even(points[changing])
        bubbles = bubbles.with_points(points, depths=bubbles.depths + depth, **shaped, **moved)
        bubbles = self._coalesce(bubbles, centers + translation, radii)
        with self._timed("conservation"):
            bubbles = self._conserve(bubbles)
            kept = contour.centroid(bubbles.control_points)[:, 1] < p.surface
            if p.surface_lifetime > 0:
                kept &= self.time + self.seconds - bubbles.surfaced < p.surface_lifetime
            bubbles = bubbles.select(kept)
        self.time += self.seconds
        self.steps += 1
        return self.released(bubbles)

    def released(self, bubbles: Bubbles) -> Bubbles:
        """`bubbles` with those the sources release at the current step."""
        if self.releases is None:
            return bubbles
        born = self.releases.at(self.steps, bubbles, self._new_ids(bubbles, 0))
        self._new_ids(bubbles, len(born))
        return bubbles.joined(born) if len(born) else bubbles

    def _new_ids(self, bubbles: Bubbles, count: int) -> int:
        """The first of `count` ids that no bubble has had (the rest follow it), taken."""
        first = max(self.next_id, int(bubbles.ids.max()) + 1 if len(bubbles) else 0)
        self.next_id = first + count
        return first

    def _relaxation(self, bubbles: Bubbles, radii: np.ndarray):
        """The deformation speed ``eta`` (N,), the further arguments of the deformation step and
        the changed state.

        Paper mode: the scene's ``eta``, towards the circle. Realistic mode: a point moves up to
        ``R`` per capillary time, towards the ellipse of Wellek et al.'s aspect ratio, which
        oscillates about its mean at Lamb's mode-2 frequency (`physics.wobble_amplitude`).
        """
        p = self.parameters
        if p.mode != "realistic":
            return np.broadcast_to(p.eta, len(bubbles)), (), {}
        eta = radii * self.seconds / physics.capillary_time(radii)
        wobble_phases = bubbles.wobble_phases + physics.wobble_frequency(radii) * self.seconds
        diameters = 2.0 * radii
        aspect = physics.aspect_ratio(diameters, p.water)
        aspect = aspect + physics.wobble_amplitude(diameters, aspect) * np.sin(wobble_phases)
        # at rest under the surface, nothing flattens it: a millimetre bubble's Bond number
        # (rho g R^2 / sigma, 0.14 at 1 mm) is small, and surface tension keeps it round
        aspect = np.where(np.isfinite(bubbles.surfaced), 1.0, aspect)
        semi_axes = deformation.ellipse_axes(radii, aspect, p.dimension)
        return eta, (semi_axes,), {"wobble_phases": wobble_phases}

    def _motion(self, bubbles: Bubbles, centers: np.ndarray, radii: np.ndarray):
        """Translation (N, 2) and depth change (N,) of every bubble, and the changed state."""
        p, count = self.parameters, len(bubbles)
        if p.mode == "realistic":
            diameters = 2.0 * radii
            terminal = physics.terminal_velocity(diameters, p.water)
            speeds, heights = motion.accelerated_rise(bubbles.speeds, terminal, self.seconds)
            translation, depth, phases, turns = motion.oscillation(
                diameters,
                heights,
                bubbles.phases,
                bubbles.turns,
                p.strouhal,
                p.spiral_after if p.dimension == 3 else None,
            )
            translation[:, 1] += heights
            if self.flow is not None:
                water = flow.carried(
                    self.flow, centers, bubbles.depths, self.seconds, self.time, self.flow_grid
                )
                translation += water[:, :2]
                depth = depth + water[:, 2]
                if self.flow.wakes:
                    positions = np.column_stack([centers, bubbles.depths])
                    lift = flow.wake_velocity(positions, bubbles.speeds, bubbles.volumes, diameters)
                    translation[:, 1] += lift * self.seconds
            return translation, depth, {"speeds": speeds, "phases": phases, "turns": turns}
        if p.rise == "constant":
            translation = motion.rise(count, p.rise_speed)
        else:
            translation = motion.variable_rise(
                centers[:, 1], p.rise_speed, p.zeta, p.surface, p.bottom
            )
        if p.swing == "bounded":
            translation += motion.bounded_swing(self.rng, count, p.swing_sigma)
        else:
            translation += motion.normal_swing(self.rng, count, p.swing_sigma)
        return translation, np.zeros(count), {}

    def _resting(self, bubbles, points, centers, translation, depth, moved):
        """`_motion`'s translation (N, 2), depth change (N,) and changed state with the bubbles
        at the surface at rest (`simulation.surface_lifetime`): those resting already, and
        those whose top the step would carry to it. Each keeps its top at the surface and moves
        with the water alone; the step it arrives is its `surfaced` time."""
        room = self.parameters.surface - points[:, :, 1].max(axis=1)
        resting = np.isfinite(bubbles.surfaced) | (translation[:, 1] >= room)
        if not resting.any():
            return translation, depth, moved
        water = np.zeros((len(bubbles), 3))
        if self.flow is not None:
            water = flow.carried(
                self.flow, centers, bubbles.depths, self.seconds, self.time, self.flow_grid
            )
        translation = np.where(resting[:, None], np.column_stack([water[:, 0], room]), translation)
        depth = np.where(resting, water[:, 2], depth)
        arrived = self.time + self.seconds
        changes = {
            "speeds": np.where(resting, 0.0, moved["speeds"]),
            "surfaced": np.where(resting, np.minimum(bubbles.surfaced, arrived), bubbles.surfaced),
        }
        return translation, depth, {**moved, **changes}

    def _coalesce(self, bubbles: Bubbles, centers: np.ndarray, radii: np.ndarray) -> Bubbles:
        with self._timed("broad phase"):
            candidates = coalescence.candidate_pairs(bubbles.control_points, centers)
        with self._timed("union"):
            pairs = coalescence.touching_pairs(bubbles.control_points, candidates)
            if self.parameters.mode == "realistic" and len(pairs):
                # overlapping on screen, they may yet pass each other in depth
                shifts = coalescence.depth_shifts(centers, bubbles.depths, *pairs.T)
                if shifts.any():
                    pairs = coalescence.touching_pairs(bubbles.control_points, pairs, shifts)
            pairs = self._after_contact(bubbles, pairs, radii)
            groups = coalescence.clusters(pairs)
            if not groups:
                return bubbles
            return self._merge(bubbles, groups)

    def _after_contact(self, bubbles: Bubbles, pairs: np.ndarray, radii: np.ndarray):
        """The touching pairs that have been in contact long enough to merge."""
        p = self.parameters
        if p.mode != "realistic" or p.contact_time == 0 or len(pairs) == 0:
            self.contacts.clear()
            return pairs
        touching = {}
        ready = []
        for a, b in pairs.tolist():
            key = (int(bubbles.ids[a]), int(bubbles.ids[b]))
            touching[key] = self.contacts.get(key, 0.0) + self.seconds
            needed = (
                physics.drainage_time(radii[a], radii[b])
                if p.contact_time == "auto"
                else p.contact_time
            )
            if touching[key] >= needed:
                ready.append((a, b))
        self.contacts = touching
        return np.array(ready, dtype=np.int64).reshape(-1, 2)

    def _merge(self, bubbles: Bubbles, groups: list[list[int]]) -> Bubbles:
        p = self.parameters
        count = bubbles.control_points.shape[1]
        held = bubbles.areas if p.dimension == 2 else bubbles.volumes
        shapes = [self._merged_shape(bubbles, g, held[g], count) for g in groups]
        merged_points = bspline.resample_even(np.array([outline for outline, _, _ in shapes]))
        axes = np.array([axis for _, axis, _ in shapes])
        depths = np.array([depth for _, _, depth in shapes])
        sizes = np.array([held[g].sum() for g in groups])
        # the added mass, most of a bubble's inertia, is proportional to its volume
        speeds = np.array([np.average(bubbles.speeds[g], weights=held[g]) for g in groups])
        merged_away = np.zeros(len(bubbles), dtype=bool)
        for group in groups:
            merged_away[group] = True
        kept = bubbles.select(~merged_away)
        new_count = len(groups)
        first_id = self._new_ids(bubbles, new_count)
        phases = wobble_phases = np.zeros(new_count)
        if p.mode == "realistic":
            phases, wobble_phases = self.rng.uniform(0, 2 * np.pi, (2, new_count))
        return Bubbles(
            ids=np.concatenate([kept.ids, np.arange(first_id, first_id + new_count)]),
            parents=kept.parents + tuple(tuple(int(i) for i in bubbles.ids[g]) for g in groups),
            control_points=np.concatenate([kept.control_points, merged_points]),
            axes=np.concatenate([kept.axes, axes]),
            areas=np.concatenate([kept.areas, sizes if p.dimension == 2 else np.zeros(new_count)]),
            volumes=np.concatenate(
                [kept.volumes, sizes if p.dimension == 3 else np.zeros(new_count)]
            ),
            depths=np.concatenate([kept.depths, depths]),
            phases=np.concatenate([kept.phases, phases]),
            turns=np.concatenate([kept.turns, np.zeros(new_count)]),
            speeds=np.concatenate([kept.speeds, speeds]),
            wobble_phases=np.concatenate([kept.wobble_phases, wobble_phases]),
            born=np.concatenate([kept.born, np.full(new_count, self.steps + 1)]),
            surfaced=np.concatenate([kept.surfaced, [bubbles.surfaced[g].min() for g in groups]]),
        )

    def _merged_shape(
        self, bubbles: Bubbles, group: list[int], held: np.ndarray, count: int
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """A cluster's merged outline ((count, 2), `coalescence.merge_outline`), axis and depth.

        In one plane (paper mode; realistic bubbles at one depth): the union's outline and
        axis, at the parents' depth. In realistic mode, a cluster at several depths merges in
        the vertical plane through its largest bubble's centre and the others'
        (`coalescence.depth_shifts`); the merged bubble stands at the parents' centre of mass
        (their centres weighted by their held measure, across the screen and in depth, on the
        chord between a pair's), and as the camera sees it the union is foreshortened across
        the screen as much as the cluster's spread across it is less than its spread in that
        plane, never narrower than its widest parent, its axis leaning with it."""
        points = bubbles.control_points[group]
        depths = bubbles.depths[group]
        shifts = np.zeros(len(group))
        if self.parameters.mode == "realistic":
            centers = contour.centroid(points)
            largest = int(np.argmax(held))
            shifts = coalescence.depth_shifts(
                centers, depths, np.full(len(group), largest), np.arange(len(group))
            )
        if not shifts.any():
            outline = coalescence.merge_outline(points, count)
            axis = coalescence.merged_axis(points, held, bubbles.axes[group])
            return outline, axis, float(np.average(depths, weights=held))
        shifted = points + np.stack([shifts, 0 * shifts], axis=-1)[:, None]
        outline = coalescence.merge_outline(shifted, count)
        axis = coalescence.merged_axis(shifted, held, bubbles.axes[group])
        across = np.abs(centers[:, 0] - centers[largest, 0])
        spread = float(np.dot(held, across + np.abs(shifts)))
        foreshortening = float(np.dot(held, across)) / spread if spread else 1.0
        middle = contour.centroid(outline[None])[0]
        width = np.ptp(outline[:, 0])
        widest = np.ptp(points[..., 0], axis=1).max()
        squeeze = max(foreshortening, min(1.0, widest / width)) if width > 0 else 1.0
        outline[:, 0] = middle[0] + (outline[:, 0] - middle[0]) * squeeze
        outline[:, 0] += np.average(centers[:, 0], weights=held) - middle[0]
        axis = axis * [squeeze, 1.0]
        axis = axis / np.linalg.norm(axis) if np.linalg.norm(axis) > 1e-12 else VERTICAL
        return outline, axis, float(np.average(depths, weights=held))

    def _conserve(self, bubbles: Bubbles) -> Bubbles:
        """Scale every contour about its centroid to its held area (2D) or volume (3D)."""
        dimension = self.parameters.dimension
        held = bubbles.areas if dimension == 2 else bubbles.volumes
        conserve = partial(_conserved, dimension=dimension)
        points, areas, volumes = _blockwise(conserve, bubbles.control_points, bubbles.axes, held)
        return bubbles.with_points(points, areas=areas, volumes=volumes)


def _blockwise(function, *arrays):
    """`function` over blocks of `bspline.BLOCK` bubbles, outputs joined: the arrays of a block
    stay in the CPU caches, which makes these many-pass numpy functions about twice as fast."""
    total = len(arrays[0])
    if total <= bspline.BLOCK:
        return function(*arrays)
    parts = [
        function(*(array[start : start + bspline.BLOCK] for array in arrays))
        for start in range(0, total, bspline.BLOCK)
    ]
    return tuple(np.concatenate(column) for column in zip(*parts, strict=True))


def _conserved(points: np.ndarray, axes: np.ndarray, held: np.ndarray, dimension: int):
    """Contours scaled about their centroids to the held measure, with their area and volume.

    Scaling by ``k`` multiplies area by ``k^2`` and volume (about an axis through the centre)
    by ``k^3``, so the measure that is not held needs no second measurement.
    """
    points = _unfolded(points)
    centers = contour.centroid(points)
    area = contour.signed_area(points)
    volume = revolved_volume(points, centers, axes)
    measure = area if dimension == 2 else volume
    power = 2.0 if dimension == 2 else 3.0
    scale = (held / np.where(measure > 0, measure, np.nan)) ** (1.0 / power)
    points = contour.scaled_about(points, centers, scale)
    return points, area * scale**2, volume * scale**3


def _unfolded(points: np.ndarray) -> np.ndarray:
    """Contours with any self-intersection removed.

    A contour whose points turn counter-clockwise about its centroid at every edge, and go round
    it once, is star-shaped and therefore simple; only the few that fail that cheap test are
    checked by shapely, and a contour that does cross itself is replaced by the outline of its
    valid part, refitted.
    """
    radial = points - contour.centroid(points)[:, None, :]
    following = np.roll(radial, -1, axis=1)
    turning = radial[..., 0] * following[..., 1] - radial[..., 1] * following[..., 0] > 0
    # edges crossing the ray from the centroid along +x, upwards: once for a single winding
    upward = (radial[..., 1] < 0) & (following[..., 1] >= 0)
    ahead = radial[..., 0] - radial[..., 1] * (following[..., 0] - radial[..., 0]) / np.where(
        upward, following[..., 1] - radial[..., 1], 1.0
    )
    windings = np.sum(upward & (ahead > 0), axis=1)
    suspect = np.flatnonzero(~(turning.all(axis=1) & (windings == 1)))
    if suspect.size == 0:
        return points
    folded = suspect[~shapely.is_simple(shapely.linearrings(points[suspect]))]
    if folded.size == 0:
        return points
    count = points.shape[1]
    repaired = np.array([coalescence.merge_outline(points[i][None], count) for i in folded])
    points = points.copy()
    points[folded] = bspline.resample_even(repaired)
    return points


def scene_obstacles(scene: Scene) -> Obstacles | None:
    """The scene's `world.obstacles` as one `Obstacles`; None without any.

    Raises
    ------
    SceneError
        An obstacle file that is not a readable, closed triangle mesh, naming its key.
    """
    meshes = []
    for index, obstacle in enumerate(scene.world.obstacles):
        path = scene.resolve_input(obstacle.file)
        try:
            meshes.append(read_obstacle(path))
        except ObstacleError as error:
            raise SceneError(
                f"{str(path)!r} {error}",
                source=scene.source_name,
                key=f"world.obstacles[{index}].file",
            ) from None
    return Obstacles.of(meshes) if meshes else None


def scene_flow_grid(scene: Scene) -> np.ndarray | None:
    """The velocities of the scene's `world.flow.grid` (`flow.read_flow_grid`); None without
    one.

    Raises
    ------
    SceneError
        A grid file that is not a readable `.npy` velocity grid, naming its key.
    """
    grid = scene.world.flow.grid
    if grid is None:
        return None
    path = scene.resolve_input(grid.file)
    try:
        return flow.read_flow_grid(path)
    except flow.FlowGridError as error:
        raise SceneError(
            f"{str(path)!r} {error}", source=scene.source_name, key="world.flow.grid.file"
        ) from None


def frames(scene: Scene, rng: np.random.Generator) -> Iterator[tuple[int, Bubbles]]:
    """Frame numbers (from 1) with their bubbles; frame 1 is the initial state.

    Raises
    ------
    SimulationError
        When a contour stops being finite or degenerates, naming the frame and bubble.
    """
    simulator = Simulator(
        scene.simulation,
        scene.frames.fps,
        rng,
        scene.world.flow,
        scene_obstacles(scene),
        scene_flow_grid(scene),
    )
    bubbles = initial_bubbles(scene, rng)
    if scene.bubbles.sources:
        simulator.releases = Releases(scene)
        bubbles = simulator.released(bubbles)
    for frame in range(1, scene.frames.count + 1):
        if frame > 1:
            for _ in range(scene.simulation.steps_per_frame):
                bubbles = simulator.step(bubbles)
        _check(bubbles, frame)
        yield frame, bubbles


def _check(bubbles: Bubbles, frame: int) -> None:
    good = np.isfinite(bubbles.control_points).all(axis=(1, 2))
    good &= np.isfinite(bubbles.areas) & (bubbles.areas > 0)
    good &= np.isfinite(bubbles.volumes) & (bubbles.volumes > 0)
    if not good.all():
        bad = int(bubbles.ids[np.argmin(good)])
        raise SimulationError(f"frame {frame}: bubble {bad} has a non-finite or degenerate contour")
