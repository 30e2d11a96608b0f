"""Lights of the Mitsuba scene: the environment map and the optional area lights.

The exposure (in stops) scales both; the plate is footage and keeps its own pixels.
"""

from __future__ import annotations

import numpy as np

from bubble_render.render.camera import up_vector
from bubble_render.render.images import read_image, srgb_to_linear
from bubble_render.render.plate import plate_environment, underwater_sky
from bubble_render.render.shutter import to_mitsuba
from bubble_render.scene import BUILTIN_BACKGROUND, PLATE_ENVIRONMENT, Camera, Scene

__all__ = ["environment_pixels", "exposure_scale", "mitsuba_lights"]


def exposure_scale(scene: Scene) -> float:
    """``2 ** exposure``."""
    return float(2.0**scene.render.exposure)


def environment_pixels(scene: Scene, plate: np.ndarray, camera: Camera) -> np.ndarray:
    """The equirectangular environment, linear (h, w, 3) float32, before intensity and exposure.

    `plate` (the view's linear plate) and `camera` make it when the scene asks for light from
    the plate (``render.environment.image: plate``).
    """
    image = scene.render.environment.image
    if image == BUILTIN_BACKGROUND:
        return underwater_sky()
    if image == PLATE_ENVIRONMENT:
        forward = np.subtract(camera.target, camera.position)
        up = up_vector(camera.position, camera.target)
        tangent = float(np.tan(np.radians(camera.fov) / 2))
        return plate_environment(plate, forward, np.array(up), tangent)
    pixels, linear = read_image(scene.resolve_input(image))
    return np.ascontiguousarray(pixels if linear else srgb_to_linear(pixels), dtype=np.float32)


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
            "to_world": mi.ScalarTransform4f().rotate(
                [0.0, 1.0, 0.0], settings.environment.rotation
            ),
        }

    for index, light in enumerate(settings.lights):
        to_world = mi.ScalarTransform4f().look_at(
            origin=to_mitsuba(light.position, origin, length_scale).tolist(),
            target=to_mitsuba(light.target, origin, length_scale).tolist(),
            up=up_vector(light.position, light.target),
        ) @ mi.ScalarTransform4f().scale([length_scale * light.size] * 2 + [1.0])
        entries[f"light_{index}"] = {
            "type": "disk" if light.type == "disc" else "rectangle",
            "to_world": to_world,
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
