"""Image files: the EXR element, the PNG composite, the sRGB curve and the `over` operation."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from bubble_render import __version__
from bubble_render.errors import RenderError

__all__ = [
    "bubble_element",
    "linear_to_srgb",
    "over",
    "read_image",
    "srgb_to_linear",
    "write_exr",
    "write_png",
]


def srgb_to_linear(encoded: np.ndarray) -> np.ndarray:
    """The sRGB decoding curve (IEC 61966-2-1), elementwise."""
    encoded = np.asarray(encoded, dtype=np.float32)
    return np.where(encoded <= 0.04045, encoded / 12.92, ((encoded + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """The sRGB encoding curve, elementwise; negative input gives 0."""
    linear = np.clip(np.asarray(linear, dtype=np.float32), 0.0, None)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


def over(element: np.ndarray, plate: np.ndarray) -> np.ndarray:
    """Premultiplied ``element`` (h, w, 4) over ``plate`` (h, w, 3): ``fg + (1 - A) bg``."""
    return element[..., :3] + (1.0 - element[..., 3:4]) * plate


def bubble_element(beauty: np.ndarray, coverage: np.ndarray, plate: np.ndarray) -> np.ndarray:
    """The premultiplied bubble element that gives `beauty` back when put `over` the plate.

    Parameters
    ----------
    beauty : (h, w, 3) float
        The render: bubbles in front of the plate.
    coverage : (h, w) float
        Fraction of each pixel covered by bubbles.
    plate : (h, w, 3) float

    Returns
    -------
    element : (h, w, 4) float32
        ``beauty - (1 - A) plate`` and ``A``; exactly 0 where no bubble covers the pixel, which
        drops the texel-boundary rounding of the plate lookup there.
    """
    rgb = beauty - (1.0 - coverage[..., None]) * plate
    rgb = np.where(coverage[..., None] > 0, rgb, 0.0)
    return np.dstack([rgb, coverage]).astype(np.float32)


def read_image(path: str | Path) -> tuple[np.ndarray, bool]:
    """Pixels of any image OpenImageIO reads, as (h, w, 3) float32 and whether they are linear.

    Float formats (EXR, HDR) are taken as linear light; integer formats (PNG, JPEG) as sRGB.
    """
    buffer = oiio.ImageBuf(str(path))
    if buffer.has_error:
        raise RenderError(f"cannot read {str(path)!r}: {buffer.geterror()}")
    pixels = buffer.get_pixels(oiio.FLOAT)
    if pixels is None or pixels.size == 0:
        raise RenderError(f"cannot read {str(path)!r}: {buffer.geterror() or 'no pixels'}")
    channels = pixels.shape[2]
    rgb = np.repeat(pixels[..., :1], 3, axis=2) if channels < 3 else pixels[..., :3]
    linear = buffer.spec().format.basetype in (oiio.HALF, oiio.FLOAT, oiio.DOUBLE)
    return np.ascontiguousarray(rgb, dtype=np.float32), linear


def _write(path: Path, spec: oiio.ImageSpec, pixels: np.ndarray) -> None:
    """Write through a temporary name and rename, so no reader sees half a file."""
    partial = path.with_name(f".{path.stem}.partial{path.suffix}")
    output = oiio.ImageOutput.create(str(partial))
    if output is None or not output.open(str(partial), spec):
        raise RenderError(f"cannot write {str(path)!r}: {oiio.geterror()}")
    ok = output.write_image(pixels)
    output.close()
    if not ok:
        partial.unlink(missing_ok=True)
        raise RenderError(f"cannot write {str(path)!r}: {output.geterror()}")
    os.replace(partial, path)


def write_exr(path: str | Path, element: np.ndarray, attributes: dict[str, object]) -> None:
    """The premultiplied bubble element as a linear, half-float, ZIP-compressed RGBA EXR.

    Parameters
    ----------
    element : (h, w, 4) float
        R, G, B premultiplied by A, the bubbles' coverage.
    attributes : dict
        Header attributes, stored as ``bubble_render:<name>``.
    """
    height, width, _ = element.shape
    spec = oiio.ImageSpec(width, height, 4, oiio.HALF)
    spec.channelnames = ("R", "G", "B", "A")
    spec.alpha_channel = 3
    spec.attribute("compression", "zip")
    spec.attribute("oiio:ColorSpace", "lin_rec709")
    spec.attribute("Software", f"bubble-render {__version__}")
    for name, value in attributes.items():
        spec.attribute(f"bubble_render:{name}", value)
    _write(Path(path), spec, np.ascontiguousarray(element, dtype=np.float32))


def write_png(path: str | Path, composite: np.ndarray) -> None:
    """A linear (h, w, 3) composite as an 8-bit sRGB PNG."""
    height, width, _ = composite.shape
    encoded = np.round(np.clip(linear_to_srgb(composite), 0.0, 1.0) * 255.0).astype(np.uint8)
    spec = oiio.ImageSpec(width, height, 3, oiio.UINT8)
    spec.attribute("oiio:ColorSpace", "sRGB")
    _write(Path(path), spec, encoded)
