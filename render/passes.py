"""A rendered frame's pixels in memory: the element, the composite and every pass its EXR holds.

`frame_images` makes them from what the renderer gives (`frame_render.FrameRender`) and the plate;
`output.write_frame` writes them, and the Python API hands them over without writing a file
(``bubble_render.render_images``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bubble_render.errors import RenderError
from bubble_render.render.images import bubble_element, denoise, inside_overscan, over
from bubble_render.scene import Scene

__all__ = [
    "COLOUR_PASSES",
    "FOOTPRINT_LAYER",
    "FrameImages",
    "frame_images",
    "replated",
    "stmap_footprint",
]

#: the passes that are light (kept as half floats in the EXR, as the element is)
COLOUR_PASSES = tuple(f"{name}.{channel}" for name in ("reflect", "transmit") for channel in "RGB")


@dataclass(frozen=True)
class FrameImages:
    """One frame's pixels, linear, in `output.colorspace`; the canvas is the render's
    resolution and `render.overscan` on each side, the plate's frame the resolution alone.

    Attributes
    ----------
    frame : int
    element : (h, w, 4) float32
        The bubbles alone over the canvas: their light premultiplied by their coverage, and
        the coverage A (time-averaged over the shutter), so that ``element over plate`` is
        the render.
    composite : (h', w', 3) float32
        The element over the plate, the plate's frame: what the PNG shows through its display
        transform.
    passes : dict of str to (h, w) float32
        The EXR's other layers by their names there (``docs``: "Outputs"): ``Z``, ``N.X``,
        ``N.Y``, ``N.Z``, ``particleid``, ``depth.Z``, ``forward.u``, ``forward.v``,
        ``backward.u``, ``backward.v``, ``stmap.u``, ``stmap.v``, ``reflect.R`` ...
        ``transmit.B`` and the Cryptomatte ranks.
    spp : int
        The samples per pixel rendered.
    """

    frame: int
    element: np.ndarray
    composite: np.ndarray
    passes: dict[str, np.ndarray]
    spp: int


#: the STMap's filter size, plate pixels a pixel's paths spread over (Nuke's STMap node reads it
#: as its blur channel)
FOOTPRINT_LAYER = "stmapblur.size"
#: a step of the STMap between neighbours larger than this share of the plate is an edge (the
#: rim, where the light turns from refraction to reflection), not a footprint
STMAP_EDGE = 0.1


def stmap_footprint(stmap: np.ndarray, reached: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(h, w) how many plate pixels across the plate region a pixel's light comes from is, from
    the STMap's step to its neighbours: the largest of its steps along and across, in plate
    pixels, over the neighbours whose paths reached the plate too and that lie on the same
    side of no edge (`STMAP_EDGE`); 0 where none reached it.

    Parameters
    ----------
    stmap : (h, w, 2) float
        u, v 0-1 across the plate's frame.
    reached : (h, w) bool
    size : (int, int)
        The plate's width and height, pixels.
    """
    footprint = np.zeros(reached.shape, dtype=np.float32)
    rows, columns = np.nonzero(reached)
    if len(rows) == 0:
        return footprint
    # the pixels that reached it and one more on each side: those further have no neighbour
    # that reached it, and the work follows the bubbles, not the frame
    box = np.s_[
        max(rows.min() - 1, 0) : rows.max() + 2, max(columns.min() - 1, 0) : columns.max() + 2
    ]
    footprint[box] = _footprint_in(stmap[box], reached[box], np.asarray(size, dtype=np.float64))
    return footprint


def replated(passes: dict[str, np.ndarray], plate: np.ndarray) -> np.ndarray:
    """The bubbles' light over a new plate from a frame's `passes`, as the README's Nuke recipe
    rebuilds it: ``reflect`` plus ``transmit`` times the plate where ``stmap`` points, averaged
    over a box as many plate pixels wide about it as ``stmapblur.size`` says (at least one), as
    the STMap node filters by its blur channel. Over that plate it is
    ``replated + (1 - A) plate``.

    Parameters
    ----------
    passes : dict of str to (h, w) float
        ``reflect.R`` ... ``transmit.B``, ``stmap.u``, ``stmap.v`` and ``stmapblur.size``, as
        `FrameImages.passes` holds them or `images.read_exr` reads them.
    plate : (h', w', 3) float
        The new plate, linear, over the plate's frame (the STMap's 0-1), at the render's
        resolution (`render.resolution`, whose pixels ``stmapblur.size`` counts).

    Returns
    -------
    light : (h, w, 3) float64
        Premultiplied, as the element's R, G, B.
    """
    height, width = plate.shape[:2]
    x = passes["stmap.u"] * width
    y = (1.0 - passes["stmap.v"]) * height
    # a summed-area table: any box's sum from four of its entries
    table = np.zeros((height + 1, width + 1, 3))
    table[1:, 1:] = np.asarray(plate, dtype=np.float64).cumsum(axis=0).cumsum(axis=1)
    half = np.maximum(passes[FOOTPRINT_LAYER], 1.0) / 2
    # edges rounded half up, so that a box is as wide wherever its centre falls
    left = np.clip(np.floor(x - half + 0.5), 0, width - 1).astype(int)
    right = np.clip(np.floor(x + half + 0.5), left + 1, width).astype(int)
    top = np.clip(np.floor(y - half + 0.5), 0, height - 1).astype(int)
    bottom = np.clip(np.floor(y + half + 0.5), top + 1, height).astype(int)
    total = table[bottom, right] - table[top, right] - table[bottom, left] + table[top, left]
    seen = total / ((right - left) * (bottom - top))[..., None]
    layers = {
        name: np.dstack([passes[f"{name}.{c}"] for c in "RGB"]) for name in ("reflect", "transmit")
    }
    return layers["reflect"] + layers["transmit"] * seen


def _footprint_in(stmap: np.ndarray, reached: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """`stmap_footprint` of a window whose edges either are the frame's or reached nothing."""
    footprint = np.zeros(reached.shape)
    for axis in (0, 1):  # columns, then rows
        for step in (-1, 1):
            neighbour = np.roll(stmap, step, axis=1 - axis)
            seen = np.roll(reached, step, axis=1 - axis)
            edge_of_frame = np.zeros_like(reached)
            if axis == 0:
                edge_of_frame[:, 0 if step == 1 else -1] = True
            else:
                edge_of_frame[0 if step == 1 else -1, :] = True
            difference = np.abs(neighbour - stmap)
            usable = reached & seen & ~edge_of_frame & (_larger(difference) < STMAP_EDGE)
            spread = _larger(difference * scale)
            footprint = np.where(usable, np.maximum(footprint, spread), footprint)
    return footprint.astype(np.float32)


def _larger(pairs: np.ndarray) -> np.ndarray:
    """(h, w) the larger of each of the (h, w, 2) `pairs`: as their ``max(axis=-1)``, whose
    reduction over so short an axis takes 15 times as long (a 1080p frame's footprint: 0.14 s
    where it took 0.70)."""
    return np.maximum(pairs[..., 0], pairs[..., 1])


def frame_images(scene: Scene, frame: int, result, plate: np.ndarray) -> FrameImages:
    """The frame's `FrameImages` from the renderer's `result` (a `frame_render.FrameRender`) and
    `plate` ((h, w, 3), the canvas's plate as the camera sees it); denoised first when the scene
    asks (`render.denoise`).

    Raises
    ------
    RenderError
        A frame with non-finite pixels (NaN or inf).
    """
    from bubble_render.render import cryptomatte

    if not np.isfinite(result.image).all():
        raise RenderError(
            f"frame {frame} came out with non-finite pixels (NaN or inf): nothing written for it"
        )

    beauty = denoise(result.beauty) if scene.render.denoise else result.beauty
    element = bubble_element(beauty, result.coverage, plate)
    margin = scene.render.overscan
    composite = over(inside_overscan(element, margin), inside_overscan(plate, margin))
    depth = result.bubble_depth
    passes = {
        "Z": result.depth,
        "N.X": result.normals[..., 0],
        "N.Y": result.normals[..., 1],
        "N.Z": result.normals[..., 2],
        "particleid": result.ids,
        # Nuke's depth convention, 1/z, so that no bubble (and outside the data window) is 0,
        # infinitely far
        "depth.Z": np.where(depth > 0, 1.0 / np.where(depth > 0, depth, 1.0), 0.0),
    }
    for index, name in enumerate(("forward.u", "forward.v", "backward.u", "backward.v")):
        passes[name] = result.vectors[..., index]
    reached = result.transmit.sum(axis=-1) > 0  # the pixels whose paths reached the plate
    for index, (axis, size) in enumerate(zip("uv", scene.render.resolution, strict=True)):
        # 0-1 across the plate's frame, which the overscan lies outside
        across = result.stmap[..., index]
        if margin:
            across = np.where(reached, (across * (size + 2 * margin) - margin) / size, 0.0)
        passes[f"stmap.{axis}"] = across
    passes[FOOTPRINT_LAYER] = stmap_footprint(
        np.dstack([passes["stmap.u"], passes["stmap.v"]]), reached, scene.render.resolution
    )
    for name in ("reflect", "transmit"):
        for index, channel in enumerate("RGB"):
            passes[f"{name}.{channel}"] = getattr(result, name)[..., index]
    passes.update(cryptomatte.layers(result.slots, result.slot_coverage, result.bubble_ids))
    return FrameImages(
        frame,
        element,
        composite,
        {name: np.asarray(layer, dtype=np.float32) for name, layer in passes.items()},
        result.spp,
    )
