"""`FlatSacAgent`: SAC acting directly in joint space, kept safe by ATACOM.

Each step the policy (a `TsacOptionPolicy` over the flat-SAC config: beta = 1, so a fresh
action every step) gives a joint-velocity direction in [-1, 1]^7, and
`AtacomController.command_joint_velocity` moves along the constraint manifold's tangent
space as close to it as the constraints allow.
"""

from __future__ import annotations

import numpy as np

from controllers.atacom import AtacomController
from envs import constants as C
from envs.parallel_env import OBS_SIZE


class FlatSacAgent:
    def __init__(self, policy, controller: AtacomController | None = None, name: str = "flat-sac") -> None:
        if policy.config.option_dim != C.N_JOINTS:
            raise ValueError(f"flat SAC acts in {C.N_JOINTS}-D joint space; the policy has {policy.config.option_dim}-D actions")
        self.policy = policy
        self.controller = controller or AtacomController()
        self.name = name
        self._fresh = True
        self.last_option: np.ndarray | None = None

    def reset(self, seed: int | None = None) -> None:
        self.policy.reset(seed)
        self._fresh = True
        self.last_option = None

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        if obs.ndim != 1 or obs.shape[0] < OBS_SIZE:
            raise ValueError(f"{self.name}: observation must have at least {OBS_SIZE} floats, got shape {obs.shape}")
        obs = obs[:OBS_SIZE]
        if self._fresh:
            self.controller.reset(obs[6 : 6 + C.N_JOINTS].astype(float))
            self._fresh = False
        direction = np.asarray(self.policy.option(obs), dtype=float)
        self.last_option = direction
        return self.controller.command_joint_velocity(obs, direction)
