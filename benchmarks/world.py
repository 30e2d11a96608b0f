"""Figures of "Bubbles in a 3D world": false merges in depth, and what judging contact in depth
costs the simulation.

Run by hand from the repository root: ``.venv/bin/python benchmarks/world.py [--commit REV]``
(under a minute on 2 cores). Each commit's package (this one's, and ``--commit``'s, default
7419f41, the simulator that judged contact on screen alone, from a temporary worktree) runs in
a process of its own on this commit's scene files:

- merges: every merge of `scenes/stream-airstone.yaml` (a disc source spread over x and depth),
  seen where the simulator decides it (the bubbles as they stand when coalescence runs): how many
  joined bubbles further apart in depth than the sum of their radii (no chain of pairs each
  nearer in depth than that joins them all), and how many further apart in 3D (centres on
  screen and in depth), by 1 % or more;
- cost: the seconds a step of the same scene's simulation takes, and of a crowd of 1 000 random
  bubbles filling a 4 cm deep volume (`bubbles.random.z`; the earlier commit's in one plane,
  which it cannot fill) for 48 frames, median of 3 runs; and this commit's crowd rising into a
  rock of 10 000 triangles (`world.obstacles`: a sphere 3 cm across above it), against the
  earlier commit's crowd.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: the program each package runs: its merges and its seconds a step, as JSON
MEASURE = """
import json, statistics, sys, time
import numpy as np
from bubble_render.scene_file import load_scene, with_overrides
from bubble_render.sim import contour, simulate

def joined(rows, pairs):  # whether `pairs` connect all of `rows`
    reached, frontier = {rows[0]}, [rows[0]]
    while frontier:
        here = frontier.pop()
        for a, b in pairs:
            for there in (b,) if a == here else (a,) if b == here else ():
                if there not in reached:
                    reached.add(there)
                    frontier.append(there)
    return len(reached) == len(rows)

def merges(scene):
    judged = []
    coalesce = simulate.Simulator._coalesce

    def watched(self, bubbles, centers, radii):
        after = coalesce(self, bubbles, centers, radii)
        index = {int(i): k for k, i in enumerate(bubbles.ids)}
        sizes = bubbles.equivalent_radii(self.parameters.dimension)
        for parents, born in zip(after.parents, after.born):
            if born != self.steps + 1 or not parents:
                continue
            rows = [index[p] for p in parents]
            pairs = [(a, b) for a in rows for b in rows if a < b]
            depth = {(a, b): abs(bubbles.depths[a] - bubbles.depths[b]) for a, b in pairs}
            apart = {
                (a, b): np.hypot(np.linalg.norm(centers[a] - centers[b]), depth[a, b])
                for a, b in pairs
            }
            near = {pair: sizes[pair[0]] + sizes[pair[1]] for pair in pairs}
            judged.append((
                not joined(rows, [p for p in pairs if depth[p] <= near[p]]),
                not joined(rows, [p for p in pairs if apart[p] <= 1.01 * near[p]]),
            ))
        return after

    simulate.Simulator._coalesce = watched
    try:
        list(simulate.frames(scene, np.random.default_rng(scene.seed)))
    finally:
        simulate.Simulator._coalesce = coalesce
    return judged

def seconds_a_step(scene):  # and a bubble-step: crowds that merge hold fewer bubbles
    runs = []
    for _ in range(3):
        start = time.perf_counter()
        counts = [len(b) for _, b in simulate.frames(scene, np.random.default_rng(scene.seed))]
        steps = (scene.frames.count - 1) * scene.simulation.steps_per_frame
        runs.append((time.perf_counter() - start) / steps)
    bubble_steps = sum(counts[1:]) * scene.simulation.steps_per_frame
    return statistics.median(runs), statistics.median(runs) * steps / bubble_steps

def sphere(path, centre, radius, rings=50, segments=100):
    # a closed UV sphere of 2 * segments * (rings - 1) triangles, as an OBJ file
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([np.sin(theta)[:, None] * np.cos(phi), np.cos(theta)[:, None] + 0 * phi,
                     np.sin(theta)[:, None] * np.sin(phi)], axis=-1).reshape(-1, 3)
    points = np.vstack([[0, 1, 0], ring, [0, -1, 0]]) * radius + centre
    faces = [(0, 1 + (j + 1) % segments, 1 + j) for j in range(segments)]
    for i in range(rings - 2):
        for j in range(segments):
            a, b = 1 + i * segments + j, 1 + i * segments + (j + 1) % segments
            faces += [(a, b, b + segments), (a, b + segments, a + segments)]
    last = len(points) - 1
    start = 1 + (rings - 2) * segments
    faces += [(last, start + j, start + (j + 1) % segments) for j in range(segments)]
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in points]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\\n".join(lines) + "\\n")
    return len(faces)

stream = load_scene(sys.argv[1])
random = {"count": 1000, "radius": [0.0007, 0.0015], "region": [[-0.04, -0.075], [0.04, -0.035]]}
if sys.argv[2] == "volume":
    random["z"] = [-0.02, 0.02]
crowd = with_overrides(
    stream, {"frames.count": 48, "bubbles.sources": [], "bubbles.random": random}
)
figures = {
    "merges": merges(stream), "stream": seconds_a_step(stream), "crowd": seconds_a_step(crowd)
}
if sys.argv[2] == "volume":  # this commit's: the same crowd under a rock of 10 000 triangles
    from pathlib import Path
    rock = Path(sys.argv[3]) / "rock.obj"
    figures["triangles"] = sphere(rock, np.array([0.0, -0.01, 0.0]), 0.015)
    under = with_overrides(crowd, {"world.obstacles": [{"file": str(rock)}]})
    figures["obstacle"] = seconds_a_step(under)
print(json.dumps(figures))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commit", default="7419f41")
    arguments = parser.parse_args()
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from worktree import checked_out, run_with_package

    stream = str(ROOT / "scenes" / "stream-airstone.yaml")

    with (
        tempfile.TemporaryDirectory() as folder,
        checked_out(arguments.commit, Path(folder) / "before") as worktree,
    ):
        before = run_with_package(worktree, MEASURE, stream, "plane")  # no crowd in depth
        now = run_with_package(ROOT, MEASURE, stream, "volume", folder)
    print(
        "stream-airstone's merges (as coalescence ran) and seconds a step; oblate bubbles "
        "reach past their equivalent radii sideways"
    )
    for name, figures in ((arguments.commit, before), ("now", now)):
        judged = figures["merges"]
        in_depth = sum(apart for apart, _ in judged)
        in_3d = sum(apart for _, apart in judged)
        (stream, _), (crowd, per_bubble) = figures["stream"], figures["crowd"]
        print(
            f"{name:>8}: {len(judged)} merges, {in_depth} joining bubbles further apart in depth "
            f"than their radii, {in_3d} further apart in 3D; a step {stream * 1e3:.2f} ms "
            f"(stream), {crowd * 1e3:.2f} ms (the crowd of 1 000, {per_bubble * 1e6:.1f} us a "
            "bubble)"
        )
    print(
        f"cost a bubble, now over {arguments.commit}: stream "
        f"{now['stream'][1] / before['stream'][1]:.2f}x, crowd "
        f"{now['crowd'][1] / before['crowd'][1]:.2f}x; the crowd under an obstacle of "
        f"{now['triangles']} triangles {now['obstacle'][0] * 1e3:.2f} ms a step, "
        f"{now['obstacle'][1] / before['crowd'][1]:.2f}x a bubble (target <= 2x), "
        f"{now['obstacle'][0] / now['crowd'][0]:.2f}x the same crowd's step without it (the "
        "earlier crowd in one plane merges down to a few bubbles, so its steps are cheaper and "
        "its bubble-steps dearer)"
    )


if __name__ == "__main__":
    main()
