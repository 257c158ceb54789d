"""Agents by name: `make_agent("baseline")`, a shipped trained agent `make_agent("zoo:NAME")`
(`agents.zoo`), or a learned agent by the path of a checkpoint folder or a training run
directory: `make_agent("runs/tsac-hit-seed0")`."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from agents.base import Agent
from agents.simple import HoldAgent, RandomWalkAgent


def _baseline() -> Agent:
    from agents.baseline import BaselineAgent  # pinocchio and osqp load only when asked for

    return BaselineAgent()


def _weak_baseline() -> Agent:
    from agents.baseline import WEAK_SKILL, BaselineAgent, BaselineConfig

    agent = BaselineAgent(BaselineConfig(skill=WEAK_SKILL))
    agent.name = "baseline-weak"
    return agent


_FACTORIES: dict[str, Callable[[], Agent]] = {
    "baseline": _baseline,
    "baseline-weak": _weak_baseline,
    "hold": HoldAgent,
    "random": RandomWalkAgent,
}


def agent_names() -> tuple[str, ...]:
    return tuple(sorted(_FACTORIES))


def register_agent(name: str, factory: Callable[[], Agent]) -> None:
    if name in _FACTORIES:
        raise ValueError(f"agent {name!r} is already registered")
    _FACTORIES[name] = factory


def _unknown(name: str) -> ValueError:
    return ValueError(f"unknown agent {name!r}; known agents: {', '.join(agent_names())}, "
                      "a shipped agent zoo:NAME (league zoo list), or a checkpoint path")


def _learned_folder(name: str) -> Path | None:
    """The policy folder a learned agent's name points at: a zoo agent's (its weights
    checked against its card, else a `ZooError`) or an existing path; None for neither."""
    if name.startswith("zoo:"):
        from agents.zoo import zoo_folder

        return zoo_folder(name)
    return Path(name) if Path(name).exists() else None


def is_named_agent(name: str) -> bool:
    """A built-in or zoo agent (played by name), as opposed to a policy folder's path."""
    return name in _FACTORIES or name.startswith("zoo:")


def check_agent_name(name: str) -> None:
    """A `ValueError` unless `make_agent(name)` would find it (without building the agent)."""
    if name not in _FACTORIES and _learned_folder(name) is None:
        raise _unknown(name)


def make_agent(name: str, acting=None) -> Agent:
    """A fresh agent of that name, or loaded from that checkpoint path (acting in `acting`,
    an `agents.tsac.ActingMode`; default `EVAL_MODE`); anything else is a `ValueError`
    listing the known names (a checkpoint that fails to load says why)."""
    factory = _FACTORIES.get(name)
    if factory is not None:
        return factory()
    folder = _learned_folder(name)
    if folder is None:
        raise _unknown(name)
    from agents.learned import load_learned_agent
    from checkpoints.files import CheckpointError

    try:
        return load_learned_agent(folder, mode=acting, name=name if name.startswith("zoo:") else None)
    except CheckpointError as error:
        raise ValueError(f"agent {name!r} does not load: {error}") from None
