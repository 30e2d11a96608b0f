"""Closed (periodic) uniform cubic B-splines through contour points, and arc-length resampling.

A periodic cubic B-spline that interpolates ``n`` points at the parameters ``u = 0, 1, ..., n-1``
has coefficients ``c`` with ``(c[i-1] + 4 c[i] + c[i+1]) / 6 = p[i]``: a circulant system, solved
for every contour at once in Fourier space. The curve is C2 everywhere, which satisfies the
paper's requirement (ii) of a C1 contour. Everything is batched over bubbles: ``(N, n, 2)``.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["dense", "evaluate", "fit", "resample_even"]

#: contours resampled together; larger batches fall out of the CPU caches
BLOCK = 256


@lru_cache(maxsize=64)
def _inverse_symbol(count: int) -> np.ndarray:
    """Reciprocal Fourier symbol of the circulant interpolation system, ``(count // 2 + 1,)``."""
    kernel = np.zeros(count)
    kernel[0], kernel[1], kernel[-1] = 4 / 6, 1 / 6, 1 / 6
    return 1.0 / np.fft.rfft(kernel)


def _weights(t: np.ndarray) -> list[np.ndarray]:
    """Weights of coefficients ``j-1, j, j+1, j+2`` at ``u = j + t``: four arrays like `t`."""
    s = 1.0 - t
    t2 = t * t
    t3 = t2 * t
    return [s * s * s / 6, (3 * t3 - 6 * t2 + 4) / 6, (-3 * t3 + 3 * t2 + 3 * t + 1) / 6, t3 / 6]


def _basis(t: np.ndarray) -> np.ndarray:
    """`_weights` stacked on a last axis, ``t.shape + (4,)``."""
    return np.stack(_weights(t), axis=-1)


def _basis_derivative(t: np.ndarray) -> np.ndarray:
    """d/du of `_basis`."""
    t2 = t * t
    return (
        np.stack([-3 * (1 - t) ** 2, 9 * t2 - 12 * t, -9 * t2 + 6 * t + 3, 3 * t2], axis=-1) / 6.0
    )


def fit(points: np.ndarray) -> np.ndarray:
    """Coefficients of the closed cubic B-spline interpolating each contour.

    Parameters
    ----------
    points : (..., n, 2) float
        Ordered contour points; the curve passes through them at ``u = 0, 1, ..., n-1``.

    Returns
    -------
    coefficients : (..., n, 2) float
    """
    count = points.shape[-2]
    spectrum = np.fft.rfft(points, axis=-2) * _inverse_symbol(count)[:, None]
    return np.fft.irfft(spectrum, n=count, axis=-2)


def _rolled(coefficients: np.ndarray) -> list[np.ndarray]:
    """For each span ``j`` the coefficients ``j-1, j, j+1, j+2`` it blends: four ``(N, n, 2)``."""
    n = coefficients.shape[-2]
    padded = np.concatenate([coefficients[:, -1:], coefficients, coefficients[:, :2]], axis=1)
    return [padded[:, k : k + n] for k in range(4)]


def _blend(weights: np.ndarray, taps: list[np.ndarray]) -> np.ndarray:
    """``sum_k weights[..., k] * taps[k]``, broadcasting weights over the last (x, y) axis."""
    terms = [weights[..., k, None] * taps[k] for k in range(4)]
    return terms[0] + terms[1] + terms[2] + terms[3]


def evaluate(coefficients: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Points of closed cubic B-splines.

    Parameters
    ----------
    coefficients : (N, n, 2) float
    u : (N, m) float
        Curve parameters, period ``n``.

    Returns
    -------
    points : (N, m, 2) float
    """
    bubbles, count = coefficients.shape[:2]
    span = np.floor(u).astype(np.int64)
    weights = _weights(u - span)
    # gather from the flattened, padded coefficients: one index array serves all four taps
    padded = np.concatenate([coefficients[:, -1:], coefficients, coefficients[:, :2]], axis=1)
    flat = padded.reshape(-1, 2)
    base = span % count + (count + 3) * np.arange(bubbles)[:, None]
    terms = [weights[k][..., None] * flat[base + k] for k in range(4)]
    return terms[0] + terms[1] + terms[2] + terms[3]


def dense(points: np.ndarray, oversample: int) -> np.ndarray:
    """The interpolating curves sampled `oversample` times per span.

    Parameters
    ----------
    points : (N, n, 2) float

    Returns
    -------
    curve : (N, n * oversample, 2) float
        Starting at the first contour point, in the same order.
    """
    taps = [tap[:, :, None, :] for tap in _rolled(fit(points))]
    curve = _blend(_basis(np.arange(oversample) / oversample), taps)
    return curve.reshape(points.shape[0], points.shape[1] * oversample, 2)


def _speeds(taps: list[np.ndarray], t: float) -> np.ndarray:
    """|C'(j + t)| on every span ``j``: ``(N, n)``."""
    velocity = _blend(_basis_derivative(np.array(t)), taps)
    return np.sqrt(velocity[..., 0] ** 2 + velocity[..., 1] ** 2)


def resample_even(points: np.ndarray, count: int | None = None) -> np.ndarray:
    """Refit each contour and put `count` points on it evenly spaced in arc length.

    On each span the curve's speed is modelled by the parabola through its values at the span's
    start, middle and end (Simpson's rule for the span length); the parameter of each target arc
    length is then the root of that cubic partial length, found by Newton steps. Contours that
    are already nearly even, as they are from one step to the next, come out even to about 1e-6
    of the spacing.

    Parameters
    ----------
    points : (N, n, 2) float
    count : int, optional
        Points per contour in the result; default ``n``.

    Returns
    -------
    resampled : (N, count, 2) float
        Points on the fitted curves, the first at the curve's start (``u = 0``).
    """
    if len(points) > BLOCK:  # blocks that stay in cache run about twice as fast
        return np.concatenate(
            [resample_even(points[i : i + BLOCK], count) for i in range(0, len(points), BLOCK)]
        )
    bubbles, n = points.shape[:2]
    count = n if count is None else count
    # Fit about each contour's mean point: far from the origin, rounding would otherwise grow.
    origin = points.mean(axis=1, keepdims=True)
    coefficients = fit(points - origin)
    taps = _rolled(coefficients)
    v0, vh, v1 = (_speeds(taps, t) for t in (0.0, 0.5, 1.0))
    # speed(t) = a + b t + c t^2 through (0, v0), (1/2, vh), (1, v1)
    a, b, c = v0, -3 * v0 + 4 * vh - v1, 2 * v0 - 4 * vh + 2 * v1
    spans = (v0 + 4 * vh + v1) / 6
    cumulative = np.concatenate([np.zeros((bubbles, 1)), np.cumsum(spans, axis=1)], axis=1)
    targets = cumulative[:, -1:] * (np.arange(count) / count)
    # One searchsorted for all contours: each row is shifted past the end of the one before.
    offsets = np.concatenate([[0.0], np.cumsum(cumulative[:, -1] + 1.0)[:-1]])[:, None]
    found = np.searchsorted((cumulative + offsets).ravel(), (targets + offsets).ravel(), "right")
    span = found.reshape(bubbles, count) - 1 - (n + 1) * np.arange(bubbles)[:, None]
    span = span.clip(0, n - 1)
    remaining = targets - np.take_along_axis(cumulative, span, axis=1)
    a, b, c = (np.take_along_axis(q, span, axis=1) for q in (a, b, c))
    length = np.take_along_axis(spans, span, axis=1)
    t = np.clip(remaining / np.where(length > 0, length, 1.0), 0.0, 1.0)
    for _ in range(2):
        partial = t * (a + t * (b / 2 + t * c / 3))
        speed = a + t * (b + t * c)
        t = np.clip(t - (partial - remaining) / np.where(speed > 0, speed, 1.0), 0.0, 1.0)
    return evaluate(coefficients, span + t) + origin
