"""Image files: the EXR element, the PNG composite, the sRGB curve and the `over` operation."""

from __future__ import annotations

import importlib.util
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

import numpy as np
import OpenImageIO as oiio

from bubble_render import __version__
from bubble_render.errors import OutputError, RenderError
from bubble_render.files import atomic_path
from bubble_render.render.buffers import pixels_of
from bubble_render.render.colour import colour_space, convert

__all__ = [
    "Palette",
    "StillBackdrop",
    "bubble_element",
    "data_window",
    "denoise",
    "display_to_linear",
    "inside_overscan",
    "linear_palette",
    "linear_to_srgb",
    "over",
    "read_exr",
    "read_image",
    "srgb_to_linear",
    "write_exr",
    "write_png",
]


def srgb_to_linear(encoded: np.ndarray) -> np.ndarray:
    """The sRGB decoding curve (IEC 61966-2-1), elementwise."""
    encoded = np.asarray(encoded, dtype=np.float32)
    return np.where(encoded <= 0.04045, encoded / 12.92, ((encoded + 0.055) / 1.055) ** 2.4)


def display_to_linear(encoded: np.ndarray, transform: tuple[str, str] | None = None) -> np.ndarray:
    """Display-referred (h, w, 3) pixels (an 8-bit plate's) as linear Rec.709: through the
    inverse of OpenColorIO's (display, view) `transform`, so that the PNG written through it
    shows them as they were, or through the sRGB decoding curve when there is none."""
    if transform is None:
        return srgb_to_linear(encoded)
    palette = linear_palette(encoded, transform)
    if palette is not None:
        return palette.image()
    # 16-bit steps tell any 16-bit value apart, and a generated plate's colours within a step
    # take their first pixel's
    image = np.asarray(encoded, dtype=np.float32)
    steps = np.rint(np.asarray(encoded, dtype=np.float64).reshape(-1, 3) * 65535).astype(np.uint64)
    keys = (steps[:, 0] << np.uint64(32)) | (steps[:, 1] << np.uint64(16)) | steps[:, 2]
    return _each_colour_once(image, keys, *transform, "rec709", inverse=True)


class Palette(NamedTuple):
    """An image as its few distinct colours and each pixel's among them.

    Attributes
    ----------
    colours : (k, 3) float32
    labels : (h, w) int
        Each pixel's row of `colours`: the image is ``colours[labels]``.
    """

    colours: np.ndarray
    labels: np.ndarray

    def image(self) -> np.ndarray:
        """(h, w, 3) float32 the image."""
        return self.colours.take(self.labels.reshape(-1), axis=0).reshape(*self.labels.shape, 3)

    def through(self, display: str, view: str, working: str) -> Palette:
        """The palette of the image in the working space `working` through OpenColorIO's
        (`display`, `view`), from linear Rec.709: each colour once (OpenColorIO gives a pixel
        the same whatever its neighbours), as `_display_encoded` gives the image whole."""
        rows = convert(_in_rows(self.colours), "rec709", working)
        shown = _ociodisplay(rows, display, view, working)
        return Palette(shown.reshape(-1, 3)[: len(self.colours)], self.labels)


def linear_palette(encoded: np.ndarray, transform: tuple[str, str]) -> Palette | None:
    """`display_to_linear` of an 8-bit file's (h, w, 3) pixels as a `Palette`, each distinct
    colour through the inverse of the (display, view) `transform` once; None where `encoded`
    is not an 8-bit file's as OpenImageIO reads it."""
    image = np.asarray(encoded, dtype=np.float32)
    levels = _eight_bit_levels(image)
    if levels is None:
        return None
    # the colours told apart by their codes, each one's place in a table of all 2^24 (a
    # binary search would take three times as long; a plate sequence asks every frame). The
    # table is 64 MB of address space, of which the pages the plate's colours fall in are
    # touched: all of it, at worst, where the kernel backs it with huge pages, for the moment
    # the call takes
    codes = (levels[:, 0] << 16) | (levels[:, 1] << 8) | levels[:, 2]
    distinct = _distinct(codes)
    place = np.empty(1 << 24, dtype=np.int32)
    place[distinct] = np.arange(len(distinct), dtype=np.int32)
    channels = np.stack([distinct >> 16, (distinct >> 8) & 255, distinct & 255], axis=-1)
    colours = channels.astype(np.float32) * EIGHT_BIT_STEP
    linear = _ociodisplay(_in_rows(colours), *transform, "rec709", inverse=True)
    return Palette(linear.reshape(-1, 3)[: len(colours)], place[codes].reshape(image.shape[:2]))


#: an 8-bit code's step as OpenImageIO reads it: code * (1 / 255) in single precision
EIGHT_BIT_STEP = np.float32(1 / 255)


def _eight_bit_levels(image: np.ndarray) -> np.ndarray | None:
    """(h * w, 3) uint32 the 8-bit codes of (h, w, 3) float32 `image` where it is an 8-bit
    file's as OpenImageIO reads it (each value bit for bit a code times `EIGHT_BIT_STEP`);
    None where it is not."""
    flat = image.reshape(-1, 3)
    with np.errstate(invalid="ignore"):  # a NaN's code is any number: the check refuses it
        levels = np.clip(np.rint(flat * np.float32(255)), 0, 255).astype(np.uint32)
    # the codes' own values, so that neither a NaN nor a -0.0 passes for code 0
    steps = levels.astype(np.float32) * EIGHT_BIT_STEP
    if not np.array_equal(steps.view(np.uint32), flat.view(np.uint32)):
        return None
    return levels


def _display_encoded(colour: np.ndarray, display: str, view: str, working: str) -> np.ndarray:
    """(h, w, 3) linear `colour` in `working` through OpenColorIO's (display, view), exactly as
    the whole image through it (OpenColorIO gives each pixel the same whatever its neighbours),
    each distinct colour once where most pixels share theirs: a composite's plate repeats an
    8-bit plate's few thousand colours over most of the frame, unless the plate was resampled
    to the frame."""
    image = np.asarray(colour, dtype=np.float32)
    flat = image.reshape(-1, 3)
    sample = _colour_keys(flat[::SAMPLE_STEP])
    if 2 * len(np.unique(sample)) > len(sample):
        # keying and sorting a resampled plate's colours (1.4 million at 1080p) would cost
        # 0.1 s more than OpenColorIO saves on them
        return _ociodisplay(image, display, view, working)
    return _each_colour_once(image, _colour_keys(flat), display, view, working, exact=True)


def _colour_keys(colours: np.ndarray) -> np.ndarray:
    """(n,) uint64 keys of (n, 3) float32 `colours`, their bits mixed: equal colours, equal
    keys (two others may share one)."""
    bits = colours.view(np.uint32).astype(np.uint64)
    return ((bits[:, 0] << np.uint64(32)) | bits[:, 1]) ^ (bits[:, 2] * np.uint64(KEY_MIX))


#: 2^64 over the golden ratio: multiplied by it, the third channel's bits spread over a key
KEY_MIX = 0x9E3779B97F4A7C15
#: one pixel in this many, sampled, tells whether most of an image's colours are distinct
SAMPLE_STEP = 16


def _each_colour_once(
    pixels: np.ndarray,
    keys: np.ndarray,
    display: str,
    view: str,
    working: str,
    inverse: bool = False,
    exact: bool = False,
) -> np.ndarray:
    """(h, w, 3) `pixels` through `_ociodisplay`, once for each distinct one of the (h * w,)
    `keys` (the colour of its first pixel); `exact`: keys that two colours may share, checked
    bit for bit, the image taken whole where any do."""
    image = np.asarray(pixels, dtype=np.float32)
    flat = image.reshape(-1, 3)
    # a sort and a search: half the time of np.unique's sort with indices (every PNG asks)
    distinct = _distinct(keys)
    key_of_pixel = np.searchsorted(distinct, keys)
    first = np.full(len(distinct), len(keys), dtype=np.intp)
    np.minimum.at(first, key_of_pixel, np.arange(len(keys)))
    colours = flat[first]
    if exact and not np.array_equal(colours[key_of_pixel].view(np.uint32), flat.view(np.uint32)):
        return _ociodisplay(image, display, view, working, inverse)
    converted = _ociodisplay(_in_rows(colours), display, view, working, inverse)
    labels = key_of_pixel.reshape(image.shape[:2])
    return Palette(converted.reshape(-1, 3)[: len(colours)], labels).image()


def _distinct(keys: np.ndarray) -> np.ndarray:
    """The distinct values of (n,) `keys`, sorted: a sort and a mask, a fifth of the time of
    `np.unique`, which hashes them first."""
    ordered = np.sort(keys)
    new = np.ones(len(ordered), dtype=bool)
    new[1:] = ordered[1:] != ordered[:-1]
    return ordered[new]


def _in_rows(colours: np.ndarray) -> np.ndarray:
    """(n, 3) `colours` as an image of rows of `OCIO_ROW`, the last filled out with black:
    OpenImageIO's threads split an image by rows, never within one."""
    width = min(len(colours), OCIO_ROW) or 1
    rows = np.zeros((-(-len(colours) // width) * width, 3), dtype=np.float32)
    rows[: len(colours)] = colours
    return rows.reshape(-1, width, 3)


#: the colours a row of `_in_rows` holds
OCIO_ROW = 1024


def _ociodisplay(
    image: np.ndarray, display: str, view: str, working: str, inverse: bool = False
) -> np.ndarray:
    """An (h, w, 3) image through OpenColorIO's (display, view) transform, from linear in the
    working space `working` to display-referred, or with `inverse` back: (h, w, 3) float32."""
    buffer = oiio.ImageBufAlgo.ociodisplay(
        oiio.ImageBuf(np.ascontiguousarray(image, dtype=np.float32)),
        display,
        view,
        colour_space(working),
        inverse=inverse,
    )
    direction = "inverse of display" if inverse else "display"
    return pixels_of(buffer, f"OpenColorIO {direction} {display!r}, view {view!r}")[..., :3]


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
    element = np.empty((*coverage.shape, 4), dtype=np.float32)
    np.subtract(beauty, (1.0 - coverage[..., None]) * plate, out=element[..., :3])
    element[coverage <= 0, :3] = 0.0
    element[..., 3] = coverage
    return element


def read_image(path: str | Path) -> tuple[np.ndarray, bool]:
    """Pixels of any image OpenImageIO reads, as (h, w, 3) float32 and whether they are linear.

    Float formats (EXR, HDR) are taken as linear light; integer formats (PNG, JPEG) as sRGB.
    """
    buffer = oiio.ImageBuf(str(path))
    pixels = pixels_of(buffer, f"cannot read {str(path)!r}")
    channels = pixels.shape[2]
    rgb = np.repeat(pixels[..., :1], 3, axis=2) if channels < 3 else pixels[..., :3]
    linear = buffer.spec().format.basetype in (oiio.HALF, oiio.FLOAT, oiio.DOUBLE)
    return np.ascontiguousarray(rgb, dtype=np.float32), linear


def read_exr(path: str | Path) -> tuple[oiio.ImageSpec, dict[str, np.ndarray]]:
    """An EXR's header and its channels over the whole display window, by name: (h, w)
    float32 each, 0 outside the data window (as compositors read it)."""
    buffer = oiio.ImageBuf(str(path))
    pixels = pixels_of(buffer, f"cannot read {str(path)!r}", buffer.roi_full)
    spec = buffer.spec()
    return spec, {name: pixels[..., index] for index, name in enumerate(spec.channelnames)}


def _write(path: Path, spec: oiio.ImageSpec, pixels: np.ndarray | Iterable[np.ndarray]) -> None:
    """Write atomically (`files.atomic_path`), so no reader sees half a file: the (h, w, c)
    `pixels`, or the strips of rows, from the top, that make them."""
    with atomic_path(path) as temporary:
        output = oiio.ImageOutput.create(str(temporary))
        if output is None or not output.open(str(temporary), spec):
            raise OutputError(f"cannot write {str(path)!r}: {oiio.geterror()}")
        if isinstance(pixels, np.ndarray):
            ok = output.write_image(pixels)
        else:
            row, ok = spec.y, True
            for strip in pixels:
                ok = ok and output.write_scanlines(row, row + len(strip), 0, strip)
                row += len(strip)
        output.close()
        if not ok:
            raise OutputError(f"cannot write {str(path)!r}: {output.geterror()}")


#: the largest finite half float: EXR colour channels are halves
HALF_MAX = 65504.0
#: rows of an EXR written at a time: a multiple of the 16 its zip compression packs together
STRIP_ROWS = 64


def data_window(coverage: np.ndarray) -> tuple[int, int, int, int]:
    """``x, y, width, height`` of the smallest box holding every pixel of (h, w) `coverage`
    above 0; a single pixel at the origin when there is none (EXR needs one)."""
    rows, columns = np.nonzero(coverage > 0)
    if len(rows) == 0:
        return 0, 0, 1, 1
    x, y = int(columns.min()), int(rows.min())
    return x, y, int(columns.max()) + 1 - x, int(rows.max()) + 1 - y


def write_exr(
    path: str | Path,
    element: np.ndarray,
    layers: dict[str, np.ndarray],
    attributes: dict[str, object],
    compression: str = "zip",
    *,
    half_layers: tuple[str, ...] = (),
    header: dict[str, object] | None = None,
    window: tuple[int, int, int, int] | None = None,
    overscan: int = 0,
) -> None:
    """The bubble element and its data layers as one linear EXR.

    Parameters
    ----------
    element : (h, w, 4) float
        R, G, B premultiplied by A, the bubbles' coverage: written as half float, clamped to
        its largest value, `HALF_MAX` (a brighter one would read back as inf).
    layers : dict of name to (h, w) float
        Data channels (``Z``, ``N.X``, ``particleid``, ...): written as float32, except those
        named in `half_layers` (colours, clamped as the element is).
    attributes : dict
        Header attributes, stored as ``bubble_render:<name>``.
    compression : {'zip', 'piz'}
        Lossless.
    header : dict, optional
        Header attributes stored under their own names (``chromaticities``, Cryptomatte's);
        a tuple of floats as a float array.
    window : (x, y, width, height), optional
        The data window within the images; all of them if not given.
    overscan : int
        Pixels of the images beyond the display window on each side: the display window is
        the images less them, at the origin, and the data window's corner lies at (x -
        overscan, y - overscan).
    """
    if compression not in ("zip", "piz"):
        raise ValueError(f"{compression!r} is not a valid option, must be one of 'zip', 'piz'")
    full_height, full_width, _ = element.shape
    x, y, width, height = window or (0, 0, full_width, full_height)
    names = ("R", "G", "B", "A", *layers)
    spec = oiio.ImageSpec(width, height, len(names), oiio.HALF)
    spec.x, spec.y = x - overscan, y - overscan
    spec.full_x, spec.full_y = 0, 0
    spec.full_width, spec.full_height = full_width - 2 * overscan, full_height - 2 * overscan
    spec.channelnames = names
    spec.channelformats = (oiio.HALF,) * 4 + tuple(
        oiio.HALF if name in half_layers else oiio.FLOAT for name in layers
    )
    spec.alpha_channel = 3
    spec.attribute("compression", compression)
    spec.attribute("Software", f"bubble-render {__version__}")
    # OpenImageIO stamps the time of writing otherwise: a frame's bytes follow its scene and
    # seed only, so that a resumed run's checksums compare
    spec.attribute("DateTime", "")
    for name, value in attributes.items():
        spec.attribute(f"bubble_render:{name}", value)
    for name, value in (header or {}).items():
        if isinstance(value, tuple):
            spec.attribute(name, oiio.TypeDesc(f"float[{len(value)}]"), value)
        else:
            spec.attribute(name, value)
    columns = slice(x, x + width)

    def strips():
        # a strip of rows at a time: a frame's channels interleaved whole would be as large
        # again as its layers (a 4K frame's 31 channels: 1 GB)
        pixels = np.empty((STRIP_ROWS, width, len(names)), dtype=np.float32)
        for top in range(y, y + height, STRIP_ROWS):
            rows = slice(top, min(top + STRIP_ROWS, y + height))
            strip = pixels[: rows.stop - rows.start]
            np.clip(element[rows, columns], -HALF_MAX, HALF_MAX, out=strip[..., :4])
            for index, (name, layer) in enumerate(layers.items(), start=4):
                strip[..., index] = layer[rows, columns]
                if name in half_layers:
                    np.clip(strip[..., index], -HALF_MAX, HALF_MAX, out=strip[..., index])
            yield strip

    _write(Path(path), spec, strips())


def write_png(
    path: str | Path,
    colour: np.ndarray,
    alpha: np.ndarray | None = None,
    display: str | None = None,
    view: str | None = None,
    working: str = "rec709",
    backdrop: tuple[np.ndarray, np.ndarray] | None = None,
) -> None:
    """A linear (h, w, 3) image in the working space `working` (`colour.SPACES`) as an 8-bit
    PNG.

    Through OpenColorIO's `display` and `view` when given (the config of ``$OCIO``, else
    OpenImageIO's built-in one), plain sRGB encoding of its Rec.709 otherwise. With `alpha`
    (h, w), `colour` is taken as premultiplied by it and written unassociated, as PNG wants:
    divided by the alpha before the display encoding, the alpha a fourth channel.

    `backdrop`, with a display and no `alpha`: an (h, w, 3) plate and its display encoding (a
    still plate's, `StillBackdrop`, or a plate sequence's frame's, `shot.FrameInputs.shown`);
    the pixels of `colour` that are the plate's bit for bit take that encoding, and the others
    alone go through OpenColorIO.
    """
    height, width, _ = colour.shape
    if alpha is not None:
        weight = alpha[..., None]
        colour = np.where(weight > 0, colour / np.where(weight > 0, weight, 1.0), 0.0)
    if display is not None and backdrop is not None and alpha is None:
        encoded = _over_backdrop(colour, *backdrop, display, view or "", working)
    elif display is not None:
        encoded = _display_encoded(colour, display, view or "", working)
    else:
        encoded = linear_to_srgb(convert(colour, working, "rec709"))
    if alpha is not None:
        encoded = np.dstack([encoded, alpha])
    spec = oiio.ImageSpec(width, height, encoded.shape[2], oiio.UINT8)
    spec.attribute("oiio:ColorSpace", "sRGB")
    # zlib level 3: half the time of the default 6 for files about a sixth larger
    spec.attribute("png:compressionLevel", 3)
    _write(Path(path), spec, np.round(np.clip(encoded, 0.0, 1.0) * 255.0).astype(np.uint8))


def _over_backdrop(
    colour: np.ndarray, plate: np.ndarray, shown: np.ndarray, display: str, view: str, working: str
) -> np.ndarray:
    """`_display_encoded` of (h, w, 3) `colour`: the encoding `shown` of the (h, w, 3) `plate`
    wherever a pixel is the plate's bit for bit (OpenColorIO gives a pixel the same whatever
    its neighbours), the others' through OpenColorIO."""
    image = np.asarray(colour, dtype=np.float32)
    bits, plate_bits = image.view(np.uint32), np.asarray(plate, dtype=np.float32).view(np.uint32)
    covered = bits[..., 0] != plate_bits[..., 0]
    for channel in (1, 2):
        covered |= bits[..., channel] != plate_bits[..., channel]
    encoded = np.array(shown, dtype=np.float32)
    pixels = image[covered]
    if len(pixels):
        through = _display_encoded(_in_rows(pixels), display, view, working)
        encoded[covered] = through.reshape(-1, 3)[: len(pixels)]
    return encoded


class StillBackdrop:
    """A still plate's display encoding for `write_png`'s ``backdrop``: made the first time a
    frame's PNG asks for it and kept for the frames after, which show the same plate wherever
    no bubble covers it (a resampled plate's encoding is most of a 1080p PNG's time). One a
    run, asked by its one writer thread alone: it takes no lock."""

    def __init__(self) -> None:
        #: the canvas plate, the transform and margin, the plate's frame and its encoding
        self._made: tuple[np.ndarray, tuple, np.ndarray, np.ndarray] | None = None

    def of(
        self, plate: np.ndarray, margin: int, display: str, view: str, working: str
    ) -> tuple[np.ndarray, np.ndarray]:
        """(h, w, 3) the canvas' `plate` less its overscan `margin`, and its display encoding
        through (`display`, `view`) from the working space `working`."""
        key = (display, view, working, margin)
        if self._made is None or self._made[1] != key or not _same_bits(self._made[0], plate):
            seen = inside_overscan(plate, margin)
            self._made = plate, key, seen, _display_encoded(seen, display, view, working)
        return self._made[2], self._made[3]


def inside_overscan(canvas: np.ndarray, margin: int) -> np.ndarray:
    """(h - 2 margin, w - 2 margin, ...) the plate's frame of an (h, w, ...) `canvas` rendered
    `margin` pixels beyond it on each side (``render.overscan``): a view."""
    height, width = canvas.shape[:2]
    return canvas[margin : height - margin, margin : width - margin]


def _same_bits(kept: np.ndarray, plate: np.ndarray) -> bool:
    """Whether `plate` is the array `kept` or holds the same bits: a moving camera's canvas plate
    is laid out anew each frame from the still one (10 ms at 1080p to compare, 0.5 s to encode)."""
    if kept is plate:
        return True
    if kept.shape != plate.shape or kept.dtype != plate.dtype:
        return False
    return np.array_equal(
        np.ascontiguousarray(kept).view(np.uint8), np.ascontiguousarray(plate).view(np.uint8)
    )


def check_denoiser() -> None:
    """Raise `RenderError` unless `denoise` can run here (its package is installed)."""
    if importlib.util.find_spec("pyoidn") is None:
        raise RenderError(
            "render.denoise needs pyoidn: .venv/bin/pip install 'bubble-render[denoise]'"
        )


def denoise(beauty: np.ndarray) -> np.ndarray:
    """Intel Open Image Denoise (pyoidn, on the CPU) on a linear HDR (h, w, 3) image."""
    check_denoiser()
    import pyoidn

    return pyoidn.denoise(np.ascontiguousarray(beauty, dtype=np.float32), hdr=True)
