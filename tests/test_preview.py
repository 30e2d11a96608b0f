"""Previews of a render (``--stage preview``): a movie browsers play, a contact sheet, and a
review page that loads in a real headless Chromium with no console message."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import av
import numpy as np
import OpenImageIO as oiio
import pytest

from bubble_render.cli import run
from bubble_render.render.preview import contact_sheet, spread

SCENE = """\
version: 1
seed: 5
frames: {count: 10, fps: 12}
bubbles:
  placed:
    - {center: [-0.8, 0.0], radius: 0.6}
    - {center: [0.9, 0.1], radius: 0.5}
render:
  resolution: [66, 40]
  spp: 2
  max_depth: 8
  camera: {fov: 40, position: [0, 0, 8], target: [0, 0, 0]}
output:
  directory: OUT
"""


@pytest.fixture(scope="module")
def reviewed(tmp_path_factory) -> Path:
    """The output folder of a 6-frame render of SCENE and its preview (made once)."""
    folder = tmp_path_factory.mktemp("preview")
    scene = folder / "scene.yaml"
    scene.write_text(SCENE.replace("OUT", str(folder / "out")))
    assert run([str(scene), "--frames", "1-6"]) == 0
    assert run([str(scene), "--stage", "preview"]) == 0
    return folder / "out"


def test_the_movie_is_h264_yuv420p_of_the_rendered_frames(reviewed):
    with av.open(str(reviewed / "preview" / "movie.mp4")) as movie:
        stream = movie.streams.video[0]
        assert stream.codec_context.name == "h264" and stream.codec_context.pix_fmt == "yuv420p"
        assert float(stream.average_rate) == 12.0
        frames = [frame.to_ndarray(format="rgb24") for frame in movie.decode(stream)]
    assert len(frames) == 6  # the frames rendered, not the ten of the sequence
    assert frames[0].shape == (40, 66, 3)
    png = oiio.ImageBuf(str(reviewed / "bubbles.0003.png")).get_pixels(oiio.UINT8)[..., :3]
    assert np.abs(frames[2].astype(int) - png.astype(int)).mean() < 4  # the frame, encoded


def test_the_contact_sheet_holds_the_frames_at_half_size(reviewed):
    sheet = oiio.ImageBuf(str(reviewed / "preview" / "contact-sheet.png"))
    assert (sheet.spec().width, sheet.spec().height) == (4 * 33, 2 * 20)
    frames = [np.full((40, 66, 3), value, np.float32) for value in (0.1, 0.5, 0.9)]
    built = contact_sheet(frames, columns=2)
    assert built.shape == (40, 66, 3) and built[25, 40].sum() == 0  # a short row: black
    assert spread(list(range(1, 49)), 4) == [1, 17, 32, 48]


def test_the_page_lists_every_frames_header_and_timing(reviewed):
    page = (reviewed / "preview" / "index.html").read_text()
    assert page.count("<details>") == 6 and "bubble_render:sceneHash" in page
    assert re.search(r'<script id="timings" type="application/json">\{"1": [0-9.]+', page)
    assert page.count("<rect") == 6


def test_the_page_plays_in_headless_chromium_with_no_console_message(reviewed):
    chromium = shutil.which("chromium")
    assert chromium, "setup.sh --dev installs Debian's chromium for this test"
    page = (reviewed / "preview" / "index.html").resolve().as_uri()
    shown = subprocess.run(
        [
            chromium,
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--autoplay-policy=no-user-gesture-required",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=8000",
            "--dump-dom",
            page,
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert '<body data-movie="playing">' in shown.stdout
    messages = [line for line in shown.stderr.splitlines() if ":CONSOLE" in line]
    assert messages == []
