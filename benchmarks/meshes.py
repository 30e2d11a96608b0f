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

from bubble_render.frames import parse_frame_range
from bubble_render.pipeline import run
from bubble_render.render.variant import choose_variant
from bubble_render.scene import load_scene, with_overrides

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    frames = parse_frame_range(sys.argv[1] if len(sys.argv) > 1 else "1-24")
    with tempfile.TemporaryDirectory() as folder:
        scene = with_overrides(
            load_scene(ROOT / "scenes" / "default.yaml"), {"output.directory": folder}
        )
        variant = choose_variant(scene.render.variant).variant
        done = list(run(scene, frames, "all", variant))
    steady = done[1:] or done  # the first frame also builds the Mitsuba scene and its kernels
    mesh = [d.timings["mesh"] for d in steady]
    per_bubble = [d.timings["mesh"] / d.bubbles for d in steady]
    total = [d.seconds for d in steady]
    print(f"default scene, frames {frames[0]}-{frames[-1]}, {variant}, medians over frames 2+:")
    print(
        f"  mesh build + clean + checks per bubble: {statistics.median(per_bubble) * 1e3:7.2f} ms"
    )
    print(
        f"  per frame ({statistics.median([d.bubbles for d in steady]):.0f} bubbles):"
        f"             {statistics.median(mesh) * 1e3:7.2f} ms"
    )
    print(f"  whole frame:                             {statistics.median(total) * 1e3:7.1f} ms")
    share = statistics.median(m / t for m, t in zip(mesh, total, strict=True))
    print(f"  share of the frame:                      {share:7.1%}")
    for phase in ("mesh", "render", "write"):
        seconds = statistics.median(d.timings[phase] for d in steady)
        print(f"    {phase:<10} {seconds * 1e3:8.1f} ms")


if __name__ == "__main__":
    main()
