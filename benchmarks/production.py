"""Figures of "A production frame in seconds": a 1080p realistic frame's time and memory against
an earlier commit at equal noise, what motion blur costs at each number of sub-frame states,
kernels and memory over a long sequence, and the tracer's rays per second against Embree's own.

Run by hand from the repository root:
``.venv/bin/python benchmarks/production.py [SECTION ...] [--commit 41089c0] [--runs 1]``
(sections ``shot blur sequence rays``, all by default: about 25 minutes on 2 cores; ``rays``
needs ``pip install embreex``).

1. shot: ``scenes/realistic-lake.yaml`` at 1920x1080, frames 20-27, each side through its own
   command line (simulation, kernels and writing included) over the frame count, and its peak
   resident memory; the noise of frame 24's picture over the bubbles against a render of 8
   times the samples (`equal_noise`), and the new time carried to the old noise. Then one 4K
   frame's peak memory, and the README's budget for both sizes.
2. blur: this commit, the same scene at 640x360 and 64 spp, frames 16-27, the shutter closed
   and at 180 degrees with 1, 4, 8 and 32 sub-frame states: seconds a frame and the ratio to
   the closed shutter.
3. sequence: the same scene at 320x180 over 500 frames in one process: kernels compiled on each
   frame after the first and resident memory after frames 20 and 500.
4. rays: one core, the camera rays of frame 20 at 1920x1080 against the triangles of its
   bubbles' mesh (every sub-frame state laid apart, as a frame traces them): Mitsuba's
   ``ray_intersect_preliminary`` (what the tracer calls for each segment) against embreex's
   ``intersect`` on the same triangles, rays per second.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from equal_noise import REFERENCE_FACTOR, _noise, _scene_spp, command_line  # noqa: E402
from worktree import checked_out  # noqa: E402

SCENE = ROOT / "scenes" / "realistic-lake.yaml"
FRAMES, NOISE_FRAME = "20-27", 24
FULL_HD, UHD = "render.resolution=[1920, 1080]", "render.resolution=[3840, 2160]"


def shot(commit: str, runs: int) -> None:
    """Section 1: before against now at 1080p, and the 4K frame's memory."""
    count = 8
    with tempfile.TemporaryDirectory() as folder_name:
        folder = Path(folder_name)
        with checked_out(commit, folder / "before") as worktree:
            sides = {"before": worktree, "now": ROOT}
            seconds: dict[str, list[float]] = {name: [] for name in sides}
            peaks: dict[str, list[float]] = {name: [] for name in sides}
            for run in range(runs):
                for name, package_root in sides.items():
                    scene = package_root / "scenes" / SCENE.name
                    out = folder / f"{name}-{run}"
                    took, peak = command_line(package_root, scene, FRAMES, out, [FULL_HD])
                    seconds[name].append(took / count)
                    peaks[name].append(peak)
            noise = {}
            for name, package_root in sides.items():
                scene = package_root / "scenes" / SCENE.name
                spp, adaptive = _scene_spp(package_root, scene, [FULL_HD])
                reference = folder / f"{name}-reference"
                more = [FULL_HD, f"render.spp={spp * REFERENCE_FACTOR}", "render.noise=null"]
                command_line(package_root, scene, str(NOISE_FRAME), reference, more)
                noise[name] = _noise(folder / f"{name}-0", reference, NOISE_FRAME, adaptive)
        _, uhd_peak = command_line(ROOT, SCENE, "20", folder / "uhd", [UHD])
    per_frame = {name: statistics.median(times) for name, times in seconds.items()}
    print(f"realistic-lake 1920x1080, frames {FRAMES} (whole process / {count})")
    for name in sides:
        print(
            f"{name:>7}: {per_frame[name]:6.2f} s a frame, peak {max(peaks[name]):6.0f} MB, "
            f"noise (frame {NOISE_FRAME}) {noise[name]:.4f}"
        )
    ratio = per_frame["before"] / per_frame["now"]
    carried = per_frame["now"] * (noise["now"] / noise["before"]) ** 2
    print(f"  now is {ratio:.2f}x as fast; at before's noise {carried:.2f} s a frame (<= 4 s)")
    print(f"  one 3840x2160 frame: peak {uhd_peak:.0f} MB (<= 4096)")
    for resolution in (FULL_HD, UHD):
        print(f"  budget, {resolution}: {_budget(resolution)}")


def _budget(resolution: str) -> str:
    """The memory the scene's budget (`budget.estimate`, the README's) gives at `resolution`."""
    from bubble_render.budget import estimate
    from bubble_render.scene_file import load_scene, parse_value, with_overrides

    key, _, value = resolution.partition("=")
    return estimate(with_overrides(load_scene(SCENE), {key: parse_value(value)})).description


def blur() -> None:
    """Section 2: motion blur's cost at each number of states, equal total spp."""
    settings = {
        "closed": ["render.motion_blur.shutter=0"],
        **{
            f"{steps} states": [
                "render.motion_blur.shutter=0.5",
                f"render.motion_blur.steps={steps}",
            ]
            for steps in (1, 4, 8, 32)
        },
    }
    frames, count = "16-27", 12
    per_frame = {}
    with tempfile.TemporaryDirectory() as folder_name:
        for name, sets in settings.items():
            out = Path(folder_name) / name.replace(" ", "-")
            took, _ = command_line(ROOT, SCENE, frames, out, ["render.spp=64", *sets])
            per_frame[name] = took / count
    print(f"realistic-lake 640x360, 64 spp, frames {frames} (whole process / {count})")
    for name, seconds in per_frame.items():
        ratio = seconds / per_frame["closed"]
        print(f"  {name:>10}: {seconds:5.2f} s a frame, {ratio:.2f}x closed (<= 1.15x)")


SEQUENCE = """
import json, resource, sys
import drjit as dr
from bubble_render.pipeline import run
from bubble_render.scene_file import load_scene, with_overrides

scene = with_overrides(load_scene(sys.argv[1]), json.loads(sys.argv[2]))
dr.set_flag(dr.JitFlag.KernelHistory, True)
built, resident = [], {}
for done in run(scene, list(range(1, scene.frames.count + 1)), "all", "llvm_ad_rgb"):
    history = dr.kernel_history()
    built.append(sum(k["type"] == dr.KernelType.JIT and not k.get("cache_hit") for k in history))
    with open("/proc/self/status") as status:
        rss = next(int(line.split()[1]) for line in status if line.startswith("VmRSS"))
    resident[len(built)] = rss / 1024
print(json.dumps({"built": built, "resident": resident}))
"""


def sequence() -> None:
    """Section 3: kernels compiled per frame and resident memory over 500 frames."""
    with tempfile.TemporaryDirectory() as folder:
        overrides = {
            "frames.count": 500,
            "render.resolution": [320, 180],
            "output.directory": folder,
            "output.formats": ["exr"],
        }
        done = subprocess.run(
            [sys.executable, "-c", SEQUENCE, str(SCENE), json.dumps(overrides)],
            capture_output=True,
            text=True,
            cwd=ROOT.parent,
        )
    if done.returncode:
        raise SystemExit(done.stderr)
    result = json.loads(done.stdout.strip().splitlines()[-1])
    built, resident = result["built"], result["resident"]
    print("realistic-lake 320x180, 500 frames in one process")
    print(f"  kernels compiled: frame 1 {built[0]}, frames 2-500 {sum(built[1:])}")
    print(f"  resident: after frame 20 {resident['20']:.0f} MB, after 500 {resident['500']:.0f} MB")


RAYS = 1 << 20


def rays() -> None:
    """Section 4: rays per second on one core, Mitsuba's intersection against embreex's."""
    import embreex.mesh_construction as construction
    import embreex.rtcore_scene as rtcore
    import numpy as np

    from bubble_render.api import render_images
    from bubble_render.render_loop import KEPT
    from bubble_render.scene_file import load_scene, parse_value, with_overrides

    key, _, value = FULL_HD.partition("=")
    scene = with_overrides(load_scene(SCENE), {key: parse_value(value)})
    # the run's renderer, kept, holds frame 20's states laid apart in its mesh
    list(render_images(scene, [20], "llvm_ad_rgb"))
    [renderer] = KEPT.values()
    import drjit as dr  # after the run, which finds the libLLVM drjit loads
    import mitsuba as mi

    dr.set_thread_count(1)

    params = mi.traverse(renderer.bubbles)
    vertices = np.asarray(params["bubbles.vertex_positions"], dtype=np.float32).reshape(-1, 3)
    faces = np.asarray(params["bubbles.faces"], dtype=np.int32).reshape(-1, 3)
    rng = np.random.default_rng(0)
    # rays from the camera towards the bubbles' box: as a frame's camera rays meet them
    low, high = vertices[: len(vertices) // 2].min(axis=0), vertices.max(axis=0)
    targets = rng.uniform(low, high, (RAYS, 3)).astype(np.float32)
    origin = np.asarray(renderer._view.position, dtype=np.float32)
    directions = targets - origin
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    origins = np.broadcast_to(origin, directions.shape).copy()
    ray = mi.Ray3f(mi.Point3f(*origins.T), mi.Vector3f(*directions.T))
    rates = {}
    for name in ("mitsuba", "mitsuba"):  # the second: its kernel compiled
        start = time.perf_counter()
        hit = renderer.bubbles.ray_intersect_preliminary(ray, coherent=True)
        dr.eval(hit.t)
        rates[name] = RAYS / (time.perf_counter() - start)
    embree_scene = rtcore.EmbreeScene()
    construction.TriangleMesh(embree_scene, vertices[faces])
    start = time.perf_counter()
    embree_hits = embree_scene.run(origins, directions)
    rates["embreex"] = RAYS / (time.perf_counter() - start)
    agree = np.mean((np.asarray(hit.prim_index) == embree_hits) | (embree_hits < 0))
    print(f"rays per second, one core, {RAYS} camera rays, {len(faces)} triangles")
    print(f"  mitsuba {rates['mitsuba'] / 1e6:.2f} M/s, embreex {rates['embreex'] / 1e6:.2f} M/s")
    print(f"  ratio {rates['mitsuba'] / rates['embreex']:.2f} (>= 0.5); same hits: {agree:.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sections", nargs="*", default=["shot", "blur", "sequence", "rays"])
    parser.add_argument("--commit", default="41089c0")
    parser.add_argument("--runs", type=int, default=1)
    arguments = parser.parse_args()
    for section in arguments.sections:
        if section == "shot":
            shot(arguments.commit, arguments.runs)
        else:
            {"blur": blur, "sequence": sequence, "rays": rays}[section]()


if __name__ == "__main__":
    main()
