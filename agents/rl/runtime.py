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


DEVICES = ("auto", "cpu", "cuda")


def resolve_device(name: str) -> torch.device:
    """The learner's device: 'auto' is CUDA where torch sees a GPU, else the CPU; 'cuda' (or
    'cuda:N') without one is a ValueError, not a silent fall-back."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError:
        raise ValueError(f"unknown device {name!r}; choose one of {', '.join(DEVICES)} (or cuda:N)") from None
    if device.type not in ("cpu", "cuda"):
        raise ValueError(f"unknown device {name!r}; choose one of {', '.join(DEVICES)} (or cuda:N)")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device {name!r}: torch sees no CUDA GPU here (this torch is {torch.__version__}); "
                         "use --device cpu or auto")
    if device.type == "cuda" and device.index is not None and device.index >= torch.cuda.device_count():
        raise ValueError(f"device {name!r}: there are {torch.cuda.device_count()} CUDA devices")
    return device
