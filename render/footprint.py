"""Where the bubbles can change a frame: the pixels whose camera rays may meet a bubble.

A camera ray that meets no bubble sees the plate's own texel (the plate fills the view exactly),
so only the pixels whose rays can reach a bubble's bounds need tracing; all the others are the
plate. Reflections of one bubble in another and refraction through them need nothing more: any
path that sees a bubble starts with a camera ray that meets one.

Each bubble's bounds are the box of its vertices; its footprint the screen rectangle of the
box's eight projected corners (the projection of a convex set is the hull of its corners'
projections), widened by the thin lens' circle of confusion at the box's nearest and farthest
depths (rays from the lens' rim reach a point at depth z from film positions up to
``aperture |1/z - 1/focus|`` away, in tangent units, at its largest at either end of a depth
range), and padded by `PADDING` pixels against rounding: the box pixel filter keeps every sample
in its own pixel.

A rectangle holds a round bubble's disc and its corners, a fifth of it, which no ray of theirs
can meet: the JIT variants trace only the pixels of a rectangle that can see the bubble's
bounding sphere (`footprint_pixels`). A pixel can when its centre's ray passes within the
sphere's angular radius of its centre, plus the angle its padded, blurred pixel spans: film
positions that far apart in tangent units are rays no farther apart in angle (the gnomonic
projection shrinks distances, never stretches them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = [
    "PADDING",
    "Footprint",
    "Pinhole",
    "bubble_rectangles",
    "footprint_pixels",
    "merged_rectangles",
    "pixel_owners",
]

#: pixels added around each rectangle
PADDING = 1


@dataclass(frozen=True)
class Pinhole:
    """The camera as projection, in any one frame of units.

    position, forward, up : (3,) float
        Centre of projection, unit viewing direction, an up vector (not parallel to forward).
    tangent : float
        ``tan(fov / 2)``, horizontal.
    width, height : int
        Image size, pixels.
    aperture : float
        Thin lens radius (0: a pinhole).
    focus_distance : float
        Depth of the plane in focus (unused for a pinhole).
    """

    position: np.ndarray
    forward: np.ndarray
    up: np.ndarray
    tangent: float
    width: int
    height: int
    aperture: float = 0.0
    focus_distance: float = 1.0

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The camera's unit right, up and forward directions."""
        forward = np.asarray(self.forward, dtype=np.float64)
        forward = forward / np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        return right, np.cross(right, forward), forward

    @property
    def pixels_per_tangent(self) -> float:
        return self.width / (2.0 * self.tangent)

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Film position and depth of (..., 3) `points`: continuous column and row (pixel
        centres at half-integers, rows down) and z-depth along `forward`, each (...)."""
        right, upward, forward = self.axes()
        relative = np.asarray(points, dtype=np.float64) - np.asarray(self.position, np.float64)
        depth = relative @ forward
        safe_depth = np.where(depth > 0, depth, 1.0)
        columns = relative @ right / safe_depth * self.pixels_per_tangent + self.width / 2
        rows = self.height / 2 - relative @ upward / safe_depth * self.pixels_per_tangent
        return columns, rows, depth

    def unproject(self, columns: np.ndarray, rows: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """(..., 3) the points at z-`depth` seen at film positions (`columns`, `rows`), the
        inverse of `project`."""
        right, upward, forward = self.axes()
        x = (np.asarray(columns, dtype=np.float64) - self.width / 2) / self.pixels_per_tangent
        y = (self.height / 2 - np.asarray(rows, dtype=np.float64)) / self.pixels_per_tangent
        direction = forward + x[..., None] * right + y[..., None] * upward
        return np.asarray(self.position, np.float64) + np.asarray(depth)[..., None] * direction


def bubble_rectangles(lows: np.ndarray, highs: np.ndarray, camera: Pinhole) -> np.ndarray:
    """The screen rectangle each box of bubble bounds can reach.

    Parameters
    ----------
    lows, highs : (N, 3) float
        Each bubble's bounding box, in the camera's units.
    camera : Pinhole

    Returns
    -------
    rectangles : (N, 4) int
        ``column_start, row_start, column_stop, row_stop`` (stops exclusive), clipped to the
        image; the whole image for a box that reaches behind the camera's plane. Empty
        (start >= stop) for a box wholly outside the view.
    """
    lows, highs = np.atleast_2d(lows), np.atleast_2d(highs)
    # the eight corners of each box: (N, 8, 3)
    pick = np.array([[(i >> axis) & 1 for axis in range(3)] for i in range(8)], dtype=bool)
    corners = np.where(pick[None], highs[:, None, :], lows[:, None, :])
    columns, rows, depth = camera.project(corners)
    relative = corners - np.asarray(camera.position, dtype=np.float64)
    behind = (depth <= 1e-9 * np.maximum(1.0, np.abs(relative).max(axis=2))).any(axis=1)
    blur = np.zeros(len(lows))
    if camera.aperture > 0:
        safe_depth = np.where(depth > 0, depth, 1.0)
        nearest, farthest = safe_depth.min(axis=1), safe_depth.max(axis=1)
        inverse_focus = 1.0 / camera.focus_distance
        blur = camera.aperture * np.maximum(
            np.abs(1.0 / nearest - inverse_focus), np.abs(1.0 / farthest - inverse_focus)
        )
    blur = blur * camera.pixels_per_tangent
    columns_low, columns_high = columns.min(axis=1) - blur, columns.max(axis=1) + blur
    rows_low, rows_high = rows.min(axis=1) - blur, rows.max(axis=1) + blur
    limits = np.array([camera.width, camera.height, camera.width, camera.height])
    rectangles = np.stack(
        [
            np.floor(columns_low) - PADDING,
            np.floor(rows_low) - PADDING,
            np.ceil(columns_high) + PADDING,
            np.ceil(rows_high) + PADDING,
        ],
        axis=1,
    )
    rectangles = np.clip(np.nan_to_num(rectangles), 0, limits).astype(np.int64)
    rectangles[behind] = [0, 0, camera.width, camera.height]
    return rectangles


class Footprint(NamedTuple):
    """What a sub-frame state's bubbles can reach on screen.

    rectangles : (N, 4) int
        Each bubble's screen rectangle, as `bubble_rectangles` gives it.
    spheres : ((N, 3) float, (N,) float) or None
        Each bubble's bounding sphere, centre and radius in the camera's units (None: every
        pixel of the rectangles).
    """

    rectangles: np.ndarray
    spheres: tuple[np.ndarray, np.ndarray] | None = None


def footprint_pixels(footprint: Footprint, camera: Pinhole) -> np.ndarray:
    """(n,) int, ascending: the flat indices (row * width + column) of the pixels in some
    bubble's rectangle whose rays can meet its bounding sphere (all of the rectangle where the
    sphere reaches the camera's plane, or none is given)."""
    rectangles = np.asarray(footprint.rectangles, dtype=np.int64).reshape(-1, 4)
    mask = np.zeros((camera.height, camera.width), dtype=bool)
    tested = np.zeros(len(rectangles), dtype=bool)
    if footprint.spheres is not None:
        centers, radii = (np.asarray(part, dtype=np.float64) for part in footprint.spheres)
        _, _, forward = camera.axes()
        near = (centers - np.asarray(camera.position, dtype=np.float64)) @ forward - radii
        tested = near > 0
    for column_start, row_start, column_stop, row_stop in rectangles[~tested]:
        mask[row_start:row_stop, column_start:column_stop] = True
    if tested.any():
        rectangles, centers, radii = rectangles[tested], centers[tested], radii[tested]
        widths = np.maximum(rectangles[:, 2] - rectangles[:, 0], 0)
        counts = widths * np.maximum(rectangles[:, 3] - rectangles[:, 1], 0)
        # every rectangle's pixels at once: their bubble, and their place in its rectangle
        owner = np.repeat(np.arange(len(rectangles)), counts)
        place = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        columns = rectangles[owner, 0] + place % widths[owner]
        rows = rectangles[owner, 1] + place // widths[owner]
        seen = _sees_sphere(columns, rows, owner, centers, radii, camera)
        mask[rows[seen], columns[seen]] = True
    return np.flatnonzero(mask)


def _sees_sphere(columns, rows, owner, centers, radii, camera: Pinhole) -> np.ndarray:
    """(n,) bool: whether any ray of pixel (`columns`, `rows`) can meet the sphere of its
    `owner`'s row of `centers` (N, 3) and `radii` (N,), each wholly in front of the camera's
    plane."""
    right, upward, forward = camera.axes()
    relative = centers - np.asarray(camera.position, dtype=np.float64)
    distance = np.linalg.norm(relative, axis=1)
    depth = relative @ forward
    blur = np.zeros(len(radii))
    if camera.aperture > 0:
        inverse_focus = 1.0 / camera.focus_distance
        blur = camera.aperture * np.maximum(
            np.abs(1.0 / (depth - radii) - inverse_focus),
            np.abs(1.0 / (depth + radii) - inverse_focus),
        )
    # the pixel's rays leave within half its diagonal, the padding and the lens' blur of its
    # centre's, in tangent units: an angle no larger; add the sphere's own angular radius
    reach = (np.sqrt(0.5) + PADDING) / camera.pixels_per_tangent + blur
    least_cosine = np.cos(np.minimum(np.arcsin(radii / distance) + reach, np.pi))
    # the pixel centre's ray, forward + x right + y up, against each sphere's centre
    x = (columns + 0.5 - camera.width / 2) / camera.pixels_per_tangent
    y = (camera.height / 2 - (rows + 0.5)) / camera.pixels_per_tangent
    along = depth[owner] + x * (relative @ right)[owner] + y * (relative @ upward)[owner]
    return along >= least_cosine[owner] * np.sqrt(1.0 + x * x + y * y) * distance[owner]


def pixel_owners(footprint: Footprint, camera: Pinhole, pixels: np.ndarray) -> np.ndarray:
    """(n,) int: for each of the flat `pixels`, the bubble whose rectangle holds it nearest the
    camera (by its bounding sphere's centre; the last one without spheres), -1 where none does.

    Examples
    --------
    >>> camera = Pinhole(np.zeros(3), np.array([0, 0, -1.0]), np.array([0, 1.0, 0]), 1.0, 4, 1)
    >>> rectangles = np.array([[0, 0, 3, 1], [2, 0, 4, 1]])
    >>> spheres = (np.array([[0, 0, -5.0], [0, 0, -2.0]]), np.ones(2))
    >>> pixel_owners(Footprint(rectangles, spheres), camera, np.arange(4)).tolist()
    [0, 0, 1, 1]
    """
    rectangles = np.asarray(footprint.rectangles, dtype=np.int64).reshape(-1, 4)
    owners = np.full((camera.height, camera.width), -1, dtype=np.int64)
    order = np.arange(len(rectangles))
    if footprint.spheres is not None:
        _, _, forward = camera.axes()
        centers = np.asarray(footprint.spheres[0], dtype=np.float64)
        depth = (centers - np.asarray(camera.position, dtype=np.float64)) @ forward
        order = np.argsort(-depth, kind="stable")  # the farthest first: nearer ones paint over
    for bubble in order.tolist():
        column_start, row_start, column_stop, row_stop = rectangles[bubble]
        owners[row_start:row_stop, column_start:column_stop] = bubble
    return owners.ravel()[np.asarray(pixels, dtype=np.int64)]


def merged_rectangles(rectangles: np.ndarray) -> np.ndarray:
    """Rectangles covering `rectangles`, overlapping ones joined into their common box.

    Joining repeats until no two overlap, so each pixel is in at most one result (a render per
    rectangle then traces no pixel twice). Empty rectangles are dropped.

    Examples
    --------
    >>> merged_rectangles(np.array([[0, 0, 4, 4], [2, 2, 6, 6], [10, 10, 12, 12]])).tolist()
    [[0, 0, 6, 6], [10, 10, 12, 12]]
    """
    pending = [tuple(box) for box in np.asarray(rectangles).tolist() if _area(box) > 0]
    done: list[tuple] = []
    while pending:
        box = pending.pop()
        touching = [other for other in pending + done if _overlap(box, other)]
        if not touching:
            done.append(box)
            continue
        for other in touching:
            (pending if other in pending else done).remove(other)
        corners = np.array([box, *touching])
        pending.append((*corners[:, :2].min(axis=0), *corners[:, 2:].max(axis=0)))
    return np.array(sorted(done), dtype=np.int64).reshape(-1, 4)


def _area(box) -> int:
    return max(0, box[2] - box[0]) * max(0, box[3] - box[1])


def _overlap(first, second) -> bool:
    return (
        first[0] < second[2]
        and second[0] < first[2]
        and first[1] < second[3]
        and second[1] < first[3]
    )
