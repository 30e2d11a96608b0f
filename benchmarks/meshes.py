"""Figures of "Meshes": build and clean time per bubble and per frame, and its share of a frame.

Run by hand from the repository root: ``.venv/bin/python benchmarks/meshes.py [FRAMES]``
(default ``1-24``). For those frames of ``scenes/default.yaml`` it reports the seconds to build
one bubble's mesh from scratch (revolve, pymeshlab clean and smoothing, volume, checks), then
renders them at the scene's settings and reports, from the pipeline's own timings, the mesh
stage per frame (with its cache of unchanged bubbles) against the whole frame. The mesh stage
runs on its own thread while the previous frame renders.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

from bubble_render.frames import parse_frame_range
from bubble_render.pipeline import run
from bubble_render.render.variant import choose_variant
from bubble_render.scene_file import load_scene, with_overrides
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    frames = parse_frame_range(sys.argv[1] if len(sys.argv) > 1 else "1-24", 48)
    scene = load_scene(ROOT / "scenes" / "default.yaml")
    scratch, built = 0.0, 0
    for frame, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed)):
        if frame in frames:
            timings: dict[str, float] = {}
            build_meshes(bubbles, scene.mesh.profile_points, scene.mesh.segments, timings)
            scratch += timings["build"]
            built += len(bubbles)
        if frame >= frames[-1]:
            break
    with tempfile.TemporaryDirectory() as folder:
        scene = with_overrides(scene, {"output.directory": folder})
        variant = choose_variant(scene.render.variant).variant
        done = list(run(scene, frames, "all", variant))
    steady = done[1:] or done  # the first frame also builds the Mitsuba scene and its kernels
    mesh = [d.timings["mesh"] for d in steady]
    total = [d.seconds for d in steady]
    count = statistics.median(d.bubbles for d in steady)
    share = statistics.median(m / t for m, t in zip(mesh, total, strict=True))
    print(f"default scene, frames {frames[0]}-{frames[-1]}, {variant}, medians over frames 2+:")
    scratch_ms = scratch / built * 1e3
    print(f"  one bubble's mesh from scratch (45 x 36, clean, checks): {scratch_ms:6.2f} ms")
    print(
        f"  mesh stage per frame ({count:.0f} bubbles, cache of unchanged ones): "
        f"{statistics.median(mesh) * 1e3:6.2f} ms"
    )
    print(f"  whole frame: {statistics.median(total) * 1e3:.1f} ms; mesh share {share:.1%}")
    print("  stages (they overlap: meshes and files are made on other threads during a render):")
    for phase in ("mesh", "render", "write"):
        seconds = statistics.median(d.timings[phase] for d in steady)
        print(f"    {phase:<8} {seconds * 1e3:8.1f} ms")


if __name__ == "__main__":
    main()
