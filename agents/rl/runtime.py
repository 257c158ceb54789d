"""Process settings that make the learners fast on this CPU (measured in
`benchmarks/learner_update.py`)."""

from __future__ import annotations

import ctypes
import ctypes.util

import torch

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3


def configure_torch(threads: int) -> None:
    """Intra-op threads for torch, and glibc's allocator told to keep freed blocks.

    The update allocates activations of ~0.5 MB per layer; above glibc's default mmap
    threshold each one is a fresh mapping whose pages fault in on first touch, which cost
    10-40 % of a TSAC update here. Raising the mmap and trim thresholds makes malloc reuse
    the heap. (No effect, and no error, where the C library is not glibc.)
    """
    if threads <= 0:
        raise ValueError(f"threads must be > 0, got {threads}")
    torch.set_num_threads(threads)
    name = ctypes.util.find_library("c")
    if name is None:
        return
    try:
        libc = ctypes.CDLL(name)
        libc.mallopt(_M_MMAP_THRESHOLD, 1 << 28)
        libc.mallopt(_M_TRIM_THRESHOLD, 1 << 30)
    except (OSError, AttributeError):
        pass
