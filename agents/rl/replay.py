"""A ring buffer of transitions (s, w_prev, w, r, s', done, w_boot, steps) in preallocated
float32 tensors.

`w` is what the learner chose at s (an option for TSAC, an action for flat SAC) and `w_prev`
what it held before. `done` is 1 only for a true termination (a goal, a fault, ...), not a
truncation at the horizon, so the target still bootstraps there. An n-step row
(`agents.rl.nstep`) carries the discounted return of its `steps` rewards in `r`, the state
`steps` later in s' and the option held on arriving there in `w_boot`; a 1-step row has
w_boot = w and steps = 1 (`Batch.one_step`).
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from checkpoints.files import CheckpointError, expect_tensors, load_tensors, save_tensors


class Batch(NamedTuple):
    obs: torch.Tensor
    option_prev: torch.Tensor
    option: torch.Tensor
    reward: torch.Tensor
    next_obs: torch.Tensor
    done: torch.Tensor
    option_boot: torch.Tensor
    """The option held at s' (the bootstrap's w): w itself for a 1-step row."""
    steps: torch.Tensor
    """Rewards summed into `reward` (the bootstrap's discount is gamma ** steps)."""

    @classmethod
    def one_step(cls, obs, option_prev, option, reward, next_obs, done) -> Batch:
        """1-step transitions (tensors with a leading batch dimension)."""
        return cls(obs, option_prev, option, reward, next_obs, done, option, torch.ones_like(torch.as_tensor(reward)))


class ReplayBuffer:
    def __init__(self, capacity: int, obs_dim: int, option_dim: int, device: torch.device | str = "cpu") -> None:
        if capacity <= 0:
            raise ValueError(f"replay capacity must be > 0, got {capacity}")
        self.capacity, self.obs_dim, self.option_dim = capacity, obs_dim, option_dim
        self.device = torch.device(device)
        """Where the rows live: on the learner's device, so a minibatch never crosses to it."""
        widths = {"obs": obs_dim, "option_prev": option_dim, "option": option_dim, "reward": None,
                  "next_obs": obs_dim, "done": None, "option_boot": option_dim, "steps": None}
        self._store = {name: torch.zeros((capacity,) if w is None else (capacity, w), device=self.device)
                       for name, w in widths.items()}
        self.size = 0
        self.pos = 0
        self._size_on_device = torch.zeros((), device=self.device)
        """`size` as a device scalar, for sampling inside a CUDA graph (`sample(..., graphable=True)`)."""

    def _set_size(self, size: int) -> None:
        self.size = size
        self._size_on_device.fill_(size)

    def __len__(self) -> int:
        return self.size

    def add(self, obs, option_prev, option, reward: float, next_obs, done: bool, option_boot=None,
            steps: float = 1.0) -> None:
        row = {
            "obs": obs, "option_prev": option_prev, "option": option,
            "reward": reward, "next_obs": next_obs, "done": float(done),
            "option_boot": option if option_boot is None else option_boot, "steps": float(steps),
        }
        for name, value in row.items():
            value = torch.as_tensor(np.asarray(value, dtype=np.float32))
            if not bool(torch.isfinite(value).all()):
                raise ValueError(f"replay: non-finite {name} {value.tolist()}")
            self._store[name][self.pos] = value
        self.pos = (self.pos + 1) % self.capacity
        self._set_size(min(self.size + 1, self.capacity))

    def add_many(self, batch: Batch) -> None:
        """Append a batch of transitions (rows of equal length), wrapping around."""
        n = batch.obs.shape[0]
        for name, value in batch._asdict().items():
            if value.shape[0] != n:
                raise ValueError(f"replay.add_many: {name} has {value.shape[0]} rows, expected {n}")
            if not bool(torch.isfinite(value).all()):
                raise ValueError(f"replay.add_many: non-finite values in {name}")
        idx = (self.pos + torch.arange(n, device=self.device)) % self.capacity
        for name, value in batch._asdict().items():
            self._store[name][idx] = value.to(self.device, torch.float32)
        self.pos = (self.pos + n) % self.capacity
        self._set_size(min(self.size + n, self.capacity))

    def newest(self, n: int) -> Batch:
        """The newest min(n, len) rows, newest first (what the learner saw last)."""
        n = min(n, self.size)
        idx = (self.pos - 1 - torch.arange(n, device=self.device)) % self.capacity
        return Batch(*(self._store[name].index_select(0, idx) for name in Batch._fields))

    def sample(self, batch_size: int, generator: torch.Generator | None, graphable: bool = False) -> Batch:
        """Uniform rows. `graphable` draws them from the device copy of the size (no host
        value baked in), so a CUDA graph that captured the draw keeps sampling the whole,
        growing buffer on replay."""
        if self.size == 0:
            raise RuntimeError("replay: sample() from an empty buffer")
        if graphable:
            u = torch.rand(batch_size, generator=generator, device=self.device)
            size = self._size_on_device
            idx = torch.minimum((u * size).long(), size.long() - 1)  # u * size may round up to size
        else:
            idx = torch.randint(self.size, (batch_size,), generator=generator, device=self.device)
        return Batch(*(self._store[name].index_select(0, idx) for name in Batch._fields))

    # ------------------------------------------------------------------ persistence
    def save(self, path: Path) -> dict:
        """Write the filled rows as safetensors; returns the metadata `load` needs."""
        sha = save_tensors(path, {name: t[: self.size] for name, t in self._store.items()})
        return {"file": Path(path).name, "sha256": sha, "size": self.size, "pos": self.pos, "capacity": self.capacity}

    def load(self, path: Path, meta: dict) -> None:
        tensors = load_tensors(path, meta.get("sha256"))
        if "option_boot" not in tensors and "steps" not in tensors and "option" in tensors:
            # a buffer written before n-step returns: its rows are 1-step ones
            tensors["option_boot"] = tensors["option"]
            tensors["steps"] = torch.ones(tensors["option"].shape[0])
        size, pos = int(meta["size"]), int(meta["pos"])
        if not (0 <= size <= self.capacity and 0 <= pos < max(self.capacity, 1)):
            raise CheckpointError(f"replay file {path}: size {size} / pos {pos} do not fit capacity {self.capacity}")
        shapes = {name: (size, *t.shape[1:]) for name, t in self._store.items()}
        expect_tensors(path, tensors, shapes)
        for name, t in self._store.items():
            t.zero_()
            t[:size] = tensors[name]
        self._set_size(size)
        self.pos = pos
