"""Figures of "Bubbles that read as real": per-bubble statistics of rendered frames, measured
as on real photographs.

Run by hand: ``.venv/bin/python benchmarks/look.py [SCENE.yaml:FRAME ...] [--photo IMAGE ...]``
(default: the realistic scenes at frames 8, 20, 32 and 44, about a minute each on 2 cores).

How a bubble is measured, on a photograph and on a render alike (``shared/notes/measured-3.md``):

- The image is an sRGB picture (a photograph's JPEG, a render's PNG composite), decoded to
  linear light; luminance is Rec.709's.
- Bubbles: on a render, the connected regions where the EXR's coverage A exceeds 0.05; on a
  photograph, the connected regions brighter than 1.25 times the median luminance of the
  surrounding 9x9-bubble window (found iteratively from a 31-pixel median).
- Each bubble is shrunk, with its surroundings, in linear light until it is `ACROSS` pixels
  across (the 3-6 px of the photos), so that every image is compared at the same on-screen
  size; its pixels are those of the shrunk mask over 0.05, its water the ring around it, one to
  three diameters out, outside every bubble.
- whiteness: the saturation, (max - min) / max of the sRGB-encoded mean colour, of the bubble
  over that of its water (below 1: whiter than the water); hue shift: the bubble's hue minus the
  water's, degrees; peak/bg and mean/bg: the bubble's brightest and mean luminance over the
  water's median.

Medians over the bubbles of an image are printed with the range the real photographs span.

``--streaks``: how continuous the motion blur's streaks are. Each bubble's brightest line is,
row by row along its streak (the bubbles rise: streaks run up the frame), the brightest
luminance of the EXR's beauty within the bubble, over the rows that hold at least a quarter of
its widest row's coverage. Its coefficient of variation about its own running mean over
`STREAK_SMOOTHING` rows (the spread of what is left once the slow change along the streak is
taken out, over the line's mean) is printed, median over the bubbles, for each scene's frame as
shipped, as shipped with each sample at its state's time (the states alone, as before each
sample had its own time; "states"), and with the shutter closed (the same bubbles rendered
sharp), and the first over the last: a row of dots, or speckle, where a highlight should draw a
line varies from row to row far more than the sharp bubble's rim does.
"""

from __future__ import annotations

import argparse
import colorsys
import statistics
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
from scipy import ndimage

from bubble_render import render_loop
from bubble_render.output import frame_paths
from bubble_render.pipeline import run
from bubble_render.render import sequence
from bubble_render.render.images import srgb_to_linear
from bubble_render.scene_file import load_scene, with_overrides

ROOT = Path(__file__).resolve().parent.parent
#: pixels across a bubble is shrunk to: the bubbles of the photographs are 3-6 px across
ACROSS = 4.5
#: the range four real photographs span (open-sea exhale, pool, a penguin's wake, a bubble
#: column; 27-330 bubbles each), measured as here: shared/notes/measured-3.md
PHOTO_RANGE = {
    "whiteness": (0.56, 0.85),
    "hue shift": (-7.4, 0.1),
    "peak/bg": (1.7, 6.6),
    "mean/bg": (1.5, 3.0),
}
SCENES = ("realistic-lake.yaml", "stream-airstone.yaml", "sunlit-pool.yaml")
#: rows of the running mean a streak's brightest line varies about
STREAK_SMOOTHING = 5
FRAMES = (8, 20, 32, 44)


@dataclass(frozen=True)
class BubbleLook:
    whiteness: float
    hue_shift: float
    peak: float
    mean: float


def _encoded(colour: np.ndarray) -> np.ndarray:
    """Linear Rec.709 (3,) as sRGB-encoded values."""
    colour = np.clip(colour, 0.0, None)
    return np.where(colour <= 0.0031308, 12.92 * colour, 1.055 * colour ** (1 / 2.4) - 0.055)


def _saturation_and_hue(colour: np.ndarray) -> tuple[float, float]:
    hue, saturation, _ = colorsys.rgb_to_hsv(*np.clip(_encoded(colour), 0.0, 1.0))
    return saturation, hue * 360.0


def _luminance(pixels: np.ndarray) -> np.ndarray:
    return pixels @ np.array([0.2126, 0.7152, 0.0722])


def _shrunk(image: np.ndarray, factor: float) -> np.ndarray:
    """(h, w, c) `image` scaled by 1/`factor` with a box filter in linear light."""
    height, width = image.shape[:2]
    size = (max(1, round(width / factor)), max(1, round(height / factor)))
    if factor <= 1.0:
        return image
    source = oiio.ImageBuf(np.ascontiguousarray(image, dtype=np.float32))
    roi = oiio.ROI(0, size[0], 0, size[1], 0, 1, 0, image.shape[2])
    return oiio.ImageBufAlgo.resize(source, filtername="box", roi=roi).get_pixels(oiio.FLOAT)


def measure(picture: np.ndarray, coverage: np.ndarray) -> list[BubbleLook]:
    """Each bubble's look.

    Parameters
    ----------
    picture : (h, w, 3) float
        Linear Rec.709, as the sRGB picture shows it.
    coverage : (h, w) float
        How much of each pixel a bubble covers (0 to 1; a photograph's is its bright mask).
    """
    labels, _ = ndimage.label(coverage > 0.05)
    anywhere = ndimage.binary_dilation(coverage > 0.01, iterations=1)
    looks = []
    for index, where in enumerate(ndimage.find_objects(labels), start=1):
        rows, cols = where
        across = max(rows.stop - rows.start, cols.stop - cols.start)
        if across < 3:
            continue
        margin = 3 * across
        top, left = max(0, rows.start - margin), max(0, cols.start - margin)
        bottom = min(picture.shape[0], rows.stop + margin)
        right = min(picture.shape[1], cols.stop + margin)
        window = np.s_[top:bottom, left:right]
        own = (labels[window] == index).astype(np.float32)
        others = (anywhere[window] & (labels[window] != index)).astype(np.float32)
        stack = np.dstack([picture[window], own * coverage[window], others])
        small = _shrunk(stack, across / ACROSS)
        colour, mask, other = small[..., :3], small[..., 3], small[..., 4]
        inside = mask > 0.05
        if not inside.any():
            continue
        distance = ndimage.distance_transform_edt(~inside)
        ring = (distance > ACROSS) & (distance <= 3 * ACROSS) & (other < 0.01) & (mask < 0.01)
        if ring.sum() < 8:
            continue
        water = np.median(colour[ring], axis=0)
        background = float(np.median(_luminance(colour[ring])))
        bubble = colour[inside].mean(axis=0)
        bubble_saturation, bubble_hue = _saturation_and_hue(bubble)
        water_saturation, water_hue = _saturation_and_hue(water)
        shift = (bubble_hue - water_hue + 180.0) % 360.0 - 180.0
        luminance = _luminance(colour[inside])
        looks.append(
            BubbleLook(
                whiteness=bubble_saturation / max(water_saturation, 1e-6),
                hue_shift=shift,
                peak=float(luminance.max()) / max(background, 1e-6),
                mean=float(luminance.mean()) / max(background, 1e-6),
            )
        )
    return looks


def photo_coverage(picture: np.ndarray) -> np.ndarray:
    """A photograph's bubbles: brighter than 1.25 times the local median luminance."""
    luminance = _luminance(picture)
    local = ndimage.median_filter(luminance, size=31)
    return (luminance > 1.25 * local).astype(np.float32)


def read_picture(path: Path) -> np.ndarray:
    """An sRGB picture (PNG, JPEG) as linear (h, w, 3) float."""
    buffer = oiio.ImageBuf(str(path))
    pixels = buffer.get_pixels(oiio.FLOAT)[..., :3]
    return srgb_to_linear(pixels)


def render_looks(
    scene_path: Path, frame: int, overrides: dict, keep: Path | None = None
) -> list[BubbleLook]:
    """The looks of a frame's bubbles, rendered into `keep` (else a temporary folder)."""
    scene = load_scene(scene_path)
    with tempfile.TemporaryDirectory() as temporary:
        folder = str(keep / scene_path.stem) if keep is not None else temporary
        scene = with_overrides(
            scene,
            {
                "output.directory": folder,
                "output.formats": ["exr", "png"],
                "output.meshes": False,
                **overrides,
            },
        )
        list(run(scene, [frame], "all", "llvm_ad_rgb", True))
        paths = frame_paths(scene, frame)
        return measure(read_picture(paths["png"]), _exr_pixels(paths["exr"])[..., 3])


def streak_variation(beauty: np.ndarray, coverage: np.ndarray) -> list[float]:
    """Each bubble's coefficient of variation along its brightest line (``--streaks``).

    Parameters
    ----------
    beauty : (h, w, 3) float
        Linear.
    coverage : (h, w) float
    """
    labels, _ = ndimage.label(coverage > 0.05)
    luminance = _luminance(beauty)
    variations = []
    for index, where in enumerate(ndimage.find_objects(labels), start=1):
        mine = labels[where] == index
        widths = (coverage[where] * mine).sum(axis=1)
        rows = widths >= 0.25 * widths.max()
        if rows.sum() < 4:
            continue
        line = np.where(mine, luminance[where], 0.0).max(axis=1)[rows]
        trend = ndimage.uniform_filter1d(line, STREAK_SMOOTHING, mode="nearest")
        variations.append(float((line - trend).std() / max(line.mean(), 1e-9)))
    return variations


def render_streaks(scene_path: Path, frame: int, overrides: dict) -> float:
    """The median `streak_variation` of a frame's bubbles, rendered with `overrides`."""
    scene = with_overrides(load_scene(scene_path), overrides)
    with tempfile.TemporaryDirectory() as folder:
        scene = with_overrides(
            scene,
            {"output.directory": folder, "output.formats": ["exr"], "output.meshes": False},
        )
        list(run(scene, [frame], "all", "llvm_ad_rgb", True))
        pixels = _exr_pixels(frame_paths(scene, frame)["exr"])
    return statistics.median(streak_variation(pixels[..., :3], pixels[..., 3]))


def _exr_pixels(path: Path) -> np.ndarray:
    """(h, w, 4) linear RGBA of an EXR over its whole display window."""
    buffer = oiio.ImageBuf(str(path))
    spec = buffer.spec()
    pixels = np.zeros((spec.full_height, spec.full_width, 4), np.float32)
    window = np.s_[spec.y : spec.y + spec.height, spec.x : spec.x + spec.width]
    pixels[window] = buffer.get_pixels(oiio.FLOAT)[..., :4]
    return pixels


def summary(looks: list[BubbleLook]) -> dict[str, float]:
    return {
        "whiteness": statistics.median(look.whiteness for look in looks),
        "hue shift": statistics.median(look.hue_shift for look in looks),
        "peak/bg": statistics.median(look.peak for look in looks),
        "mean/bg": statistics.median(look.mean for look in looks),
    }


def _row(name: str, count: int, figures: dict[str, float]) -> str:
    cells = []
    for key, value in figures.items():
        low, high = PHOTO_RANGE[key]
        mark = " " if low <= value <= high else "!"
        cells.append(f"{value:9.2f}{mark}")
    return f"{name:34s} {count:5d} " + " ".join(cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("shots", nargs="*", help="SCENE.yaml:FRAME (scenes/ relative)")
    parser.add_argument("--photo", action="append", default=[], help="a real photograph")
    parser.add_argument("--set", action="append", default=[], help="KEY=VALUE for every scene")
    parser.add_argument("--keep", type=Path, help="render into this folder and keep the frames")
    parser.add_argument("--streaks", action="store_true", help="streak continuity instead")
    arguments = parser.parse_args()
    overrides = {}
    for item in arguments.set:
        key, _, value = item.partition("=")
        from bubble_render.scene_file import parse_value

        overrides[key] = parse_value(value)
    shots = [
        (scene, int(frame))
        for scene, _, frame in (shot.rpartition(":") for shot in arguments.shots)
    ] or [(scene, frame) for scene in SCENES for frame in FRAMES]

    if arguments.streaks:
        print(
            f"{'frame':34s} {'blurred':>8s} {'states':>8s} {'sharp':>8s} {'ratio':>6s} "
            "(ratio: blurred over sharp, target at most 1.5)"
        )
        for scene, frame in shots:
            path = ROOT / "scenes" / scene
            blurred = render_streaks(path, frame, overrides)
            states = float("nan")
            if hasattr(sequence, "state_spread"):  # samples at their states' times only
                spread, sequence.state_spread = sequence.state_spread, lambda *_: 0.0
                render_loop.KEPT.clear()  # a renderer made with the spread is kept between runs
                try:
                    states = render_streaks(path, frame, overrides)
                finally:
                    sequence.state_spread = spread
                    render_loop.KEPT.clear()
            sharp = render_streaks(path, frame, {**overrides, "render.motion_blur.shutter": 0.0})
            name = f"{scene}:{frame}"
            print(f"{name:34s} {blurred:8.3f} {states:8.3f} {sharp:8.3f} {blurred / sharp:6.2f}")
        return
    header = " ".join(f"{key:>10s}" for key in PHOTO_RANGE)
    print(f"{'image':34s} {'count':>5s} {header}")
    print(
        f"{'real photographs (range)':34s} {'':5s} "
        + " ".join(f"{low:4.2f}-{high:<5.2f}" for low, high in PHOTO_RANGE.values())
    )
    for photo in arguments.photo:
        looks = measure(read_picture(Path(photo)), photo_coverage(read_picture(Path(photo))))
        if looks:
            print(_row(Path(photo).name, len(looks), summary(looks)))
        else:
            print(f"{Path(photo).name:34s} no bubbles found")
    for scene, frame in shots:
        looks = render_looks(ROOT / "scenes" / scene, frame, overrides, arguments.keep)
        print(_row(f"{scene}:{frame}", len(looks), summary(looks)), flush=True)
    print("! outside the photographs' range")


if __name__ == "__main__":
    sys.exit(main())
