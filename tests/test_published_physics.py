"""Realistic mode against published physics: measured figures and laws from the literature.

Every expected value here is a figure that ``shared/notes/physics-and-optics.md`` quotes from the
literature, or a closed-form law written out in this file; none comes from
``bubble_render.sim.physics``. The speeds, paths and shapes are measured from what the simulator
does to the bubbles (their centres and contours), not read from its state.

Sources, as the notes give them:

- Water at 20 C: sigma = 0.0728 N/m, rho = 998 kg/m^3, g = 9.81 m/s^2.
- Mendelson's wave analogy (1967), valid above about 1.3 mm:
  ``U = sqrt(2 sigma / (rho d) + g d / 2)``.
- Davies and Taylor's spherical cap (large bubbles): ``U = 0.711 sqrt(g d)``; caps above about
  17 mm (Eo > 40).
- Measured rise speeds (Clift, Grace and Weber 1978; Duineveld 1995): clean water peaks near
  35 cm/s around d = 1.8 mm; contaminated water rises more slowly below about 3 mm and joins
  Mendelson's curve above it.
- Shape and path: below about 1.3-1.5 mm bubbles stay spherical and rise straight; the path's
  Strouhal number ``St = f d / U`` is 0.1-0.15 for 2-3 mm bubbles and its lateral amplitude
  about 0.5-1 diameter (Ellingsen and Risso 2001, Wu and Gharib 2002).
- Prince and Blanch's film drainage before two touching bubbles merge,
  ``t = sqrt(r^3 rho / (16 sigma)) ln(h0 / hf)``, h0 = 1e-4 m, hf = 1e-8 m, "milliseconds for
  mm bubbles".
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from published import RHO, SIGMA, G

from bubble_render.scene import Simulation
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.simulate import Simulator


def _mendelson(diameter):
    """Mendelson's (1967) wave-analogy terminal velocity (m/s)."""
    return np.sqrt(2 * SIGMA / (RHO * diameter) + G * diameter / 2)


def _davies_taylor(diameter):
    """Davies and Taylor's spherical-cap rise velocity (m/s)."""
    return 0.711 * np.sqrt(G * diameter)


def _simulator(water: str, fps: float, **parameters) -> Simulator:
    simulation = Simulation(mode="realistic", water=water, surface=10.0, bottom=-10.0, **parameters)
    return Simulator(simulation, fps, np.random.default_rng(0))


def _side_by_side(diameters) -> Bubbles:
    """Round bubbles of `diameters` (m) in a row, far enough apart never to touch."""
    diameters = np.asarray(diameters, dtype=np.float64)
    spacing = 3.0 * diameters.max() + 0.01  # zigzags of 0.5-1 d cannot reach a neighbour
    centers = np.column_stack([np.arange(diameters.size) * spacing, np.zeros(diameters.size)])
    return Bubbles.circles(centers, diameters / 2, 90, phases=np.zeros(diameters.size))


@cache
def _paths(diameters: tuple[float, ...], water: str, fps: float = 1000.0, seconds: float = 0.6):
    """Centres (steps, N, 2) of bubbles of `diameters` released from rest, one row a step."""
    simulator = _simulator(water, fps)
    bubbles = _side_by_side(diameters)
    centres = []
    for _ in range(round(seconds * fps)):
        bubbles = simulator.step(bubbles)
        assert len(bubbles) == len(diameters)  # none merged, none burst
        centres.append(bubbles.centers.copy())
    return np.array(centres)


def _rise_speeds(diameters, water: str) -> np.ndarray:
    """Terminal rise speeds (m/s), measured: the height risen over the last 0.2 s of 0.6 s from
    rest (a bubble is at speed within 0.1 s), over that time."""
    fps = 1000.0
    heights = _paths(tuple(float(d) for d in diameters), water, fps)[..., 1]
    tail = round(0.2 * fps)
    return (heights[-1] - heights[-1 - tail]) * fps / tail


# ---------------------------------------------------------------- terminal rise velocity


@pytest.mark.parametrize("water", ["clean", "contaminated"])
def test_above_three_millimetres_both_waters_rise_at_mendelsons_speed(water):
    """Measured speeds in clean and contaminated water join Mendelson's curve above about 3 mm
    (Clift, Grace and Weber 1978, via the notes). 2%: how closely a coincidence of two curves
    can be read off their log-log figure, and the air's density (0.1%) Mendelson neglects."""
    diameters = np.array([3e-3, 4e-3, 6e-3, 10e-3])
    np.testing.assert_allclose(_rise_speeds(diameters, water), _mendelson(diameters), rtol=0.02)


def test_spherical_caps_rise_at_davies_and_taylors_speed():
    """Above about 17 mm (Eo > 40) bubbles are spherical caps rising at 0.711 sqrt(g d). 5%: the
    cap law is the large-bubble limit; at Eo of 50-200 surface tension still adds a few per
    cent to the speed (Mendelson's capillary term is 6% of U^2 at 20 mm)."""
    diameters = np.array([20e-3, 40e-3])
    speeds = _rise_speeds(diameters, "clean")
    np.testing.assert_allclose(speeds, _davies_taylor(diameters), rtol=0.05)


#: clean-water diameters (m) scanned for the peak speed, 0.1 mm apart
SCAN = np.round(np.arange(0.8, 3.01, 0.1), 1) * 1e-3


def test_clean_water_top_speed_is_the_measured_35_cm_s():
    """The fastest clean-water bubble rises near 35 cm/s (Duineveld 1995; Clift, Grace and
    Weber 1978, via the notes). 5%: the notes give the figure to two digits, "near 35 cm/s"."""
    assert _rise_speeds(SCAN, "clean").max() == pytest.approx(0.35, rel=0.05)


#: what the clean-water model gets wrong against the measurements (README, "Realistic mode")
TOMIYAMA_CLEAN_PEAKS_EARLY = (
    "Tomiyama's clean-water drag, the model the notes give, peaks at 1.2 mm (0.357 m/s) and "
    "meets Mendelson's curve from about 1.3 mm: 0.30 m/s at 1.8 mm, where Duineveld measured "
    "about 0.35 m/s; the too fast 1.2 mm bubble comes out too oblate"
)


@pytest.mark.xfail(strict=True, reason=TOMIYAMA_CLEAN_PEAKS_EARLY)
def test_clean_water_peak_is_at_the_measured_1_8_mm():
    """The peak lies around d = 1.8 mm, where clean water rises near 35 cm/s (Duineveld 1995;
    Clift, Grace and Weber 1978, via the notes). The notes round the diameter to 0.1 mm and the
    speed to "near 35 cm/s": the peak within 0.3 mm of 1.8 mm and the speed at 1.8 mm within
    5% of 35 cm/s are looser than that rounding."""
    speeds = _rise_speeds(SCAN, "clean")
    peak = SCAN[np.argmax(speeds)]
    at = speeds[np.argmin(np.abs(SCAN - 1.8e-3))]
    assert abs(peak - 1.8e-3) <= 0.3e-3 and at == pytest.approx(0.35, rel=0.05), (
        f"clean-water peak at {peak * 1e3:.1f} mm ({speeds.max():.3f} m/s); "
        f"at 1.8 mm {at:.3f} m/s, measured about 0.35 m/s there"
    )


def test_contaminated_water_rises_more_slowly_below_three_millimetres():
    """Contaminated water rises more slowly than clean below about 3 mm (via the notes)."""
    diameters = np.array([1e-3, 1.5e-3, 2e-3, 2.5e-3])
    assert (_rise_speeds(diameters, "contaminated") < _rise_speeds(diameters, "clean")).all()


# ---------------------------------------------------------------- shape and path


def _settled_aspects(diameters, water: str) -> np.ndarray:
    """Height / width of each contour 0.05 s after release (29 capillary times of a 1.2 mm
    bubble, 1.7 ms each: settled), at 0.5 ms steps."""
    fps = 2000.0
    simulator = _simulator(water, fps)
    bubbles = _side_by_side(diameters)
    for _ in range(round(0.05 * fps)):
        bubbles = simulator.step(bubbles)
    points = bubbles.control_points
    return np.ptp(points[..., 1], axis=-1) / np.ptp(points[..., 0], axis=-1)


@pytest.mark.parametrize(
    "water",
    [
        pytest.param(
            "clean", marks=pytest.mark.xfail(strict=True, reason=TOMIYAMA_CLEAN_PEAKS_EARLY)
        ),
        "contaminated",
    ],
)
def test_below_about_1_3_mm_bubbles_stay_spherical_and_rise_straight(water):
    """Below about 1.3-1.5 mm bubbles stay spherical and rise straight (via the notes).

    The notes give no number for "spherical"; here it is height / width of at least 0.9 (a
    flattening of 10%, which shows plainly on screen). Straight: no lateral motion at all."""
    diameters = np.array([0.8e-3, 1.0e-3, 1.2e-3])
    aspects = _settled_aspects(diameters, water)
    shown = dict(zip((diameters * 1e3).round(1).tolist(), aspects.round(3).tolist(), strict=True))
    assert (aspects >= 0.9).all(), f"height / width by diameter (mm): {shown}"
    lateral = _paths(tuple(diameters), water)[..., 0]
    assert np.abs(lateral - lateral[0]).max() < 1e-12


@pytest.mark.parametrize("diameter", [2e-3, 2.5e-3, 3e-3])
def test_two_to_three_millimetre_paths_oscillate_as_measured(diameter):
    """St = f d / U of 0.1-0.15 and a lateral amplitude of 0.5-1 d for 2-3 mm bubbles
    (Ellingsen and Risso 2001, Wu and Gharib 2002, via the notes): f from the path's crossings
    of its centre line, U from the centre's rise, both once at speed (after 0.1 s)."""
    fps = 1000.0
    path = _paths((diameter,), "clean", fps)[round(0.1 * fps) :, 0]
    x, y = path[:, 0], path[:, 1]
    crossings = np.flatnonzero(np.diff(np.sign(x - x.mean())) != 0)
    assert len(crossings) >= 8  # 0.5 s at speed: four or more periods
    frequency = (len(crossings) - 1) / 2 / ((crossings[-1] - crossings[0]) / fps)
    speed = (y[-1] - y[0]) * fps / (len(y) - 1)
    assert 0.10 <= frequency * diameter / speed <= 0.15
    assert 0.5 * diameter <= np.ptp(x) / 2 <= 1.0 * diameter


# ---------------------------------------------------------------- coalescence


def _merge_delay(radius: float, contact_time, fps: float = 96000.0) -> float:
    """Simulated seconds until two overlapping bubbles of `radius` (m), side by side, merge.
    Steps of 0.01 ms; equal bubbles released together rise, zigzag and wobble together, so they
    touch from the first step until they merge."""
    pair = Bubbles.circles(
        np.array([[0.0, 0.0], [1.9 * radius, 0.0]]),
        np.array([radius, radius]),
        90,
        phases=np.zeros(2),
        first_id=4,
    )
    simulator = _simulator("clean", fps, contact_time=contact_time)
    steps = 0
    while len(pair) == 2 and steps < round(0.1 * fps):
        pair = simulator.step(pair)
        steps += 1
    assert len(pair) == 1 and pair.parents[0] == (4, 5)  # merged: one bubble of both
    return steps / fps


#: the notes' "milliseconds for mm bubbles", as a band (s). The notes do not say which radius
#: r is: for the 2 and 4 mm bubbles below, Prince and Blanch's time runs from 1.1 ms (r the
#: pair's equivalent radius ``(1/2) (1/r1 + 1/r2)^-1``, a quarter of a bubble's, 0.25 mm) to
#: 24 ms (r a bubble's own, 2 mm). The band leaves a factor of 2 on either side of those, and
#: still rules out a merge on contact (one 0.01 ms step) or a contact held for tenths of a second
MILLISECONDS = (0.5e-3, 50e-3)


@pytest.mark.parametrize("radius", [1e-3, 2e-3])
def test_touching_millimetre_bubbles_merge_after_milliseconds(radius):
    """With ``contact_time: auto`` two touching 2 or 4 mm bubbles merge once the film between
    them has drained, which takes milliseconds (Prince and Blanch, via the notes); with no
    contact time they merge in the first step."""
    assert _merge_delay(radius, 0.0) == pytest.approx(1 / 96000.0)
    delay = _merge_delay(radius, "auto")
    assert MILLISECONDS[0] <= delay <= MILLISECONDS[1], f"merged after {delay * 1e3:.2f} ms"


def test_the_drainage_time_grows_as_the_bubbles_radius_to_the_three_halves():
    """``t = sqrt(r^3 rho / (16 sigma)) ln(h0 / hf)``: a pair of bubbles twice the size waits
    2^1.5 = 2.83 times as long, whichever radius of the pair r is (each scales with the pair).
    2%: the delays are whole steps of 0.01 ms, one step in the 100 or more of each wait (1%)
    either way."""
    small, large = _merge_delay(1e-3, "auto"), _merge_delay(2e-3, "auto")
    assert large / small == pytest.approx(2**1.5, rel=0.02)
