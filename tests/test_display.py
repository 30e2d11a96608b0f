"""How the PNG shows the scene-linear render: a shoulder in realistic mode, the plain curve by
name, and a plate that shows as it was either way.

A display transform with a shoulder keeps highlights apart that a clip at 1 makes one flat
value; an 8-bit plate is display-referred footage, so it is linearised through the inverse of
the PNG's own transform and comes back out of the PNG as it went in.
"""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
import pytest
from conftest import scene_file

from bubble_render.output import frame_paths
from bubble_render.pipeline import run
from bubble_render.render.colour import colour_space
from bubble_render.render.images import display_to_linear, read_exr, read_image, write_png
from bubble_render.scene_file import load_scene

ACES = ("sRGB - Display", "ACES 2.0 - SDR 100 nits (Rec.709)")

SCENE = """
    version: 1
    seed: 2
    frames: {count: 1}
    bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
    simulation: {mode: MODE}
    render:
      resolution: [64, 40]
      spp: 8
      background: plate.png
      camera: {fov: 40, position: [0, 0, 0.04], target: [0, 0, 0]}
      motion_blur: {shutter: 0}
    output: {directory: OUT, formats: [exr, png], meshes: false}
"""


def _png(path) -> np.ndarray:
    return oiio.ImageBuf(str(path)).get_pixels(oiio.UINT8)[..., :3].astype(int)


def _shown(image: np.ndarray) -> np.ndarray:
    """(h, w, 3) the 8-bit values of linear Rec.709 `image` through ACES, the image whole."""
    every = oiio.ImageBufAlgo.ociodisplay(
        oiio.ImageBuf(image), *ACES, colour_space("rec709")
    ).get_pixels(oiio.FLOAT)[..., :3]
    return np.round(np.clip(every, 0.0, 1.0) * 255.0).astype(int)


def _counting_ocio(monkeypatch) -> list[int]:
    """The pixels of each image OpenColorIO encodes from now on, in the list returned."""
    from bubble_render.render import images

    encoded: list[int] = []
    ociodisplay = images._ociodisplay
    monkeypatch.setattr(
        images,
        "_ociodisplay",
        lambda image, *args: (
            encoded.append(image.shape[0] * image.shape[1]) or ociodisplay(image, *args)
        ),
    )
    return encoded


@pytest.mark.parametrize(
    ("mode", "display", "expected"),
    [
        ("realistic", None, ACES),
        ("paper", None, None),
        ("realistic", "clip", None),
    ],
)
def test_the_png_transform_follows_the_mode_and_gives_way_to_the_scene(
    tmp_path, mode, display, expected
):
    text = SCENE.replace("MODE", mode).replace("background: plate.png", "max_depth: 16")
    if display is not None:
        text = text.replace("meshes: false}", f"meshes: false, display: {display}}}")
    assert load_scene(scene_file(tmp_path, text)).display_transform == expected


def test_a_shoulder_keeps_apart_the_highlights_a_clip_flattens(tmp_path):
    greys = np.array([0.5, 1.0, 2.0, 4.0, 8.0], dtype=np.float32)
    ramp = np.repeat(greys[None, :, None], 3, axis=2)
    write_png(tmp_path / "aces.png", ramp, None, *ACES)
    write_png(tmp_path / "clip.png", ramp)
    shoulder, clipped = _png(tmp_path / "aces.png")[0, :, 1], _png(tmp_path / "clip.png")[0, :, 1]
    assert (clipped[1:] == 255).all()  # everything from 1 up is one flat white
    assert np.all(np.diff(shoulder) > 0)  # each stop brighter than the last
    assert (shoulder[:4] < 255).all()  # up to 4 times the diffuse white, not yet clipped


def test_a_bright_tinted_highlight_rolls_off_towards_white_not_a_flat_tint(tmp_path):
    # a highlight brighter than 1 in every channel, green-tinted by the water
    highlight = np.array([[[3.0, 4.5, 3.2], [12.0, 18.0, 12.8]]], dtype=np.float32)
    write_png(tmp_path / "aces.png", highlight, None, *ACES)
    write_png(tmp_path / "clip.png", highlight)
    assert (_png(tmp_path / "clip.png") == 255).all()  # both flattened to the same white
    shown = _png(tmp_path / "aces.png")[0]
    assert shown[0, 1] < 255 and shown[0].min() < shown[1].min()  # brighter is whiter
    assert shown[1].max() - shown[1].min() <= shown[0].max() - shown[0].min()


@pytest.mark.parametrize("mode", ["realistic", "paper"])
def test_the_plate_comes_out_of_the_png_as_it_went_in(tmp_path, mode):
    rows, columns = np.mgrid[0:40, 0:64]
    plate = np.dstack([columns * 4, rows * 6, 255 - columns * 3]).astype(np.uint8)
    buffer = oiio.ImageBuf(oiio.ImageSpec(64, 40, 3, oiio.UINT8))
    buffer.set_pixels(oiio.ROI(0, 64, 0, 40, 0, 1, 0, 3), plate)
    assert buffer.write(str(tmp_path / "plate.png"))
    scene = load_scene(scene_file(tmp_path, SCENE.replace("MODE", mode)))
    list(run(scene, [1], "all", "llvm_ad_rgb"))
    paths = frame_paths(scene, 1)
    alpha = read_exr(paths["exr"])[1]["A"]
    away = alpha == 0
    assert away.mean() > 0.5
    difference = np.abs(_png(paths["png"])[away] - plate[away].astype(int))
    assert difference.max() <= 1  # the 8-bit round trip, at most one code value


@pytest.mark.parametrize("depth", [oiio.UINT8, oiio.UINT16])
def test_a_plate_is_linearised_as_the_inverse_transform_takes_each_pixel(tmp_path, depth, rng):
    # the plate's colours are each taken once and spread back: the same as the transform of
    # every pixel, from an 8-bit file (few colours, many pixels each) or a 16-bit one; more
    # colours than a row of OpenColorIO's image holds
    top = 255 if depth == oiio.UINT8 else 65535
    codes = rng.integers(0, top + 1, size=(60, 40, 3))
    codes[:20] = codes[20:40]  # colours many pixels share
    codes[40:] = codes[20:40, :, [1, 0, 2]]  # and colours of the same channels in other orders
    buffer = oiio.ImageBuf(oiio.ImageSpec(40, 60, 3, depth))
    buffer.set_pixels(oiio.ROI(0, 40, 0, 60, 0, 1, 0, 3), codes.astype(np.float32) / top)
    assert buffer.write(str(tmp_path / "plate.png"))
    encoded, linear = read_image(tmp_path / "plate.png")
    assert not linear
    every = oiio.ImageBufAlgo.ociodisplay(
        oiio.ImageBuf(encoded), *ACES, colour_space("rec709"), inverse=True
    ).get_pixels(oiio.FLOAT)[..., :3]
    np.testing.assert_array_equal(display_to_linear(encoded, ACES), every)


# the 16-bit keys of a NaN, which no plate file holds (the scene check refuses it), are any number
@pytest.mark.filterwarnings("ignore:invalid value encountered in cast:RuntimeWarning")
def test_values_only_alike_an_8_bit_files_are_linearised_as_the_whole_image_is():
    # codes of an 8-bit file but for a NaN and a -0.0, which no code gives: the 8-bit shortcut
    # must not take them for code 0 (black)
    codes = np.arange(60 * 3).reshape(20, 3, 3) % 256
    encoded = codes.astype(np.float32) * np.float32(1 / 255)
    encoded[2, 1, 2], encoded[5, 0, 0] = np.nan, -0.0
    every = oiio.ImageBufAlgo.ociodisplay(
        oiio.ImageBuf(encoded), *ACES, colour_space("rec709"), inverse=True
    ).get_pixels(oiio.FLOAT)[..., :3]
    linear = display_to_linear(encoded, ACES)
    np.testing.assert_array_equal(linear.view(np.uint32), every.view(np.uint32))


@pytest.mark.parametrize("plate_kind", ["few colours", "keys that clash", "resampled"])
def test_the_png_shows_each_pixel_as_the_transform_of_the_whole_image_does(
    tmp_path, rng, plate_kind, monkeypatch
):
    # a composite: a plate of eight colours over most of the frame, a bubble's own colours,
    # encoded a colour at a time. With every key made to clash (the third channel left out
    # of the keys, and colours alike but for it), or a plate resampled to the frame (every
    # pixel its own colour, told from a sample before any pixel is keyed), the image must go
    # through OpenColorIO whole
    from bubble_render.render import images

    plate = rng.random((8, 3)).astype(np.float32)[rng.integers(0, 8, size=(30, 40))]
    if plate_kind == "resampled":
        plate = rng.random((30, 40, 3)).astype(np.float32)
    plate[10:20, 15:25] = 4.0 * rng.random((10, 10, 3)).astype(np.float32)
    if plate_kind == "keys that clash":
        plate[:, :, 2] = rng.random((30, 40)).astype(np.float32)
        monkeypatch.setattr(images, "KEY_MIX", 0)
    keyed: list[int] = []
    each_colour_once = images._each_colour_once
    monkeypatch.setattr(
        images,
        "_each_colour_once",
        lambda pixels, *args, **kwargs: (
            keyed.append(pixels.size // 3) or each_colour_once(pixels, *args, **kwargs)
        ),
    )
    encoded = _counting_ocio(monkeypatch)
    write_png(tmp_path / "composite.png", plate, None, *ACES)
    assert encoded == [8 + 10 * 10 if plate_kind == "few colours" else 30 * 40]
    assert keyed == ([] if plate_kind == "resampled" else [30 * 40])
    np.testing.assert_array_equal(_png(tmp_path / "composite.png"), _shown(plate))


def test_a_still_plates_encoding_is_made_once_and_shows_each_frame_as_the_whole_image_does(
    tmp_path, rng, monkeypatch
):
    # frames over one resampled plate (every pixel its own colour) with an overscan: the first
    # PNG encodes the plate's frame once, each then encodes only the pixels a bubble covers,
    # and every one is the transform of its whole image. A plate pixel of -0.0 comes
    # out of `over` as +0.0, not the plate's bits: it goes through OpenColorIO as its own
    from bubble_render.render import images

    margin = 2
    plate = rng.random((30 + 2 * margin, 40 + 2 * margin, 3)).astype(np.float32)
    plate[margin + 3, margin + 5] = -0.0
    encoded = _counting_ocio(monkeypatch)
    backdrop = images.StillBackdrop()
    # the plate, its copy (a moving camera's canvas, laid out anew: the same bits) and another
    other = plate.copy()
    other[0, 0] += 0.25
    plates = [plate, plate, plate.copy(), other]
    for frame, (top, left) in enumerate([(8, 10), (15, 22), (4, 4), (20, 30)]):
        canvas = plates[frame]
        element = np.zeros((30, 40, 4), dtype=np.float32)
        element[top : top + 6, left : left + 6] = 0.3 + rng.random((6, 6, 4)).astype(np.float32)
        composite = images.over(element, canvas[margin:-margin, margin:-margin])
        path = tmp_path / f"frame{frame}.png"
        write_png(
            path, composite, None, *ACES, "rec709", backdrop.of(canvas, margin, *ACES, "rec709")
        )
        np.testing.assert_array_equal(_png(path), _shown(composite))
    # the plate's frame, then each frame's 36 covered pixels and the -0.0 one (a row of 37);
    # the other plate's frame anew (the pixel changed lies in the overscan: still encoded anew)
    assert encoded == [30 * 40, 37, 37, 37, 30 * 40, 37]


SEQUENCE = """
    version: 1
    frames: {count: 2}
    bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
    simulation: {mode: realistic}
    render:
      resolution: [64, 40]
      overscan: 2
      background: plates/shot.####.png
      camera: {fov: 40, position: [0, 0, 0.04], target: [0, 0, 0]}
    output: {directory: OUT, colorspace: acescg}
"""


@pytest.mark.parametrize("size", [(64, 40), (80, 50)])
def test_a_plate_sequences_8_bit_frame_brings_its_display_encoding_made_from_its_colours(
    tmp_path, rng, size
):
    # an 8-bit plate at the render's size: its few colours, each through the transforms once,
    # give the plate's frame as the PNG's display transform shows it (in ACEScg, past an
    # overscan), bit for bit as the transform of the frame whole; a plate resampled to the
    # render's size has no such colours, and the PNG encodes it itself
    from bubble_render.render.camera import camera_at
    from bubble_render.render.shot import Shot

    (tmp_path / "plates").mkdir()
    width, height = size
    for frame in (1, 2):
        codes = rng.integers(0, 256, size=(8, 3))[rng.integers(0, 8, size=(height, width))]
        buffer = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, oiio.UINT8))
        buffer.set_pixels(oiio.ROI(0, width, 0, height, 0, 1, 0, 3), codes.astype(np.uint8))
        assert buffer.write(str(tmp_path / f"plates/shot.{frame:04d}.png"))
    scene = load_scene(scene_file(tmp_path, SEQUENCE))
    inputs = Shot(scene, {frame: camera_at(scene, frame) for frame in (1, 2)}).inputs(2)
    if size != (64, 40):
        assert inputs.shown is None
        return
    frame_plate = inputs.plate[2:-2, 2:-2]
    every = oiio.ImageBufAlgo.ociodisplay(
        oiio.ImageBuf(np.ascontiguousarray(frame_plate)), *ACES, colour_space("acescg")
    ).get_pixels(oiio.FLOAT)[..., :3]
    assert inputs.shown is not None
    np.testing.assert_array_equal(inputs.shown.view(np.uint32), every.view(np.uint32))


def test_a_plate_sequences_pngs_encode_only_the_bubbles_pixels(tmp_path, rng, monkeypatch):
    # a run over 8-bit plates at the render's size hands each frame's plate encoding to its
    # PNG: OpenColorIO never sees the plate's whole frame, and the plate shows as it was
    from bubble_render.render import images

    (tmp_path / "plates").mkdir()
    codes = {}
    for frame in (1, 2):
        codes[frame] = rng.integers(0, 256, size=(40, 64, 3)).astype(np.uint8)  # every pixel
        buffer = oiio.ImageBuf(oiio.ImageSpec(64, 40, 3, oiio.UINT8))
        buffer.set_pixels(oiio.ROI(0, 64, 0, 40, 0, 1, 0, 3), codes[frame])
        assert buffer.write(str(tmp_path / f"plates/shot.{frame:04d}.png"))
    text = SEQUENCE.replace(
        "      overscan: 2\n", "      spp: 8\n      motion_blur: {shutter: 0}\n"
    )
    scene = load_scene(scene_file(tmp_path, text))
    encoded_shapes = []
    display_encoded = images._display_encoded
    monkeypatch.setattr(
        images,
        "_display_encoded",
        lambda colour, *args: (
            encoded_shapes.append(colour.shape[:2]) or display_encoded(colour, *args)
        ),
    )
    list(run(scene, [1, 2], "all", "llvm_ad_rgb"))
    assert encoded_shapes and (40, 64) not in encoded_shapes
    for frame in (1, 2):
        paths = frame_paths(scene, frame)
        away = read_exr(paths["exr"])[1]["A"] == 0
        assert away.mean() > 0.5
        # the plate's own pixels, through ACEScg and back: at most one code value off
        difference = np.abs(_png(paths["png"])[away] - codes[frame][away].astype(int))
        assert difference.max() <= 1


@pytest.mark.parametrize("kind", ["a FIFO", "a directory"])
def test_an_ocio_that_names_no_config_is_one_line_not_a_hang(tmp_path, kind):
    """OpenColorIO would wait on a FIFO for ever (``validate`` too); a folder is no config."""
    import os
    import subprocess
    import sys

    named = tmp_path / "config.ocio"
    if kind == "a FIFO":
        os.mkfifo(named)
    else:
        named.mkdir()
    scene = tmp_path / "scene.yaml"
    scene.write_text("version: 1\nbubbles: {placed: [{center: [0, 0], radius: 0.5}]}\n")
    done = subprocess.run(
        [sys.executable, "-m", "bubble_render.cli", "validate", str(scene)],
        capture_output=True,
        text=True,
        env={**os.environ, "OCIO": str(named)},
        timeout=60,  # a watchdog, not a measure: the unfixed run never returns
    )
    assert done.returncode == 2
    assert done.stderr.strip().endswith(f"which is not an OpenColorIO config: {kind}")
