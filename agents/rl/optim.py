"""Optimisers (fused Adam) and Polyak averaging for the learners."""

from __future__ import annotations

import torch


def adam(groups: list[dict], capturable: bool = False) -> torch.optim.Adam:
    """Adam with the fused kernel over param groups (each with its own "lr"): one kernel
    call per step instead of one per tensor. `capturable` (CUDA) keeps its step counters on
    the device, so a step can be captured in a CUDA graph."""
    return torch.optim.Adam(groups, fused=True, capturable=capturable)


def polyak(target: list[torch.Tensor], online: list[torch.Tensor], tau: float) -> None:
    """target <- tau online + (1 - tau) target, in one foreach call."""
    with torch.no_grad():
        torch._foreach_lerp_(target, online, tau)
