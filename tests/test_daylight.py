"""Daylight under water (`render.environment.image: daylight`) against published optics.

Snell's window and the sun's refracted direction follow from the index of water (1.333) by
Snell's law written out here; the water's colour filter from Jerlov's printed table
(`published.JERLOV_KD`) read at the Rec.709 primaries' dominant wavelengths; the light from
below from the irradiance reflectance natural waters have. Then through a render: a bubble lit
by daylight shows a highlight whiter than the water, as real bubbles do.
"""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
import pytest
from conftest import scene_file
from published import (
    IRRADIANCE_REFLECTANCE,
    JERLOV_KD,
    JERLOV_WAVELENGTHS,
    N_WATER,
    REC709_DOMINANT,
)

from bubble_render.output import frame_paths
from bubble_render.pipeline import run
from bubble_render.render import daylight, lighting
from bubble_render.render.camera import camera_at, up_vector
from bubble_render.render.images import read_exr, srgb_to_linear
from bubble_render.render.lighting import environment_pixels
from bubble_render.scene_file import load_scene, with_overrides

SIZE = (512, 256)  # 0.7 degrees a texel


def _light(elevation=60.0, azimuth=30.0, depth=2.0, water="IB") -> daylight.Daylight:
    kd = tuple(float(np.interp(w, JERLOV_WAVELENGTHS, JERLOV_KD[water])) for w in REC709_DOMINANT)
    return daylight.Daylight(elevation, azimuth, depth, kd)


def _zenith_angles(height: int) -> np.ndarray:
    return (np.arange(height) + 0.5) / height * 180.0


def test_the_water_types_attenuate_as_jerlov_printed():
    for water in JERLOV_KD:
        expected = [np.interp(w, JERLOV_WAVELENGTHS, JERLOV_KD[water]) for w in REC709_DOMINANT]
        assert daylight.jerlov_attenuation(water) == pytest.approx(expected, rel=1e-9)


def test_the_sky_shows_only_within_snells_window():
    window = daylight.daylight_sky(_light(), *SIZE)
    zenith = _zenith_angles(SIZE[1])
    critical = np.degrees(np.arcsin(1.0 / N_WATER))  # 48.6: the window is 97.2 degrees across
    texel = 180.0 / SIZE[1]
    lit = window.max(axis=(1, 2)) > 0
    assert lit[zenith < critical - texel].all()
    assert not lit[zenith > critical + texel].any()


@pytest.mark.parametrize("elevation", [35.0, 50.0, 70.0])
def test_the_sun_shows_where_snells_law_refracts_it(elevation):
    light = _light(elevation=elevation, azimuth=-40.0)
    window = daylight.daylight_sky(light, *SIZE)
    directions = daylight.directions(*SIZE)
    brightest = window.sum(axis=2)
    sun = brightest > 0.5 * brightest.max()
    edges = np.radians(np.linspace(0.0, 180.0, SIZE[1] + 1))
    solid = np.broadcast_to((np.cos(edges[:-1]) - np.cos(edges[1:]))[:, None], sun.shape)
    centre = (directions[sun] * (brightest * solid)[sun][:, None]).sum(axis=0)
    centre /= np.linalg.norm(centre)
    # Snell: the sun at `elevation` in air is asin(cos(elevation) / n) from the zenith in water
    expected_zenith = np.degrees(np.arcsin(np.cos(np.radians(elevation)) / N_WATER))
    assert np.degrees(np.arccos(centre[1])) == pytest.approx(expected_zenith, abs=0.5)
    # azimuth from -z towards +x
    assert np.degrees(np.arctan2(centre[0], -centre[2])) == pytest.approx(-40.0, abs=0.5)


def test_the_window_dims_by_jerlovs_attenuation_along_the_way_down():
    shallow = daylight.daylight_sky(_light(depth=0.0, water="9C"), *SIZE)
    deep = daylight.daylight_sky(_light(depth=3.0, water="9C"), *SIZE)
    kd = [np.interp(w, JERLOV_WAVELENGTHS, JERLOV_KD["9C"]) for w in REC709_DOMINANT]
    zenith = np.radians(_zenith_angles(SIZE[1]))
    row = 20  # about 7 degrees from the zenith, on the side away from the sun (29 degrees off)
    column = SIZE[0] // 2
    ratio = deep[row, column] / shallow[row, column]
    assert ratio == pytest.approx(np.exp(-np.array(kd) * 3.0 / np.cos(zenith[row])), rel=1e-4)
    # murky coastal water passes green and red, and takes the blue: yellow light
    assert ratio[2] < 0.5 * min(ratio[0], ratio[1])


def test_light_from_below_is_a_few_per_cent_of_the_light_from_above():
    light = _light()
    window = daylight.daylight_sky(light, *SIZE)
    everything = window + daylight.scattered_light(light, window)
    directions = daylight.directions(*SIZE)
    edges = np.radians(np.linspace(0.0, 180.0, SIZE[1] + 1))
    solid = (2 * np.pi / SIZE[0] * (np.cos(edges[:-1]) - np.cos(edges[1:])))[:, None]
    cosine = directions[..., 1]
    luminance = everything @ np.array([0.2126, 0.7152, 0.0722])
    down = (luminance * np.clip(cosine, 0, None) * solid).sum()
    up = (luminance * np.clip(-cosine, 0, None) * solid).sum()
    low, high = IRRADIANCE_REFLECTANCE
    assert low <= up / down <= high


def test_scattered_light_falls_from_the_horizon_to_the_nadir():
    light = _light()
    scattered = daylight.scattered_light(light, daylight.daylight_sky(light, *SIZE))
    zenith = _zenith_angles(SIZE[1])
    rows = scattered.mean(axis=(1, 2))[zenith > 50.0]
    assert np.all(np.diff(rows) < 0)
    assert rows[-1] < rows[0] / 3  # the nadir far darker than the window's edge


def test_the_sun_can_come_from_the_plates_brightest_region():
    plate = np.full((90, 160, 3), 0.1)
    plate[5:20, 120:150] = 2.0  # a glow at the top right
    forward, up, tangent = np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]), 0.5
    azimuth, elevation = daylight.sun_from_plate(plate, forward, up, tangent)
    # the glow's centre, in tangent units, right of the view's centre: towards +x
    x = ((135 + 0.5) / 160 * 2 - 1) * tangent
    assert azimuth == pytest.approx(np.degrees(np.arctan2(x, 1.0)), abs=3.0)
    assert elevation is None  # a camera looking level sees no part of Snell's window

    # a camera tilted 60 degrees up (up vector as the camera takes it) sees into the window
    looking_up = np.array([0.0, np.sin(np.radians(60)), -np.cos(np.radians(60))])
    up_tilted = np.array(up_vector((0.0, 0.0, 0.0), tuple(looking_up)))
    azimuth, elevation = daylight.sun_from_plate(plate, looking_up, up_tilted, tangent)
    right, upward, ahead = daylight.view_axes(looking_up, up_tilted)
    y = (1.0 - ((12 + 0.5) / 90) * 2.0) * tangent * 90 / 160  # the glow's centre row
    ray = ahead + x * right + y * upward
    ray /= np.linalg.norm(ray)
    in_water = np.degrees(np.arccos(ray[1]))
    expected = 90.0 - np.degrees(np.arcsin(N_WATER * np.sin(np.radians(in_water))))
    assert in_water < np.degrees(np.arcsin(1 / N_WATER))  # inside the window
    assert elevation == pytest.approx(expected, abs=3.0)
    assert azimuth == pytest.approx(np.degrees(np.arctan2(ray[0], -ray[2])), abs=3.0)


def test_a_black_plate_shows_no_sun_and_the_scene_keeps_its_own():
    forward, up = np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0])
    black = np.zeros((90, 160, 3))
    assert daylight.sun_from_plate(black, forward, up, 0.5) == (None, None)


REALISTIC = """
    version: 1
    seed: 3
    frames: {count: 1}
    bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
    simulation: {mode: realistic}
    render:
      resolution: [96, 64]
      spp: 32
      camera: {fov: 40, position: [0, 0, 0.03], target: [0, 0, 0]}
      motion_blur: {shutter: 0}
      water: {depth: 1.0, type: IB}
    output: {directory: OUT, formats: [exr, png], meshes: false}
"""


def _saturation(colour: np.ndarray) -> float:
    encoded = np.clip(colour, 0.0, None) ** (1 / 2.2)
    return float((encoded.max() - encoded.min()) / max(encoded.max(), 1e-9))


def test_a_bubble_in_daylight_has_a_highlight_whiter_than_the_water(tmp_path):
    scene = load_scene(scene_file(tmp_path, REALISTIC))
    assert scene.environment_image == "daylight"
    list(run(scene, [1], "all", "llvm_ad_rgb"))
    _, channels = read_exr(frame_paths(scene, 1)["exr"])
    coverage = channels["A"]
    element = np.dstack([channels[c] for c in "RGB"])  # the bubble's own light
    bubble = coverage > 0.9
    luminance = element @ np.array([0.2126, 0.7152, 0.0722])
    brightest = np.unravel_index(np.argmax(np.where(bubble, luminance, 0)), luminance.shape)
    png = oiio.ImageBuf(str(frame_paths(scene, 1)["png"])).get_pixels(oiio.FLOAT)[..., :3]
    water = srgb_to_linear(png[~(coverage > 0)]).mean(axis=0)
    highlight = srgb_to_linear(png[brightest])
    assert _saturation(highlight) < 0.6 * _saturation(water)
    assert highlight @ np.array([0.2126, 0.7152, 0.0722]) > 2 * (
        water @ np.array([0.2126, 0.7152, 0.0722])
    )


def test_sky_brightness_brightens_the_window_and_the_sun_against_the_plate(tmp_path):
    plate = np.full((40, 64, 3), 0.2, dtype=np.float32)
    plate[:, :, 2] = 0.35
    skies = []
    for brightness in (1.0, 2.0):
        text = REALISTIC.replace(
            "water: {depth: 1.0, type: IB}",
            f"water: {{depth: 1.0, type: IB}}\n      environment: {{sky_brightness: {brightness}}}",
        )
        scene = load_scene(scene_file(tmp_path, text))
        scene = scene.model_copy(
            update={"render": scene.render.model_copy(update={"background": "plate.exr"})}
        )
        skies.append(environment_pixels(scene, plate, camera_at(scene)))
    zenith = _zenith_angles(skies[0].shape[0])
    window, below = zenith < 45.0, zenith > 120.0
    np.testing.assert_allclose(skies[1][window], 2.0 * skies[0][window], rtol=1e-5)
    np.testing.assert_array_equal(skies[1][below], skies[0][below])  # the plate's own light


@pytest.mark.parametrize("tilt", [0.0, 60.0, 90.0])
def test_daylight_over_a_plate_stays_bounded_whichever_way_the_camera_looks(tilt):
    """However far up the camera looks (into the window, where the water scatters nothing to
    compare the plate with), the window is scaled as when it looks level; and a plate whose
    8-bit colours decode below 0 gives no negative light."""
    plate = np.full((40, 64, 3), 0.2, dtype=np.float32)
    plate[:, :10, 0] = -0.5  # a saturated cyan through ACES 2.0's inverse
    light = _light()
    up = np.array([0.0, 1.0, 0.0]) if tilt < 90 else np.array([0.0, 0.0, -1.0])
    forward = np.array([0.0, np.sin(np.radians(tilt)), -np.cos(np.radians(tilt))])
    tilted = lighting._daylight_environment(light, 1.0, plate, forward, up, 0.36)
    level = lighting._daylight_environment(
        light, 1.0, plate, np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]), 0.36
    )
    assert tilted.min() >= 0.0
    zenith = _zenith_angles(tilted.shape[0])
    window = zenith < 40.0
    # the window's brightness against the plate's within the plate gradient's change of row
    assert tilted[window].max() < 3.0 * level[window].max()


@pytest.mark.parametrize("precision", [np.float32, np.float64])
def test_the_plate_is_seen_over_the_light_only_where_the_bubbles_are_in_front_of_it(precision, rng):
    """`PlateLight.over` blends at its directions alone, bit for bit the whole map's
    ``weight * seen + (1 - weight) * light`` (a weight of 0 leaves the light as it was), in
    the daylight's single precision and the plate environment's double."""
    from bubble_render.render.plate import PlateLight

    weight = np.where(rng.random((16, 32)) < 0.3, rng.random((16, 32)), 0.0).astype(np.float32)
    weight[2:5, 3:9] = 1.0  # within the view
    seen = rng.random((16, 32, 3)).astype(np.float32)
    light = rng.random((16, 32, 3)).astype(precision)
    where = np.flatnonzero(weight > 0)
    plate = PlateLight(where, weight.reshape(-1, 1)[where], seen.reshape(-1, 3)[where], light)
    blended = plate.over(light.copy())
    whole = weight[..., None] * seen + (np.float32(1.0) - weight[..., None]) * light
    assert blended.dtype == whole.dtype == precision
    np.testing.assert_array_equal(blended.view(np.uint8), whole.view(np.uint8))
    np.testing.assert_array_equal(blended[weight == 0], light[weight == 0])


def test_daylight_over_a_plate_shows_the_plate_ahead_and_its_rows_elsewhere():
    """Ahead of the camera (here across the map's seam) the light is the plate's own, each half
    its colour; away from the view it is the plate's rows alone: a plate of the same rows with
    its halves swapped lights everything more than 100 degrees off the view the same."""
    red, blue = np.array([0.6, 0.1, 0.05], np.float32), np.array([0.05, 0.2, 0.7], np.float32)
    plate = np.empty((360, 640, 3), dtype=np.float32)
    plate[:, :320], plate[:, 320:] = red, blue
    forward, up, tangent = np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]), 0.36
    skies = [
        lighting._daylight_environment(_light(), 1.0, image, forward, up, tangent)
        for image in (plate, plate[:, ::-1])
    ]
    direction = daylight.directions(skies[0].shape[1], skies[0].shape[0])
    ahead = -direction[..., 2]
    across = direction[..., 0] / np.maximum(ahead, 1e-6) / tangent  # -1 to 1 over the view
    level = np.abs(direction[..., 1]) < 0.05
    left, right = level & (across > -0.9) & (across < -0.2), level & (across > 0.2) & (across < 0.9)
    assert left.any() and right.any()
    assert skies[0][left].min() > 0 and skies[0][right].min() > 0
    np.testing.assert_allclose(skies[0][left], np.broadcast_to(red, skies[0][left].shape), 1e-5)
    np.testing.assert_allclose(skies[0][right], np.broadcast_to(blue, skies[0][right].shape), 1e-5)
    np.testing.assert_allclose(skies[1][left], np.broadcast_to(blue, skies[1][left].shape), 1e-5)
    away = ahead < np.cos(np.radians(100.0))
    # (the rows' means summed in another order: to the last bit or so)
    np.testing.assert_allclose(skies[0][away], skies[1][away], rtol=1e-5)


PAPER = """
    version: 1
    frames: {count: 1}
    bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
    render:
      resolution: [64, 36]
      camera: {position: [0, 0, 8]}
      environment: {image: "builtin:underwater", sun_elevation: 50, sun_azimuth: -40}
    output: {directory: OUT}
"""


def _sun_centre(sky: np.ndarray) -> np.ndarray:
    """The direction of the brightest half of `sky`'s sun, weighted by solid angle."""
    height, width, _ = sky.shape
    brightest = sky.sum(axis=2)
    sun = brightest > 0.5 * brightest.max()
    edges = np.radians(np.linspace(0.0, 180.0, height + 1))
    solid = np.broadcast_to((np.cos(edges[:-1]) - np.cos(edges[1:]))[:, None], sun.shape)
    centre = (daylight.directions(width, height)[sun] * (brightest * solid)[sun][:, None]).sum(0)
    return centre / np.linalg.norm(centre)


def test_the_built_in_sky_is_daylight_from_the_scenes_sun(tmp_path):
    scene = load_scene(scene_file(tmp_path, PAPER))
    plate = np.full((36, 64, 3), 0.1, dtype=np.float32)
    centre = _sun_centre(environment_pixels(scene, plate, camera_at(scene)))
    # Snell: the sun 50 degrees up in air is asin(cos(50) / n) from the zenith in water
    expected_zenith = np.degrees(np.arcsin(np.cos(np.radians(50.0)) / N_WATER))
    assert np.degrees(np.arccos(centre[1])) == pytest.approx(expected_zenith, abs=0.5)
    assert np.degrees(np.arctan2(centre[0], -centre[2])) == pytest.approx(-40.0, abs=0.5)


def test_the_built_in_sky_takes_the_water_types_colour_and_not_the_plates(tmp_path):
    scene = load_scene(scene_file(tmp_path, PAPER))
    camera = camera_at(scene)
    grey = np.full((36, 64, 3), 0.1, dtype=np.float32)
    red = np.zeros_like(grey)
    red[..., 0] = 0.8
    # a plate swapped in compositing finds the same light in the bubbles' passes
    np.testing.assert_array_equal(
        environment_pixels(scene, grey, camera), environment_pixels(scene, red, camera)
    )
    horizons = {}
    for water in ("II", "9C"):
        typed = with_overrides(scene, {"render.water.type": water})
        sky = environment_pixels(typed, grey, camera)
        horizons[water] = sky[sky.shape[0] // 2].mean(axis=0)
    # Jerlov: oceanic II passes blue far better than red; coastal 9C the other way round
    blue_over_red = {water: horizon[2] / horizon[0] for water, horizon in horizons.items()}
    assert blue_over_red["II"] > 3.0 > 1.0 > blue_over_red["9C"], blue_over_red
    # paper mode's water is type II unless the scene names one
    assert scene.render.water.type is None and scene.water_type == "II"


def test_daylight_over_the_built_in_plate_is_the_built_in_sky_and_turns(tmp_path):
    """Fixed in the world, it takes a rotation (over a plate it cannot: a hostile case)."""
    text = PAPER.replace('image: "builtin:underwater"', "image: daylight, rotation: 90")
    scene = load_scene(scene_file(tmp_path, text))
    builtin = load_scene(scene_file(tmp_path, PAPER, name="builtin.yaml"))
    plate = np.full((36, 64, 3), 0.1, dtype=np.float32)
    np.testing.assert_array_equal(
        environment_pixels(scene, plate, camera_at(scene)),
        environment_pixels(builtin, plate, camera_at(builtin)),
    )
    assert scene.render.environment.rotation == 90.0  # taken, as the built-in sky takes it
