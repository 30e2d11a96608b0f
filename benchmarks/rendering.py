"""Figures of "Rendering": overhead per frame, kernel compiles, memory, the sampler choice, and
what tracing only the bubbles' footprint saves.

Run by hand from the repository root: ``.venv/bin/python benchmarks/rendering.py [SECTION ...]``
(sections ``kernels overhead samplers footprint counts``, all by default: about twenty minutes on
2 cores; ``--quick`` shortens the memory run and the reference).

1. Kernel compiles: kernels the JIT had to build (not found in its in-memory cache) per frame of
   a sequence, and resident memory after frame 10 and after frame 500 of a small sequence.
2. Overhead: a frame's wall time through the pipeline (meshes, geometry update, render, layers,
   files) minus the bare render of the frame inside it, as a share of the frame, for the default
   scene at 16, 64 and 256 spp.
3. Samplers: the default scene's frame 26 with each sampler at 16, 64 and 256 spp, noise (RMSE
   over the bubbles) against a high-spp reference versus render seconds.
4. Footprint: frames 1, 26 and 48 of the default scene at 16 to 256 spp and adaptively (the
   default scene's setting among them): the share of the pixels traced, seconds, noise against
   a 2048-spp reference (samples of its own), and the same renderer made to trace every pixel.
5. Counts: frame time against the pixels covered, for 1, 10 and 100 random bubbles, and their
   noise from two seeds (RMSE(a - b) / sqrt 2: no reference needed).
"""

from __future__ import annotations

import hashlib
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bubble_render.hashes import render_seed
from bubble_render.pipeline import run
from bubble_render.render.camera import camera_at
from bubble_render.render.footprint import Footprint
from bubble_render.render.lighting import environment_pixels
from bubble_render.render.plate import underwater_plate
from bubble_render.render.sequence import SequenceRenderer
from bubble_render.render.variant import choose_variant
from bubble_render.scene_file import load_scene, with_overrides
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes

ROOT = Path(__file__).resolve().parents[1]
QUICK = "--quick" in sys.argv
SAMPLERS = ("independent", "multijitter")
REFERENCE_SPP = 256 if QUICK else 2048
REFERENCE_SEED = 1000


def _scene(folder: str, **overrides):
    """The default scene, writing to `folder`, at a fixed spp (no `render.noise`) unless
    `overrides` set one."""
    scene = load_scene(ROOT / "scenes" / "default.yaml")
    fixed = {"output.directory": folder, "render.noise": None}
    return with_overrides(scene, {**fixed, **overrides})


def _frames(scene, wanted):
    frames = {}
    for frame, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed)):
        if frame in wanted:
            frames[frame] = bubbles
        if frame >= max(wanted):
            return frames
    return frames


def _renderer(scene, variant):
    width, height = scene.render.resolution
    plate = underwater_plate(width, height)
    sky = environment_pixels(scene, plate, camera_at(scene))
    return SequenceRenderer(scene, camera_at(scene), plate, sky, variant)


def overhead(variant: str) -> None:
    """Frame wall time against the bare render of the same frame: the one inside the frame
    (timed where the pipeline makes it), and one run on its own afterwards, with no meshes being
    built or files written beside it."""
    print("2. overhead per frame (default scene, frames 2-13, medians; seconds)")
    print(
        f"   {'spp':>5} {'frame':>7} {'render in it':>16} {'on its own':>11}"
        f"  {'overhead: vs in it':>19} {'vs on its own':>14}"
    )
    frames = list(range(1, 14))
    for spp in (16, 64, 256):
        with tempfile.TemporaryDirectory() as folder:
            scene = _scene(folder, **{"render.spp": spp})
            steady = list(run(scene, frames, "all", variant))[1:]
        wall = statistics.median(d.seconds for d in steady)
        inside = statistics.median(d.timings["mitsuba"] for d in steady)
        states = _frames(scene, set(frames))
        meshes = {f: build_meshes(b, 45, 36) for f, b in states.items()}
        renderer = _renderer(scene, variant)
        alone = []
        for frame in frames:
            start = time.perf_counter()
            renderer.render(meshes[frame], seed=render_seed(scene, frame))
            alone.append(time.perf_counter() - start)
        alone_s = statistics.median(alone[1:])
        print(
            f"   {spp:>5} {wall:>7.3f} {inside:>16.3f} {alone_s:>11.3f}"
            f"  {(wall - inside) / wall:>19.1%} {(wall - alone_s) / wall:>14.1%}"
        )


def kernels_and_memory(variant: str) -> None:
    import drjit as dr

    print("1. kernel compiles and memory")
    with tempfile.TemporaryDirectory() as folder:
        scene = _scene(
            folder, **{"render.spp": 4, "render.resolution": [160, 90], "output.meshes": False}
        )
        dr.set_flag(dr.JitFlag.KernelHistory, True)
        dr.kernel_history()  # clear
        built = []
        for _ in run(scene, list(range(1, 13)), "all", variant):
            history = dr.kernel_history()
            built.append(
                sum(1 for k in history if k["type"] == dr.KernelType.JIT and not k.get("cache_hit"))
            )
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    print(f"   kernels built per frame, frames 1-12: {built}  (total {sum(built)})")
    count = 120 if QUICK else 500
    text = (ROOT / "scenes" / "default.yaml").read_text().replace("count: 48", f"count: {count}")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "long.yaml"
        path.write_text(text)
        scene = with_overrides(
            load_scene(path),
            {
                "output.directory": folder,
                "render.spp": 1,
                "render.resolution": [48, 27],
                "output.meshes": False,
                "output.formats": ["exr"],
                "simulation.rise_speed": 0.005,
            },
        )
        rss = {}
        for done in run(scene, list(range(1, count + 1)), "all", variant):
            if done.frame in (10, count):
                rss[done.frame] = _resident_mb()
    growth = (rss[count] - rss[10]) / rss[10]
    print(f"   resident memory after frame 10: {rss[10]:.1f} MB, after frame {count}: ", end="")
    print(f"{rss[count]:.1f} MB ({growth:+.1%})")


def _resident_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def samplers(variant: str) -> None:
    print("3. samplers (default scene, frame 26; RMSE over the bubbles against the reference)")
    scene, meshes, seed = _default_frame(26)
    reference = _reference(scene, meshes, variant, 26)
    covered = reference.coverage > 0.01
    results = {}
    print(
        f"   {'sampler':<12} " + "  ".join(f"{spp:>4} spp: RMSE / s      " for spp in (16, 64, 256))
    )
    for sampler in SAMPLERS:
        row = []
        for spp in (16, 64, 256):
            configured = with_overrides(scene, {"render.sampler": sampler, "render.spp": spp})
            frame, seconds = _timed(_renderer(configured, variant), meshes, seed)
            row.append((spp, _rmse(frame, reference, covered), seconds))
        results[sampler] = row
        print(f"   {sampler:<12} " + "  ".join(f"{r:.4f} / {s:6.2f} s" for _, r, s in row))
    target = results["independent"][2][1]
    print(f"   seconds to reach independent's 256-spp noise ({target:.4f}), log-log interpolated:")
    for sampler, row in results.items():
        rmse = np.log([r for _, r, _ in row])
        secs = np.log([s for _, _, s in row])
        reach = float(np.exp(np.interp(np.log(target), rmse[::-1], secs[::-1])))
        print(f"     {sampler:<12} {reach:6.2f} s")


def _default_frame(frame: int, **overrides):
    """The default scene (with `overrides`), the meshes of `frame`, and its seed."""
    scene = _scene(tempfile.gettempdir(), **overrides)
    bubbles = _frames(scene, {frame})[frame]
    return scene, build_meshes(bubbles, 45, 36), render_seed(scene, frame)


def _timed(renderer, meshes, seed, repeats: int = 3):
    """A frame of `renderer` and its fastest wall time over `repeats` (after one to warm up)."""
    renderer.render(meshes, seed=seed + 1)
    best, frame = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        frame = renderer.render(meshes, seed=seed)
        best = min(best, time.perf_counter() - start)
    return frame, best


def _reference(scene, meshes, variant, frame: int):
    """The frame at `REFERENCE_SPP`, samples of its own (another seed), cached on disk for this
    renderer, scene and meshes (a digest of the renderer's sources, the scene's settings and
    the meshes: a reference of another tracer or other geometry is no measure of this noise)."""
    digest = hashlib.sha256()
    for source in sorted((ROOT / "render").glob("*.py")):
        digest.update(source.read_bytes())
    digest.update(scene.model_dump_json(exclude={"source"}).encode())
    for mesh in meshes:
        digest.update(np.ascontiguousarray(mesh.vertices).tobytes())
        digest.update(np.ascontiguousarray(mesh.faces).tobytes())
    version = digest.hexdigest()[:12]
    cache = (
        Path(tempfile.gettempdir())
        / f"bubble-render-reference-{frame}-{REFERENCE_SPP}-{version}.npz"
    )
    if cache.exists():
        stored = np.load(cache)
        return FrameRenderView(stored["image"])
    configured = with_overrides(scene, {"render.spp": REFERENCE_SPP})
    image = _renderer(configured, variant).render(meshes, seed=REFERENCE_SEED).image
    np.savez(cache, image=image)
    return FrameRenderView(image)


class FrameRenderView:
    """The parts of a rendered frame the comparisons read."""

    def __init__(self, image):
        self.image = image
        self.coverage = image[..., 3]


def _rmse(frame, reference, mask) -> float:
    return float(np.sqrt(np.mean((frame.image[..., :3] - reference.image[..., :3])[mask] ** 2)))


def _everywhere(renderer):
    """`renderer` made to trace every pixel (its footprint the whole frame for each bubble)."""
    whole = Footprint(np.array([[0, 0, *renderer.settings.resolution]]))
    renderer.footprint = lambda offsets=None, motion=None: whole
    return renderer


def footprint(variant: str) -> None:
    """Frames 1, 26, 48 of the default scene: the footprint's share, time and noise against
    the same renderer tracing every pixel, at several spp and adaptively."""
    print(f"4. footprint (default scene; RMSE over the bubble pixels against {REFERENCE_SPP} spp)")
    print(
        f"   {'frame':>5} {'setting':<18} {'traced':>7} {'seconds':>8} {'RMSE':>7}"
        f" {'full frame s':>13} {'speed-up':>9}"
    )
    settings = [(f"{spp} spp", {"render.spp": spp}) for spp in (16, 32, 64, 128, 256)]
    default = load_scene(ROOT / "scenes" / "default.yaml").render
    settings += [
        (
            f"{default.spp}, noise {default.noise} *",
            {"render.spp": default.spp, "render.noise": default.noise},
        ),
        ("256, noise 0.03", {"render.spp": 256, "render.noise": 0.03}),
    ]
    for frame in (1, 26, 48):
        scene, meshes, seed = _default_frame(frame)
        reference = _reference(scene, meshes, variant, frame)
        covered = reference.coverage > 0.01
        for name, overrides in settings:
            configured = with_overrides(scene, overrides)
            rendered, seconds = _timed(_renderer(configured, variant), meshes, seed)
            full = ""
            if "render.noise" not in overrides:
                _, full_seconds = _timed(_everywhere(_renderer(configured, variant)), meshes, seed)
                full = f"{full_seconds:>13.3f} {full_seconds / seconds:>8.2f}x"
            print(
                f"   {frame:>5} {name:<18} {rendered.traced:>7.1%} {seconds:>8.3f}"
                f" {_rmse(rendered, reference, covered):>7.4f} {full}"
            )
    print("   *: the default scene's setting")


def bubble_counts(variant: str) -> None:
    """Frame time against the pixels the bubbles cover, for 1, 10 and 100 random bubbles, and
    the noise over the covered pixels (from two seeds: RMSE(a - b) / sqrt 2)."""
    print("5. time against covered pixels (random bubbles of radius 0.2-0.4, 64 spp, frame 1)")
    print(
        f"   {'bubbles':>7} {'covered':>8} {'traced':>7} {'seconds':>8} {'s per 1% covered':>17}"
        f" {'noise':>7}"
    )
    for count in (1, 10, 100):
        random = {"count": count, "radius": [0.2, 0.4], "region": [[-5, -3], [5, 3]]}
        scene = _scene(
            tempfile.gettempdir(),
            **{"bubbles.placed": None, "bubbles.random": random, "render.spp": 64},
        )
        bubbles = _frames(scene, {1})[1]
        meshes = build_meshes(bubbles, 45, 36)
        renderer = _renderer(scene, variant)
        rendered, seconds = _timed(renderer, meshes, 1)
        other = renderer.render(meshes, seed=2)
        mask = rendered.coverage > 0.01
        noise = np.sqrt(np.mean((rendered.image[..., :3] - other.image[..., :3])[mask] ** 2) / 2)
        covered = float((rendered.coverage > 0).mean())
        print(
            f"   {count:>7} {covered:>8.2%} {rendered.traced:>7.1%} {seconds:>8.3f}"
            f" {seconds / max(covered * 100, 1e-9):>17.3f} {noise:>7.4f}"
        )


def main() -> None:
    variant = choose_variant("auto").variant
    print(f"variant {variant}")
    sections = [a for a in sys.argv[1:] if not a.startswith("--")] or [
        "kernels",
        "overhead",
        "samplers",
        "footprint",
        "counts",
    ]
    # kernels first: a later section would leave its kernels in the cache
    for name, section in (
        ("kernels", kernels_and_memory),
        ("overhead", overhead),
        ("samplers", samplers),
        ("footprint", footprint),
        ("counts", bubble_counts),
    ):
        if name in sections:
            section(variant)


if __name__ == "__main__":
    main()
