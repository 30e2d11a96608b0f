"""Canonical bubble sets (centres, radii), shared by the simulation and mesh tests."""

import numpy as np

BUBBLE_SETS = {
    "none": (np.zeros((0, 2)), np.zeros(0)),
    "one": (np.array([[0.0, 0.0]]), np.array([0.5])),
    "two_touching": (np.array([[-0.5, 0.0], [0.5, 0.0]]), np.array([0.6, 0.6])),
    "two_apart": (np.array([[-2.0, 0.0], [2.0, 0.0]]), np.array([0.5, 0.7])),
    "three_in_a_row": (np.array([[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]]), np.array([0.55] * 3)),
    "one_inside_another": (np.array([[0.0, 0.0], [0.1, 0.05]]), np.array([1.0, 0.3])),
}
