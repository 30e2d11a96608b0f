"""A rendered frame: the average of its sub-frame states, and its channels and the layers made
from them (`FrameRender`).

Pure numpy: the states come from `tracing`, the frame goes to `passes` and the writer.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from bubble_render.render.cryptomatte import ranked
from bubble_render.render.integrator import SLOTS
from bubble_render.render.tracing import FRAME_CHANNELS, LUMINANCE, TracedState

__all__ = ["FrameRender", "averaged"]


class FrameRender:
    """One rendered frame: the film's channels, and the layers derived from them on first use
    (so that the writer's thread, not the renderer's, does that work).

    Parameters
    ----------
    image : (h, w, len(FRAME_CHANNELS)) float32
        The `FRAME_CHANNELS`, averaged over each pixel's samples: R, G, B; A (1 where the first
        hit is a bubble) and, premultiplied by it, the bubble's camera depth (scene units) and
        normal (x, y, z); ``reflect``, ``transmit`` and the weighted ``stmap``.
    plate_distance : float
        Camera depth of the plate, scene units.
    bubble_ids : (N,) float
        The bubble id of each slot.
    seconds : float
        Wall seconds spent in Mitsuba.
    spp : int
        Samples per pixel over all the frame's sub-frame states.
    samples : (h, w) float32, optional
        Samples each pixel took over all states (0: not traced, the plate); `spp` everywhere
        if not given.
    slots, slot_coverage : (h, w, SLOTS) int, float32, optional
        The bubbles each pixel's camera rays first met, as slot + 1 (0: none), highest coverage
        first, and the share of the samples that met each; none if not given.
    vectors : (h, w, 4) float32, optional
        Motion vectors in pixels: forward u, v to the next frame, backward u, v to the
        previous one (`vectors.motion_vectors`); 0 if not given.
    """

    def __init__(
        self,
        image: np.ndarray,
        plate_distance: float,
        bubble_ids: np.ndarray,
        seconds: float,
        spp: int,
        samples: np.ndarray | None = None,
        slots: np.ndarray | None = None,
        slot_coverage: np.ndarray | None = None,
        vectors: np.ndarray | None = None,
    ):
        self.image = image
        self.plate_distance = plate_distance
        self.bubble_ids = bubble_ids
        self.seconds = seconds
        self.spp = spp
        size = image.shape[:2]
        self.samples = np.full(size, spp, np.float32) if samples is None else samples
        self.slots = np.zeros((*size, SLOTS), np.int64) if slots is None else slots
        self.slot_coverage = (
            np.zeros((*size, SLOTS), np.float32) if slot_coverage is None else slot_coverage
        )
        self.vectors = np.zeros((*size, 4), np.float32) if vectors is None else vectors

    def channel(self, name: str) -> np.ndarray:
        """(h, w) the `FRAME_CHANNELS` channel `name`."""
        return self.image[..., FRAME_CHANNELS.index(name)]

    @property
    def traced(self) -> float:
        """Share of the pixels some state path traced (the others are the plate)."""
        return float((self.samples > 0).mean())

    @property
    def beauty(self) -> np.ndarray:
        """(h, w, 3) linear radiance: the bubbles over the plate."""
        return self.image[..., :3]

    @cached_property
    def coverage(self) -> np.ndarray:
        """(h, w) fraction of each pixel's camera rays whose first hit is a bubble."""
        return np.clip(self.channel("A"), 0.0, 1.0)

    @cached_property
    def _weight(self) -> np.ndarray:
        return np.where(self.channel("A") > 0, self.channel("A"), 1.0)

    @cached_property
    def bubble_depth(self) -> np.ndarray:
        """(h, w) camera z-depth of the bubbles at the pixel (their mean); 0 where none."""
        depth = np.where(self.coverage > 0, self.channel("Z") / self._weight, 0.0)
        return depth.astype(np.float32)

    @cached_property
    def depth(self) -> np.ndarray:
        """(h, w) camera z-depth of the bubble at the pixel; of the plate where none covers it."""
        depth = np.where(self.coverage > 0, self.bubble_depth, self.plate_distance)
        return depth.astype(np.float32)

    @cached_property
    def normals(self) -> np.ndarray:
        """(h, w, 3) world-space unit normal of the bubble at the pixel; 0 where none."""
        start = FRAME_CHANNELS.index("N.X")
        normals = self.image[..., start : start + 3] / self._weight[..., None]
        length = np.linalg.norm(normals, axis=-1, keepdims=True)
        return (normals / np.where(length > 0, length, 1.0)).astype(np.float32)

    @cached_property
    def ids(self) -> np.ndarray:
        """(h, w) the id of the bubble that covers most of the pixel; -1 where none."""
        return np.r_[-1.0, self.bubble_ids][self.slots[..., 0]].astype(np.float32)

    @property
    def reflect(self) -> np.ndarray:
        """(h, w, 3) the bubbles' light that does not come from the plate (reflections of the
        environment, lights)."""
        start = FRAME_CHANNELS.index("reflect.R")
        return self.image[..., start : start + 3]

    @property
    def transmit(self) -> np.ndarray:
        """(h, w, 3) the weight of the plate texel at `stmap` in the bubbles' light: the light
        of paths that reach the plate is ``transmit`` times it."""
        start = FRAME_CHANNELS.index("transmit.R")
        return self.image[..., start : start + 3]

    @cached_property
    def stmap(self) -> np.ndarray:
        """(h, w, 2) the plate coordinate (0-1, v up) the pixel's paths first reached, their
        mean weighted by ``transmit``'s luminance; 0 where none reached it."""
        weight = self.transmit @ LUMINANCE
        start = FRAME_CHANNELS.index("stmap.u")
        weighted = self.image[..., start : start + 2]
        safe = np.where(weight > 0, weight, 1.0)[..., None]
        return np.where(weight[..., None] > 0, weighted / safe, 0.0).astype(np.float32)


def averaged(
    states: list[TracedState], seen_plate: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The frame that is the average of its sub-frame `states`, a state that did not trace a
    pixel having seen the (h, w, 3) `seen_plate` there, exactly: (h, w, len(FRAME_CHANNELS)) its
    channels, (h, w, SLOTS) its ranked slots and their coverage, (h, w) the samples each pixel
    took. The work runs on the pixels some state traced only, so its cost follows the bubbles."""
    height, width = seen_plate.shape[:2]
    plate = seen_plate.reshape(-1, 3)
    if len(states) == 1:
        return _laid_out(states[0], plate, (height, width))
    # each pixel's row among those some state traced (-1: none did)
    row_of = np.full(height * width, -1, dtype=np.int64)
    for state in states:
        row_of[state.pixels] = 0
    reached = np.flatnonzero(row_of >= 0)
    row_of[reached] = np.arange(len(reached))
    count = len(states)
    total = np.zeros((len(reached), len(FRAME_CHANNELS)))
    untraced = np.full(len(reached), count)
    state_slots = np.zeros((len(reached), count * SLOTS), dtype=np.int64)
    state_coverage = np.zeros(state_slots.shape, dtype=np.float32)
    samples = np.zeros(height * width, dtype=np.float32)
    for index, state in enumerate(states):
        rows = row_of[state.pixels]
        total[rows] += state.frame
        untraced[rows] -= 1
        columns = slice(index * SLOTS, (index + 1) * SLOTS)
        state_slots[rows, columns] = state.slots
        state_coverage[rows, columns] = state.coverage / count
        samples[state.pixels] += state.samples
    missed = np.flatnonzero(untraced)
    total[missed, :3] += untraced[missed, None] * plate[reached[missed]]
    image = np.zeros((height * width, len(FRAME_CHANNELS)), dtype=np.float32)
    image[:, :3] = plate
    image[reached] = total / count
    slots = np.zeros((height * width, SLOTS), dtype=np.int64)
    slot_coverage = np.zeros(slots.shape, dtype=np.float32)
    # a pixel whose samples met no bubble keeps no slot: ranking it would give zeros
    met = np.count_nonzero(state_slots, axis=1) > 0
    slots[reached[met]], slot_coverage[reached[met]] = ranked(
        state_slots[met], state_coverage[met], SLOTS
    )
    return (
        image.reshape(height, width, -1),
        slots.reshape(height, width, SLOTS),
        slot_coverage.reshape(height, width, SLOTS),
        samples.reshape(height, width),
    )


def _laid_out(state: TracedState, plate: np.ndarray, size: tuple[int, int]):
    """`averaged` of the one `state` (its slots ranked already): its pixels laid out in the
    frame over the (h * w, 3) `plate`, with no copy of them on the way."""
    height, width = size
    image = np.zeros((height * width, len(FRAME_CHANNELS)), dtype=np.float32)
    image[:, :3] = plate
    image[state.pixels] = state.frame
    slots = np.zeros((height * width, SLOTS), dtype=np.int64)
    slot_coverage = np.zeros(slots.shape, dtype=np.float32)
    slots[state.pixels], slot_coverage[state.pixels] = state.slots, state.coverage
    samples = np.zeros(height * width, dtype=np.float32)
    samples[state.pixels] = state.samples
    return (
        image.reshape(height, width, -1),
        slots.reshape(height, width, SLOTS),
        slot_coverage.reshape(height, width, SLOTS),
        samples.reshape(height, width),
    )
