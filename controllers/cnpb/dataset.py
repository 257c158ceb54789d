"""Start and goal joint states for training CNP-B (thesis §3.2.1, Table 3.3).

A *bank* of table points: each a uniformly drawn (x, y) in the option box, its joint posture
from IK at the table's height started from the home pose plus Gaussian noise ("noise around
optimal configurations"), a hitting direction within `max_angle_deg` of +x, and the joint
velocity of the hitting LP (`controllers.hitting`, thesis Eq. 3.1) at that posture — the
fastest end-effector speed along the direction within the joint limits. A goal is a bank
point with its LP velocity scaled by ζ ∈ [0, 1], and a share `rest_goal_fraction` of goals
with ζ = 0 exactly (arrive at rest: what the controller asks for an [x, y] option and after
every hit; a continuous ζ never draws it); a start is a bank point at rest.

Strategies (Table 3.3): FIXED (1) draws the start/goal pairs once; PAIRED (2) pairs bank
points afresh in every minibatch; PRETRAINED (3) starts half of them mid-motion on a
pre-trained planner's plans; FAILURES (4) is 3 with the problems whose plans broke a
constraint kept and fed back into later minibatches (`training.CnpbLearner`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import torch

from controllers.hitting import HittingLPError, max_hitting_velocity
from controllers.kinematics import ArmKinematics, IKError
from envs import constants as C


class Strategy(enum.Enum):
    FIXED = "fixed"
    PAIRED = "paired"
    PRETRAINED = "pretrained"
    """Table 3.3's strategy 3: half the problems start at rest at bank points, half at a random
    phase of a plan made by a pre-trained planner (moving: q̇ and q̈ of that plan), so the
    planner learns to re-plan mid-motion — what a switch of option asks of it."""
    FAILURES = "failures"
    """Table 3.3's strategy 4: strategy 3, and every problem whose plan broke a constraint is
    added to a failure set that a share of each later minibatch is drawn from."""


@dataclass(frozen=True)
class DatasetConfig:
    points: int = 2000
    """Table points in the bank."""
    posture_noise_rad: float = 0.1
    """Std of the noise on the IK's start posture (the home pose)."""
    max_angle_deg: float = 60.0
    velocity_limit_scale: float = 0.8
    """The LP's joint-velocity bounds: this × 0.95 q̇_max (room to spare for the plan)."""
    rest_goal_fraction: float = 0.25
    """Share of goals at rest (ζ = 0) in training minibatches."""
    seed: int = 0

    def __post_init__(self) -> None:
        if self.points < 2:
            raise ValueError(f"the bank needs >= 2 points, got {self.points}")
        if not 0 <= self.rest_goal_fraction <= 1:
            raise ValueError(f"rest_goal_fraction must be in [0, 1], got {self.rest_goal_fraction}")
        if not 0 < self.velocity_limit_scale <= 1:
            raise ValueError(f"velocity_limit_scale must be in (0, 1], got {self.velocity_limit_scale}")


class PointBank(NamedTuple):
    xy: np.ndarray
    """(M, 2) table points, robot frame (m)."""
    q: np.ndarray
    """(M, 7) postures with the end-effector there, at the table's height."""
    q_dot_hit: np.ndarray
    """(M, 7) the hitting LP's joint velocity along each point's direction."""


def build_bank(config: DatasetConfig, kinematics: ArmKinematics | None = None) -> PointBank:
    kinematics = kinematics or ArmKinematics()
    rng = np.random.default_rng(config.seed)
    low, high = np.array(C.GEOMETRY.option_low), np.array(C.GEOMETRY.option_high)
    limit = config.velocity_limit_scale * C.LIMIT_SCALE * C.Q_DOT_MAX
    xy, qs, q_dots = [], [], []
    while len(xy) < config.points:
        point = rng.uniform(low, high)
        angle = np.deg2rad(rng.uniform(-config.max_angle_deg, config.max_angle_deg))
        try:
            q = kinematics.ik_table_point(point, q_init=C.Q_HOME + rng.normal(0.0, config.posture_noise_rad, 7))
            if np.any(np.abs(q) > C.LIMIT_SCALE * C.Q_MAX):
                continue
            jac = kinematics.jacobians(q)[1].ee  # all three rows: the hit keeps the mallet's height
            hit = max_hitting_velocity(jac, np.array([np.cos(angle), np.sin(angle), 0.0]), -limit, limit)
        except (IKError, HittingLPError):
            continue
        xy.append(point)
        qs.append(q)
        q_dots.append(hit.q_dot)
    return PointBank(np.array(xy), np.array(qs), np.array(q_dots))


class Pairs(NamedTuple):
    """A minibatch of planning problems, float32 tensors: (B, 7) each, goal_xy (B, 2)."""

    q0: torch.Tensor
    q_dot0: torch.Tensor
    q_ddot0: torch.Tensor
    qd: torch.Tensor
    q_dotd: torch.Tensor
    goal_xy: torch.Tensor


def draw_pairs(bank: PointBank, n: int, rng: np.random.Generator, rest_goal_fraction: float = 0.0) -> Pairs:
    """n problems from the bank: a start at rest, a goal with ζ × its LP velocity, ζ ~ U[0, 1],
    or ζ = 0 with probability `rest_goal_fraction`."""
    start = rng.integers(len(bank.xy), size=n)
    goal = (start + rng.integers(1, len(bank.xy), size=n)) % len(bank.xy)  # never the start itself
    zeta = rng.uniform(0.0, 1.0, size=(n, 1))
    if rest_goal_fraction > 0:
        zeta[rng.random(n) < rest_goal_fraction] = 0.0
    f = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32)  # noqa: E731
    zeros = np.zeros((n, C.N_JOINTS))
    return Pairs(f(bank.q[start]), f(zeros), f(zeros), f(bank.q[goal]), f(zeta * bank.q_dot_hit[goal]),
                 f(bank.xy[goal]))


def cat_pairs(*parts: Pairs) -> Pairs:
    return Pairs(*(torch.cat(fields) for fields in zip(*parts)))


def take(pairs: Pairs, index: torch.Tensor) -> Pairs:
    return Pairs(*(t[index] for t in pairs))
