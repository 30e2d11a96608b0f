"""Sample numbers for the pixel tracer: one stream per pixel, keyed by the pixel itself.

Each pixel's stream depends on the frame's seed and the pixel's own index only, never on which
other pixels are traced with it: a pixel traced alone, in a bubble's footprint or in the whole
frame gets the same samples, so a footprint render equals the full frame's exactly.

Two kinds, named as Mitsuba's samplers whose sequences they follow:

- ``independent``: uniform pseudorandom numbers (PCG32).
- ``multijitter``: correlated multi-jittered sampling (Kensler, "Correlated Multi-Jittered
  Sampling", Pixar technical memo 13-01, 2013): in each dimension, the pixel's N samples fall
  one in each of N strata (in 2D, one in each row and each column of an m x n grid of cells,
  one per cell), in an order shuffled per pixel and per dimension, so any first k of them are
  a uniform random subset (adaptive sampling may stop early).

The state is a dataclass of JIT arrays, so it travels through Dr.Jit's symbolic loops (the
sample index and the dimension change inside the loop, per lane).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["KINDS", "PixelSamples", "grid"]

#: the sample sequences the tracer knows
KINDS = ("independent", "multijitter")
#: mixes a dimension into a permutation seed (odd constants from Kensler's memo)
_COLUMN_MIX, _ROW_MIX = 0x51633E2D, 0x68BC21EB
#: mixes a round (a further stratified set of samples) into a key: the golden ratio's bits
_ROUND_MIX = 0x9E3779B9
#: the largest float32 under 1: a stratum's jitter near 1 rounds up to exactly 1 in float32,
#: which a sample must never be (a test ``u < p`` with p = 1 would fail)
BELOW_ONE = 1.0 - 2.0**-24


def grid(count: int) -> tuple[int, int]:
    """The m x n cells of `count` 2D strata: the most nearly square factors, m <= n.

    Examples
    --------
    >>> grid(64), grid(12), grid(7)
    ((8, 8), (3, 4), (1, 7))
    """
    columns = math.isqrt(count)
    while count % columns:
        columns -= 1
    return columns, count // columns


@dataclass
class PixelSamples:
    """The sample state of a wavefront of pixels (one lane each).

    Attributes
    ----------
    index : mitsuba.UInt32
        The lane's current sample, 0 to `count` - 1.
    dimension : mitsuba.UInt32
        The next dimension within the sample.
    key : mitsuba.UInt32
        The pixel's permutation key (from the seed and the pixel).
    rng : mitsuba.PCG32
        The pixel's jitter, or its numbers for ``independent``.
    count : int
        Samples a pixel takes at most (the strata).
    stratified : bool
        ``multijitter`` rather than ``independent``.
    """

    index: Any
    dimension: Any
    key: Any
    rng: Any
    count: int
    stratified: bool

    @classmethod
    def seeded(cls, kind: str, pixels, seed, count: int) -> PixelSamples:
        """Streams for the flat pixel indices `pixels` (mitsuba.UInt32), from `seed` (an opaque
        mitsuba.UInt32), for at most `count` samples each."""
        import drjit as dr
        import mitsuba as mi

        if kind not in KINDS:
            raise ValueError(f"unknown sample kind {kind!r}; known: {', '.join(KINDS)}")
        key, stream = mi.sample_tea_32(pixels, seed)
        lanes = dr.width(pixels)
        rng = mi.PCG32(lanes)  # type: ignore[operator]  # left out of mitsuba's stubs
        # seeded afterwards: the constructor would add each lane's position to the sequence
        rng.seed(mi.UInt64(key), mi.UInt64(stream))
        return cls(
            dr.zeros(mi.UInt32, lanes),
            dr.zeros(mi.UInt32, lanes),
            key,
            rng,
            int(count),
            kind == "multijitter",
        )

    def advance(self) -> None:
        """On to the next sample, its first dimension."""
        import drjit as dr
        import mitsuba as mi

        self.index += 1
        self.dimension = dr.zeros(mi.UInt32, dr.width(self.dimension))

    def next_1d(self, active=True):
        import drjit as dr
        import mitsuba as mi

        jitter = self.rng.next_float32(active)
        if not self.stratified:
            self.dimension += 1
            return jitter
        key = self._dimension_key()
        stratum = mi.permute_kensler(self.index % self.count, self.count, key, active)
        return dr.minimum((mi.Float(stratum) + jitter) / self.count, BELOW_ONE)

    def next_2d(self, active=True):
        import drjit as dr
        import mitsuba as mi

        jitter = mi.Point2f(self.rng.next_float32(active), self.rng.next_float32(active))
        if not self.stratified:
            self.dimension += 1
            return jitter
        columns, rows = grid(self.count)
        key = self._dimension_key()
        cell = mi.permute_kensler(self.index % self.count, self.count, key, active)
        row = cell // columns
        column = cell - row * columns
        # the sample's stratum within its cell: one of `rows` across, one of `columns` up, the
        # same shuffle for every cell of a column (of a row), so each fine column and each fine
        # row of the whole square holds one sample
        across = mi.permute_kensler(row, rows, key * _ROW_MIX, active)
        up = mi.permute_kensler(column, columns, key * _COLUMN_MIX, active)
        x = (mi.Float(column * rows + across) + jitter.x) / self.count
        y = (mi.Float(row * columns + up) + jitter.y) / self.count
        return mi.Point2f(dr.minimum(x, BELOW_ONE), dr.minimum(y, BELOW_ONE))

    def _dimension_key(self):
        """The permutation key of the next dimension, in this round of `count` samples."""
        round_ = self.index // self.count
        key = self.key + self.dimension + round_ * _ROUND_MIX
        self.dimension += 1
        return key
