"""Closed (periodic) uniform cubic B-splines through contour points, and arc-length resampling.

A periodic cubic B-spline that interpolates ``n`` points at the parameters ``u = 0, 1, ..., n-1``
has coefficients ``c`` with ``(c[i-1] + 4 c[i] + c[i+1]) / 6 = p[i]``: a circulant system whose
inverse is the same for every contour of ``n`` points, so one matrix product fits all bubbles.
The curve is C2 everywhere, which satisfies the paper's requirement (ii) of a C1 contour.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["evaluate", "fit", "resample_even"]

#: dense samples per span when measuring arc length; the spacing error falls as its square
OVERSAMPLE = 16


@lru_cache(maxsize=32)
def _interpolation_matrix(count: int) -> np.ndarray:
    """(count, count) inverse of the circulant interpolation system."""
    system = 4.0 * np.eye(count) + np.roll(np.eye(count), 1, axis=1) + np.roll(np.eye(count), -1, 1)
    return np.linalg.inv(system / 6.0)


def _basis(t: np.ndarray) -> np.ndarray:
    """Uniform cubic B-spline weights of coefficients ``j-1, j, j+1, j+2`` at ``u = j + t``."""
    t2, t3 = t * t, t * t * t
    return (
        np.stack([(1 - t) ** 3, 3 * t3 - 6 * t2 + 4, -3 * t3 + 3 * t2 + 3 * t + 1, t3], axis=-1)
        / 6.0
    )


@lru_cache(maxsize=32)
def _dense_matrix(count: int, oversample: int) -> np.ndarray:
    """(count * oversample, count) matrix from contour points to dense curve points."""
    u = np.arange(count * oversample) / oversample
    span = np.floor(u).astype(int)
    weights = _basis(u - span)
    basis = np.zeros((u.size, count))
    for k in range(4):
        np.add.at(basis, (np.arange(u.size), (span - 1 + k) % count), weights[:, k])
    return basis @ _interpolation_matrix(count)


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
    return _interpolation_matrix(points.shape[-2]) @ points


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
    count = coefficients.shape[1]
    span = np.floor(u).astype(np.int64)
    weights = _basis(u - span)
    rows = np.arange(coefficients.shape[0])[:, None, None]
    index = (span[..., None] + np.arange(-1, 3)) % count
    return np.einsum("bmk,bmkd->bmd", weights, coefficients[rows, index])


def dense(points: np.ndarray, oversample: int = OVERSAMPLE) -> np.ndarray:
    """The interpolating curves sampled ``oversample`` times per span.

    Parameters
    ----------
    points : (..., n, 2) float

    Returns
    -------
    curve : (..., n * oversample, 2) float
        Starting at the first contour point, in the same order.
    """
    return _dense_matrix(points.shape[-2], oversample) @ points


def resample_even(points: np.ndarray, count: int | None = None) -> np.ndarray:
    """Refit each contour and put `count` points on it evenly spaced in arc length.

    Parameters
    ----------
    points : (N, n, 2) float
    count : int, optional
        Points per contour in the result; default ``n``.

    Returns
    -------
    resampled : (N, count, 2) float
        Points on the fitted curves, the first at the curve's start.
    """
    bubbles, n = points.shape[:2]
    count = n if count is None else count
    curve = dense(points)
    closed = np.concatenate([curve, curve[:, :1]], axis=1)
    segment = np.linalg.norm(np.diff(closed, axis=1), axis=2)
    cumulative = np.concatenate([np.zeros((bubbles, 1)), np.cumsum(segment, axis=1)], axis=1)
    length = cumulative[:, -1:]
    # One searchsorted for all contours: rows are shifted apart so that they never interleave.
    shift = 2.0 * np.arange(bubbles)[:, None]
    targets = np.arange(count) / count
    flat = (cumulative / length + shift).ravel()
    found = np.searchsorted(flat, (targets + shift).ravel(), side="right").reshape(bubbles, count)
    index = np.clip(found - 1 - (curve.shape[1] + 1) * np.arange(bubbles)[:, None], 0, None)
    index = np.minimum(index, curve.shape[1] - 1)
    start = np.take_along_axis(cumulative, index, axis=1)
    span = np.take_along_axis(segment, index, axis=1)
    fraction = np.where(span > 0, (targets * length - start) / np.where(span > 0, span, 1), 0.0)
    u = (index + np.clip(fraction, 0.0, 1.0)) / OVERSAMPLE
    return evaluate(fit(points), u)
