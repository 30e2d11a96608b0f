"""Render the README's contact sheets: four frames of each showcased scene, 2 x 2 at 480x270,
into ``docs/NAME-contact-sheet.png``.

Run by hand from the repository root after a showcased scene or the renderer's look changes:
``.venv/bin/python docs/make_contact_sheets.py [NAME ...]`` (a few minutes on 2 cores). Each
scene renders as shipped (its resolution, samples and shutter) into a temporary folder; the
sheet is its PNG frames, shrunk in linear light, in reading order.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from bubble_render.output import frame_paths
from bubble_render.pipeline import run
from bubble_render.render.images import linear_to_srgb, srgb_to_linear
from bubble_render.render.variant import choose_variant
from bubble_render.scene_file import load_scene, with_overrides

ROOT = Path(__file__).resolve().parents[1]
#: each showcased scene and the frames its sheet shows, as the README's captions name them
SHEETS = {
    "realistic-lake": (8, 20, 32, 44),
    "stream-airstone": (24, 48, 72, 96),
    "sunlit-pool": (8, 20, 32, 44),
    "default": (1, 12, 26, 48),
    "crowd-10k": (1, 16, 32, 48),
    "tracked-reef": (6, 12, 18, 24),
    "leak-overhang": (24, 48, 72, 96),
    "diver-mask": (12, 30, 48, 72),
}
TILE = (480, 270)


def contact_sheet(name: str, frames: tuple[int, ...], variant: str) -> np.ndarray:
    """(540, 960, 3) sRGB values: the four frames, each shrunk to `TILE`."""
    scene = load_scene(ROOT / "scenes" / f"{name}.yaml")
    tiles = []
    with tempfile.TemporaryDirectory() as folder:
        scene = with_overrides(
            scene, {"output.directory": folder, "output.formats": ["png"], "output.meshes": False}
        )
        list(run(scene, list(frames), "all", variant, True))
        for frame in frames:
            shown = oiio.ImageBuf(str(frame_paths(scene, frame)["png"])).get_pixels(oiio.FLOAT)
            linear = oiio.ImageBuf(np.ascontiguousarray(srgb_to_linear(shown[..., :3])))
            roi = oiio.ROI(0, TILE[0], 0, TILE[1], 0, 1, 0, 3)
            small = oiio.ImageBufAlgo.resize(linear, filtername="box", roi=roi)
            tiles.append(linear_to_srgb(small.get_pixels(oiio.FLOAT)))
    top, bottom = np.hstack(tiles[:2]), np.hstack(tiles[2:])
    return np.vstack([top, bottom])


def main(names: list[str]) -> None:
    variant = choose_variant("auto").variant
    for name in names or list(SHEETS):
        sheet = contact_sheet(name, SHEETS[name], variant)
        height, width = sheet.shape[:2]
        buffer = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, oiio.UINT8))
        buffer.set_pixels(
            oiio.ROI(0, width, 0, height, 0, 1, 0, 3),
            np.round(np.clip(sheet, 0, 1) * 255).astype(np.uint8),
        )
        path = ROOT / "docs" / f"{name}-contact-sheet.png"
        if not buffer.write(str(path)):
            raise SystemExit(f"cannot write {path}: {buffer.geterror()}")
        print(path, flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
