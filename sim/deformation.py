"""Relaxation of a contour towards a circle: the paper's (5)-(8), made to settle.

Formula (6) as printed divides by ``dmax - dmin``, so its step does not shrink as a contour nears
a circle: points overshoot the mean distance and end in a limit cycle, and the rounding noise of a
perfect circle is blown up to full-size steps. Two changes keep the paper's behaviour far from the
circle and make it settle: no point moves past the mean distance (``|tau_i| <= |d_i - dbar|``),
and a spread ``dmax - dmin`` below `SPREAD_TOLERANCE` of ``dbar`` counts as a circle (6's else).

The normal ``n_i`` is the direction from the centre ``C`` through ``P_i``, as the paper's note 3
reads ("the normal direction of control point is away from the center point C"). Moving along it
changes only each point's distance to ``C``, towards ``dbar`` and never past it, so a contour that
every ray from its centre crosses once keeps that property and cannot fold over itself; the
curve's own normals converge in concave waists and fold them.
"""

from __future__ import annotations

import numpy as np

from bubble_render.sim import contour

__all__ = ["SPREAD_TOLERANCE", "deformation_step"]

#: relative spread of centre distances under which a contour is treated as a circle
SPREAD_TOLERANCE = 1e-9


def deformation_step(
    points: np.ndarray, eta, centers: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Displacement of every control point by (6)-(8): ``-tau_i n_i``.

    Parameters
    ----------
    points : (N, n, 2) float
        Counter-clockwise contours.
    eta : float or (N,) float
        Deformation speed, > 0: the most a point moves per step.
    centers : (N, 2) float, optional
        The contours' centroids, when the caller has them.

    Returns
    -------
    displacement : (N, n, 2) float
    settled : (N,) bool
        Contours that are circles already: (6) moves none of their points.
    """
    center = (contour.centroid(points) if centers is None else centers)[:, None, :]
    radial = points - center
    distance = np.sqrt(radial[..., 0] ** 2 + radial[..., 1] ** 2)
    mean = distance.mean(axis=1, keepdims=True)  # (5)
    spread = distance.max(axis=1, keepdims=True) - distance.min(axis=1, keepdims=True)  # (7)
    settled = spread <= SPREAD_TOLERANCE * mean
    offset = distance - mean
    eta = np.reshape(eta, (-1, 1))
    tau = np.where(settled, 0.0, eta * offset / np.where(settled, 1.0, spread))  # (6)
    tau = np.clip(tau, -np.abs(offset), np.abs(offset))
    return -(tau / distance)[..., None] * radial, settled[:, 0]  # (8)
