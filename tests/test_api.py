"""The Python API through its public face: the docs page's example runs as written."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

import bubble_render
from bubble_render.render.images import linear_to_srgb

ROOT = Path(__file__).resolve().parents[1]


def test_the_api_names_are_all_there_and_load_lazily():
    assert all(callable(getattr(bubble_render, name)) for name in bubble_render.__all__[1:])
    # importing the package loads none of the stages (a refused command line stays quick)
    code = "import sys, bubble_render; print([m for m in sys.modules if 'bubble_render.' in m])"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert loaded.stdout.strip() == "[]"


def test_the_docs_example_runs(tmp_path, monkeypatch, capsys):
    page = (ROOT / "docs" / "api.md").read_text()
    example = re.search(r"```python\n(.*?)```", page, re.DOTALL)[1]
    assert len(example.strip().splitlines()) <= 12  # the page promises a short one
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    monkeypatch.chdir(tmp_path)
    exec(compile(example, "docs/api.md", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == "1 7 bubbles" and len(printed) == 48 + 3
    assert printed[-2] == "frame 24 -> renders/default/bubbles.0024.exr"
    assert printed[-1].startswith("(90, 160, 3) composite, ")
    assert (tmp_path / "renders" / "default" / "bubbles.0024.exr").exists()


def _small(tmp_path):
    scene = bubble_render.load_scene(ROOT / "scenes" / "default.yaml")
    return bubble_render.with_overrides(
        scene, {"render": {"resolution": [96, 54], "spp": 4}}, output={"directory": str(tmp_path)}
    )


def test_overrides_nested_or_by_keyword_are_the_dotted_ones(tmp_path):
    scene = bubble_render.load_scene(ROOT / "scenes" / "default.yaml")
    dotted = bubble_render.with_overrides(
        scene, {"render.spp": 4, "render.camera.fov": 30, "seed": 9}
    )
    nested = bubble_render.with_overrides(
        scene, {"render": {"spp": 4, "camera": {"fov": 30}}}, seed=9
    )
    keyword = bubble_render.with_overrides(scene, seed=9, render={"spp": 4, "camera": {"fov": 30}})
    assert dotted == nested == keyword
    # a section's other keys are kept
    assert keyword.render.camera.position == scene.render.camera.position
    assert keyword.render.resolution == scene.render.resolution


def test_refusals_speak_in_python_terms(tmp_path):
    scene = _small(tmp_path)
    with pytest.raises(bubble_render.SceneError) as refused:
        bubble_render.render_frames(scene, frames=[99])
    assert str(refused.value) == "frames: frames 99 are outside 1-48 (frames.count)"
    with pytest.raises(bubble_render.SceneError) as refused:
        bubble_render.with_overrides(scene, render={"spp": 0})
    assert str(refused.value).startswith("overrides: render.spp: ")
    with pytest.raises(bubble_render.SceneError, match=r"^overrides: render\.sppp: unknown key"):
        bubble_render.with_overrides(scene, render={"sppp": 4})
    assert not tmp_path.joinpath("bubbles.0001.exr").exists()


def test_render_frames_renders_when_called_and_the_iterator_when_advanced(tmp_path):
    scene = _small(tmp_path)
    done = bubble_render.render_frames(scene, frames=[1, 2])  # the result is never iterated
    assert [frame.frame for frame in done] == [1, 2]
    assert all(path.is_file() for frame in done for path in frame.paths)
    later = bubble_render.with_overrides(scene, output={"directory": str(tmp_path / "later")})
    frames = bubble_render.render_frames_iter(later, frames=[1, 2])
    assert not (tmp_path / "later" / "bubbles.0001.exr").exists()
    first = next(frames)
    assert first.frame == 1 and first.paths[0].is_file()
    frames.close()
    assert not (tmp_path / "later" / "bubbles.0002.exr").exists()


def test_images_in_memory_are_the_files_pixels_and_write_nothing(tmp_path):
    from bubble_render.render.images import read_exr

    scene = _small(tmp_path / "files")
    (written,) = bubble_render.render_frames(scene, frames=[26])
    header, channels = read_exr(written.paths[0])
    in_memory = bubble_render.with_overrides(scene, output={"directory": str(tmp_path / "memory")})
    (images,) = list(bubble_render.render_images(in_memory, frames=[26]))
    assert not (tmp_path / "memory").exists()  # no folder, no manifest, no simulation file
    assert images.frame == 26 and images.spp == header.get_int_attribute("bubble_render:spp")
    # the EXR keeps the element and the light passes as half floats: 11 significant bits
    element = np.dstack([channels[c] for c in "RGBA"])
    np.testing.assert_allclose(images.element, element, rtol=2**-10, atol=2**-14)
    np.testing.assert_allclose(
        images.passes["reflect.G"], channels["reflect.G"], rtol=2**-10, atol=2**-14
    )
    # the EXR holds the passes over its data window, the bubbles' box, and 0 outside it
    box = np.s_[header.y : header.y + header.height, header.x : header.x + header.width]
    for name in ("Z", "N.Y", "stmap.u", "particleid", "forward.v"):
        np.testing.assert_array_equal(images.passes[name][box], channels[name][box], err_msg=name)
    png = oiio.ImageBuf(str(written.paths[1])).get_pixels(oiio.FLOAT)[..., :3]
    # the PNG: the composite through the plain sRGB curve (paper mode), clipped, 8 bits
    assert np.abs(np.clip(linear_to_srgb(images.composite), 0, 1) - png).max() <= 1 / 255


def test_a_run_left_suspended_does_not_share_its_renderer_with_another(tmp_path, monkeypatch):
    """A run iterated a frame at a time has its next frame rendering while it waits: a second
    run of the same scene in the process renders on a renderer of its own, never on the one
    in use (two renders at once on one Mitsuba scene)."""
    import threading
    import time

    from bubble_render.render.sequence import SequenceRenderer

    rendering: dict[int, int] = {}
    overlaps = []
    lock = threading.Lock()
    render = SequenceRenderer.render

    calls = []

    def watched(self, *args, **kwargs):
        with lock:
            calls.append(id(self))
            rendering[id(self)] = rendering.get(id(self), 0) + 1
            overlaps.append(rendering[id(self)] > 1)
        try:
            if len(calls) == 2:  # the suspended run's frame 2: long enough for the other to come
                time.sleep(2)
            return render(self, *args, **kwargs)
        finally:
            with lock:
                rendering[id(self)] -= 1

    monkeypatch.setattr(SequenceRenderer, "render", watched)
    scene = _small(tmp_path)
    suspended = bubble_render.render_frames_iter(scene, frames=[1, 2, 3])
    next(suspended)  # frame 2 renders in the background now
    (images,) = list(bubble_render.render_images(scene, frames=[5]))
    suspended.close()
    assert images.frame == 5 and overlaps and not any(overlaps)
