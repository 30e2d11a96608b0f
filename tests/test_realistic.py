"""Realistic mode against published physics: oblate shapes, wobble, smooth paths, acceleration.

Expected values come from the published formulas, evaluated here (and in tests/published.py) on
their own: Wellek, Agrawal and Skelland's aspect ratios (1966, in Clift, Grace and Weber 1978),
Tomiyama's drag for the terminal velocity, Lamb's mode-2 frequency ``sqrt(12 sigma / (rho R^3))``,
the exact solution of ``dU/dt = a (1 - U^2 / U_t^2)`` with the added mass of a sphere
(``C_A = 1/2``), and Prince and Blanch's film drainage time.

Of these, shared/notes/physics-and-optics.md gives Tomiyama's drag, Wellek's
``1 / (1 + 0.163 Eo^0.757)`` and the drainage time (but not which radius it takes); the
clean-water ``1 / (1 + 0.091 We^0.95)``, Lamb's frequency and the added mass are the package's
cited literature (README, "How it works"), and the drainage time's equivalent radius its
reading of Prince and Blanch (1990), none of them in the notes.
These tests check that the simulator follows the models it names; whether the models match
measured bubbles is tests/test_published_physics.py's.
"""

from functools import cache

import numpy as np
import pytest
from published import RHO, RHO_AIR, SIGMA, G, eotvos, tomiyama

from bubble_render.scene_file import parse_scene
from bubble_render.sim import contour, simulate
from bubble_render.sim.mesh import build_meshes
from bubble_render.sim.revolution import revolved_volume

ACCELERATION = G * (RHO - RHO_AIR) / (RHO_AIR + 0.5 * RHO)  # buoyancy / (mass + added mass)
STROUHAL = 0.12  # the scene default

SCENE = """\
version: 1
seed: 8
frames: {{count: {count}, fps: {fps}}}
bubbles:
  placed:
{placed}
simulation:
  mode: realistic
  water: {water}
  dimension: {dimension}
  contact_time: {contact_time}
"""


def _frames(
    radii, water="contaminated", fps=2000.0, count=400, dimension=3, gap=0.0, contact_time=0.0
):
    """The bubbles of every frame of a scene with bubbles of `radii` side by side, `gap` apart."""
    edges = np.concatenate([[0.0], np.cumsum(2 * np.asarray(radii) + gap)])
    placed = "\n".join(
        f"    - {{center: [{float(edge + radius)!r}, 0.0], radius: {float(radius)!r}}}"
        for edge, radius in zip(edges, radii, strict=False)
    )
    text = SCENE.format(
        count=count,
        fps=fps,
        placed=placed,
        water=water,
        dimension=dimension,
        contact_time=contact_time,
    )
    scene = parse_scene(text)
    return [bubbles for _, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed))]


def _wellek(diameter, water):
    """Wellek et al.'s aspect ratio: Eo for contaminated water, We at Tomiyama's U for clean."""
    if water == "contaminated":
        return 1.0 / (1.0 + 0.163 * eotvos(diameter) ** 0.757)
    weber = RHO * tomiyama(diameter, water) ** 2 * diameter / SIGMA
    return 1.0 / (1.0 + 0.091 * weber**0.95)


def _lamb_hz(radius):
    return np.sqrt(12 * SIGMA / (RHO * radius**3)) / (2 * np.pi)


def _aspect(points):
    """Height over width of contours ``(N, n, 2)``, from their points."""
    return np.ptp(points[..., 1], axis=-1) / np.ptp(points[..., 0], axis=-1)


SETTLE = 0.1  # s: long after the capillary time of a 10 mm bubble (41 ms)
FPS = 2000.0  # 0.5 ms steps: 25 or more per wobble period up to 10 mm


@cache
def _history(diameter, water):
    """E(t) of one bubble at FPS from SETTLE on, over three wobble periods (at least 20 ms), and
    the last frame's bubbles."""
    window = max(3.0 / _lamb_hz(diameter / 2), 0.02)
    samples = round(window * FPS)
    frames = _frames([diameter / 2], water, FPS, round(SETTLE * FPS) + samples)
    return np.array([_aspect(b.control_points)[0] for b in frames[-samples:]]), frames[-1]


@pytest.mark.parametrize("water", ["contaminated", "clean"])
@pytest.mark.parametrize("diameter_mm", [1, 2, 3, 5, 10])
def test_settled_aspect_ratio_follows_wellek(diameter_mm, water):
    """The mean height / width of the contour (over whole wobble periods) is Wellek's E to
    within 0.005 (the points miss the exact poles by at most 0.06% of R)."""
    diameter = diameter_mm * 1e-3
    aspect, _ = _history(diameter, water)
    assert aspect.mean() == pytest.approx(_wellek(diameter, water), abs=0.005)


def test_contaminated_anchors_and_a_round_millimetre_bubble():
    """The README's rounded values of Wellek's contaminated curve: about 0.9 at 2 mm, 0.7 at
    5 mm, under 0.5 at 10 mm; 1 mm is nearly round (the notes: spherical below about 1.3 mm;
    Wellek's contaminated E at 1 mm is 0.966, so "round" here means E > 0.96)."""
    means = {d: _history(d * 1e-3, "contaminated")[0].mean() for d in (1, 2, 5, 10)}
    assert means[2] == pytest.approx(0.9, abs=0.02)
    assert means[5] == pytest.approx(0.7, abs=0.02)
    assert means[10] < 0.5
    assert means[1] > 0.96


@pytest.mark.parametrize(("diameter_mm", "water"), [(2, "contaminated"), (10, "clean")])
def test_revolved_mesh_is_the_oblate_spheroid(diameter_mm, water):
    """The mesh of a never-merged bubble has the contour's E in its height / width and the same
    width across the plane and out of it (a vertical axis of revolution)."""
    aspect, last = _history(diameter_mm * 1e-3, water)
    vertices = build_meshes(last, 45, 36)[0].vertices.astype(np.float64)
    width, height, depth = np.ptp(vertices, axis=0)
    assert height / width == pytest.approx(aspect[-1], abs=0.003)
    assert depth == pytest.approx(width, rel=0.003)
    if diameter_mm == 2:  # no wobble: the published value itself
        assert height / width == pytest.approx(_wellek(2e-3, water), abs=0.005)


@pytest.mark.parametrize("dimension", [2, 3])
def test_measure_held_exactly_while_oblate(dimension):
    radius = 2.5e-3
    frames = _frames([radius], "contaminated", FPS, 200, dimension)
    points = np.array([b.control_points[0] for b in frames])
    assert _aspect(points[-50:]).max() < 0.8  # oblate (and wobbling)
    if dimension == 3:
        held = 4.0 / 3.0 * np.pi * radius**3
        volumes = revolved_volume(points, contour.centroid(points), np.tile([0.0, 1.0], (200, 1)))
        np.testing.assert_allclose(volumes, held, rtol=1e-12)
        np.testing.assert_allclose([b.volumes[0] for b in frames], held, rtol=1e-12)
    else:
        np.testing.assert_allclose(contour.signed_area(points), np.pi * radius**2, rtol=1e-12)


def test_wobble_at_lambs_mode_two_frequency():
    """The dominant frequency of E(t) of a 5 mm bubble (0.5 s, 19 periods, 0.5 ms steps) is
    within 2% of sqrt(12 sigma / (rho R^3)) / (2 pi); its amplitude is 10-15% of 1 - E (the
    README's 12%, a chosen fraction: no published amplitude backs it)."""
    frames = _frames([2.5e-3], "contaminated", FPS, round(0.6 * FPS))
    aspect = _aspect(np.array([b.control_points[0] for b in frames]))[round(SETTLE * FPS) :]
    wave = aspect - aspect.mean()
    padded = 16 * wave.size
    spectrum = np.abs(np.fft.rfft(wave * np.hanning(wave.size), padded))
    frequency = np.fft.rfftfreq(padded, 1.0 / FPS)[np.argmax(spectrum)]
    assert frequency == pytest.approx(_lamb_hz(2.5e-3), rel=0.02)
    deformation = 1.0 - _wellek(5e-3, "contaminated")
    assert 0.10 * deformation <= np.ptp(aspect) / 2 <= 0.15 * deformation


def test_no_wobble_at_one_millimetre():
    aspect, _ = _history(1e-3, "contaminated")
    assert np.ptp(aspect) < 1e-6


PATH_FPS, PATH_FRAMES = 400.0, 600  # 1.5 s: about 39 zigzag periods of a 1.5 mm bubble


@pytest.mark.parametrize("diameter", [1.5e-3, 1.5e-3 * (1 - 1e-12), 1.5e-3 * (1 + 1e-12), 1.6e-3])
def test_path_near_the_zigzag_onset_is_continuous_and_recentres(diameter):
    """The path is one centre line plus A sin(phase), to 1 nm over dozens of periods (no drift,
    no jump); lateral steps never exceed A omega dt (omega = 2 pi St U_t / d, the fastest the
    phase turns); A is at most the README's 0.75 d (full amplitude, inside the measured
    0.5-1 d, which tests/test_published_physics.py checks); the same out of the plane once it
    spirals."""
    frames = _frames([diameter / 2], "clean", PATH_FPS, PATH_FRAMES)
    x = np.array([b.centers[0, 0] for b in frames])
    z = np.array([b.depths[0] for b in frames])
    phases = np.array([b.phases[0] for b in frames])
    design = np.stack([np.ones_like(phases), np.sin(phases)], axis=-1)
    (centre, amplitude), *_ = np.linalg.lstsq(design, x, rcond=None)
    assert np.abs(design @ [centre, amplitude] - x).max() < 1e-9
    assert 0.1 * diameter < amplitude <= 0.75 * diameter
    omega = 2 * np.pi * STROUHAL * tomiyama(diameter, "clean") / diameter
    largest = amplitude * omega / PATH_FPS
    assert np.abs(np.diff(x)).max() <= 1.0001 * largest
    # z = A s cos(phase), s ramped in over a period: at most 1 + 1.5 / (2 pi) times that
    assert np.abs(np.diff(z)).max() <= 1.25 * largest
    assert np.ptp(z) > amplitude and np.abs(z).max() <= amplitude * (1 + 1e-9)  # it spirals


def test_straight_rise_below_the_onset():
    frames = _frames([0.6e-3], "clean", PATH_FPS, 100)
    x = np.array([b.centers[0, 0] for b in frames])
    assert np.abs(x - x[0]).max() < 1e-15


@pytest.mark.parametrize(("diameter", "water"), [(2e-3, "clean"), (1e-3, "contaminated")])
def test_released_from_rest_accelerates_to_tomiyama(diameter, water):
    """From rest, U(t) = U_t tanh(a t / U_t) and y(t) = (U_t^2 / a) ln cosh(a t / U_t): the speed
    reaches 0.99 U_t at atanh(0.99) U_t / a (tens of ms), never overshoots, and the position
    is the integral of the speed."""
    fps = 1000.0
    frames = _frames([diameter / 2], water, fps, 150)
    speeds = np.array([b.speeds[0] for b in frames])
    heights = np.array([b.centers[0, 1] for b in frames])
    times = np.arange(len(frames)) / fps
    terminal = tomiyama(diameter, water)
    assert speeds[0] == 0.0 and speeds[1] <= ACCELERATION / fps
    reach = np.arctanh(0.99) * terminal / ACCELERATION
    assert 0.01 < reach < 0.1
    assert times[np.argmax(speeds >= 0.99 * terminal)] == pytest.approx(reach, abs=1.0 / fps)
    assert (np.diff(speeds) >= 0).all() and speeds.max() <= terminal * (1 + 1e-9)
    np.testing.assert_allclose(speeds, terminal * np.tanh(ACCELERATION * times / terminal), 1e-6)
    expected = terminal**2 / ACCELERATION * np.log(np.cosh(ACCELERATION * times / terminal))
    np.testing.assert_allclose(heights - heights[0], expected, rtol=1e-6, atol=1e-12)
    # the speed only grows, so each step's rise lies between its start and end speeds times dt
    rises = np.diff(heights) * fps
    assert (rises >= speeds[:-1] * (1 - 1e-9)).all() and (rises <= speeds[1:] * (1 + 1e-9)).all()


@pytest.mark.parametrize("radius", [2e-5, 1e-3, 6e-3])
def test_rise_stable_with_a_step_longer_than_the_acceleration(radius):
    """At 24 frames per second (a step of 42 ms) the speed jumps close to U_t, never past it."""
    speeds = np.array([b.speeds[0] for b in _frames([radius], "clean", 24.0, 5)])
    terminal = tomiyama(2 * radius, "clean")
    assert np.isfinite(speeds).all()
    assert (speeds[1:] > 0.9 * terminal).all() and (speeds <= terminal * (1 + 1e-9)).all()


def test_merged_bubble_keeps_its_parents_momentum():
    """Two overlapping bubbles merge in the first step; the merged speed is the parents' speeds
    after that step, U_t tanh(a dt / U_t), weighted by their volumes."""
    radii = np.array([1e-3, 0.5e-3])
    fps = 1000.0
    frames = _frames(radii, "contaminated", fps, 2, gap=-1e-5)
    assert len(frames[0]) == 2 and len(frames[1]) == 1
    parents = [tomiyama(2 * r, "contaminated") for r in radii]
    after = np.array([u * np.tanh(ACCELERATION / fps / u) for u in parents])
    expected = np.average(after, weights=radii**3)
    assert frames[1].speeds[0] == pytest.approx(expected, rel=1e-9)


def test_touching_bubbles_merge_after_prince_and_blanchs_drainage_time():
    """With ``contact_time: auto`` two touching bubbles merge once they have touched for
    ``sqrt(r^3 rho / (16 sigma)) ln(h0 / hf)``, h0 = 1e-4 m and hf = 1e-8 m (the notes), with r
    the pair's equivalent radius ``(1/2) (1/r1 + 1/r2)^-1`` (Prince and Blanch 1990, as the
    package reads them). Unequal radii, so that another reading of r (a bubble's own, or one
    of the two) shows; released together from rest they rise alike (the same acceleration,
    far below their terminal speeds) and stay in contact. To a step: the contact is counted
    in whole steps."""
    radii, fps = np.array([1e-3, 0.5e-3]), 48000.0  # steps of 0.02 ms
    frames = _frames(radii, "contaminated", fps, 200, gap=-1e-4, contact_time="auto")
    counts = np.array([len(bubbles) for bubbles in frames])
    merged = int(np.argmax(counts == 1))  # frames[k] is the state after k steps
    assert counts[merged] == 1 and (counts[:merged] == 2).all()
    assert frames[merged].parents[0] == tuple(frames[0].ids.tolist())
    equivalent = 0.5 / (1 / radii[0] + 1 / radii[1])
    drainage = np.sqrt(equivalent**3 * RHO / (16 * SIGMA)) * np.log(1e-4 / 1e-8)
    assert abs(merged / fps - drainage) <= 1.0 / fps


@pytest.mark.parametrize("diameter_mm", [20, 25])
def test_spherical_caps_hold_the_last_ellipse(diameter_mm):
    """Above Eo = 40 (about 17 mm) bubbles are spherical caps, which Wellek's ellipses do not
    describe (the notes; Clift, Grace and Weber): their contour keeps the aspect ratio Wellek
    gives at Eo = 40 rather than flattening on with the formula."""
    cap = np.sqrt(40.0 * SIGMA / ((RHO - RHO_AIR) * G))  # Eo = 40
    aspect, _ = _history(diameter_mm * 1e-3, "contaminated")
    assert aspect.mean() == pytest.approx(_wellek(cap, "contaminated"), abs=0.01)
    assert aspect.mean() > _wellek(diameter_mm * 1e-3, "contaminated") + 0.02
