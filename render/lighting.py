"""Lights of the Mitsuba scene: the environment map and the optional area lights.

The exposure (in stops) scales both; the plate is footage and keeps its own pixels.
"""

from __future__ import annotations

import functools

import numpy as np

from bubble_render.render.camera import FrameCamera, up_vector
from bubble_render.render.daylight import (
    LUMINANCE,
    Daylight,
    critical_angle,
    daylight_sky,
    directions,
    jerlov_attenuation,
    scattered_light,
    sun_from_plate,
)
from bubble_render.render.images import read_image, srgb_to_linear
from bubble_render.render.plate import plate_environment, plate_light, underwater_plate
from bubble_render.render.shutter import to_mitsuba
from bubble_render.scene import (
    BUILTIN_BACKGROUND,
    DAYLIGHT_ENVIRONMENT,
    PLATE_ENVIRONMENT,
    Light,
    Render,
    Scene,
)

__all__ = [
    "builtin_sky",
    "daylight_of",
    "environment_pixels",
    "environment_transform",
    "exposure_scale",
    "light_transform",
    "mitsuba_lights",
]

#: size of the daylight map: 0.35 degrees a texel, so the sun's glow spans some 46 texels across
DAYLIGHT_SIZE = (1024, 512)
#: the size the built-in plate is made at to measure its brightness (the same at any size)
BUILTIN_PLATE_SIZE = (256, 144)


def exposure_scale(scene: Scene) -> float:
    """``2 ** exposure``."""
    return float(2.0**scene.render.exposure)


def environment_pixels(scene: Scene, plate: np.ndarray, camera: FrameCamera) -> np.ndarray:
    """The equirectangular environment, linear (h, w, 3) float32, before intensity and exposure.

    `plate` (the view's linear plate) and `camera` make it when the scene asks for light from
    the plate (``render.environment.image: plate``) or for daylight over a plate.
    """
    image = scene.environment_image
    forward = np.subtract(camera.target, camera.position)
    up = np.array(camera.up)
    tangent = float(np.tan(np.radians(camera.fov) / 2))
    if image == PLATE_ENVIRONMENT:
        return plate_environment(plate, forward, up, tangent)
    if image in (DAYLIGHT_ENVIRONMENT, BUILTIN_BACKGROUND):
        light = daylight_of(scene, plate, forward, up, tangent)
        brightness = scene.render.environment.sky_brightness
        if image == BUILTIN_BACKGROUND or scene.render.background == BUILTIN_BACKGROUND:
            return builtin_sky(light, brightness, scene.display_transform)
        return _daylight_environment(light, brightness, plate, forward, up, tangent)
    pixels, linear = read_image(scene.resolve_input(image))
    return np.ascontiguousarray(pixels if linear else srgb_to_linear(pixels), dtype=np.float32)


def daylight_of(
    scene: Scene, plate: np.ndarray, forward: np.ndarray, up: np.ndarray, tangent: float
) -> Daylight:
    """The scene's daylight: its sun (or the plate's, with ``sun_from_plate``), its water."""
    environment, water = scene.render.environment, scene.render.water
    azimuth, elevation = environment.sun_azimuth, environment.sun_elevation
    if environment.sun_from_plate:
        seen_azimuth, seen_elevation = sun_from_plate(plate, forward, up, tangent)
        azimuth = seen_azimuth if seen_azimuth is not None else azimuth
        elevation = seen_elevation if seen_elevation is not None else elevation
    attenuation = water.attenuation or jerlov_attenuation(scene.water_type)
    return Daylight(
        sun_elevation=elevation, sun_azimuth=azimuth, depth=water.depth, attenuation=attenuation
    )


def builtin_sky(
    light: Daylight, sky_brightness: float, transform: tuple[str, str] | None
) -> np.ndarray:
    """The built-in sky (``builtin:underwater``, and daylight over the built-in plate): `light`'s
    window and sun, times `sky_brightness`, and its scattered light in the water type's own
    colour, all scaled so that the scattered light at the horizon is as bright as the built-in
    plate across its middle (made as the PNG's `transform` shows it). Fixed in the world, it
    turns with ``render.environment.rotation``, and the same whatever the plate, so that a plate
    swapped in compositing (the ``reflect`` and ``transmit`` passes) finds the same light.

    Returns
    -------
    sky : (height, width, 3) float32
        `DAYLIGHT_SIZE`, linear.
    """
    window, scattered = _window_and_scattered(light)
    horizon = scattered[scattered.shape[0] // 2]
    scale = _builtin_plate_luminance(transform) / max(float((horizon @ LUMINANCE).mean()), 1e-12)
    return (scale * (sky_brightness * window + scattered)).astype(np.float32)


@functools.lru_cache(maxsize=4)
def _builtin_plate_luminance(transform: tuple[str, str] | None) -> float:
    """The built-in plate's mean luminance across its middle row, linear (about 0.083 through
    the plain sRGB curve, at any size the plate is made)."""
    plate = underwater_plate(*BUILTIN_PLATE_SIZE, transform)
    return float(plate[plate.shape[0] // 2].mean(axis=0) @ LUMINANCE)


def _daylight_environment(
    light: Daylight,
    sky_brightness: float,
    plate: np.ndarray,
    forward: np.ndarray,
    up: np.ndarray,
    tangent: float,
) -> np.ndarray:
    """Daylight over a plate: the window and the sun, times `sky_brightness`, and the light the
    water scatters from them in the plate's colours (the plate itself behind the bubbles, its
    colours by elevation elsewhere); the window and the sun are scaled so that the model's
    scattered light where the camera looks would be the plate's brightness there."""
    width, height = DAYLIGHT_SIZE
    window, scattered = _window_and_scattered(light)
    from_plate = plate_light(plate, forward, up, tangent, width, height)
    gradient = from_plate.gradient
    ahead = np.asarray(forward, dtype=np.float64) / np.linalg.norm(forward)
    direction = directions(width, height)
    # where the camera looks, or below the window's edge when it looks up into the window,
    # where the model scatters no light to compare the plate's with
    zenith = max(np.degrees(np.arccos(np.clip(ahead[1], -1.0, 1.0))), critical_angle() + 5.0)
    row = int(np.clip(zenith / 180.0 * height, 0, height - 1))
    column = int(np.argmax(direction[row] @ ahead))
    model_there = float(scattered[row, column] @ LUMINANCE)
    plate_there = float(gradient[row, column] @ LUMINANCE)
    outside = np.degrees(np.arccos(direction[:, :1, 1])) > critical_angle()  # a row each
    # the plate's colours a row each, outside the window
    scattered_there = (gradient[:, :1] * outside[..., None]).astype(np.float32)
    # in place: a plate sequence's light is made anew every frame
    light_map = np.float32(sky_brightness * plate_there / max(model_there, 1e-12)) * window
    light_map += scattered_there
    return from_plate.over(light_map).astype(np.float32, copy=False)


@functools.lru_cache(maxsize=2)
def _window_and_scattered(light: Daylight) -> tuple[np.ndarray, np.ndarray]:
    """`daylight_sky` and its `scattered_light` at `DAYLIGHT_SIZE`, single precision (the map
    Mitsuba gets), read-only: kept, as the light of a plate sequence or a moving camera is made
    anew each frame from the same sun."""
    window = daylight_sky(light, *DAYLIGHT_SIZE)
    scattered = scattered_light(light, window)
    kept = window.astype(np.float32), scattered.astype(np.float32)
    for array in kept:
        array.setflags(write=False)
    return kept


def mitsuba_lights(
    scene: Scene, sky: np.ndarray, origin=(0.0, 0.0, 0.0), length_scale: float = 1.0
) -> dict:
    """Scene-dictionary entries of the environment and of every area light (variant set), in
    Mitsuba's frame: scene points about `origin`, times `length_scale` (Mitsuba units per scene
    unit), which scales the lights' sizes too.

    A black environment is left out: Mitsuba's envmap sampling divides by its total power and
    would give NaN pixels.
    """
    import mitsuba as mi

    settings = scene.render
    scale = exposure_scale(scene)
    entries = {}
    if settings.environment.intensity * scale * float(sky.max()) > 0:
        entries["sky"] = {
            "type": "envmap",
            "bitmap": mi.Bitmap(np.ascontiguousarray(sky, dtype=np.float32)),
            "scale": settings.environment.intensity * scale,
            "to_world": environment_transform(settings),
        }

    for index, light in enumerate(settings.lights):
        entries[f"light_{index}"] = {
            "type": "disk" if light.type == "disc" else "rectangle",
            "to_world": light_transform(light, origin, length_scale),
            # a light only emits (its back is black), so a path that meets it ends there
            "bsdf": {"type": "conductor", "specular_reflectance": {"type": "rgb", "value": 0.0}},
            "emitter": {
                "type": "area",
                "radiance": {
                    "type": "rgb",
                    "value": [c * light.intensity * scale for c in light.color],
                },
            },
        }
    return entries


def environment_transform(settings: Render, rotation: np.ndarray | None = None):
    """The environment's to_world (variant set): ``render.environment.rotation`` about the
    vertical, then the (3, 3) `rotation` (a moving camera's view, `camera.view_transform`)."""
    import mitsuba as mi

    turned = mi.ScalarTransform4f().rotate([0.0, 1.0, 0.0], settings.environment.rotation)
    if rotation is None:
        return turned
    view = np.eye(4)
    view[:3, :3] = rotation
    return mi.ScalarTransform4f(view.tolist()) @ turned


def light_transform(
    light: Light,
    origin=(0.0, 0.0, 0.0),
    length_scale: float = 1.0,
    view: tuple[np.ndarray, np.ndarray] | None = None,
):
    """An area light's to_world (variant set) in Mitsuba's frame (`mitsuba_lights`), its
    place and aim first moved by `view`, a moving camera's (rotation, translation)."""
    import mitsuba as mi

    position, target = np.asarray(light.position, float), np.asarray(light.target, float)
    up = np.asarray(up_vector(light.position, light.target), float)
    if view is not None:
        rotation, translation = view
        position, target = rotation @ position + translation, rotation @ target + translation
        up = rotation @ up
    return mi.ScalarTransform4f().look_at(
        origin=to_mitsuba(position, origin, length_scale).tolist(),
        target=to_mitsuba(target, origin, length_scale).tolist(),
        up=up.tolist(),
    ) @ mi.ScalarTransform4f().scale([length_scale * light.size] * 2 + [1.0])
