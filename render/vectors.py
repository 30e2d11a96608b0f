"""Motion vectors as Nuke reads them: each pixel's bubble surface, moved by its bubble's motion.

Nuke's convention (ScanlineRender writes it, VectorBlur reads it): ``forward.u forward.v`` is
where the surface under a pixel will be in the next frame, ``backward.u backward.v`` where it
was in the previous one, both in pixels from the pixel, u to the right and v up. The surface
point is the pixel's bubble depth on its centre ray; it moves with the bubble that covers most
of the pixel, by the simulation's own motion of that bubble (which follows a merged bubble to
its parents). Pixels no bubble covers get 0.
"""

from __future__ import annotations

import numpy as np

from bubble_render.render.footprint import Pinhole

__all__ = ["motion_vectors"]


def motion_vectors(
    depth: np.ndarray, slots: np.ndarray, motion: np.ndarray, camera: Pinhole
) -> np.ndarray:
    """The pixel motion of each pixel's bubble surface along its bubble's `motion`.

    Parameters
    ----------
    depth : (h, w) float
        The bubble's z-depth at each pixel, in the camera's units.
    slots : (h, w) int
        The covering bubble's row of `motion` + 1 (0: no bubble).
    motion : (N, 3) float
        Each bubble's displacement, in the camera's units.
    camera : Pinhole

    Returns
    -------
    vectors : (h, w, 2) float32
        u (columns, to the right) and v (rows, up) in pixels; 0 where no bubble.
    """
    height, width = slots.shape
    vectors = np.zeros((height, width, 2), dtype=np.float32)
    rows, columns = np.nonzero(slots > 0)
    if len(rows) == 0:
        return vectors
    centre_columns, centre_rows = columns + 0.5, rows + 0.5
    surface = camera.unproject(centre_columns, centre_rows, depth[rows, columns])
    moved = surface + np.asarray(motion, dtype=np.float64)[slots[rows, columns] - 1]
    moved_columns, moved_rows, _ = camera.project(moved)
    vectors[rows, columns, 0] = moved_columns - centre_columns
    vectors[rows, columns, 1] = centre_rows - moved_rows
    return vectors
