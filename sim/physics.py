"""Air bubbles in water at 20 C, in SI units, for the realistic mode.

Sources (see ``../shared/notes/physics-and-optics.md``): Tomiyama's drag correlation for the
terminal rise velocity (clean and contaminated water), the capillary time for the relaxation of
a bubble's shape, Prince and Blanch's film drainage time for the contact before two bubbles merge,
and a path-oscillation Strouhal number of 0.1-0.15 above about 1.5 mm.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "OSCILLATION_THRESHOLD",
    "capillary_time",
    "drainage_time",
    "oscillation_frequency",
    "terminal_velocity",
]

SURFACE_TENSION = 0.0728  # N/m
WATER_DENSITY = 998.0  # kg/m^3
AIR_DENSITY = 1.2  # kg/m^3
VISCOSITY = 1.0e-3  # Pa s
GRAVITY = 9.81  # m/s^2
#: bubbles of smaller diameter (m) rise straight and stay spherical
OSCILLATION_THRESHOLD = 1.5e-3
#: initial and critical film thickness (m) of Prince and Blanch's drainage time
FILM_START, FILM_RUPTURE = 1e-4, 1e-8


def _drag(reynolds: np.ndarray, eotvos: np.ndarray, water: str) -> np.ndarray:
    viscous = 1.0 + 0.15 * reynolds**0.687
    shape = (8.0 / 3.0) * eotvos / (eotvos + 4.0)
    if water == "clean":
        return np.maximum(np.minimum(16.0 / reynolds * viscous, 48.0 / reynolds), shape)
    return np.maximum(24.0 / reynolds * viscous, shape)


def terminal_velocity(diameter: np.ndarray, water: str = "clean") -> np.ndarray:
    """Tomiyama terminal rise velocity (m/s) of air bubbles of equivalent `diameter` (m).

    Solves ``U = sqrt(4 g d drho / (3 rho C_D(Re(U), Eo)))`` by bisection, elementwise.

    Parameters
    ----------
    diameter : (...,) float
    water : {'clean', 'contaminated'}
    """
    if water not in ("clean", "contaminated"):
        raise ValueError(f"{water!r} is not a valid option, must be one of 'clean', 'contaminated'")
    diameter = np.asarray(diameter, dtype=np.float64)
    buoyancy = WATER_DENSITY - AIR_DENSITY
    eotvos = buoyancy * GRAVITY * diameter**2 / SURFACE_TENSION
    low, high = np.full_like(diameter, 1e-7), np.full_like(diameter, 5.0)
    for _ in range(80):
        middle = 0.5 * (low + high)
        reynolds = WATER_DENSITY * middle * diameter / VISCOSITY
        drag = _drag(reynolds, eotvos, water)
        balanced = np.sqrt(4 * GRAVITY * diameter * buoyancy / (3 * WATER_DENSITY * drag))
        too_slow = balanced > middle
        low, high = np.where(too_slow, middle, low), np.where(too_slow, high, middle)
    return 0.5 * (low + high)


def capillary_time(radius: np.ndarray) -> np.ndarray:
    """``sqrt(rho R^3 / sigma)`` (s): the time scale on which a bubble's shape relaxes."""
    return np.sqrt(WATER_DENSITY * np.asarray(radius) ** 3 / SURFACE_TENSION)


def drainage_time(radius_a: float, radius_b: float) -> float:
    """Prince and Blanch's film drainage time (s) of two touching bubbles of these radii (m)."""
    radius = 0.5 / (1.0 / radius_a + 1.0 / radius_b)
    return float(
        np.sqrt(radius**3 * WATER_DENSITY / (16 * SURFACE_TENSION))
        * np.log(FILM_START / FILM_RUPTURE)
    )


def oscillation_frequency(
    diameter: np.ndarray, velocity: np.ndarray, strouhal: float
) -> np.ndarray:
    """Path oscillation frequency (Hz) ``St U / d``; 0 below `OSCILLATION_THRESHOLD`."""
    diameter = np.asarray(diameter)
    return np.where(diameter >= OSCILLATION_THRESHOLD, strouhal * velocity / diameter, 0.0)
