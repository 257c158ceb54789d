"""Flat SAC as an agent: SAC acting directly in joint space, kept safe by ATACOM.

Each step the policy (a `TsacOptionPolicy` over the flat-SAC config: beta = 1, so a fresh
action every step) gives a joint-velocity direction in [-1, 1]^7, and
`AtacomController.command_joint_velocity` moves along the constraint manifold's tangent
space as close to it as the constraints allow. The agent is a `HierarchicalAgent` whose
"controller" takes that direction instead of a target point.
"""

from __future__ import annotations

import numpy as np

from agents.hierarchical import HierarchicalAgent
from controllers.atacom import AtacomController
from envs import constants as C


class JointVelocityAtacom:
    """`Controller` adapter: the "option" is a joint-velocity direction in [-1, 1]^7."""

    def __init__(self, atacom: AtacomController | None = None) -> None:
        self.atacom = atacom or AtacomController()

    def reset(self, q: np.ndarray) -> None:
        self.atacom.reset(q)

    def command(self, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
        return self.atacom.command_joint_velocity(obs, option)


def flat_sac_agent(policy, name: str = "flat-sac") -> HierarchicalAgent:
    if policy.config.option_dim != C.N_JOINTS:
        raise ValueError(f"flat SAC acts in {C.N_JOINTS}-D joint space; the policy has {policy.config.option_dim}-D actions")
    return HierarchicalAgent(policy, JointVelocityAtacom(), name=name)
