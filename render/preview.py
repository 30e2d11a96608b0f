"""Previews of a rendered sequence for review: an H.264 movie, a contact sheet, and a static
page that shows them with the key frames' contours, the frames' timings and their EXR headers.

Everything is made from the files a render wrote (its PNG frames, its manifest, its EXR
headers); nothing is rendered again. The movie is H.264 in yuv420p (every browser plays it),
its size rounded down to even numbers as the chroma subsampling needs.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from bubble_render.errors import OutputError
from bubble_render.files import atomic_path, write_bytes
from bubble_render.render.buffers import pixels_of

__all__ = [
    "contact_sheet",
    "exr_header",
    "read_display",
    "review_page",
    "spread",
    "write_display_png",
    "write_movie",
]

#: frames across a contact sheet row, and the most it shows
SHEET_COLUMNS, SHEET_FRAMES = 4, 8


def write_movie(path: Path, frames: list[np.ndarray], fps: float) -> None:
    """An H.264 movie (yuv420p) of (h, w, 3) display-referred `frames` (0-1), at `fps`."""
    import av

    height, width = (size - size % 2 for size in frames[0].shape[:2])
    with atomic_path(path) as temporary, av.open(str(temporary), mode="w", format="mp4") as movie:
        stream = movie.add_stream("libx264", rate=_rate(fps))
        stream.width, stream.height, stream.pix_fmt = width, height, "yuv420p"
        stream.options = {"crf": "18", "preset": "medium"}
        for pixels in frames:
            rgb = np.clip(pixels[:height, :width] * 255 + 0.5, 0, 255).astype(np.uint8)
            for packet in stream.encode(av.VideoFrame.from_ndarray(rgb, format="rgb24")):
                movie.mux(packet)
        for packet in stream.encode():
            movie.mux(packet)


def _rate(fps: float):
    from fractions import Fraction

    return Fraction(fps).limit_denominator(1001)


def contact_sheet(frames: list[np.ndarray], columns: int = SHEET_COLUMNS) -> np.ndarray:
    """(H, W, 3) the `frames` (each (h, w, 3)) at half size, `columns` a row, left to right and
    top to bottom; a short last row is filled with black."""
    halves = [_half(frame) for frame in frames]
    height, width, _ = halves[0].shape
    rows = -(-len(halves) // columns)
    sheet = np.zeros((rows * height, min(columns, len(halves)) * width, 3), dtype=np.float32)
    for index, half in enumerate(halves):
        row, column = divmod(index, columns)
        sheet[row * height : (row + 1) * height, column * width : (column + 1) * width] = half
    return sheet


def _half(frame: np.ndarray) -> np.ndarray:
    height, width = frame.shape[0] // 2 * 2, frame.shape[1] // 2 * 2
    cropped = frame[:height, :width, :3]
    return cropped.reshape(height // 2, 2, width // 2, 2, 3).mean(axis=(1, 3))


def spread(frames: list[int], count: int = SHEET_FRAMES) -> list[int]:
    """At most `count` of `frames`, spread evenly, the first and the last included."""
    if len(frames) <= count:
        return list(frames)
    picks = np.linspace(0, len(frames) - 1, count).round().astype(int)
    return [frames[index] for index in sorted(set(picks))]


def review_page(
    path: Path,
    title: str,
    movie: str,
    sheet: str,
    keyframes: str,
    seconds: dict[int, float],
    headers: dict[int, dict[str, str]],
) -> None:
    """A static page: the movie (`movie`, a path relative to the page), the contact sheet and
    the key frames' contours (images beside it), the seconds each frame took as a plot, and
    each frame's EXR header."""
    rows = "".join(
        f"<details><summary>frame {frame}</summary><table>"
        + "".join(
            f"<tr><th>{html.escape(name)}</th><td>{html.escape(value)}</td></tr>"
            for name, value in header.items()
        )
        + "</table></details>"
        for frame, header in sorted(headers.items())
    )
    page = _PAGE.format(
        title=html.escape(title),
        movie=html.escape(movie),
        sheet=html.escape(sheet),
        keyframes=html.escape(keyframes),
        plot=_plot(seconds),
        headers=rows,
        # raw JSON inside <script>: no entities there, only "</" must not appear
        timings=json.dumps({str(k): v for k, v in sorted(seconds.items())}).replace("</", "<\\/"),
    )
    write_bytes(path, page.encode("utf-8"))


def _plot(seconds: dict[int, float], width: int = 640, height: int = 160) -> str:
    """An inline SVG of the seconds per frame: a bar a frame, the longest full height."""
    if not seconds:
        return "<p>No timings: the manifest records none.</p>"
    frames = sorted(seconds)
    longest = max(seconds.values()) or 1.0
    bar = width / len(frames)
    bars = "".join(
        f'<rect x="{index * bar:.1f}" y="{height - seconds[frame] / longest * height:.1f}" '
        f'width="{max(bar - 1, 1):.1f}" height="{seconds[frame] / longest * height:.1f}">'
        f"<title>frame {frame}: {seconds[frame]:.2f} s</title></rect>"
        for index, frame in enumerate(frames)
    )
    return (
        f'<svg viewBox="0 0 {width} {height}" width="{width}" height="{height}" role="img" '
        f'aria-label="seconds per frame, longest {longest:.2f} s">{bars}</svg>'
        f"<p>Seconds per frame, frames {frames[0]} to {frames[-1]}: the longest "
        f"{longest:.2f} s, the mean {np.mean(list(seconds.values())):.2f} s.</p>"
    )


def exr_header(path: Path) -> dict[str, str]:
    """The attributes of an EXR's header as text, Cryptomatte's long manifest left out."""
    source = oiio.ImageInput.open(str(path))
    if source is None:
        return {"error": oiio.geterror()}
    spec = source.spec()
    source.close()
    header = {
        "size": f"{spec.full_width}x{spec.full_height}",
        "channels": " ".join(spec.channelnames),
    }
    for attribute in spec.extra_attribs:
        if not attribute.name.endswith("/manifest"):
            header[attribute.name] = str(spec.getattribute(attribute.name))
    return header


def read_display(path: Path) -> np.ndarray:
    """A display-referred image (a PNG frame) as (h, w, 3) floats 0-1, as the file holds them
    (no linearisation: a preview shows the frames as encoded)."""
    pixels = pixels_of(oiio.ImageBuf(str(path)), f"cannot read {str(path)!r}")
    return pixels[..., :3] if pixels.shape[2] >= 3 else np.repeat(pixels[..., :1], 3, axis=2)


def write_display_png(path: Path, pixels: np.ndarray) -> None:
    """(h, w, 3) display-referred `pixels` (0-1) as an 8-bit PNG, written atomically."""
    height, width, _ = pixels.shape
    encoded = np.clip(pixels * 255 + 0.5, 0, 255).astype(np.uint8)
    with atomic_path(path) as temporary:
        output = oiio.ImageOutput.create(str(temporary))
        if output is None or not output.open(
            str(temporary), oiio.ImageSpec(width, height, 3, oiio.UINT8)
        ):
            raise OutputError(f"cannot write {str(path)!r}: {oiio.geterror()}")
        output.write_image(encoded)
        output.close()


_PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font: 15px/1.4 system-ui, sans-serif; margin: 2em auto; max-width: 1000px; color: #222; }}
video, img {{ max-width: 100%; }}
svg rect {{ fill: #3a7bd5; }}
th {{ text-align: left; padding-right: 1em; font-weight: 600; }}
td {{ font-family: ui-monospace, monospace; word-break: break-all; }}
</style>
</head>
<body>
<h1>{title}</h1>
<video id="movie" src="{movie}" controls muted loop autoplay playsinline></video>
<h2>Contact sheet</h2>
<img src="{sheet}" alt="frames of the sequence, left to right and top to bottom">
<h2>Key frames</h2>
<img src="{keyframes}" alt="the bubbles' contours at the key frames">
<h2>Seconds per frame</h2>
{plot}
<h2>EXR headers</h2>
{headers}
<script id="timings" type="application/json">{timings}</script>
<script>
// the page says whether its movie plays (a reviewer's browser, or the tests' headless one)
const movie = document.getElementById("movie");
movie.addEventListener("timeupdate", () => {{
  if (movie.currentTime > 0) document.body.dataset.movie = "playing";
}});
movie.addEventListener("error", () => {{ document.body.dataset.movie = "error"; }});
</script>
</body>
</html>
"""
