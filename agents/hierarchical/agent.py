"""`HierarchicalAgent`: a high-level option policy on top of a low-level controller.

The high level (TSAC's `TsacOptionPolicy`, or any object with `reset(seed)` and
`option(obs) -> (x, y)`, and optionally `target(obs, option) -> (x, y)` where its options are
not the target itself) picks a target point on the table each step; the low level (ATACOM
now, CNP-B later: any `controllers.Controller`) turns it into the env's safe joint command.
With the agent interface, a trained high level plays matches and tournaments like any agent.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from controllers.base import Controller
from envs.obs_layout import OBS_SIZE, OBS_SIZE_WITH_OPPONENT_EE, Q_PART


@runtime_checkable
class OptionPolicy(Protocol):
    def reset(self, seed: int | None = None) -> None: ...

    def option(self, obs: np.ndarray) -> np.ndarray: ...


class HierarchicalAgent:
    def __init__(self, policy: OptionPolicy, controller: Controller, name: str = "hierarchical") -> None:
        self.policy = policy
        self.controller = controller
        self.name = name
        self._fresh = True
        self.last_option: np.ndarray | None = None

    def reset(self, seed: int | None = None) -> None:
        self.policy.reset(seed)
        self._fresh = True
        self.last_option = None

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.act_and_choose(obs)[0]

    def act_and_choose(self, obs: np.ndarray):
        """The joint command and what the high level chose: its `choose(obs)` record (TSAC's
        `OptionChoice`), or None for a policy that only has `option(obs)`."""
        obs = np.asarray(obs)
        width = self.obs_width
        if obs.ndim != 1 or obs.shape[0] < width:
            raise ValueError(f"{self.name}: observation must have at least {width} floats, got shape {obs.shape}")
        obs = obs[:width]
        if self._fresh:  # the controller starts from the arm's state at the episode's start
            self.controller.reset(obs[Q_PART].astype(float))
            self._fresh = False
        choose = getattr(self.policy, "choose", None)
        choice = choose(obs) if choose is not None else None
        option = np.asarray(choice.option if choice is not None else self.policy.option(obs), dtype=float)
        self.last_option = option
        target = getattr(self.policy, "target", None)  # a policy whose options are not the target itself
        goal = option if target is None else target(obs, option)
        return self.controller.command(obs[:OBS_SIZE], goal), choice

    @property
    def obs_width(self) -> int:
        """The observation the high level takes: the thesis's 20 floats, or 23 for a policy
        trained on the opponent's end-effector too (its `obs_dim`)."""
        return int(getattr(self.policy, "obs_dim", OBS_SIZE))

    @property
    def needs_opponent_ee(self) -> bool:
        # The same rule as `TsacConfig.observes_opponent_ee`: only the 23-float width means it.
        return self.obs_width == OBS_SIZE_WITH_OPPONENT_EE
