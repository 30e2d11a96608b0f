"""Make ``scenes/plates/sunlit-pool.jpg``: the far wall of a sunlit pool seen through a few
metres of clear water, for ``scenes/sunlit-pool.yaml``.

Run by hand from the repository root: ``.venv/bin/python docs/make_pool_plate.py``. Pure numpy
with a fixed seed, so it makes the same pixels everywhere: square tiles with grout between them
and a dark lane line, the dancing net of caustics a wavy surface focuses onto them (brightest
near the surface), and the water's own blue, which veils the wall more with depth. The plate is
dedicated to the public domain (CC0 1.0), as the other generated plates are.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenImageIO as oiio

ROOT = Path(__file__).resolve().parents[1]
WIDTH, HEIGHT = 960, 540
#: the wall's height in view, metres; tiles of 12.5 cm
VIEW_HEIGHT, TILE = 1.6, 0.125
#: the plate's mean luminance as its sRGB values decode: exposed as a camera's reflected-light
#: meter exposes a scene, to about 12 % (its mid-grey). The wall as lit here averages 39 %,
#: 1.7 stops over: against it the display's shoulder held the bubbles' mean at 1.2 times the
#: water's
MEAN_LUMINANCE = 0.12
#: Rec.709 luminance weights
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


def pool_plate(width: int = WIDTH, height: int = HEIGHT) -> np.ndarray:
    """(height, width, 3) sRGB-encoded values in 0-1."""
    rng = np.random.default_rng(20261224)
    rows, columns = np.mgrid[0:height, 0:width].astype(np.float64)
    y = (1.0 - rows / height) * VIEW_HEIGHT  # metres up the wall from the view's bottom
    x = (columns - width / 2) / height * VIEW_HEIGHT
    # tiles: pale blue-white, grout lines a little darker, a dark blue lane line off to the
    # left: right behind the exhale, a stripe narrower than the bubbles' surroundings showed
    # through them bluer than the water around them (their hue shift +1 degree)
    grout = np.maximum(np.abs(((x / TILE) % 1.0) - 0.5), np.abs(((y / TILE) % 1.0) - 0.5))
    tile = np.where(grout > 0.455, 0.62, 1.0)[..., None] * np.array([0.80, 0.90, 0.94])
    lane = np.abs(x + 0.9) < 0.11
    tile[lane] *= np.array([0.25, 0.35, 0.65])
    tile *= 1.0 + 0.04 * rng.standard_normal((height, width, 1))
    # caustics: bright ridges where a sum of warped waves crosses zero
    warp = 0.6 * np.sin(2.3 * x + 1.1 * y) + 0.5 * np.sin(1.7 * y - 2.9 * x)
    waves = (
        np.sin(23.0 * x + 7.0 * warp)
        + np.sin(19.0 * y + 5.0 * np.sin(3.0 * x))
        + np.sin(17.0 * (x + y) + 6.0 * warp)
    )
    caustics = np.exp(-((waves / 0.28) ** 2)) * (0.35 + 0.65 * y / VIEW_HEIGHT)
    lit = tile * (0.55 + 0.9 * caustics[..., None])
    # the water between: its blue veils the wall, more towards the bottom (farther, deeper)
    water = np.array([0.10, 0.48, 0.66]) * (0.75 + 0.35 * y / VIEW_HEIGHT)[..., None]
    veil = (0.55 + 0.2 * (1.0 - y / VIEW_HEIGHT))[..., None]
    linear = (1.0 - veil) * lit * np.array([0.55, 0.85, 1.0]) + veil * water
    linear *= MEAN_LUMINANCE / float(np.mean(linear @ LUMINANCE))
    encoded = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    return np.clip(encoded, 0.0, 1.0)


def main() -> None:
    pixels = np.round(pool_plate() * 255.0).astype(np.uint8)
    spec = oiio.ImageSpec(WIDTH, HEIGHT, 3, oiio.UINT8)
    spec.attribute("Compression", "jpeg:92")
    buffer = oiio.ImageBuf(spec)
    buffer.set_pixels(oiio.ROI(0, WIDTH, 0, HEIGHT, 0, 1, 0, 3), pixels)
    path = ROOT / "scenes" / "plates" / "sunlit-pool.jpg"
    if not buffer.write(str(path)):
        raise SystemExit(f"cannot write {path}: {buffer.geterror()}")
    print(path)


if __name__ == "__main__":
    main()
