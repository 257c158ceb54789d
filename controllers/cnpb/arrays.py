"""The array library of an input: CNP-B's math is written once for torch (training, with
autograd) and numpy (the controller's planning, where torch's dispatch — 3–4 µs an
operation — costs more than the arithmetic on a plan's few thousand numbers). Both accept the
numpy spellings used here (`concatenate`, `stack`, `cumsum` with `axis=`, `einsum`, `@`)."""

from __future__ import annotations

import numpy as np
import torch


def namespace(x) -> object:
    """`torch` for a tensor, `numpy` otherwise."""
    return torch if isinstance(x, torch.Tensor) else np


def as_array(values, like_dtype) -> np.ndarray | torch.Tensor:
    """`values` as a numpy array for a numpy dtype, else as a tensor of that torch dtype (a
    copy: the env's constraint matrices are read-only arrays)."""
    if isinstance(like_dtype, torch.dtype):
        return torch.as_tensor(np.array(values), dtype=like_dtype)
    return np.asarray(values, dtype=like_dtype)


def transposed(x):
    """A 2-D array's or tensor's transpose, laid out row by row (elementwise work on the rows
    of a strided view runs several times slower in numpy)."""
    return x.T.contiguous() if isinstance(x, torch.Tensor) else np.ascontiguousarray(x.T)


def softplus(x):
    """log(1 + eˣ), without overflow."""
    return torch.nn.functional.softplus(x) if isinstance(x, torch.Tensor) else np.logaddexp(0.0, x)
