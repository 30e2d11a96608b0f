"""Figures of crowds: what a frame of 10 to 10 000 live bubbles costs, and the kernels of a stream.

Run by hand from the repository root: ``.venv/bin/python benchmarks/crowds.py`` (a few minutes
on 2 cores).

1. Crowds: random bubbles of radius 0.1-0.2 at one density (the region grows with the count),
   paper mode, meshes to their size on screen (``mesh.level_of_detail``), 640x360 at 16 spp,
   through the pipeline: for frame 3 the seconds of the simulation (frames 1-3), the meshes,
   the render (geometry update and tracer) and the writing, and the process' peak memory
   (each count in a process of its own); then the growth from 1 000 to 10 000.
2. Stream: the kernels a 200-frame stream from a source launches while its count grows: the
   tracer's, all of them, and those compiled anew.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

COUNTS = (10, 100, 1000, 10000)


def _crowd(count: int, folder: str):
    from bubble_render.scene import Scene

    side = float(np.sqrt(count))
    return Scene.model_validate(
        {
            "version": 1,
            "seed": 3,
            "frames": {"count": 3},
            "bubbles": {
                "random": {
                    "count": count,
                    "radius": [0.1, 0.2],
                    "region": [[-side, -side], [side, side]],
                }
            },
            "simulation": {"contour_points": 48, "bottom": -side - 5, "surface": side + 50},
            "mesh": {"level_of_detail": True},
            "render": {"resolution": [640, 360], "spp": 16},
            "output": {"directory": folder},
        }
    )


def measure(count: int) -> dict:
    """One count's figures, in this process."""
    from bubble_render.pipeline import run
    from bubble_render.render.variant import choose_variant
    from bubble_render.sim import simulate

    with tempfile.TemporaryDirectory() as folder:
        scene = _crowd(count, folder)
        start = time.perf_counter()
        for _ in simulate.frames(scene, np.random.default_rng(scene.seed)):
            pass
        simulation = time.perf_counter() - start
        variant = choose_variant("auto").variant
        done = list(run(scene, [1, 2, 3], "all", variant))[-1]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"bubbles": done.bubbles, "simulation": simulation, **done.timings, "peak": peak}


def crowds() -> None:
    results = {}
    for count in COUNTS:
        child = subprocess.run(
            [sys.executable, __file__, "--count", str(count)],
            check=True,
            capture_output=True,
            text=True,
        )
        results[count] = json.loads(child.stdout.splitlines()[-1])
        figures = results[count]
        print(
            f"crowd of {count}: {figures['bubbles']} live in frame 3; simulation (3 frames) "
            f"{figures['simulation']:.2f} s, meshes {figures['mesh']:.2f} s, render "
            f"{figures['render']:.2f} s (tracer {figures['mitsuba']:.2f} s), write "
            f"{figures['write']:.2f} s, peak memory {figures['peak']:.0f} MB"
        )
    small, large = results[1000], results[10000]
    print(
        f"crowd from 1 000 to 10 000: render {large['render'] / small['render']:.1f}x "
        f"(target <= 5x), peak memory {large['peak'] / 1024:.2f} GB (target <= 4 GB)"
    )


def stream() -> None:
    from bubble_render.pipeline import run
    from bubble_render.render.variant import choose_variant, set_variant
    from bubble_render.scene import Scene

    source = {
        "name": "stone",
        "shape": "box",
        "center": [0.0, -1.5],
        "size": [3.0, 0.6],
        "rate": 0.4,
        "burst": 3,
        "radius": {"distribution": "uniform", "range": [0.08, 0.12]},
    }
    with tempfile.TemporaryDirectory() as folder:
        scene = Scene.model_validate(
            {
                "version": 1,
                "frames": {"count": 200},
                "bubbles": {"sources": [source]},
                "simulation": {"contour_points": 24, "bottom": -4.0, "surface": 1.5},
                "render": {
                    "resolution": [160, 90],
                    "spp": 4,
                    "camera": {"position": [0, 0, 9], "target": [0, 0, 0]},
                },
                "output": {"directory": folder, "formats": ["exr"], "meshes": False},
            }
        )
        variant = choose_variant("auto").variant
        set_variant(variant)  # drjit's backend up before its history is switched on
        import drjit as dr  # after bubble-render has pointed it at a working libLLVM

        dr.set_flag(dr.JitFlag.KernelHistory, True)
        dr.kernel_history()
        live = [done.bubbles for done in run(scene, list(range(1, 201)), "all", variant)]
        history = dr.kernel_history()
    jit = [kernel for kernel in history if kernel["type"] == dr.KernelType.JIT]
    tracers = {kernel["hash"] for kernel in jit if kernel["operation_count"] > 500}
    built = sum(1 for kernel in jit if not kernel["cache_hit"] and not kernel["cache_disk"])
    print(
        f"stream of 200 frames: {min(live)} to {max(live)} live bubbles; tracer kernels "
        f"{len(tracers)}; JIT kernels launched {len(jit)}, of {len({k['hash'] for k in jit})} "
        f"kinds, {built} compiled anew (neither in memory nor in the disk cache)"
    )


if __name__ == "__main__":
    if "--count" in sys.argv:
        print(json.dumps(measure(int(sys.argv[sys.argv.index("--count") + 1]))))
    else:
        crowds()
        stream()
