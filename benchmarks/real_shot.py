"""Figures of "Photoreal in a real shot": scale invariance, the backlit band, motion blur's cost.

Run by hand: ``.venv/bin/python benchmarks/real_shot.py [scale] [band] [blur]`` (all by default:
about four minutes on 2 cores, llvm_ad_rgb). Shapes and rise speeds are in
``benchmarks/realistic_physics.py``.

1. Scale: one frame of a two-bubble scene and of the same scene with every length times 1000
   (paper units and metres), as the mean absolute difference over the bubbles' pixels against
   the difference between two seeds (the noise); then the same with Mitsuba handed the scene's
   own units (``mitsuba_scale`` forced to 1), as before this change.
2. Band: a 0.5 mm and a 0.25 mm bubble in front of a disc light of half-angle theta; where the
   light seen through the centre ends (half the centre's brightness, along the middle row)
   against ``2 (asin(b / 0.75) - asin b) = theta``, with and without the normalised scale.
3. Blur: the kernels compiled over a 24-frame blurred sequence, and the frame time (geometry
   updates and Mitsuba) of the default scene at 64 samples per pixel in all with motion blur
   steps 1, 4 and 8 (medians of frames 3-8 of three interleaved runs each).
"""

from __future__ import annotations

import copy
import statistics
import sys
import tempfile
from contextlib import contextmanager, nullcontext
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from bubble_render.output import frame_paths
from bubble_render.pipeline import run
from bubble_render.render import sequence
from bubble_render.scene import Scene
from bubble_render.scene_file import load_scene, with_overrides

ROOT = Path(__file__).resolve().parent.parent
VARIANT = "llvm_ad_rgb"
#: interleaved repetitions of the motion-blur timings
REPEATS = 3


def _render(data: dict, folder: str, frame: int = 1) -> dict[str, np.ndarray]:
    data = {**data, "output": {"directory": folder, "formats": ["exr"], "meshes": False}}
    scene = Scene.model_validate(data)
    list(run(scene, [frame], "all", VARIANT))
    buffer = oiio.ImageBuf(str(frame_paths(scene, frame)["exr"]))
    pixels = buffer.get_pixels(oiio.FLOAT)
    return {name: pixels[..., i] for i, name in enumerate(buffer.spec().channelnames)}


@contextmanager
def _scene_units():
    """Mitsuba handed the scene's own units, as before the scale was normalised."""
    normalised = sequence.mitsuba_scale
    sequence.mitsuba_scale = lambda scene: 1.0
    try:
        yield
    finally:
        sequence.mitsuba_scale = normalised


def _two_bubbles(unit: float) -> dict:
    return {
        "version": 1,
        "seed": 3,
        "frames": {"count": 1},
        "bubbles": {
            "placed": [
                {"center": [-0.7 * unit, 0.0], "radius": 0.5 * unit},
                {"center": [0.6 * unit, 0.2 * unit], "radius": 0.35 * unit},
            ]
        },
        "simulation": {"mode": "paper" if unit == 1 else "realistic", "swing_sigma": 0.0},
        "render": {
            "resolution": [200, 120],
            "spp": 64,
            "camera": {"fov": 30, "position": [0, 0, 6 * unit], "target": [0, 0, 0]},
            "background_distance": 4 * unit,
            "motion_blur": {"shutter": 0.0},
        },
    }


def _times(data: dict, factor: float) -> dict:
    data = copy.deepcopy(data)
    for bubble in data["bubbles"]["placed"]:
        bubble["center"] = [factor * c for c in bubble["center"]]
        bubble["radius"] *= factor
    camera = data["render"]["camera"]
    camera["position"] = [factor * c for c in camera["position"]]
    data["render"]["background_distance"] *= factor
    return data


def scale() -> None:
    print("1. scale invariance: mean |difference| over the bubbles' pixels, R G B")
    print("   mode        units      scene x1000 vs scene   seed vs seed   ratio")
    for unit, mode in ((1.0, "paper"), (1e-3, "realistic")):
        data = _two_bubbles(unit)
        for label, units in (("normalised", None), ("scene's", _scene_units)):
            with tempfile.TemporaryDirectory() as folder, units() if units else nullcontext():
                small = _render(data, f"{folder}/a")
                large = _render(_times(data, 1000.0), f"{folder}/b")
                reseeded = _render({**data, "seed": 4}, f"{folder}/c")
            covered = small["A"] > 0
            if not covered.any():
                print(f"   {mode:<11} {label:<10}   no pixel shows a bubble (A = 0 everywhere)")
                continue
            error = np.mean([np.abs(small[c] - large[c])[covered].mean() for c in "RGB"])
            noise = np.mean([np.abs(small[c] - reseeded[c])[covered].mean() for c in "RGB"])
            print(f"   {mode:<11} {label:<10} {error:>20.6f} {noise:>14.5f} {error / noise:>7.3f}")


def _band_start(angle: float) -> float:
    b = np.linspace(0.0, 0.75, 200_001)
    deflection = 2.0 * (np.arcsin(b / 0.75) - np.arcsin(b))
    return float(np.interp(np.radians(angle), deflection, b))


def _measured_band(radius: float, angle: float, folder: str) -> float:
    size, distance, camera = 256, 0.4, 100 * radius
    black = Path(folder) / "black.exr"
    oiio.ImageBuf(np.zeros((8, 8, 3), np.float32)).write(str(black))
    half_view = np.tan(np.radians(1.0))
    data = {
        "version": 1,
        "frames": {"count": 2},
        "bubbles": {"placed": [{"center": [0.0, 0.0], "radius": radius}]},
        "simulation": {"mode": "realistic"},
        "render": {
            "resolution": [size, size],
            "spp": 64,
            "max_depth": 12,
            "camera": {"fov": 2.0, "position": [0, 0, camera], "target": [0, 0, 0]},
            "background": str(black),
            "background_distance": 1.0,
            "motion_blur": {"shutter": 0.0},
            "environment": {"intensity": 0.0},
            "lights": [
                {
                    "type": "disc",
                    "position": [0, 0, -distance],
                    "size": distance * np.tan(np.radians(angle)),
                    "color": [1, 1, 1],
                    "intensity": 1.0,
                }
            ],
        },
    }
    row = _render(data, folder)["R"][size // 2]
    b = (np.arange(size) + 0.5 - size / 2) / (radius / (camera * half_view) * size / 2)
    inside = (b > 0) & (b < 0.75)
    centre = row[inside][:3].mean()
    return float(b[inside][np.argmax(row[inside] < centre / 2)])


def band() -> None:
    print("2. backlit band start b (in radii): measured, analytic, error")
    print("   radius   theta   analytic   normalised (error)   scene's units (error)")
    for radius in (0.5e-3, 0.25e-3):
        for angle in (15.0, 20.0, 33.0):
            expected = _band_start(angle)
            with tempfile.TemporaryDirectory() as folder:
                normalised = _measured_band(radius, angle, folder)
            with tempfile.TemporaryDirectory() as folder, _scene_units():
                raw = _measured_band(radius, angle, folder)
            print(
                f"   {radius * 1e3:.2f} mm {angle:>6.0f} {expected:>10.3f}"
                f"   {normalised:>8.3f} ({normalised - expected:+.3f})"
                f"   {raw:>11.3f} ({raw - expected:+.3f})"
            )


def _blurred_default(folder: str, steps: int, **overrides):
    return with_overrides(
        load_scene(ROOT / "scenes" / "default.yaml"),
        {
            "output.directory": folder,
            "output.formats": ["exr"],
            "output.meshes": False,
            "render.motion_blur.shutter": 0.5,
            "render.motion_blur.steps": steps,
            # 64 spp in all, fixed: adaptive sampling would stop at 64 only with one state
            "render.spp": 64,
            "render.noise": None,
            **overrides,
        },
    )


def blur() -> None:
    import drjit as dr

    print("3. motion blur: kernels, and frame time at 64 spp in all (default scene, 640x360)")
    # kernels first: a later run would find its kernels cached
    with tempfile.TemporaryDirectory() as folder:
        scene = _blurred_default(folder, 8, **{"render.resolution": [160, 90], "render.spp": 8})
        dr.eval()
        dr.set_flag(dr.JitFlag.KernelHistory, True)
        dr.kernel_history()
        built = []
        for _ in run(scene, list(range(1, 25)), "all", VARIANT):
            history = dr.kernel_history()
            built.append(
                sum(k["type"] == dr.KernelType.JIT and not k.get("cache_hit") for k in history)
            )
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    print(f"   kernels compiled per frame over 24 frames of 8 states: {built} (total {sum(built)})")
    seconds = {steps: [] for steps in (1, 4, 8)}
    for _ in range(REPEATS):  # interleaved: the machine's drift hits every setting alike
        for steps in seconds:
            with tempfile.TemporaryDirectory() as folder:
                frames = run(_blurred_default(folder, steps), list(range(1, 9)), "all", VARIANT)
                seconds[steps] += [done.timings["render"] for done in frames][2:]
    base = statistics.median(seconds[1])
    for steps, times in seconds.items():
        median = statistics.median(times)
        print(f"   steps {steps}: {median:.3f} s per frame, {median / base:.2f}x of steps 1")


SECTIONS = {"scale": scale, "band": band, "blur": blur}

if __name__ == "__main__":
    for name in sys.argv[1:] or list(SECTIONS):
        SECTIONS[name]()
