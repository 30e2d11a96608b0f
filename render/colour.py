"""The working colour space: what the renderer's RGB means, and conversions into and out of it.

bubble-render renders in linear Rec.709 (``rec709``) or in ACEScg (``acescg``, the working
space of ACES pipelines). Rendering is linear in the plate and the environment and the bubbles
are colourless, so the same render serves either space once its inputs are in it: the plate
and the environment are converted into the working space on the way in. Conversions go through
OpenColorIO with the config of ``$OCIO``, else OpenImageIO's built-in one (OpenColorIO's CG
config, which names both spaces). The EXR's standard ``chromaticities`` attribute says which
primaries and white its RGB has.
"""

from __future__ import annotations

import functools
import os

import numpy as np
import OpenImageIO as oiio

from bubble_render.errors import RenderError
from bubble_render.render.buffers import pixels_of

__all__ = ["CHROMATICITIES", "SPACES", "colour_space", "convert"]

#: the names OpenColorIO configs give each working space, first found wins
SPACES = {
    "rec709": ("Linear Rec.709 (sRGB)", "lin_rec709", "Utility - Linear - sRGB", "scene_linear"),
    "acescg": ("ACEScg", "ACES - ACEScg", "acescg"),
}
#: red, green, blue and white CIE xy of each working space (Rec.709 D65; ACES AP1, ACES white)
CHROMATICITIES = {
    "rec709": (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290),
    "acescg": (0.713, 0.293, 0.165, 0.830, 0.128, 0.044, 0.32168, 0.33767),
}


def colour_space(working: str) -> str:
    """The OpenColorIO name of the working space `working` (a key of `SPACES`) in the config
    in use; `RenderError` if the config has none of its names."""
    names = _colour_space_names(os.environ.get("OCIO", ""))
    found = next((name for name in SPACES[working] if name in names), None)
    if found is None:
        raise RenderError(
            f"output.colorspace {working}: the OpenColorIO config has no colour space named "
            f"{' or '.join(map(repr, SPACES[working]))}"
        )
    return found


@functools.cache
def _colour_space_names(config: str) -> tuple[str, ...]:
    """The colour spaces of the config that ``$OCIO`` names (`config`; '' for the built-in
    one), read once: reading a config takes tens of milliseconds, a frame's EXR needs it."""
    return tuple(oiio.ColorConfig().getColorSpaceNames())


def convert(pixels: np.ndarray, source: str, target: str) -> np.ndarray:
    """(h, w, 3) linear `pixels` from working space `source` to `target` (keys of `SPACES`)."""
    if source == target:
        return pixels
    buffer = oiio.ImageBuf(np.ascontiguousarray(pixels, dtype=np.float32))
    converted = oiio.ImageBufAlgo.colorconvert(buffer, colour_space(source), colour_space(target))
    pixels = pixels_of(converted, f"OpenColorIO {source} to {target}")
    return np.ascontiguousarray(pixels[..., :3], dtype=np.float32)
