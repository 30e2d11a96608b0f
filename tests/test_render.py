"""Low-spp CPU renders, in every variant this machine has, that would catch a wrong picture."""

import numpy as np
import OpenImageIO as oiio
import pytest
from conftest import TINY_SCENE, changed, scene_file

from bubble_render.errors import SceneError
from bubble_render.output import frame_paths
from bubble_render.pipeline import run
from bubble_render.preflight import check_machine
from bubble_render.render.images import (
    linear_to_srgb,
    over,
    read_exr,
    read_image,
    srgb_to_linear,
)
from bubble_render.scene_file import load_scene, parse_scene

WIDTH, HEIGHT = 64, 40


def _write_plate(path, pixels):
    assert oiio.ImageBuf(np.ascontiguousarray(pixels, dtype=np.float32)).write(str(path))


def _asymmetric(width=WIDTH, height=HEIGHT):
    """Left-to-right red ramp, top-to-bottom green ramp: any flip or shift shows."""
    v, u = np.meshgrid(np.linspace(0, 1, height), np.linspace(0, 1, width), indexing="ij")
    return np.stack([u, v, 0.3 + 0.4 * u * v], axis=-1)


def _render(folder, variant, plate=None, frames=(1,), bubbles=None):
    changes = {}
    if plate is not None:
        _write_plate(folder / "plate.exr", plate)
        changes["render.background"] = "plate.exr"
    if bubbles is not None:
        changes["bubbles.placed"] = bubbles
    scene = load_scene(scene_file(folder, changes=changes))
    done = list(run(scene, list(frames), "all", variant))
    return scene, done


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, module_variant):
    """Frames 1 and 3 over an asymmetric plate, rendered once for the module's tests."""
    plate = _asymmetric()
    folder = tmp_path_factory.mktemp("rendered")
    scene, done = _render(folder, module_variant, plate=plate, frames=(1, 3))
    return scene, plate, done


def test_exr_has_premultiplied_rgba_half_and_float_data_layers(rendered):
    scene, _, done = rendered
    assert [d.frame for d in done] == [1, 3]
    paths = frame_paths(scene, 3)
    assert all(path.is_file() for path in paths.values()), paths
    spec, channels = read_exr(paths["exr"])
    base = {"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z", "particleid", "depth.Z"}
    passes = {f"{layer}.{c}" for layer in ("reflect", "transmit") for c in "RGB"}
    passes |= {f"{way}.{axis}" for way in ("forward", "backward", "stmap") for axis in "uv"}
    passes |= {"stmapblur.size"}
    passes |= {f"CryptoObject0{k}.{c}" for k in (0, 1) for c in "RGBA"}
    assert set(spec.channelnames) == base | passes
    formats = dict(zip(spec.channelnames, spec.channelformats, strict=True))
    assert all(formats[c] == oiio.HALF for c in "RGBA")
    assert all(formats[f"{layer}.R"] == oiio.HALF for layer in ("reflect", "transmit"))
    data = ("Z", "N.X", "particleid", "depth.Z", "forward.u", "stmap.v", "CryptoObject01.A")
    assert all(formats[c] == oiio.FLOAT for c in data)
    assert spec.get_string_attribute("compression") == "zip"
    assert spec.get_int_attribute("bubble_render:frame") == 3
    assert spec.get_int_attribute("bubble_render:spp") == 4
    assert len(spec.get_string_attribute("bubble_render:sceneHash")) == 64
    # no wall time nor date in the header: identical frames have identical bytes
    assert spec.getattribute("bubble_render:renderSeconds") is None
    assert spec.getattribute("DateTime") is None
    assert spec.get_string_attribute("bubble_render:version")
    for values in channels.values():
        assert np.isfinite(values).all()
    covered = channels["A"] > 0.99
    ids = channels["particleid"]
    window = np.zeros(ids.shape, dtype=bool)
    window[spec.y : spec.y + spec.height, spec.x : spec.x + spec.width] = True
    # -1 where no bubble covers a pixel of the data window (outside it every channel reads 0)
    assert (ids[window & (channels["A"] == 0)] == -1).all()
    # scalar_rgb takes the layers from one sample a pixel: it may miss at a bubble's very edge
    assert np.isin(ids[covered], [0.0, 1.0]).mean() > 0.97
    assert set(np.unique(ids[covered])) <= {-1.0, 0.0, 1.0}
    normal = np.stack([channels["N.X"], channels["N.Y"], channels["N.Z"]], axis=-1)
    normal = normal[covered & (ids >= 0)]
    np.testing.assert_allclose(np.linalg.norm(normal, axis=-1), 1.0, atol=1e-2)
    assert (normal[:, 2] > 0).mean() > 0.9  # facing the camera (on +z)
    depth = channels["Z"]
    seen = covered & (ids >= 0)
    assert depth[seen].min() > 6.5 and depth[seen].max() < 8.0  # bubbles near z = 0
    # the plate, 6 behind the target, where no bubble covers a pixel of the data window
    assert depth[window & (channels["A"] == 0)].min() > 13.0


def test_plate_shows_unchanged_away_from_bubbles_and_changed_through_them(rendered):
    scene, plate, _ = rendered
    paths = frame_paths(scene, 1)
    _, channels = read_exr(paths["exr"])
    composite, _ = read_image(paths["png"])
    alpha = channels["A"]
    for row, col in [(1, 1), (1, 62), (38, 1), (38, 62), (2, 32)]:
        assert alpha[row, col] == 0
        np.testing.assert_allclose(
            composite[row, col], linear_to_srgb(plate[row, col]), atol=1 / 255
        )
    row, col = 20, 23  # the left bubble's centre (x = -0.8 at z = 0 seen from z = 8, fov 40)
    assert alpha[row, col] == pytest.approx(1.0)
    assert np.abs(composite[row, col] - linear_to_srgb(plate[row, col])).max() > 0.02
    assert 0.05 < (alpha > 0).mean() < 0.5


def test_exr_over_plate_gives_the_png(rendered):
    scene, plate, _ = rendered
    paths = frame_paths(scene, 3)
    _, channels = read_exr(paths["exr"])
    element = np.stack([channels[c] for c in "RGBA"], axis=-1)
    composite, _ = read_image(paths["png"])
    np.testing.assert_allclose(
        np.clip(linear_to_srgb(over(element, plate)), 0, 1),
        composite,
        atol=1.5 / 255,
        err_msg="the EXR is half float and the PNG 8-bit, clipped at 1",
    )


def test_with_no_bubbles_the_composite_is_the_plate(write_scene, tmp_path, variant):
    plate = _asymmetric()
    scene, _ = _render(tmp_path, variant, plate=plate, bubbles=[])
    composite, _ = read_image(frame_paths(scene, 1)["png"])
    np.testing.assert_allclose(srgb_to_linear(composite), plate, atol=1e-3 + 0.5 / 255 * 2)
    _, channels = read_exr(frame_paths(scene, 1)["exr"])
    assert (channels["A"] == 0).all() and (channels["R"] == 0).all()


def _one_big_bubble(write_scene, tmp_path, variant, plate, seed=5, lights=(), max_depth=12):
    """Render one bubble of radius 1.4 at the centre of a 96 x 96 view over `plate`, lit by
    nothing but the plate and `lights`; return its scene."""
    _write_plate(tmp_path / "plate.exr", plate)
    changes = {
        "seed": seed,
        "render.resolution": [96, 96],
        "render.spp": 16,
        "render.max_depth": max_depth,
        "render.background": "plate.exr",
        "render.environment": {"intensity": 0},
        "render.lights": list(lights),
        "bubbles.placed": [{"center": [0.0, 0.0], "radius": 1.4}],
    }
    scene = load_scene(write_scene(changes=changes))
    list(run(scene, [1], "all", variant))
    return scene


def test_through_a_bubble_the_plate_is_upright_and_shrunk(write_scene, tmp_path, variant):
    """An air bubble in water is a diverging lens: what shows through is upright and smaller."""
    plate = _asymmetric(96, 96)
    scene = _one_big_bubble(write_scene, tmp_path, variant, plate)
    image, _ = read_image(frame_paths(scene, 1)["png"])
    linear = srgb_to_linear(image)
    middle = slice(40, 56)  # the central sixth of the bubble, which spans about 0.7 of the view
    red_step = np.diff(linear[middle, middle, 0], axis=1).mean()
    green_step = np.diff(linear[middle, middle, 1], axis=0).mean()
    plate_red = np.diff(plate[..., 0], axis=1).mean()
    plate_green = np.diff(plate[..., 1], axis=0).mean()
    assert red_step > 0 and green_step > 0  # upright: not mirrored, not upside down
    assert red_step > 1.3 * plate_red and green_step > 1.3 * plate_green  # shrunk: more per pixel


def test_total_internal_reflection_darkens_the_rim(write_scene, tmp_path, variant):
    """Against a bright plate and dark surroundings, the ring from 0.75 R to R reflects the
    dark: it is darker than the centre, which shows the plate."""
    scene = _one_big_bubble(write_scene, tmp_path, variant, np.full((96, 96, 3), 0.8))
    _, channels = read_exr(frame_paths(scene, 1)["exr"])
    luminance = (channels["R"] + channels["G"] + channels["B"]) / 3
    rows, cols = np.indices(luminance.shape)
    covered = channels["A"] > 0.99
    centre_row, centre_col = (rows[covered].mean(), cols[covered].mean())
    radius = np.sqrt(covered.sum() / np.pi)
    distance = np.hypot(rows - centre_row, cols - centre_col) / radius
    centre = luminance[covered & (distance < 0.5)].mean()
    ring = luminance[covered & (distance > 0.8) & (distance < 0.97)].mean()
    assert ring < 0.5 * centre


#: a square light behind the camera, facing the bubble: what the bubble's front reflects
_BEHIND_THE_CAMERA = {"type": "rectangle", "position": [0, 0, 9], "size": 60, "intensity": 10}


@pytest.mark.parametrize(
    ("plate_value", "lights", "max_depth", "choice_noise"),
    [(0.8, (), 12, 0.02), (0.0, (_BEHIND_THE_CAMERA,), 3, 0.1)],
    ids=["plate", "light"],
)
def test_a_smooth_bubble_has_no_noise_from_choosing_reflection_or_refraction(
    write_scene, tmp_path, variant, plate_value, lights, max_depth, choice_noise
):
    """Over a uniform plate, with no other light, a camera ray through a bubble's middle half
    meets surfaces whose reflectance (about 2%) barely changes across a pixel. A path tracer that
    chooses each surface's reflection or refraction by chance (Mitsuba's, in scalar_rgb) ends
    about 4% of its samples in the dark instead of on the plate: 0.8 sqrt(0.04) / 4 = 0.04 of
    noise per pixel at 16 samples, 0.05 between two seeds. The JIT tracer follows both branches
    where one ends at once: two seeds agree there to the pixels' own variation and the
    roulette of the dim internal reflections (under 0.005).

    Over a black plate, with a light (10) behind the camera that the front reflects, the
    choice puts the light in about 2% of the samples: 10 sqrt(0.02) / 4 = 0.35. Paths end at
    the third vertex (`max_depth` 3): what is measured is the choice at the two surfaces a
    camera ray crosses, not the roulette of internal reflections that would take the light's
    whole brightness on in a few of their paths."""
    plate = np.full((96, 96, 3), plate_value)
    seen = []
    for seed in (1, 2):
        scene = _one_big_bubble(write_scene, tmp_path, variant, plate, seed, lights, max_depth)
        seen.append(read_exr(frame_paths(scene, 1)["exr"])[1])
    rows, cols = np.indices((96, 96))
    covered = seen[0]["A"] > 0.99
    radius = np.sqrt(covered.sum() / np.pi)
    distance = np.hypot(rows - rows[covered].mean(), cols - cols[covered].mean()) / radius
    middle = covered & (distance < 0.5)
    assert np.mean([seen[0][c][middle].mean() for c in "RGB"]) > 0.1  # lit, not black
    difference = np.stack([seen[0][c] - seen[1][c] for c in "RGB"])[:, middle]
    spread = float(np.sqrt(np.mean(difference**2)))
    if variant == "scalar_rgb":
        assert spread > choice_noise  # the measure sees the choice's noise
    else:
        assert spread < 0.005


def test_delta_lights_are_refused_with_what_to_use_instead():
    lights = {"render.lights": [{"type": "point", "position": [0, 5, 0]}]}
    text = changed(TINY_SCENE.replace("OUT", "/tmp/unused"), lights)
    with pytest.raises(SceneError, match=r"delta light.*black.*disc or rectangle"):
        parse_scene(text)


def test_area_light_environment_file_exposure_and_roughness_render(write_scene, tmp_path, variant):
    sky = np.zeros((32, 64, 3), np.float32)
    sky[:8] = 2.0
    assert oiio.ImageBuf(sky).write(str(tmp_path / "sky.exr"))
    changes = {
        "render.environment": {"image": "sky.exr", "rotation": 90, "intensity": 1.5},
        "render.lights": [{"type": "disc", "position": [0, 6, 2], "size": 1.5, "intensity": 20}],
        "render.exposure": 1.0,
        "render.roughness": 0.1,
    }
    scene = load_scene(write_scene(changes=changes))
    list(run(scene, [1], "all", variant))
    _, channels = read_exr(frame_paths(scene, 1)["exr"])
    assert np.isfinite(channels["R"]).all() and channels["R"][channels["A"] > 0.99].mean() > 0.01


def test_water_absorption_keeps_the_plate_and_tints_the_bubbles(write_scene, tmp_path, variant):
    plate = _asymmetric()
    scene, _ = _render(tmp_path, variant, plate=plate)
    base, _ = read_image(frame_paths(scene, 1)["png"])
    changes = {
        "render.background": "plate.exr",
        "render.water": {"absorption": True, "metres_per_unit": 0.5},
    }
    scene = load_scene(write_scene(name="water.yaml", changes=changes))
    list(run(scene, [1], "all", variant))
    watered, _ = read_image(frame_paths(scene, 1)["png"])
    _, channels = read_exr(frame_paths(scene, 1)["exr"])
    free = channels["A"] == 0
    np.testing.assert_allclose(watered[free], base[free], atol=2 / 255)  # the plate stays itself
    covered = channels["A"] > 0.99
    assert watered[covered][:, 0].mean() < base[covered][:, 0].mean()  # red is absorbed most


def test_default_camera_frames_the_simulated_region(write_scene, tmp_path, variant):
    from bubble_render.render.camera import default_camera
    from bubble_render.sim import simulate

    scene = load_scene(write_scene(changes={"render.camera": None}))
    assert scene.render.camera is None
    frames = [b for _, b in simulate.frames(scene, np.random.default_rng(scene.seed))]
    camera = default_camera(scene, frames)
    every = np.concatenate([b.control_points.reshape(-1, 2) for b in frames])
    half_width = camera.position[2] * np.tan(np.radians(camera.fov) / 2)
    half_height = half_width * HEIGHT / WIDTH
    assert (np.abs(every[:, 0] - camera.target[0]) < half_width).all()
    assert (np.abs(every[:, 1] - camera.target[1]) < half_height).all()
    assert (
        max(np.ptp(every[:, 0]) / (2 * half_width), np.ptp(every[:, 1]) / (2 * half_height)) > 0.75
    )
    list(run(scene, [1], "all", variant))
    _, channels = read_exr(frame_paths(scene, 1)["exr"])
    assert (channels["A"] > 0).mean() > 0.05


def test_png_through_opencolorio_and_with_unassociated_alpha(write_scene, tmp_path, variant):
    view = "Un-tone-mapped"
    extra = (
        f"  display: 'sRGB - Display'\n  view: '{view}'\n  compression: piz\n  png_alpha: true\n"
    )
    scene = load_scene(write_scene(TINY_SCENE + extra))
    list(run(scene, [1], "all", variant))
    buffer = oiio.ImageBuf(str(frame_paths(scene, 1)["png"]))
    assert buffer.spec().nchannels == 4
    png = buffer.get_pixels(oiio.FLOAT)
    spec, channels = read_exr(frame_paths(scene, 1)["exr"])
    assert spec.get_string_attribute("compression") == "piz"
    alpha = channels["A"]
    np.testing.assert_allclose(png[..., 3], alpha, atol=1 / 255)
    full = alpha > 0.99
    # un-tone-mapped sRGB display of the element: the plain sRGB curve where the bubble is opaque
    expected = linear_to_srgb(np.stack([channels[c] for c in "RGB"], axis=-1)[full])
    np.testing.assert_allclose(png[..., :3][full], np.clip(expected, 0, 1), atol=3 / 255)


def test_unknown_display_is_refused_with_the_choices(write_scene):
    with pytest.raises(
        SceneError, match=r"output.display: 'Cinema' is not a display.*sRGB - Display"
    ):
        check_machine(load_scene(write_scene(TINY_SCENE + "  display: Cinema\n  view: Raw\n")))


def test_denoiser_brings_a_one_sample_beauty_closer_to_the_converged_one(
    write_scene, tmp_path, variant
):
    pytest.importorskip("pyoidn", reason="the denoise extra is not installed")
    renders = {}
    for name, settings in [
        ("noisy", {"render.spp": 1}),
        ("denoised", {"render.spp": 1, "render.denoise": True}),
        ("reference", {"render.spp": 64}),
    ]:
        changes = {
            **settings,
            "render.resolution": [128, 128],
            "bubbles.placed": [{"center": [0.0, 0.0], "radius": 1.4}],
            "output.directory": str(tmp_path / f"out-{name}"),
        }
        scene = load_scene(write_scene(name=f"{name}.yaml", changes=changes))
        list(run(scene, [1], "all", variant))
        renders[name] = read_exr(frame_paths(scene, 1)["exr"])[1]
    covered = renders["reference"]["A"] > 0.99  # inside the bubble: noise, not edges

    def error(name):
        return np.sqrt(
            np.mean([(renders[name][c] - renders["reference"][c])[covered] ** 2 for c in "RGB"])
        )

    assert error("denoised") < 0.8 * error("noisy")


@pytest.mark.parametrize(
    ("sampler", "spp", "rendered_spp"), [("multijitter", 32, 35), ("independent", 32, 32)]
)
def test_the_header_says_the_samples_the_sampler_took(
    write_scene, sampler, spp, rendered_spp, variant
):
    """`multijitter` rounds a count up to a product of two near-equal numbers in every variant
    (32: 5 x 7), as Mitsuba's sampler does; `independent` takes the count as it is."""
    scene = load_scene(write_scene(changes={"render.sampler": sampler, "render.spp": spp}))
    list(run(scene, [1], "all", variant, overwrite=True))
    spec, _ = read_exr(frame_paths(scene, 1)["exr"])
    assert spec.get_int_attribute("bubble_render:spp") == rendered_spp
