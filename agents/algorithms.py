"""Learning algorithms behind one seam: the `Learner` protocol and a registry keyed by the
checkpoint's `kind`.

    algo = algorithm("tsac")                      # or the kind a checkpoint names
    learner = algo.new_learner(algo.make_config(settings), seed=0)
    acting = algo.acting(learner.config)          # agent + policy over fresh networks
    acting.load(learner.policy_tensors())

The trainer (`league train`), the league service and its workers, the checkpoint loaders and
the tournament find an algorithm here; adding one is its own package with an `ALGORITHM`
plus one line in `_BUILTIN`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import torch


class Learner(Protocol):
    """What the trainer and the league need of a learner."""

    config: Any
    kind: str
    steps_seen: int
    updates: int
    buffer: Any
    """Its replay buffer; len() is the transitions it holds."""

    def add(self, obs, option_prev, option, reward: float, next_obs, done: bool, option_boot=None,
            steps: float = 1.0) -> None: ...

    def add_batch(self, batch) -> None: ...

    def due_updates(self) -> int: ...

    def update(self) -> Any: ...

    def update_async(self) -> Any: ...

    def drain_metrics(self) -> tuple[int, dict[str, float], dict[str, int]]: ...

    def policy_tensors(self) -> dict[str, torch.Tensor]: ...

    def save(self, folder: Path, with_buffer: bool = True) -> dict: ...


@dataclass
class Acting:
    """An acting agent over a policy's networks: `agent` acts, `policy` makes the choices
    the learner records, `load(tensors, source=path)` puts published or saved weights into
    it (a `CheckpointError` naming `source` if they do not fit)."""

    agent: Any
    policy: Any
    load: Callable[..., None]


@dataclass(frozen=True)
class Algorithm:
    kind: str
    """Its name on the command line and in checkpoints (`learner.json`, `policy.json`)."""
    summary: str
    make_config: Callable[[Any], Any]
    """The algorithm's config from the shared learner settings (a `TsacConfig`)."""
    new_learner: Callable[..., Learner]
    """new_learner(config, seed, device=torch.device("cpu")) -> Learner."""
    load_learner: Callable[..., Learner]
    """load_learner(folder, device=torch.device("cpu")) -> Learner."""
    acting: Callable[..., Acting]
    """acting(config, mode=None, seed=None, name=..., learner=None) -> Acting: on fresh
    networks, or on `learner`'s own (single-process training)."""
    config_from_json: Callable[[dict], Any]
    config_to_json: Callable[[Any], dict]


#: Built-in algorithms: kind -> "module:attribute" of its `Algorithm` (imported when asked for).
_BUILTIN = {
    "tsac": "agents.tsac.algorithm:ALGORITHM",
    "sac": "agents.flat_sac.algorithm:ALGORITHM",
}
_LOADED: dict[str, Algorithm] = {}


def algorithm_names() -> tuple[str, ...]:
    return tuple(sorted(_BUILTIN))


def algorithm(kind: str) -> Algorithm:
    """The algorithm of that kind; anything else is a ValueError listing the known ones."""
    if kind not in _LOADED:
        if kind not in _BUILTIN:
            raise ValueError(f"unknown algorithm {kind!r}; known: {', '.join(algorithm_names())}")
        module, attribute = _BUILTIN[kind].split(":")
        _LOADED[kind] = getattr(importlib.import_module(module), attribute)
    return _LOADED[kind]


def checkpoint_kind(state: dict) -> str:
    """The algorithm a checkpoint's JSON names. Checkpoints written before flat SAC had a
    kind of its own say 'tsac' with 7-D actions."""
    kind = state.get("kind")
    if kind == "tsac" and len(state.get("config", {}).get("option_low", ())) == 7:
        return "sac"
    return kind
