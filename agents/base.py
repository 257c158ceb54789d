"""The agent interface every player implements (scripted, learned or random)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from envs.parallel_env import needs_opponent_ee, observation_for  # noqa: F401  (re-exported; the rule lives beside the widths)


@runtime_checkable
class Agent(Protocol):
    """A player: observations in its own base frame in, joint commands out.

    `act` takes the 20-float observation of `envs.parallel_env` and returns a (2, 7) array
    [q_desired, q_dot_desired]. `reset` starts a new episode; a seed makes it reproducible.
    An agent with a true `observes_opponent_ee` attribute can also use the 23-float one (the
    opponent's end-effector appended: the baseline aims past it) where a match shares it; one
    with a true `needs_opponent_ee` (a policy trained on it) takes only that one.
    `observation_for` gives every agent the width it takes.
    """

    name: str

    def reset(self, seed: int | None = None) -> None: ...

    def act(self, obs: np.ndarray) -> np.ndarray: ...
