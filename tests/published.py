"""Published values and closed forms the physics and optics tests check against, written out
independently of the package; sources: /work/shared/notes/physics-and-optics.md."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

#: water at 20 C: surface tension (N/m), density (kg/m^3), viscosity (Pa s); gravity (m/s^2)
SIGMA, RHO, MU, G = 0.0728, 998.0, 1.0e-3, 9.81
#: air's density (kg/m^3) at 20 C: not in the notes, but a standard figure (and the package's);
#: it moves the density difference in the Eotvos number and Tomiyama's speed by 0.12%
RHO_AIR = 1.2
#: refractive indices of air and water (Mitsuba's ``'air'`` and ``'water'``)
N_AIR, N_WATER = 1.00028, 1.3330


def eotvos(diameter):
    """The Eotvos number ``(rho_w - rho_a) g d^2 / sigma`` of a bubble of `diameter` (m)."""
    return (RHO - RHO_AIR) * G * diameter**2 / SIGMA


def tomiyama(diameter: float, water: str) -> float:
    """Tomiyama's terminal velocity (m/s) in "clean" or "contaminated" water, as the notes write
    it, solved here with brentq: ``U = sqrt(4 g d drho / (3 rho C_D))`` with clean water's
    ``C_D = max(min(16/Re (1 + 0.15 Re^0.687), 48/Re), (8/3) Eo / (Eo + 4))`` and contaminated
    water's ``C_D = max(24/Re (1 + 0.15 Re^0.687), (8/3) Eo / (Eo + 4))``."""
    shape_drag = 8.0 / 3.0 * eotvos(diameter) / (eotvos(diameter) + 4.0)

    def excess(velocity):
        reynolds = RHO * velocity * diameter / MU
        if water == "clean":
            viscous = min(16.0 / reynolds * (1.0 + 0.15 * reynolds**0.687), 48.0 / reynolds)
        else:
            viscous = 24.0 / reynolds * (1.0 + 0.15 * reynolds**0.687)
        drag = max(viscous, shape_drag)
        return velocity - np.sqrt(4 * G * diameter * (RHO - RHO_AIR) / (3 * RHO * drag))

    return brentq(excess, 1e-6, 5.0, xtol=1e-14)


def refract(direction: np.ndarray, normal: np.ndarray, ratio: float) -> np.ndarray:
    """Snell's law in vector form: the unit `direction` of a ray after it crosses a surface of
    unit `normal` (facing the incoming ray, against `direction`), `ratio` = n before / n after.
    Only for rays that pass: past the critical angle the square root is of a negative number."""
    cosine = -normal @ direction
    return ratio * direction + (ratio * cosine - np.sqrt(1 - ratio**2 * (1 - cosine**2))) * normal


#: Jerlov's diffuse attenuation coefficient of downwelling irradiance (per metre) as printed
#: in N. G. Jerlov, "Marine Optics" (Elsevier, 1976), Table XXVII, for his ten water types at
#: the wavelengths printed (nm)
JERLOV_WAVELENGTHS = (450, 475, 500, 525, 550, 575, 600, 625, 650)
JERLOV_KD = {
    "I": (0.019, 0.018, 0.027, 0.043, 0.063, 0.089, 0.235, 0.305, 0.36),
    "IA": (0.026, 0.025, 0.032, 0.048, 0.067, 0.094, 0.24, 0.31, 0.37),
    "IB": (0.036, 0.033, 0.042, 0.054, 0.072, 0.099, 0.245, 0.315, 0.375),
    "II": (0.068, 0.062, 0.07, 0.076, 0.089, 0.115, 0.26, 0.335, 0.4),
    "III": (0.135, 0.116, 0.115, 0.116, 0.12, 0.148, 0.295, 0.375, 0.445),
    "1C": (0.25, 0.17, 0.14, 0.13, 0.12, 0.15, 0.3, 0.37, 0.45),
    "3C": (0.39, 0.29, 0.22, 0.2, 0.19, 0.21, 0.33, 0.4, 0.46),
    "5C": (0.56, 0.43, 0.36, 0.31, 0.3, 0.33, 0.4, 0.48, 0.54),
    "7C": (0.89, 0.71, 0.58, 0.49, 0.46, 0.46, 0.48, 0.54, 0.63),
    "9C": (1.6, 1.23, 0.99, 0.78, 0.63, 0.58, 0.6, 0.65, 0.76),
}
#: the dominant wavelengths (nm) of the Rec.709 red, green and blue primaries against D65
REC709_DOMINANT = (611, 549, 464)
#: the irradiance reflectance Eu / Ed of natural waters lies within about 1 to 10 per cent
#: (Mobley, "Light and Water", 1994: a few per cent in the open ocean, more in turbid water)
IRRADIANCE_REFLECTANCE = (0.01, 0.1)
