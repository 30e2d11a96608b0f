import numpy as np

from bubble_render.sim import bspline, contour


def test_fit_interpolates_the_points(rng):
    points = rng.normal(size=(3, 20, 2))
    coefficients = bspline.fit(points)
    u = np.tile(np.arange(20.0), (3, 1))
    np.testing.assert_allclose(bspline.evaluate(coefficients, u), points, atol=1e-12)


def test_curve_is_c1_at_the_knots(rng):
    """Left and right tangents agree at every knot (the paper's requirement (ii))."""
    points = contour.circle(np.zeros((1, 2)), np.ones(1), 12) + rng.normal(
        scale=0.05, size=(1, 12, 2)
    )
    coefficients = bspline.fit(points)
    knots = np.arange(12.0)[None]
    h = 1e-6
    left = (bspline.evaluate(coefficients, knots) - bspline.evaluate(coefficients, knots - h)) / h
    right = (bspline.evaluate(coefficients, knots + h) - bspline.evaluate(coefficients, knots)) / h
    np.testing.assert_allclose(left, right, atol=1e-4)


def test_resampling_spaces_points_evenly_along_the_curve():
    angle = np.linspace(0, 2 * np.pi, 90, endpoint=False) ** 1.3 / (2 * np.pi) ** 0.3  # uneven
    ellipse = np.stack([1.5 * np.cos(angle), 0.7 * np.sin(angle)], axis=-1)[None]
    resampled = bspline.resample_even(ellipse)
    gaps = np.linalg.norm(np.roll(resampled, -1, axis=1) - resampled, axis=2)
    assert gaps.std() / gaps.mean() < 1e-3
    before = np.linalg.norm(np.roll(ellipse, -1, axis=1) - ellipse, axis=2)
    assert before.std() / before.mean() > 0.1


def test_a_circle_resamples_to_itself():
    circle = contour.circle(np.array([[0.3, -2.0]]), np.array([0.7]), 90)
    resampled = bspline.resample_even(circle)
    radius = np.linalg.norm(resampled - [0.3, -2.0], axis=2)
    assert np.ptp(radius) / radius.mean() < 1e-5
