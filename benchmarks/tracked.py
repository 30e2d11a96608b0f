"""The figures of a tracked shot: frame time over a plate sequence with a moving camera against a
still plate and a still camera, the kernels a moving camera's sequence compiles, and memory over
a long shot.

Run by hand from the repository root: ``.venv/bin/python benchmarks/tracked.py [--frames N]
[--long N]``. The shot is `docs/make_tracked_shot.py`'s, made afresh in a temporary folder (so
``--long`` frames of it can be had), rendered by `scenes/tracked-reef.yaml` as shipped:

- ``time``: the median seconds a frame (its render and write, as the run reports them) of the
  sequence with its plates and its track, and of the same scene over the shot's first plate
  with the camera standing at the track's first frame, the two runs interleaved frame range by
  frame range; their ratio.
- ``kernels``: the JIT kernels of over 500 operations the moving camera's run launched (one a
  sequence: a moving camera and a new plate compile nothing).
- ``memory``: the resident memory after each frame of a ``--long`` sequence at 320x180, 8 spp;
  its first tenth's highest against its last tenth's.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _scene(folder: Path, still: bool, overrides: dict | None = None):
    from bubble_render.render.camera import camera_at
    from bubble_render.scene import load_scene, with_overrides

    (folder / "tracked-reef.yaml").write_text((ROOT / "scenes/tracked-reef.yaml").read_text())
    scene = load_scene(folder / "tracked-reef.yaml")
    changes = {"output.directory": str(folder / ("still" if still else "tracked"))}
    if still:
        first = camera_at(scene, 1)
        changes.update(
            {
                "render.background": "plates/tracked-reef/reef.1001.jpg",
                "render.camera": {
                    "fov": first.fov,
                    "position": list(first.position),
                    "target": list(first.target),
                },
            }
        )
    return with_overrides(scene, {**changes, **(overrides or {})})


def _make_shot(folder: Path, frames: int, size: tuple[int, int] = (640, 360)) -> None:
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "docs/make_tracked_shot.py"),
            "--frames",
            str(frames),
            "--folder",
            str(folder),
            "--size",
            *map(str, size),
        ],
        check=True,
        stdout=subprocess.DEVNULL,
    )


def frame_times(frames: int) -> None:
    import drjit as dr

    from bubble_render import pipeline
    from bubble_render.render.variant import choose_variant

    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        _make_shot(folder, max(frames, 24))
        scenes = {still: _scene(folder, still) for still in (False, True)}
        variant = choose_variant("auto").variant
        times: dict[bool, list[float]] = {False: [], True: []}
        kernels: set[str] = set()
        step = 6
        for start in range(1, frames + 1, step):
            chunk = list(range(start, min(start + step, frames + 1)))
            for still in (False, True):
                pipeline._KEPT.clear()
                dr.set_flag(dr.JitFlag.KernelHistory, not still)
                dr.kernel_history()
                for done in pipeline.run(scenes[still], chunk, "all", variant, overwrite=True):
                    if done.timings:
                        times[still].append(done.timings["render"] + done.timings["write"])
                if not still:
                    kernels |= {
                        kernel["hash"]
                        for kernel in dr.kernel_history()
                        if kernel["type"] == dr.KernelType.JIT and kernel["operation_count"] > 500
                    }
                dr.set_flag(dr.JitFlag.KernelHistory, False)
        moving, still = statistics.median(times[False]), statistics.median(times[True])
        print(
            f"time: plate sequence and track {moving:.3f} s a frame, still plate and camera "
            f"{still:.3f} s: {moving / still:.3f}x ({frames} frames each, {variant})"
        )
        print(
            f"kernels: {len(kernels)} path-tracing kernel(s) over {frames} frames, compiled "
            f"afresh a chunk of {step}"
        )


def memory(frames: int) -> None:
    from bubble_render import pipeline
    from bubble_render.render.variant import choose_variant

    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        _make_shot(folder, frames, (320, 180))
        overrides = {
            "frames.count": frames,
            "render.resolution": [320, 180],
            "render.spp": 8,
            "output.formats": ["exr"],
        }
        scene = _scene(folder, False, overrides)
        resident = []
        for _ in pipeline.run(
            scene, list(range(1, frames + 1)), "all", choose_variant("auto").variant
        ):
            resident.append(_resident_megabytes())
        tenth = max(len(resident) // 10, 1)
        print(
            f"memory: {max(resident[:tenth]):.0f} MB over the first {tenth} frames, "
            f"{max(resident[-tenth:]):.0f} MB over the last {tenth} of {frames} "
            f"(peak {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB)"
        )


def _resident_megabytes() -> float:
    with open("/proc/self/statm") as statm:
        pages = int(statm.read().split()[1])
    return pages * resource.getpagesize() / 2**20


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--long", type=int, default=200)
    options = parser.parse_args()
    frame_times(options.frames)
    memory(options.long)


if __name__ == "__main__":
    main()
