"""The paper's experiments, as shipped under scenes/paper/, give the results the paper reports."""

import itertools
from pathlib import Path

import numpy as np
import pytest

from bubble_render.scene import load_scene
from bubble_render.sim import contour, simulate

PAPER = Path(__file__).resolve().parents[1] / "scenes" / "paper"


def _counts_and_last(name: str):
    scene = load_scene(PAPER / name)
    frames = list(simulate.frames(scene, np.random.default_rng(scene.seed)))
    return [len(bubbles) for _, bubbles in frames], frames[-1][1]


@pytest.mark.parametrize("name", ["3.1-two-horizontal.yaml", "3.2-any-direction.yaml"])
def test_two_bubbles_merge_and_end_round(name):
    counts, last = _counts_and_last(name)
    assert counts[0] == 2 and counts[-1] == 1
    assert contour.circularity(last.control_points)[0] > 0.999


@pytest.mark.parametrize(
    ("name", "first", "final"),
    [
        ("3.3a-six-constant.yaml", 6, 5),
        ("3.3b-five-variable.yaml", 5, 3),
        ("3.5-fig8-composite.yaml", 5, 3),
    ],
)
def test_multi_bubble_experiments_end_with_the_reported_count(name, first, final):
    counts, _ = _counts_and_last(name)
    assert counts[0] == first and counts[-1] == final
    assert counts[1] == first  # the merges happen during the rise, not at the start


def test_fig10_trailing_bubble_catches_up():
    scene = load_scene(PAPER / "fig10-vertical-pair.yaml")
    frames = list(simulate.frames(scene, np.random.default_rng(scene.seed)))
    gaps = [np.ptp(b.centers[:, 1]) for _, b in frames if len(b) == 2]
    assert len(gaps) > 3 and all(b < a for a, b in itertools.pairwise(gaps))
    assert len(frames[-1][1]) == 1
