"""Frame time of a realistic scene at equal noise over its bubbles, against an earlier commit's
renderer (issue "Bubbles that read as real": realistic-lake at 640x360, at most 1.2x).

Run by hand from the repository root:
``.venv/bin/python benchmarks/equal_noise.py [--commit 964ffcb] [--scene realistic-lake.yaml]
[--frames 9-20] [--noise-frame 20] [--runs 3] [--set KEY=VALUE ...]``
(about 5 minutes on 2 cores). ``964ffcb`` is the renderer before the issue: the plate-derived
light, 32 motion-blur states, no display transform.

Each side renders its own commit's scene file (its look as it shipped), through its own command
line in a process of its own, into a temporary folder:

- time: the whole process's wall-clock seconds for ``--frames`` over their count (simulation,
  kernels and writing included, as a user waits for them), the median of ``--runs`` runs, the two
  sides interleaved;
- noise: over the pixels a bubble covers (the EXR's A over 0.05) of ``--noise-frame``, the RMS
  difference of the PNG composite (the picture as shown, 0-1) from a render of 8 times the
  samples at a fixed spp (``render.noise`` off, so an adaptive frame is held to a reference
  that is not its own prefix), corrected for the reference's own noise where the frame itself
  has a fixed spp (an eighth of its variance) and left uncorrected for an adaptive frame, whose
  noise it then slightly overstates. Measured on the picture because the sun's glints, hundreds
  of times the water's radiance, dominate any linear measure while the display shows them
  white either way.

``--set`` changes this commit's scene (candidate settings; the reference takes them too). The
last lines give the ratio of the two times and of the two noises, and this commit's time
carried to the earlier one's noise by noise going as one over the square root of the time.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

ROOT = Path(__file__).resolve().parents[1]
#: the reference's samples over the frame's own
REFERENCE_FACTOR = 8


def _command_line(package_root: Path, scene: Path, frames: str, folder: Path, sets) -> float:
    """Render `frames` of `scene` with the package at `package_root` into `folder`: seconds."""
    return command_line(package_root, scene, frames, folder, sets)[0]


def command_line(
    package_root: Path, scene: Path, frames: str, folder: Path, sets
) -> tuple[float, float]:
    """Render `frames` of `scene` with the package at `package_root` into `folder`: seconds,
    and the process's peak resident memory in MB."""
    with tempfile.TemporaryDirectory() as parent:
        (Path(parent) / "bubble_render").symlink_to(package_root)
        arguments = [sys.executable, "-m", "bubble_render.cli", str(scene), "--frames", frames]
        arguments += ["--overwrite", "--set", f"output.directory={folder}"]
        arguments += ["--set", "output.formats=[exr, png]", "--set", "output.meshes=false"]
        for item in sets:
            arguments += ["--set", item]
        start = time.perf_counter()
        # run from `parent`: the repository root on the path would put its modules beside the
        # package's
        with tempfile.TemporaryFile("w+") as errors:
            process = subprocess.Popen(
                arguments,
                env={**os.environ, "PYTHONPATH": parent},
                cwd=parent,
                stdout=subprocess.DEVNULL,
                stderr=errors,
            )
            # the child's own resource use, not every child's so far
            _, status, usage = os.wait4(process.pid, 0)
            seconds = time.perf_counter() - start
            process.returncode = os.waitstatus_to_exitcode(status)
            errors.seek(0)
            if process.returncode:
                message = errors.read()
                raise SystemExit(f"rendering {scene} with {package_root} failed:\n{message}")
    return seconds, usage.ru_maxrss / 1024


def _frame_files(folder: Path, frame: int) -> tuple[Path, Path]:
    exr = next(folder.glob(f"*{frame:04d}.exr"))
    return exr, exr.with_suffix(".png")


def _noise(test: Path, reference: Path, frame: int, adaptive: bool) -> float:
    """RMS difference over the bubbles of `frame`'s PNG in `test` from that in `reference`."""
    test_exr, test_png = _frame_files(test, frame)
    _, reference_png = _frame_files(reference, frame)
    coverage = oiio.ImageBuf(str(test_exr))
    spec = coverage.spec()
    alpha = np.zeros((spec.full_height, spec.full_width), np.float32)
    window = np.s_[spec.y : spec.y + spec.height, spec.x : spec.x + spec.width]
    alpha[window] = coverage.get_pixels(oiio.FLOAT)[..., spec.channelnames.index("A")]
    pictures = [
        oiio.ImageBuf(str(p)).get_pixels(oiio.FLOAT)[..., :3] for p in (test_png, reference_png)
    ]
    difference = (pictures[0] - pictures[1])[alpha > 0.05]
    reference_share = 0.0 if adaptive else 1 / REFERENCE_FACTOR
    return float(np.sqrt((difference**2).mean() / (1 + reference_share)))


def _scene_spp(package_root: Path, scene: Path, sets) -> tuple[int, bool]:
    """The scene's spp and whether it samples adaptively, `sets` applied (this commit's
    reader, which reads the earlier commit's scene files too)."""
    from bubble_render.scene_file import load_scene, parse_value, with_overrides

    overrides = {key: parse_value(value) for key, _, value in (s.partition("=") for s in sets)}
    render = with_overrides(load_scene(scene), overrides).render
    return render.spp, render.noise is not None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commit", default="964ffcb")
    parser.add_argument("--scene", default="realistic-lake.yaml")
    parser.add_argument("--frames", default="9-20")
    parser.add_argument("--noise-frame", type=int, default=20)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--set", action="append", default=[], help="KEY=VALUE for this commit")
    arguments = parser.parse_args()
    first, _, last = arguments.frames.partition("-")
    count = int(last or first) - int(first) + 1
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from worktree import checked_out

    with tempfile.TemporaryDirectory() as folder_name:
        folder = Path(folder_name)
        with checked_out(arguments.commit, folder / "before") as worktree:
            sides = {
                "before": (worktree, worktree / "scenes" / arguments.scene, []),
                "now": (ROOT, ROOT / "scenes" / arguments.scene, arguments.set),
            }
            seconds: dict[str, list[float]] = {name: [] for name in sides}
            for run in range(arguments.runs):
                for name, (package_root, scene, sets) in sides.items():
                    out = folder / f"{name}-{run}"
                    seconds[name].append(
                        _command_line(package_root, scene, arguments.frames, out, sets)
                    )
            noise = {}
            frame = arguments.noise_frame
            for name, (package_root, scene, sets) in sides.items():
                spp, adaptive = _scene_spp(package_root, scene, sets)
                reference = folder / f"{name}-reference"
                more = [f"render.spp={spp * REFERENCE_FACTOR}", "render.noise=null"]
                _command_line(package_root, scene, str(frame), reference, [*sets, *more])
                noise[name] = _noise(folder / f"{name}-0", reference, frame, adaptive)
    per_frame = {name: statistics.median(runs) / count for name, runs in seconds.items()}
    print(f"{arguments.scene}, frames {arguments.frames} (time), frame {frame} (noise)")
    for name in sides:
        runs = ", ".join(f"{s / count:.2f}" for s in seconds[name])
        print(f"{name:>7}: {per_frame[name]:6.3f} s a frame ({runs}), noise {noise[name]:.4f}")
    print(f"   time, now over before: {per_frame['now'] / per_frame['before']:.2f}x")
    print(f"  noise, now over before: {noise['now'] / noise['before']:.2f}x")
    carried = per_frame["now"] * (noise["now"] / noise["before"]) ** 2
    print(f"  now's time at before's noise: {carried / per_frame['before']:.2f}x (target <= 1.2x)")


if __name__ == "__main__":
    main()
