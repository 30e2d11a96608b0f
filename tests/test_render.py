"""Low-spp CPU smoke renders through the pipeline, in every variant this machine has."""

import numpy as np
import OpenImageIO as oiio
import pytest

from bubble_render.pipeline import frame_paths, run
from bubble_render.render.images import linear_to_srgb, over, read_image, srgb_to_linear
from bubble_render.scene import load_scene


def _asymmetric_plate(path, width=64, height=40):
    """Left-to-right red ramp, top-to-bottom green ramp: any flip or shift shows."""
    v, u = np.meshgrid(np.linspace(0, 1, height), np.linspace(0, 1, width), indexing="ij")
    pixels = np.stack([u, v, 0.3 + 0.4 * u * v], axis=-1)
    buffer = oiio.ImageBuf(np.round(pixels * 255).astype(np.uint8))
    assert buffer.write(str(path))
    return srgb_to_linear(np.round(pixels * 255) / 255)


@pytest.fixture
def rendered(write_scene, tmp_path, variant):
    plate = _asymmetric_plate(tmp_path / "plate.png")
    from conftest import TINY_SCENE

    scene = load_scene(
        write_scene(TINY_SCENE.replace("  spp: 4\n", "  spp: 4\n  background: plate.png\n"))
    )
    done = list(run(scene, [1, 3], "all", variant))
    return scene, plate, done


def _read(path):
    buffer = oiio.ImageBuf(str(path))
    return buffer.spec(), buffer.get_pixels(oiio.FLOAT)


def test_smoke_render_writes_exr_png_and_meshes(rendered):
    scene, _, done = rendered
    assert [d.frame for d in done] == [1, 3]
    for frame in (1, 3):
        paths = frame_paths(scene, frame)
        assert all(path.is_file() for path in paths.values()), paths
        spec, element = _read(paths["exr"])
        assert list(spec.channelnames) == ["R", "G", "B", "A"]
        assert spec.format == oiio.HALF
        assert spec.get_string_attribute("compression") == "zip"
        assert spec.get_int_attribute("bubble_render:frame") == frame
        assert np.isfinite(element).all()
        assert paths["exr"].name == f"bubbles.{frame:04d}.exr"
    assert not list(paths["exr"].parent.glob(".*partial*"))


def test_plate_shows_unchanged_away_from_bubbles_and_changed_through_them(rendered):
    scene, plate, _ = rendered
    paths = frame_paths(scene, 1)
    _, element = _read(paths["exr"])
    composite, _ = read_image(paths["png"])
    alpha = element[..., 3]
    # Corners are far from both bubbles: coverage 0 and the plate itself.
    for row, col in [(1, 1), (1, 62), (38, 1), (38, 62), (2, 32)]:
        assert alpha[row, col] == 0
        np.testing.assert_allclose(
            composite[row, col], linear_to_srgb(plate[row, col]), atol=1 / 255
        )
    # The centre of the left bubble (x = -0.8 at z = 0 seen from z = 8, fov 40): fully covered,
    # and the plate seen through it is shrunk, so it differs from the plate behind that pixel.
    row, col = 20, 23
    assert alpha[row, col] == pytest.approx(1.0)
    assert np.abs(composite[row, col] - linear_to_srgb(plate[row, col])).max() > 0.02
    covered = alpha > 0
    assert 0.05 < covered.mean() < 0.5


def test_exr_over_plate_gives_the_png(rendered):
    scene, plate, _ = rendered
    paths = frame_paths(scene, 3)
    _, element = _read(paths["exr"])
    composite, _ = read_image(paths["png"])
    np.testing.assert_allclose(
        np.clip(linear_to_srgb(over(element, plate)), 0, 1),
        composite,
        atol=1.5 / 255,
        err_msg="the EXR is half float and the PNG 8-bit, clipped at 1",
    )
