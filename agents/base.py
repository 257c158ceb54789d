"""The agent interface every player implements (scripted, learned or random)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from envs.parallel_env import OBS_SIZE, OBS_SIZE_WITH_OPPONENT_EE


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


def needs_opponent_ee(agent: Agent) -> bool:
    """Whether `agent` acts only on the 23-float observation (a policy trained on it)."""
    return bool(getattr(agent, "needs_opponent_ee", False))


def observation_for(agent: Agent, obs: np.ndarray, share_opponent_ee: bool = True) -> np.ndarray:
    """`obs` as `agent` takes it: the opponent's end-effector (floats 20-22) for an agent that
    needs it, and for one that can use it where `share_opponent_ee`; the first 20 otherwise."""
    if needs_opponent_ee(agent):
        if len(obs) < OBS_SIZE_WITH_OPPONENT_EE:
            raise ValueError(f"{agent.name} acts on the opponent's end-effector ({OBS_SIZE_WITH_OPPONENT_EE} floats); this env gives "
                             f"{len(obs)} (EnvConfig.opponent_ee_in_obs)")
        return obs
    if share_opponent_ee and getattr(agent, "observes_opponent_ee", False):
        return obs
    return obs[:OBS_SIZE]
