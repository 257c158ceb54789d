"""The agent interface every player implements (scripted, learned or random)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Agent(Protocol):
    """A player: observations in its own base frame in, joint commands out.

    `act` takes the 20-float observation of `envs.parallel_env` and returns a (2, 7) array
    [q_desired, q_dot_desired]. `reset` starts a new episode; a seed makes it reproducible.
    An agent with a true `observes_opponent_ee` attribute also takes the 23-float one (the
    opponent's end-effector appended) where the env provides it; `observation_for` gives
    every agent the width it takes.
    """

    name: str

    def reset(self, seed: int | None = None) -> None: ...

    def act(self, obs: np.ndarray) -> np.ndarray: ...


BASE_OBS_SIZE = 20
"""The observation every agent takes (`envs.parallel_env` without the opponent's end-effector)."""


def observation_for(agent: Agent, obs: np.ndarray) -> np.ndarray:
    """`obs` as `agent` takes it: the opponent's end-effector (floats 20-22) only for an agent
    that observes it."""
    return obs if getattr(agent, "observes_opponent_ee", False) else obs[:BASE_OBS_SIZE]
