"""OpenImageIO's image buffers as numpy arrays."""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio

from bubble_render.errors import RenderError

__all__ = ["pixels_of"]


def pixels_of(buffer: oiio.ImageBuf, what: str, roi: oiio.ROI | None = None) -> np.ndarray:
    """(h, w, c) float32 pixels of an OpenImageIO `buffer` (over `roi`, else its data window);
    `RenderError` naming `what` when it has none."""
    pixels = (
        buffer.get_pixels(oiio.FLOAT, roi) if roi is not None else buffer.get_pixels(oiio.FLOAT)
    )
    if buffer.has_error or pixels is None or pixels.size == 0:
        raise RenderError(f"{what}: {buffer.geterror() or 'no pixels'}")
    return pixels
