"""Freed memory kept for the next frame (glibc's allocator).

A frame allocates some tens of megabytes of numpy arrays (the traced pixels' channels, the
frame's channels and layers), then frees them. glibc serves a block over its mmap threshold
(128 KiB at first, rising to the largest block freed) with pages fresh from the kernel, and
gives freed memory at the top of its heap back; so each frame's arrays start as pages the
kernel must map and zero again, one fault each. Measured on the default scene at 16 spp
(llvm, 2 cores): 168-171 ms a frame, 153-156 ms with the thresholds below, the assembly of the
frame going from 17 ms to 9 ms. Resident memory then stays at the largest frame's, which is
what the next frame takes anyway.
"""

from __future__ import annotations

import ctypes

__all__ = ["keep_freed_memory"]

#: mallopt's parameters (glibc's malloc.h) and the values set: blocks up to glibc's largest
#: mmap threshold (32 MiB: a 640x360 frame's channels are 15 MB) come from the heap, and up to
#: 1 GiB of freed heap stays with the process
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
TRIM_THRESHOLD, MMAP_THRESHOLD = 1 << 30, 32 << 20


def keep_freed_memory() -> bool:
    """Keep freed blocks for reuse rather than hand them back (process-wide; a no-op where the
    C library has no ``mallopt``). Whether the thresholds were set."""
    mallopt = getattr(ctypes.CDLL(None), "mallopt", None)
    if mallopt is None:
        return False
    settings = ((M_MMAP_THRESHOLD, MMAP_THRESHOLD), (M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    return all([bool(mallopt(parameter, value)) for parameter, value in settings])
