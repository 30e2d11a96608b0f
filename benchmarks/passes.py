"""Figures of the compositing passes: what they cost a frame, and how well the STMap re-plates.

Run by hand from the repository root: ``.venv/bin/python benchmarks/passes.py [--package DIR]
[--photograph FILE ...] [--skip-cost]`` (a few minutes on 2 cores). ``--package DIR`` imports
bubble_render from another checkout (``git worktree add /tmp/before <commit>``), so that the
same script measures the code before a change and after.

1. Cost: frames 1, 26 and 48 of the default scene through the pipeline (640x360, its 128 spp):
   seconds in the renderer, seconds writing the frame's files, the EXR's size, and resident
   memory after the frames; then the whole sequence's wall seconds per frame (the frame time an
   artist waits, writing overlapping the next frame's render).
2. STMap: frame 26 rendered over the built-in plate, its element rebuilt over plates it never
   saw (`reflect + transmit x STMap(plate)`: bilinear as Nuke's STMap node, and box-filtered
   by ``stmapblur.size`` as the README's recipe has it, `passes.replated`) against real renders
   over them: PSNR over the bubble pixels (peak 1). The plates: a smooth gradient, the shipped
   ``dusk-reef.exr`` and reef wall, and each ``--photograph`` (an 8-bit one decoded as sRGB;
   scikit-image's wheel holds CC0 photographs, ``skimage/data/coffee.png`` among them).
"""

from __future__ import annotations

import sys

if "--package" in sys.argv:  # before anything imports bubble_render (not --package=DIR)
    import pathlib
    import tempfile

    checkout = pathlib.Path(sys.argv[sys.argv.index("--package") + 1]).resolve()
    links = pathlib.Path(tempfile.mkdtemp())
    (links / "bubble_render").symlink_to(checkout)
    sys.path.insert(0, str(links))  # before the editable install's finder

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.ndimage import map_coordinates

from bubble_render.pipeline import run
from bubble_render.render.camera import camera_at
from bubble_render.render.images import read_image, srgb_to_linear
from bubble_render.render.plate import fit_to_view, underwater_plate
from bubble_render.render.sequence import SequenceRenderer
from bubble_render.render.variant import choose_variant

try:
    from bubble_render.scene_file import load_scene, with_overrides
except ImportError:  # --package: a checkout from before the scene file's reader was its own
    from bubble_render.scene import load_scene, with_overrides  # type: ignore[no-redef]
from bubble_render.sim import simulate
from bubble_render.sim.mesh import build_meshes

ROOT = Path(__file__).resolve().parents[1]
FRAMES = [1, 26, 48]


def cost(variant: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        # a folder for each run: a rerun into one would skip the frames it has whole
        def scene(name):
            default = load_scene(ROOT / "scenes" / "default.yaml")
            # its 128 spp, fixed (the scene samples adaptively)
            fixed = {"output.directory": str(Path(folder) / name), "render.noise": None}
            return with_overrides(default, fixed)

        list(run(scene("warm"), [1], "all", variant))  # kernels compiled and cached
        for done in run(scene("frames"), FRAMES, "all", variant):
            exr = next(path for path in done.paths if path.suffix == ".exr")
            print(
                f"frame {done.frame}: render {done.timings['render']:.2f} s "
                f"(tracer {done.timings['mitsuba']:.2f} s), write {done.timings['write']:.2f} s, "
                f"EXR {exr.stat().st_size / 1e6:.2f} MB"
            )
        # the whole sequence, as the command line runs it: writing overlaps the next render
        start = time.perf_counter()
        count = sum(1 for _ in run(scene("sequence"), list(range(1, 49)), "all", variant))
        seconds = time.perf_counter() - start
        print(f"whole sequence: {count} frames, {seconds / count:.3f} s per frame")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory {peak:.0f} MB")


def _point_lookup(plate, stmap):
    """The plate where (h, w, 2) `stmap` points, bilinear as Nuke's STMap node without a blur
    channel."""
    height, width, _ = plate.shape
    x, y = stmap[..., 0] * width - 0.5, (1.0 - stmap[..., 1]) * height - 0.5
    return np.dstack(
        [map_coordinates(plate[..., c], [y, x], order=1, mode="nearest") for c in range(3)]
    )


def stmap(variant: str, photographs: list[Path]) -> None:
    # here, not above: a checkout from before these passes (``--package``) times the cost alone
    from bubble_render.render.passes import frame_images, replated

    scene = load_scene(ROOT / "scenes" / "default.yaml")
    width, height = scene.render.resolution
    states = simulate.frames(scene, np.random.default_rng(scene.seed))
    bubbles = next(state for number, state in states if number == 26)
    meshes = build_meshes(bubbles, scene.mesh.profile_points, scene.mesh.segments)
    sky = np.full((16, 32, 3), 0.5, dtype=np.float32)
    rows, columns = np.mgrid[0:height, 0:width] / np.array([height, width])[:, None, None]
    plates = {
        "built-in (rendered over)": underwater_plate(width, height),
        "smooth gradient": np.dstack([0.2 + 0.6 * columns, 0.3 + 0.5 * rows, 0.6 - 0.4 * rows]),
        "dusk-reef.exr": fit_to_view(
            read_image(ROOT / "scenes/plates/dusk-reef.exr")[0], width, height
        ),
        "reef wall (fine detail)": fit_to_view(
            srgb_to_linear(read_image(ROOT / "scenes/plates/tracked-reef/reef.1001.jpg")[0]),
            width,
            height,
        ),
    }
    for photograph in photographs:
        pixels, linear = read_image(photograph)
        plates[f"photograph {photograph.name}"] = fit_to_view(
            pixels if linear else srgb_to_linear(pixels), width, height
        )
    frames = {}
    for name, plate in plates.items():
        plate = np.ascontiguousarray(plate, dtype=np.float32)
        renderer = SequenceRenderer(scene, camera_at(scene), plate, sky, variant)
        frames[name] = (plate, renderer.render(meshes, seed=26))
    _, result = frames["built-in (rendered over)"]
    passes = frame_images(scene, 26, result, plates["built-in (rendered over)"]).passes
    covered = result.coverage > 0
    alpha = result.coverage[..., None]
    for name, (plate, truth) in list(frames.items())[1:]:
        point = result.reflect + result.transmit * _point_lookup(plate, result.stmap)
        figures = [
            10 * np.log10(1 / np.mean((light + (1 - alpha) * plate - truth.beauty)[covered] ** 2))
            for light in (point, replated(passes, plate))
        ]
        print(
            f"STMap rebuild over {name}: PSNR {figures[0]:.1f} dB (point lookup), "
            f"{figures[1]:.1f} dB (filtered by stmapblur.size)"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--package", type=Path, help="import bubble_render from this checkout (--package DIR)"
    )
    parser.add_argument(
        "--photograph",
        type=Path,
        action="append",
        default=[],
        help="a photograph to re-plate over too (8-bit: sRGB; float: linear); repeatable",
    )
    parser.add_argument("--skip-cost", action="store_true", help="the STMap figures alone")
    arguments = parser.parse_args()
    variant = choose_variant("auto").variant
    print(f"variant {variant}")
    if not arguments.skip_cost:
        cost(variant)
    if arguments.package is None:
        stmap(variant, arguments.photograph)


if __name__ == "__main__":
    main()
