"""Rigid motion of each bubble per step.

Paper mode: the rise of (10) or (14) and the swing of (13) or (11), in scene units per step.
Realistic mode: Tomiyama's terminal velocity and a size-dependent path oscillation, in metres.
"""

from __future__ import annotations

import numpy as np

from bubble_render.sim import physics

__all__ = ["bounded_swing", "normal_swing", "oscillation", "rise", "terminal_rise", "variable_rise"]


def rise(count: int, speed: float) -> np.ndarray:
    """(10): the same upward step ``v = H / f`` for every bubble, ``(count, 2)``."""
    step = np.zeros((count, 2))
    step[:, 1] = speed
    return step


def variable_rise(
    heights: np.ndarray, speed: float, zeta: float, surface: float, bottom: float
) -> np.ndarray:
    """(14): ``v_y = (H / f) (1 + zeta (1 - H_o / H))``, ``(N,) -> (N, 2)``.

    ``H = surface - bottom`` is the height of the water column and ``H_o`` the distance from a
    bubble's centroid to the surface, so bubbles speed up from ``H / f`` at the bottom to
    ``(1 + zeta) H / f`` at the surface.
    """
    column = surface - bottom
    to_surface = np.clip(surface - heights, 0.0, column)
    step = np.zeros((heights.size, 2))
    step[:, 1] = speed * (1.0 + zeta * (1.0 - to_surface / column))
    return step


def bounded_swing(rng: np.random.Generator, count: int, sigma: float) -> np.ndarray:
    """(13): ``tau_x = 0.1 clip(tau, -sigma, sigma)`` with ``tau ~ N(0, 1)``, ``(count, 2)``."""
    step = np.zeros((count, 2))
    step[:, 0] = 0.1 * np.clip(rng.standard_normal(count), -sigma, sigma)
    return step


def normal_swing(rng: np.random.Generator, count: int, sigma: float) -> np.ndarray:
    """(11): ``eps ~ N(0, sigma^2)`` in x and y, one draw per bubble (a rigid shift)."""
    return sigma * rng.standard_normal((count, 2))


def terminal_rise(diameters: np.ndarray, water: str, seconds: float) -> np.ndarray:
    """Tomiyama's terminal velocity times the time step, ``(N,) -> (N, 2)`` metres."""
    step = np.zeros((diameters.size, 2))
    step[:, 1] = physics.terminal_velocity(diameters, water) * seconds
    return step


def oscillation(
    diameters: np.ndarray,
    ages: np.ndarray,
    phases: np.ndarray,
    seconds: float,
    water: str,
    strouhal: float,
    spiral_after: float | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Lateral and out-of-plane displacement of a zigzagging, then spiralling, path.

    The path is ``x = A sin(w t + phase)`` with amplitude ``A = 0.75 d`` and ``w = 2 pi St U / d``
    (none below 1.5 mm); after `spiral_after` periods (None: never) it gains
    ``z = A cos(w t + phase)``: a circle seen from above, a spiral in 3D.

    Returns
    -------
    lateral : (N, 2) float
        Displacement in the simulation plane over this step.
    depth : (N,) float
        Displacement along z over this step.
    """
    velocity = physics.terminal_velocity(diameters, water)
    omega = 2.0 * np.pi * physics.oscillation_frequency(diameters, velocity, strouhal)
    amplitude = 0.75 * diameters
    before, after = omega * ages + phases, omega * (ages + seconds) + phases
    lateral = np.zeros((diameters.size, 2))
    lateral[:, 0] = amplitude * (np.sin(after) - np.sin(before))
    depth = np.zeros(diameters.size)
    if spiral_after is not None:
        spiralling = omega * ages >= 2.0 * np.pi * spiral_after
        depth = np.where(spiralling, amplitude * (np.cos(after) - np.cos(before)), 0.0)
    return lateral, depth
