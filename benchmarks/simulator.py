"""Figures of "Simulator": time per step, its phases, and the paper's 3.5 case.

Run by hand from the repository root: ``.venv/bin/python benchmarks/simulator.py``.

- The paper's 3.5 case (5 bubbles of 90 points, radii 0.4-0.8, the data of its Fig. 8): seconds
  per step for the simulation alone, and with the 3D meshes of every bubble (the paper: 0.10 s
  per step in Matlab on an i7-4710MQ).
- Random starts of 10, 100, 1 000 and 10 000 bubbles at the same density (about a fifth of
  the area covered, so that many merge): the median time per step over the steps after the
  first (which merges most), and the share of each phase, like the paper's Fig. 9.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from bubble_render.scene import Simulation
from bubble_render.sim.bubbles import Bubbles
from bubble_render.sim.mesh import build_meshes
from bubble_render.sim.simulate import PHASES, Simulator

STEPS = 20


def paper_case(seed: int = 35) -> tuple[float, float, float]:
    """Median seconds per step: simulation; building the 3D meshes from scratch (revolve,
    pymeshlab clean, checks); the same with the pipeline's cache of unchanged shapes."""
    rng = np.random.default_rng(seed)
    centers = rng.uniform((-3, -3), (3, -1), size=(5, 2))
    bubbles = Bubbles.circles(centers, rng.uniform(0.4, 0.8, 5), 90)
    simulator = Simulator(Simulation(), 24.0, rng)
    simulation, building, cached = [], [], []
    cache: dict = {}
    for _ in range(60):
        start = time.perf_counter()
        bubbles = simulator.step(bubbles)
        simulation.append(time.perf_counter() - start)
        timings: dict[str, float] = {}
        build_meshes(bubbles, 45, 36, timings)
        building.append(timings["build"])
        timings = {}
        build_meshes(bubbles, 45, 36, timings, cache=cache)
        cached.append(timings["build"])
    return tuple(statistics.median(times) for times in (simulation, building, cached))


def crowd(count: int, seed: int = 1) -> tuple[float, int, int, dict[str, float]]:
    rng = np.random.default_rng(seed)
    side = 2.0 * np.sqrt(count)
    centers = rng.uniform(-side / 2, side / 2, size=(count, 2))
    bubbles = Bubbles.circles(centers, rng.uniform(0.3, 0.7, count), 90)
    simulator = Simulator(Simulation(), 24.0, rng)
    bubbles = simulator.step(bubbles)
    simulator.timings.clear()
    after_first = len(bubbles)
    times = []
    for _ in range(STEPS):
        start = time.perf_counter()
        bubbles = simulator.step(bubbles)
        times.append(time.perf_counter() - start)
    total = sum(simulator.timings.values())
    shares = {phase: simulator.timings[phase] / total for phase in PHASES}
    return statistics.median(times), after_first, len(bubbles), shares


def main() -> None:
    sim, build, cached = paper_case()
    print("paper 3.5 case (5 bubbles, 90 points; paper: 100 ms per step)")
    rows = [
        ("simulation", sim, "(target <= 1 ms)"),
        ("+ 3D meshes, cached", sim + cached, "(target <= 5 ms)"),
        ("+ 3D meshes, all rebuilt", sim + build, ""),
    ]
    for name, seconds, target in rows:
        print(f"  {name:<28} {seconds * 1e3:7.2f} ms per step  {target}")
    print()
    header = "".join(f"{phase:>14}" for phase in PHASES)
    print(f"{'bubbles':>8} {'after merges':>13} {'ms/step':>9}{header}")
    results = {}
    for count in (10, 100, 1000, 10000):
        median, first, last, shares = crowd(count)
        results[count] = median
        row = "".join(f"{shares[phase]:>13.0%} " for phase in PHASES)
        print(f"{count:>8} {f'{first}->{last}':>13} {median * 1e3:>9.2f}{row}")
    print()
    print(f"10 000 vs 1 000: {results[10000] / results[1000]:.1f}x (target <= 12x; 200 ms)")


if __name__ == "__main__":
    main()
