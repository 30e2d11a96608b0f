"""The figures of a tracked shot: frame time over a plate sequence with a moving camera against a
still plate and a still camera, the kernels a moving camera's sequence compiles, and memory over
a long shot.

Run by hand from the repository root: ``.venv/bin/python benchmarks/tracked.py [--frames N]
[--rounds N] [--long N]``. The shot is `docs/make_tracked_shot.py`'s, made afresh in a
temporary folder (so ``--long`` frames of it can be had), rendered by
`scenes/tracked-reef.yaml` as shipped:

- ``time``: the median wall seconds a frame (from one frame's report to the next's: a run's
  stages overlap, the next frame's meshes and plate made while this one renders and the one
  before is written, so a stage's own seconds would count work done beside the render) of the
  sequence with its plates and its track, of the plate sequence with the camera standing at
  the track's first frame (the issue's figure: a plate sequence against a still plate), and of
  the same scene over the shot's first plate with that still camera, each run whole, the three
  interleaved; the first two over the last; over the shipped 8-bit JPEG plates (each decoded
  through the display transform's inverse) and over the same plates as linear half-float EXRs,
  as a scan's are. The track's own cost is mostly the camera's motion in the bubbles': their
  streaks, and so the pixels traced, grow with it.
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


def _as_exr(folder: Path) -> None:
    """The shot's plates as half-float linear EXRs beside the JPEGs, as a scan's are."""
    import numpy as np
    import OpenImageIO as oiio

    from bubble_render.render.images import read_image, srgb_to_linear

    for jpeg in sorted((folder / "plates/tracked-reef").glob("reef.*.jpg")):
        pixels = srgb_to_linear(read_image(jpeg)[0]).astype(np.float16)
        assert oiio.ImageBuf(pixels).write(str(jpeg.with_suffix(".exr")))


def _scene(
    folder: Path,
    still: bool,
    overrides: dict | None = None,
    suffix: str = "jpg",
    plates: bool | None = None,
):
    """The shipped tracked shot over `folder`'s plates: its plate sequence and track, or
    `still`, the first plate and the track's first camera; `plates` (default: not `still`)
    takes the plate sequence whatever the camera."""
    from bubble_render.render.camera import camera_at
    from bubble_render.scene_file import load_scene, with_overrides

    (folder / "tracked-reef.yaml").write_text((ROOT / "scenes/tracked-reef.yaml").read_text())
    scene = load_scene(folder / "tracked-reef.yaml")
    sequence = not still if plates is None else plates
    changes: dict = {
        "output.directory": str(
            folder / f"{'still-camera' if still else 'track'}-{'plates' if sequence else 'plate'}"
        ),
        "render.background": f"plates/tracked-reef/reef.{'####' if sequence else '1001'}.{suffix}",
    }
    if still:
        first = camera_at(scene, 1)
        changes["render.camera"] = {
            "fov": first.fov,
            "position": list(first.position),
            "target": list(first.target),
        }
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


def frame_times(frames: int, rounds: int = 2) -> None:
    from bubble_render import pipeline, render_loop
    from bubble_render.render.variant import choose_variant

    variant = choose_variant("auto").variant  # before drjit loads: it finds libLLVM first
    import drjit as dr

    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        _make_shot(folder, max(frames, 24))
        _as_exr(folder)
        every = list(range(1, frames + 1))
        for suffix in ("jpg", "exr"):
            scenes = {
                "plate sequence and track": _scene(folder, False, suffix=suffix),
                "plate sequence, still camera": _scene(folder, True, suffix=suffix, plates=True),
                "still plate and camera": _scene(folder, True, suffix=suffix),
            }
            times: dict[str, list[float]] = {name: [] for name in scenes}
            for _ in range(rounds):  # interleaved, each run whole (one renderer each)
                for name, scene in scenes.items():
                    render_loop.KEPT.clear()
                    for done in pipeline.run(scene, every, "all", variant, overwrite=True):
                        times[name].append(done.seconds)
            medians = {name: statistics.median(runs) for name, runs in times.items()}
            still = medians["still plate and camera"]
            print(
                f"time ({suffix} plates, medians of {frames} frames x {rounds} runs each, "
                f"interleaved, {variant}): still plate and camera {still:.3f} s a frame"
            )
            for name, seconds in list(medians.items())[:2]:
                print(f"  {name}: {seconds:.3f} s, {seconds / still:.3f}x")
        scenes = {still: _scene(folder, still) for still in (False, True)}
        render_loop.KEPT.clear()
        dr.set_flag(dr.JitFlag.KernelHistory, True)
        dr.kernel_history()  # clear
        list(pipeline.run(scenes[False], every, "all", variant, overwrite=True))
        kernels = {
            kernel["hash"]
            for kernel in dr.kernel_history()
            if kernel["type"] == dr.KernelType.JIT and kernel["operation_count"] > 500
        }
        dr.set_flag(dr.JitFlag.KernelHistory, False)
        print(f"kernels: {len(kernels)} path-tracing kernel(s) over the {frames} tracked frames")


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
    parser.add_argument("--rounds", type=int, default=2, help="interleaved runs of each")
    options = parser.parse_args()
    frame_times(options.frames, options.rounds)
    memory(options.long)


if __name__ == "__main__":
    main()
