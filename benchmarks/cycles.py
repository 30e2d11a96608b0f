"""Equal-noise render time of bubble-render against Blender Cycles 4.5 on the same frames.

Run by hand from the repository root:
``.venv/bin/python benchmarks/cycles.py [--frames 1,26,48] [--quick] [--blender-python PATH]``
(about 8 minutes on 2 cores for frames 1, 26 and 48, longer while other processes take CPU;
``--quick``: frame 26 at 16, 64, 128 and 256 spp, about 2 minutes).

Setting Cycles up: bpy cannot share a process with Mitsuba's python reliably, and needs Python
3.11 and numpy < 2, so it lives in a venv of its own, and this script runs its Cycles half there
as a subprocess (``--blender-python``, default ``/tmp/cycles-venv/bin/python``; with ``-P``, or
this file, named cycles, would hide Blender's Cycles add-on)::

    python3.11 -m venv /tmp/cycles-venv
    /tmp/cycles-venv/bin/pip install 'bpy==4.5.*' 'numpy<2'   # or a downloaded bpy wheel

On a Debian 12 machine with Python 3.11 ``import bpy`` and CPU rendering needed no
system package beyond what was there (no apt-get install). bpy 4.5 can hang in its exit
handlers after a render, so the Cycles half leaves with ``os._exit``.

Method
------
1. The scene: `scenes/default.yaml` (640x360, its own camera: fov 40 horizontal, from
   (0, 0.5, 14) at (0, 0.5, 0); no lights, no water absorption, closed shutter, smooth
   bubbles), frames 1, 26 and 48: the meshes bubble-render builds (`simulate` + `build_meshes`,
   as `benchmarks/rendering.py`), the built-in underwater plate at 640x360 and the built-in
   underwater sky (`environment_pixels`, 256x128). Both renderers get the scene in Mitsuba's
   units (`shutter.to_mitsuba`: about the camera target, times `shutter.mitsuba_scale`), the
   very numbers Mitsuba traces; Cycles has no fixed ray offset, so the scale does not matter to
   it, and the bubbles sit at its origin, where floats are finest. Blender is z-up, Mitsuba
   y-up: every point and normal is turned by (x, y, z) -> (x, -z, y), a proper rotation.
2. Cycles (bpy 4.5, CPU, ``threads_mode FIXED``, 2 threads): path tracing; max 16 bounces, 16
   glossy, transmission and transparent bounces (Mitsuba's ``max_depth`` 17: 16 scattering
   events plus the emitter hit); reflective and refractive caustics on; Filter Glossy 0; no
   clamping (direct and indirect 0); no denoising; no adaptive sampling; box pixel filter 1 px
   wide (as bubble-render's film); the default (Automatic) sampling pattern; no persistent data
   (in bpy 4.5 it keeps the first render's sample count). The bubbles: one mesh, smooth
   shaded, bubble-render's vertex normals as custom normals, a Glass BSDF of roughness 0
   (singular) and IOR 1.000277 / 1.333 = 0.7504 (Mitsuba's air in water). The plate: a quad at
   bubble-render's plate distance whose corners are exactly the view's at that depth
   (`sequence._plate_shape`), UVs 0-1 over the view, an Emission shader of strength 1 whose
   colour is the plate EXR (Closest interpolation). The world: the sky EXR as an
   equirectangular Environment Texture (Linear), strength 1. Mitsuba's envmap reads u =
   atan2(x, -z) / 2 pi, Blender's u = 1/2 - atan2(y, x) / 2 pi of the turned direction, which
   is Mitsuba's u + 1/4: the sky is rolled by a quarter of its width; both put its top row
   straight up. Mitsuba's rows lie at v = j / (h - 1), Cycles' at (j + 1/2) / h: the sky is
   resampled onto 8 times the rows (`_sky_for_cycles`); a view of the sky alone then differs
   between the two by 0.05 % (2 % without, which made Cycles' bubbles 1 % brighter, all of it
   in the rims' reflections). Nothing in the scene can sample a light (every surface is a
   perfect dielectric), so the plate's emission sampling and the world's importance map are
   off: they would only cost Cycles time.
3. Noise, for each renderer against itself: two renders at N spp with independent seeds, a
   and b, give RMSE(a - b) / sqrt(2), an unbiased estimate of one render's RMSE against its own
   converged image, without a reference render (so no bias from a reference's own noise and
   no 2048-spp Cycles reference to pay for; on bubble-render it comes within about 10 % of
   the RMSEs against 2048 spp in README's footprint table, whose mask is A > 0.01). RMSE is
   over R, G and B of the bubble pixels: those bubble-render's coverage at the top spp calls
   covered (A > 0.99), the same mask for both. The ladders: 16, 32, 64, 128, 256 and 512 spp
   for each.
4. Times, render only, warm, the fastest of three renders per spp (the two seeds' and one
   more; ``--repeats``), each pass over the whole ladder in turn. bubble-render: wall time of
   `SequenceRenderer.render` (geometry update, Embree's BVH rebuild, the trace of the
   footprint, the frame's assembly) after a warm-up render of the same frame at the same spp
   (kernels compiled), llvm_ad_rgb, 2 threads. Cycles: its own ``render_time`` from the
   render result's metadata (path tracing only: no bpy import, scene build, sync or BVH; 10 ms
   resolution), after a first, warm-up render in the same process; the wall time of
   ``bpy.ops.render.render(write_still=False)`` (which adds sync, BVH and film, 20-30 ms) is
   printed beside it. The figures use ``render_time``, the smaller, so they flatter Cycles.
   The two renderers run one after the other. Other processes share this machine: a render
   during which they took more than 5 % of the CPUs (``/proc/stat`` against this process's
   own CPU time) is run again, up to 3 tries, and a time that never ran quiet is marked ``*``.
5. Equal noise: the figure is bubble-render's measured time at 64 spp and at 128 spp (the
   default scene's most, fixed) over Cycles' time at bubble-render's measured noise there,
   interpolated log-log between the two points of Cycles' ladder around it. Cycles' noise per
   spp is 2.1-2.8 times bubble-render's, so bubble-render's 64-spp noise falls between Cycles'
   256 and 512 spp, and its 128-spp noise past Cycles' 512: there Cycles' time is carried on
   from its 512 spp as noise^(-1/k), with its fitted k (below), and the fits are the better
   figure. Checked against
   fits: each renderer's noise fitted as c spp^-k (k free: both sample stratified, and their
   noise falls faster than 1 / sqrt(spp) over these ladders, k 0.56-0.65) and its time as
   a + b spp, least squares over its ladder; bubble-render's fitted time at 128 spp over
   Cycles' fitted time at the spp where its fitted noise is bubble-render's there. The fits
   miss single points by up to 8 % in noise, which mostly cancels in the ratio (both curves
   bend alike).
6. What Cycles spends on the pixels bubble-render does not trace: the same frame without the
   bubbles (the plate alone) at 128 spp (the faster of two renders), as a share of the frame
   with them; and bubble-render's 128-spp time over Cycles' increment for the bubbles (its
   frame less the plate alone), which charges Cycles for the bubbles only.
7. Agreement: the mean of the bubble pixels in the two top-spp renders of each and their
   difference, the largest difference where no bubble is (the plate seen directly), and a
   side-by-side PNG (bubble-render | Cycles | 4 |difference|) in ``--out`` (default
   /tmp/cycles-bench) as ``compare-FRAME.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LADDER = (16, 32, 64, 128, 256, 512)
QUICK_LADDER = (16, 64, 128, 256)
#: Mitsuba's "air" and "water" (its IOR table), the bubbles' relative index
AIR, WATER = 1.000277, 1.3330
#: the bubble pixels: bubble-render's coverage above this
COVERED = 0.99
#: bubble-render's spp whose noise is the target (the default scene's most), and a second target
TARGETS = (128, 64)
CYCLES_SEEDS = (1, 2)
#: bubble-render's second seed: far from `render_seed`'s, so no sample is shared
SECOND_SEED = 123_456_789
#: Cycles' sky has this many rows per row of Mitsuba's (`_sky_for_cycles`)
SKY_UPSAMPLE = 8
#: a timed render is quiet when other processes took at most this share of the CPUs
QUIET = 0.05
#: tries at a quiet render
TRIES = 3
#: renders of Cycles' frame without the bubbles, the fastest kept
PLATE_ALONE_RENDERS = 2


def _busy_seconds() -> tuple[float, float]:
    """CPU seconds the whole machine (steal included) and this process have been busy."""
    with open("/proc/stat") as stat:
        ticks = [int(tick) for tick in stat.readline().split()[1:9]]
    usage = resource.getrusage(resource.RUSAGE_SELF)
    machine = (sum(ticks) - ticks[3] - ticks[4]) / os.sysconf("SC_CLK_TCK")
    return machine, usage.ru_utime + usage.ru_stime


def _timed(render):
    """`render()`'s value, its wall seconds and whether it ran quiet: other processes took at
    most `QUIET` of the machine's CPUs meanwhile. Others share this machine, so a render that
    did not run quiet is run again, `TRIES` times at most (the last is kept)."""
    for _ in range(TRIES):
        machine, own = _busy_seconds()
        start = time.perf_counter()
        value = render()
        wall = time.perf_counter() - start
        machine_after, own_after = _busy_seconds()
        others = (machine_after - machine) - (own_after - own)
        # /proc/stat counts in ticks of 10 ms: a few of them are no sign of a neighbour
        quiet = others <= QUIET * (os.cpu_count() or 1) * wall + 0.03
        if quiet:
            break
    return value, wall, quiet


def _to_blender(points) -> np.ndarray:
    """Mitsuba's y-up frame to Blender's z-up one: (x, y, z) -> (x, -z, y)."""
    points = np.asarray(points, dtype=np.float64)
    return np.stack([points[..., 0], -points[..., 2], points[..., 1]], axis=-1)


# --- bubble-render's half (the project's venv) -----------------------------------------------
# bubble_render is imported inside these functions: the same file runs under bpy's python,
# which has none of the project's packages.


def _default_frame(frame: int):
    """The default scene, the meshes of `frame` and its seed, as `benchmarks/rendering.py`."""
    from bubble_render.hashes import render_seed
    from bubble_render.scene_file import load_scene, with_overrides
    from bubble_render.sim import simulate
    from bubble_render.sim.mesh import build_meshes

    scene = load_scene(ROOT / "scenes" / "default.yaml")
    scene = with_overrides(scene, {"output.directory": tempfile.gettempdir()})
    settings = scene.render
    # what the export below carries over: anything more would make the two scenes differ
    if (
        settings.lights
        or settings.water.absorption
        or settings.roughness
        or scene.shutter
        or settings.camera is None
        or settings.camera.aperture
        or settings.exposure
        or settings.environment.rotation
        or settings.environment.intensity != 1
    ):
        raise SystemExit("the export handles the default scene's settings only")
    for number, bubbles in simulate.frames(scene, np.random.default_rng(scene.seed)):
        if number == frame:
            mesh = scene.mesh
            return (
                scene,
                build_meshes(bubbles, mesh.profile_points, mesh.segments),
                render_seed(scene, frame),
            )
    raise SystemExit(f"the default scene has no frame {frame}")


def _plate_and_sky(scene):
    """The built-in plate at the render's size and the environment, as `pipeline` makes them."""
    from bubble_render.render.camera import camera_at
    from bubble_render.render.lighting import environment_pixels
    from bubble_render.render.plate import underwater_plate

    width, height = scene.render.resolution
    plate = underwater_plate(width, height)
    return plate, environment_pixels(scene, plate, camera_at(scene))


def _renderer(scene, spp: int):
    import drjit as dr

    from bubble_render.render.camera import camera_at
    from bubble_render.render.sequence import SequenceRenderer
    from bubble_render.scene_file import with_overrides

    scene = with_overrides(scene, {"render.spp": spp, "render.noise": None})  # a fixed spp
    renderer = SequenceRenderer(scene, camera_at(scene), *_plate_and_sky(scene), "llvm_ad_rgb")
    dr.set_thread_count(2)  # as Cycles, whatever the machine has
    return renderer


def _bubble_render_ladder(scene, meshes, seed: int, ladder, repeats: int) -> dict:
    """Per spp: the two seeds' images, the fastest render's seconds (of the two and `repeats`
    more of the first seed), the share traced and the coverage. Each pass renders the whole
    ladder, so a burst of another process's work slows one render of a spp, not all."""
    renderers = {spp: _renderer(scene, spp) for spp in ladder}
    for renderer in renderers.values():
        renderer.render(meshes, seed=seed + 1)  # warm-up: kernels, buffer sizes
    results = {spp: {"images": [], "times": []} for spp in ladder}
    for index, each in enumerate((seed, SECOND_SEED, *[seed] * repeats)):
        for spp, renderer in renderers.items():
            frame, wall, quiet = _timed(lambda r=renderer, e=each: r.render(meshes, seed=e))
            results[spp]["times"].append((wall, quiet))
            if index < 2:
                results[spp]["images"].append(frame.beauty.astype(np.float64))
            results[spp].update(traced=frame.traced, coverage=frame.coverage)
    for result in results.values():
        result.update(_fastest(result.pop("times")))
    return results


def _fastest(times) -> dict:
    """The fastest of (wall, quiet) timings, of the quiet ones if any ran quiet; and whether
    none did."""
    quiet = [wall for wall, calm in times if calm]
    return {"seconds": min(quiet or [wall for wall, _ in times]), "contended": not quiet}


def _export(scene, meshes, folder: Path, ladder, repeats: int) -> None:
    """What Cycles needs, in Blender's frame: the bubbles (npz), the plate and the sky (EXR),
    the camera, the plate's corners and the render settings (JSON)."""
    import OpenImageIO as oiio

    from bubble_render.render.camera import camera_at
    from bubble_render.render.shutter import mitsuba_scale, to_mitsuba

    plate, sky = _plate_and_sky(scene)
    camera = camera_at(scene)
    origin, scale = np.asarray(camera.target, dtype=np.float64), mitsuba_scale(scene)
    position = to_mitsuba(camera.position, origin, scale)
    target_distance = float(np.linalg.norm(position))
    forward = -position / target_distance
    up = np.array([0.0, 1.0, 0.0])  # `camera.up_vector` of a camera that looks along -z
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    upward = np.cross(right, forward)
    width, height = scene.render.resolution
    tangent = math.tan(math.radians(camera.fov) / 2)
    # `SequenceRenderer._plate_shape`: the view's rectangle at the plate's depth, no lens margin
    distance = target_distance + scene.background_distance * scale
    half_width, half_height = distance * tangent, distance * tangent * height / width
    centre = position + forward * distance
    corners = [
        centre + sx * half_width * right + sy * half_height * upward
        for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    ]  # counter-clockwise seen from the camera, UVs (0, 0), (1, 0), (1, 1), (0, 1)
    starts = np.cumsum([0, *(len(m.vertices) for m in meshes)])
    np.savez(
        folder / "bubbles.npz",
        vertices=_to_blender(
            to_mitsuba(np.concatenate([m.vertices for m in meshes]), origin, scale)
        ),
        normals=_to_blender(np.concatenate([m.normals for m in meshes])),
        faces=np.concatenate([m.faces + s for m, s in zip(meshes, starts[:-1], strict=True)]),
    )
    oiio.ImageBuf(np.ascontiguousarray(plate, dtype=np.float32)).write(str(folder / "plate.exr"))
    cycles_sky = np.ascontiguousarray(_sky_for_cycles(sky), dtype=np.float32)
    oiio.ImageBuf(cycles_sky).write(str(folder / "sky.exr"))
    job = {
        "resolution": [width, height],
        "fov": camera.fov,
        "position": _to_blender(position).tolist(),
        "forward": _to_blender(forward).tolist(),
        "right": _to_blender(right).tolist(),
        "up": _to_blender(upward).tolist(),
        "plate_distance": distance,
        "plate_corners": _to_blender(np.array(corners)).tolist(),
        "ior": AIR / WATER,
        "bounces": scene.render.max_depth - 1,
        "ladder": list(ladder),
        "seeds": list(CYCLES_SEEDS),
        "repeats": repeats,
        "plate_alone_spp": TARGETS[0] if TARGETS[0] in ladder else max(ladder),
    }
    (folder / "job.json").write_text(json.dumps(job, indent=1))


def _sky_for_cycles(sky: np.ndarray) -> np.ndarray:
    """The equirect image whose Cycles lookup is Mitsuba's lookup of `sky`.

    Both interpolate bilinearly, with texel centres at (i + 1/2) / w across, but Mitsuba's
    envmap puts its rows at v = j / (h - 1), poles included, and Cycles at (j + 1/2) / h: half a
    row apart at the poles, 2 % of the light seen straight in the sky. Mitsuba's rows,
    interpolated onto 8 times as many Cycles rows, differ from it by 0.05 % (measured, a view of
    the sky alone). Columns are rolled by a quarter turn: Blender's u, of the direction turned
    to z up, is Mitsuba's u + 1/4.
    """
    height = sky.shape[0]
    rows = height * SKY_UPSAMPLE
    place = (np.arange(rows) + 0.5) / rows * (height - 1)
    low = np.floor(place).astype(int)
    high = np.minimum(low + 1, height - 1)
    weight = (place - low)[:, None, None]
    resampled = (1 - weight) * sky[low] + weight * sky[high]
    return np.roll(resampled, sky.shape[1] // 4, axis=1)


def _run_cycles(blender_python: str, folder: Path) -> dict:
    """Run the Cycles half on `folder`'s job; per spp the two seeds' images and times."""
    from bubble_render.render.images import read_exr

    log = folder / "cycles.log"
    with log.open("w") as out:
        done = subprocess.run(
            # -P: this file's folder must not come first on sys.path, where this file, named
            # cycles, would hide Blender's Cycles add-on
            [blender_python, "-P", str(Path(__file__).resolve()), "cycles-worker", str(folder)],
            stdout=out,
            stderr=subprocess.STDOUT,
            check=False,
        )
    if done.returncode != 0:
        print(log.read_text()[-3000:])
        raise SystemExit(f"the Cycles half failed ({done.returncode}); log: {log}")
    walls = json.loads((folder / "times.json").read_text())
    results = {}
    job = json.loads((folder / "job.json").read_text())
    for spp in job["ladder"]:
        images, render, wall = [], [], []
        for name, _ in _cycles_renders(job):
            spec, channels = read_exr(folder / f"cycles-{spp}-{name}.exr")
            if name.startswith("seed"):
                images.append(np.dstack([channels[c] for c in "RGB"]).astype(np.float64))
            seconds, quiet = walls[f"{spp}-{name}"]
            render.append((_cycles_seconds(spec), quiet))
            wall.append((seconds, quiet))
        results[spp] = {"images": images, **_fastest(render), "wall": _fastest(wall)["seconds"]}
    alone = []
    for index in range(PLATE_ALONE_RENDERS):
        spec, _ = read_exr(folder / f"cycles-plate-alone-{index}.exr")
        alone.append((_cycles_seconds(spec), walls[f"plate-alone-{index}"][1]))
    results["plate alone"] = _fastest(alone)
    return results


def _cycles_seconds(spec) -> float:
    """Cycles' own path-tracing time from the render result's metadata (``[H:]MM:SS.ss``)."""
    for attribute in spec.extra_attribs:
        if attribute.name.startswith("cycles.") and attribute.name.endswith(".render_time"):
            seconds = 0.0
            for part in str(attribute.value).split(":"):
                seconds = seconds * 60 + float(part)
            return seconds
    raise SystemExit("Cycles' EXR has no render_time")


def _noise(images, mask) -> float:
    """One render's RMSE over `mask` from two independent ones: E|a - b|^2 = 2 sigma^2."""
    difference = (images[0] - images[1])[mask]
    return float(np.sqrt(np.mean(difference**2) / 2))


def _fit(ladder: dict, mask) -> dict:
    """noise = c spp^-k and seconds = a + b spp over the ladder, least squares (noise in log);
    the time to reach a noise, and the same from log-log interpolation of the ladder.

    k is fitted, not 1/2: both renderers' samples are stratified (multijitter, Cycles' default
    pattern), and their noise falls faster than 1 / sqrt(spp) over these ladders."""
    spps = np.array(sorted(ladder), dtype=np.float64)
    noise = np.array([_noise(ladder[s]["images"], mask) for s in sorted(ladder)])
    seconds = np.array([ladder[s]["seconds"] for s in sorted(ladder)])
    slope, log_c = np.polyfit(np.log(spps), np.log(noise), 1)
    c, k = float(np.exp(log_c)), -float(slope)
    b, a = np.polyfit(spps, seconds, 1)
    if a < 0:  # no negative overhead: a line through 0
        a, b = 0.0, float(seconds @ spps / (spps @ spps))

    def fitted(target: float) -> tuple[float, float]:
        spp = (c / target) ** (1 / k)
        return spp, a + b * spp

    def interpolated(target: float) -> float:
        # past the ladder's ends, time grows as spp, which grows as noise^(-1/k)
        order = np.argsort(noise)
        log_noise, log_time = np.log(noise[order]), np.log(seconds[order])
        x = math.log(target)
        if x < log_noise[0]:
            return float(np.exp(log_time[0] - (x - log_noise[0]) / k))
        if x > log_noise[-1]:
            return float(np.exp(log_time[-1] - (x - log_noise[-1]) / k))
        return float(np.exp(np.interp(x, log_noise, log_time)))

    return {
        "noise": dict(zip(sorted(ladder), noise, strict=True)),
        "at": lambda spp: (c * spp**-k, a + b * spp),
        "c": c,
        "k": k,
        "a": a,
        "b": b,
        "fitted": fitted,
        "interpolated": interpolated,
    }


def _mark(timing: dict) -> str:
    return "*" if timing["contended"] else " "


def _compare_png(path: Path, ours, theirs) -> None:
    from bubble_render.render.images import write_png

    difference = 4 * np.abs(ours - theirs)
    write_png(path, np.concatenate([ours, theirs, difference], axis=1).astype(np.float32))


def benchmark(frames, ladder, cycles_ladder, blender_python: str, out: Path, repeats: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    summary = []
    for frame in frames:
        scene, meshes, seed = _default_frame(frame)
        load = os.getloadavg()[0]
        ours = _bubble_render_ladder(scene, meshes, seed, ladder, repeats)
        folder = out / f"frame-{frame}"
        folder.mkdir(exist_ok=True)
        _export(scene, meshes, folder, cycles_ladder, repeats)
        theirs = _run_cycles(blender_python, folder)
        load = max(load, os.getloadavg()[0])
        print(f"frame {frame}: {len(meshes)} bubbles; load average up to {load:.2f}")
        summary.append((frame, *_report(frame, ours, theirs, folder, out)))
    print("summary: bubble-render's time / Cycles' render_time at equal noise (interpolated;")
    print("fits), and the share of the frame bubble-render traced")
    print(f"   {'frame':>5} {'traced':>7} " + "  ".join(f"{f'at {t} spp':>17}" for t in TARGETS))
    for frame, traced, ratios in summary:
        cells = "  ".join(f"{ratios[t][0]:>7.3f}; {ratios[t][1]:>7.3f}" for t in TARGETS)
        print(f"   {frame:>5} {traced:>7.1%} {cells}")


def _report(frame: int, ours: dict, theirs: dict, folder: Path, out: Path):
    """Print one frame's ladders, fits, equal-noise ratios and agreement; the share traced and
    the ratios."""
    plate_alone = theirs.pop("plate alone")
    alone = plate_alone["seconds"]
    top, top_c = max(ours), max(theirs)
    mask = ours[top]["coverage"] > COVERED
    mine, cyc = _fit(ours, mask), _fit(theirs, mask)
    print(
        f"   bubble pixels (A > {COVERED}) {mask.mean():.2%} of the frame; "
        f"bubble-render traced {ours[top]['traced']:.1%} (its footprint)"
    )
    print(
        f"   {'spp':>5} {'bubble-render s':>16} {'RMSE':>8}   {'Cycles render s':>16}"
        f" {'wall s':>7} {'RMSE':>8}   {'noise C/br':>10} {'time C/br':>9}"
    )
    for spp in sorted(set(ours) | set(theirs)):
        row = f"   {spp:>5} "
        row += (
            f"{ours[spp]['seconds']:>15.3f}{_mark(ours[spp])} {mine['noise'][spp]:>8.4f}   "
            if spp in ours
            else " " * 28
        )
        if spp in theirs:
            row += (
                f"{theirs[spp]['seconds']:>15.2f}{_mark(theirs[spp])} {theirs[spp]['wall']:>7.2f}"
            )
            row += f" {cyc['noise'][spp]:>8.4f}   "
            if spp in ours:
                row += f"{cyc['noise'][spp] / mine['noise'][spp]:>10.2f}"
                row += f" {theirs[spp]['seconds'] / ours[spp]['seconds']:>8.1f}x"
        print(row)
    if plate_alone["contended"] or any(
        side[spp]["contended"] for side in (ours, theirs) for spp in side
    ):
        print(f"   * no try of {TRIES} ran quiet (other processes took CPU): the fastest is shown")
    alone_spp = json.loads((folder / "job.json").read_text())["plate_alone_spp"]
    with_them = theirs[alone_spp]["seconds"]
    print(
        f"   Cycles without the bubbles (the plate alone), {alone_spp} spp: {alone:.2f} s"
        f"{_mark(plate_alone).strip()}, {alone / with_them:.0%} of its frame with them"
    )
    if alone_spp in ours and with_them > alone:
        # what is left when Cycles is not charged for the pixels no bubble reaches
        print(
            f"   bubble-render's {alone_spp} spp over Cycles' increment for the bubbles "
            f"({with_them - alone:.2f} s): {ours[alone_spp]['seconds'] / (with_them - alone):.2f}x"
        )
    print(
        f"   fits: bubble-render RMSE {mine['c']:.3f} spp^-{mine['k']:.2f}, "
        f"{mine['a']:.3f} s + {mine['b'] * 1e3:.3f} ms/spp; Cycles RMSE {cyc['c']:.3f} "
        f"spp^-{cyc['k']:.2f}, {cyc['a']:.3f} s + {cyc['b'] * 1e3:.2f} ms/spp"
    )
    ratios = {}
    for target_spp in TARGETS:
        # bubble-render's own point; Cycles' ladder interpolated to its noise
        target, measured = mine["noise"][target_spp], ours[target_spp]["seconds"]
        interpolated = cyc["interpolated"](target)
        # the check: both from the fits over the whole ladders
        fitted_noise, ours_s = mine["at"](target_spp)
        cycles_spp, cycles_s = cyc["fitted"](fitted_noise)
        ratios[target_spp] = (measured / interpolated, ours_s / cycles_s)
        print(
            f"   equal noise, bubble-render's {target_spp} spp (RMSE {target:.4f}): "
            f"bubble-render {measured:.3f} s, Cycles {interpolated:.2f} s: "
            f"{measured / interpolated:.3f}x; from the fits (RMSE {fitted_noise:.4f}): "
            f"{ours_s:.3f} s, {cycles_s:.2f} s ({cycles_spp:.0f} spp): {ours_s / cycles_s:.3f}x"
        )
    mean_ours = np.mean([image[mask].mean(axis=0) for image in ours[top]["images"]], axis=0)
    mean_cyc = np.mean([image[mask].mean(axis=0) for image in theirs[top_c]["images"]], axis=0)
    gap = (mean_cyc - mean_ours) / mean_ours
    print(
        f"   bubble pixels' mean (R, G, B): bubble-render {np.round(mean_ours, 4).tolist()}, "
        f"Cycles {np.round(mean_cyc, 4).tolist()}: Cycles {', '.join(f'{g:+.2%}' for g in gap)}"
    )
    clear = ours[top]["coverage"] == 0
    plate_gap = np.abs(theirs[top_c]["images"][0] - ours[top]["images"][0])[clear].max()
    print(f"   largest difference where no bubble is (the plate itself): {plate_gap:.1e}")
    picture = out / f"compare-{frame}.png"
    both = [np.mean(side[spp]["images"], axis=0) for side, spp in ((ours, top), (theirs, top_c))]
    _compare_png(picture, *both)
    print(f"   side by side (bubble-render | Cycles | 4 |difference|): {picture}")
    return ours[top]["traced"], ratios


# --- Cycles' half (bpy's venv) ------------------------------------------------------------


def cycles_worker(folder: Path) -> None:
    """Build the job's scene in Cycles, render once to warm up, then each spp with each seed:
    EXRs and wall times into `folder`."""
    import bpy

    job = json.loads((folder / "job.json").read_text())
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    _cycles_settings(scene, job)
    _cycles_camera(scene, job)
    _cycles_bubbles(scene, folder, job)
    _cycles_plate(scene, folder, job)
    _cycles_world(scene, folder)
    # the EXR of the render result: linear scene light, float, as rendered
    settings = scene.render.image_settings
    settings.file_format, settings.color_depth, settings.exr_codec = "OPEN_EXR", "32", "ZIP"
    scene.cycles.samples = min(job["ladder"])
    bpy.ops.render.render(write_still=False)  # warm-up: kernels, images, first sync
    walls = {}
    # each pass the whole ladder, as bubble-render's (`_bubble_render_ladder`)
    for name, seed in _cycles_renders(job):
        for spp in job["ladder"]:
            walls[f"{spp}-{name}"] = _cycles_render(scene, folder, spp, seed, f"{spp}-{name}")
    # what the pixels bubble-render does not trace cost Cycles: the frame without the bubbles
    bpy.data.objects["bubbles"].hide_render = True
    spp = job["plate_alone_spp"]
    for index in range(PLATE_ALONE_RENDERS):
        name = f"plate-alone-{index}"
        walls[name] = _cycles_render(scene, folder, spp, job["seeds"][0], name)
    (folder / "times.json").write_text(json.dumps(walls))
    sys.stdout.flush()
    # bpy 4.5 can hang in its exit handlers after a render
    os._exit(0)


def _cycles_render(scene, folder: Path, spp: int, seed: int, name: str) -> tuple[float, bool]:
    """Render at `spp` with `seed` (`_timed`), the result to ``cycles-NAME.exr`` (Cycles'
    own times in its header); the wall seconds and whether it ran quiet."""
    import bpy

    scene.cycles.samples, scene.cycles.seed = spp, seed
    _, wall, quiet = _timed(lambda: bpy.ops.render.render(write_still=False))
    result = bpy.data.images["Render Result"]
    result.save_render(filepath=str(folder / f"cycles-{name}.exr"), scene=scene)
    print(f"cycles {name}: {wall:.2f} s{'' if quiet else ', not quiet'}", flush=True)
    return wall, quiet


def _cycles_renders(job) -> list[tuple[str, int]]:
    """Each spp's renders: one per seed, then `repeats` more of the first seed, for the time."""
    seeds = job["seeds"]
    return [(f"seed{s}", s) for s in seeds] + [
        (f"repeat{r}", seeds[0]) for r in range(job["repeats"])
    ]


def _cycles_settings(scene, job) -> None:
    render = scene.render
    render.engine = "CYCLES"
    render.resolution_x, render.resolution_y = job["resolution"]
    render.resolution_percentage = 100
    render.threads_mode, render.threads = "FIXED", 2
    # persistent data keeps the old sample count between renders in bpy 4.5: off
    render.use_persistent_data = False
    render.use_compositing = render.use_sequencer = False
    render.film_transparent = False
    render.dither_intensity = 0.0
    scene.view_settings.view_transform, scene.view_settings.look = "Standard", "None"
    scene.view_settings.exposure, scene.view_settings.gamma = 0.0, 1.0
    cycles = scene.cycles
    cycles.device, cycles.samples = "CPU", 16
    cycles.use_adaptive_sampling = cycles.use_denoising = False
    cycles.use_animated_seed = False
    bounces = job["bounces"]
    cycles.max_bounces = cycles.glossy_bounces = cycles.transmission_bounces = bounces
    cycles.transparent_max_bounces = cycles.diffuse_bounces = bounces
    cycles.volume_bounces = 0
    cycles.caustics_reflective = cycles.caustics_refractive = True
    cycles.blur_glossy = 0.0
    cycles.sample_clamp_direct = cycles.sample_clamp_indirect = 0.0
    cycles.pixel_filter_type, cycles.filter_width = "BOX", 1.0
    cycles.time_limit = 0.0


def _cycles_camera(scene, job) -> None:
    import bpy
    from mathutils import Matrix

    data = bpy.data.cameras.new("camera")
    data.sensor_fit, data.lens_unit = "HORIZONTAL", "FOV"
    data.angle = math.radians(job["fov"])
    data.clip_start, data.clip_end = 1e-3, 4.0 * job["plate_distance"]
    camera = bpy.data.objects.new("camera", data)
    scene.collection.objects.link(camera)
    # a Blender camera looks along its -z, its +y up
    right, up, back = job["right"], job["up"], [-f for f in job["forward"]]
    rows = [[right[i], up[i], back[i], job["position"][i]] for i in range(3)]
    camera.matrix_world = Matrix([*rows, [0.0, 0.0, 0.0, 1.0]])
    scene.camera = camera


def _cycles_bubbles(scene, folder: Path, job) -> None:
    import bpy

    arrays = np.load(folder / "bubbles.npz")
    mesh = bpy.data.meshes.new("bubbles")
    mesh.from_pydata(arrays["vertices"].tolist(), [], arrays["faces"].tolist())
    mesh.shade_smooth()
    mesh.normals_split_custom_set_from_vertices(arrays["normals"].tolist())
    material = bpy.data.materials.new("air in water")
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    glass = nodes.new("ShaderNodeBsdfGlass")
    glass.distribution = "GGX"
    glass.inputs["Roughness"].default_value = 0.0  # singular: a perfect dielectric
    glass.inputs["IOR"].default_value = job["ior"]
    glass.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(glass.outputs["BSDF"], output.inputs["Surface"])
    mesh.materials.append(material)
    scene.collection.objects.link(bpy.data.objects.new("bubbles", mesh))


def _cycles_image(folder: Path, name: str):
    import bpy

    image = bpy.data.images.load(str(folder / name))
    image.colorspace_settings.name = "Linear Rec.709"
    return image


def _image_shader(tree, texture_type: str, shader_type: str, output_type: str):
    """`tree` (a material's or a world's nodes) emptied, then an image texture of `texture_type`
    feeding a shader of `shader_type` (an emission or a background, strength 1) into the output
    of `output_type`; the texture node, for its image and settings."""
    tree.nodes.clear()
    texture = tree.nodes.new(texture_type)
    shader = tree.nodes.new(shader_type)
    shader.inputs["Strength"].default_value = 1.0
    output = tree.nodes.new(output_type)
    tree.links.new(texture.outputs["Color"], shader.inputs["Color"])
    tree.links.new(shader.outputs[0], output.inputs["Surface"])
    return texture


def _cycles_plate(scene, folder: Path, job) -> None:
    import bpy

    mesh = bpy.data.meshes.new("plate")
    mesh.from_pydata(job["plate_corners"], [], [[0, 1, 2, 3]])
    layer = mesh.uv_layers.new(name="UVMap")
    for loop, uv in zip(mesh.loops, ((0, 0), (1, 0), (1, 1), (0, 1)), strict=True):
        layer.data[loop.index].uv = uv
    material = bpy.data.materials.new("plate")
    material.use_nodes = True
    # nothing can sample it (perfect dielectrics only): a light tree entry would only cost
    material.cycles.emission_sampling = "NONE"
    texture = _image_shader(
        material.node_tree, "ShaderNodeTexImage", "ShaderNodeEmission", "ShaderNodeOutputMaterial"
    )
    texture.image = _cycles_image(folder, "plate.exr")
    texture.interpolation, texture.extension = "Closest", "EXTEND"
    mesh.materials.append(material)
    scene.collection.objects.link(bpy.data.objects.new("plate", mesh))


def _cycles_world(scene, folder: Path) -> None:
    import bpy

    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    world.cycles.sampling_method = "NONE"  # as the plate: nothing can sample it
    texture = _image_shader(
        world.node_tree, "ShaderNodeTexEnvironment", "ShaderNodeBackground", "ShaderNodeOutputWorld"
    )
    texture.image = _cycles_image(folder, "sky.exr")
    texture.interpolation, texture.projection = "Linear", "EQUIRECTANGULAR"
    scene.world = world


def main() -> None:
    if sys.argv[1:2] == ["cycles-worker"]:
        cycles_worker(Path(sys.argv[2]))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", default="1,26,48", help="frames of the default scene")
    parser.add_argument("--quick", action="store_true", help="frame 26 at 16, 64, (128,) 256 spp")
    parser.add_argument("--blender-python", default="/tmp/cycles-venv/bin/python")
    parser.add_argument("--out", type=Path, default=Path("/tmp/cycles-bench"))
    parser.add_argument("--spp", help="bubble-render's ladder, e.g. 16,32,64,128,256,512")
    parser.add_argument("--cycles-spp", help="Cycles' ladder, the same by default")
    parser.add_argument(
        "--repeats", type=int, default=1, help="timed renders per spp beyond the two seeds'"
    )
    args = parser.parse_args()
    frames = [26] if args.quick else [int(f) for f in args.frames.split(",")]
    ladder = QUICK_LADDER if args.quick else LADDER
    if args.spp:
        ladder = tuple(int(s) for s in args.spp.split(","))
    cycles_ladder = tuple(int(s) for s in args.cycles_spp.split(",")) if args.cycles_spp else ladder
    if not set(TARGETS) <= set(ladder):
        raise SystemExit(f"bubble-render's ladder needs {TARGETS} spp: the targets")
    print("bubble-render llvm_ad_rgb against Cycles (bpy 4.5, CPU, 2 threads); RMSE over the")
    print("bubble pixels, each renderer against its own converged image (independent-seed pairs)")
    benchmark(frames, ladder, cycles_ladder, args.blender_python, args.out, args.repeats)


if __name__ == "__main__":
    main()
