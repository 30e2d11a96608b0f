"""Rigid motion of each bubble per step: rise (10) and bounded horizontal swing (13)."""

from __future__ import annotations

import numpy as np

__all__ = ["bounded_swing", "rise"]


def rise(count: int, speed: float) -> np.ndarray:
    """(10): the same upward step for every bubble, ``(count, 2)``."""
    step = np.zeros((count, 2))
    step[:, 1] = speed
    return step


def bounded_swing(rng: np.random.Generator, count: int, sigma: float) -> np.ndarray:
    """(13): ``tau_x = 0.1 clip(tau, -sigma, sigma)`` with ``tau ~ N(0, 1)``, ``(count, 2)``."""
    step = np.zeros((count, 2))
    step[:, 0] = 0.1 * np.clip(rng.standard_normal(count), -sigma, sigma)
    return step
