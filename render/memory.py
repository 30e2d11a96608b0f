"""Freed memory kept for the next frame (glibc's allocator).

A frame allocates some tens of megabytes of numpy arrays (the traced pixels' channels, the
frame's channels and layers), then frees them. glibc serves a block over its mmap threshold
(128 KiB at first, rising to the largest block freed) with pages fresh from the kernel, and
gives freed memory at the top of its heap back; so each frame's arrays start as pages the
kernel must map and zero again, one fault each. Measured on the default scene at 16 spp
(llvm, 2 cores): 168-171 ms a frame, 153-156 ms with the thresholds below, the assembly of the
frame going from 17 ms to 9 ms. Resident memory then stays at the largest frame's, which is
what the next frame takes anyway (in a Dask worker too, whose nanny asks glibc to trim early
so that its monitor sees freed memory: it sees the frames' peak instead).
"""

from __future__ import annotations

import ctypes

__all__ = ["keep_freed_memory"]

#: mallopt's parameters (glibc's malloc.h) and the values set: blocks up to 32 MiB (a 640x360
#: frame's channels are 15 MB; glibc 2.34 and older take no larger mmap threshold) come from
#: the heap, and up to 1 GiB of freed heap stays with the process
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
TRIM_THRESHOLD, MMAP_THRESHOLD = 1 << 30, 32 << 20


def keep_freed_memory() -> bool:
    """Keep freed blocks for reuse rather than hand them back (process-wide). Whether the C
    library took both thresholds (False where it has no ``mallopt``, or refuses them)."""
    mallopt = getattr(ctypes.CDLL(None), "mallopt", None)
    if mallopt is None:
        return False
    # both set, whatever the first answers
    taken = [mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD), mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD)]
    return all(taken)
