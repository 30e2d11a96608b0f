"""The gallery of shipped scenes stays in step with scenes/: a page entry and a picture each."""

from __future__ import annotations

import runpy
from pathlib import Path

import OpenImageIO as oiio

ROOT = Path(__file__).resolve().parents[1]
MAKER = runpy.run_path(str(ROOT / "docs" / "make_gallery.py"))


def test_the_gallery_page_lists_every_shipped_scene():
    assert (ROOT / "docs" / "gallery.md").read_text() == MAKER["gallery_page"](), (
        "docs/gallery.md is out of date: run .venv/bin/python docs/make_gallery.py"
    )


def test_every_shipped_scene_has_its_picture():
    for path in sorted((ROOT / "scenes").rglob("*.yaml")):
        picture = ROOT / "docs" / "gallery" / f"{MAKER['picture_name'](path)}.png"
        assert picture.is_file(), f"{picture.name}: run .venv/bin/python docs/make_gallery.py"
        assert oiio.ImageInput.open(str(picture)).spec().width == 320
