"""CNP-B as a low-level `Controller`: plan on a new option, follow the spline, re-plan from
the commanded state on a switch.

The option is the thesis's [x, y, ρ, η] (target on the table, robot frame; hit direction ρ
in rad from +x; speed scale η ∈ [0, 1]: the goal velocity is η × the hitting LP's along ρ)
or ATACOM's [x, y] (arrive at rest). The goal posture comes from IK at the table's height
started from the home posture, as the training bank's goals are (a warm start from the last
goal drifts toward the joint limits and failed 3 % of the option box in 200 iterations; from
home none fail, in 0.2 ms mean). A new option re-plans from the state the previous plan
commands at that instant — (q, q̇, q̈) — so a switch never breaks continuity of the command
(the thesis's CNP-B re-planned from elsewhere and broke the velocity limits under frequent
terminations, §4.2.1). When a plan ends it is followed by one from its end to the target at
rest. Commands are clipped to 0.95 × the limits as a last safety net.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import torch

from controllers.cnpb.bspline import SplineBasis, control_points, evaluate
from controllers.cnpb.network import CnpbNetwork
from controllers.hitting import HittingLPError, max_hitting_velocity
from controllers.kinematics import ArmKinematics, IKConfig, IKError
from envs import constants as C

Q_PART = slice(6, 6 + C.N_JOINTS)
_GOAL_IK = IKConfig(max_iterations=60)


@dataclass(frozen=True)
class CnpbControllerConfig:
    follow_samples: int = 256
    """Phases at which a plan is evaluated for following (interpolated in time between)."""
    velocity_limit_scale: float = 0.8
    """The hitting LP's bounds: this × 0.95 q̇_max (as in training)."""


class _Plan:
    def __init__(self, t: np.ndarray, q: np.ndarray, q_dot: np.ndarray, q_ddot: np.ndarray) -> None:
        self.t, self.q, self.q_dot, self.q_ddot = t, q, q_dot, q_ddot

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = min(max(t, 0.0), self.duration)
        i = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 2))
        w = (t - self.t[i]) / max(self.t[i + 1] - self.t[i], 1e-12)
        lerp = lambda a: (1 - w) * a[i] + w * a[i + 1]  # noqa: E731
        return lerp(self.q), lerp(self.q_dot), lerp(self.q_ddot)


class CnpbController:
    def __init__(self, network: CnpbNetwork, config: CnpbControllerConfig = CnpbControllerConfig(),
                 kinematics: ArmKinematics | None = None) -> None:
        self.network = network.eval()
        self.config = config
        self.basis = SplineBasis(replace(network.config.spline, samples=config.follow_samples), dtype=torch.float64)
        self.kinematics = kinematics or ArmKinematics()
        self._limit = config.velocity_limit_scale * C.LIMIT_SCALE * C.Q_DOT_MAX
        self._plan: _Plan | None = None
        self._option: np.ndarray | None = None
        self._t = 0.0
        self._q_goal: np.ndarray | None = None
        self.plans = 0
        self.planning_s: list[float] = []
        """Wall time of every plan (IK, LP, network, spline), for the benchmark."""

    def reset(self, q: np.ndarray) -> None:
        q = np.asarray(q, dtype=float)
        zero = np.zeros(C.N_JOINTS)
        self._plan = _Plan(np.array([0.0, 1e-9]), np.stack([q, q]), np.stack([zero, zero]), np.stack([zero, zero]))
        self._option, self._t, self._q_goal = None, 0.0, q

    def command(self, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
        option = np.asarray(option, dtype=float)
        if option.shape not in ((2,), (4,)) or not np.isfinite(option).all():
            raise ValueError(f"CNP-B takes an option [x, y] or [x, y, rho, eta] (finite), got {option.tolist()}")
        if self._plan is None:
            self.reset(np.asarray(obs)[Q_PART])
        if self._option is None or not np.array_equal(option, self._option):
            self._replan(option, rest=option.shape == (2,))
            self._option = option.copy()
        elif self._t >= self._plan.duration and np.abs(self._plan.q_dot[-1]).max() > 0:
            self._replan(self._option[:2], rest=True)  # the plan arrived moving: come to rest at the target
        self._t += C.CONTROL_DT_S
        q, q_dot, _ = self._plan.state(self._t)
        q = np.clip(q, -C.LIMIT_SCALE * C.Q_MAX, C.LIMIT_SCALE * C.Q_MAX)
        q_dot = np.clip(q_dot, -C.LIMIT_SCALE * C.Q_DOT_MAX, C.LIMIT_SCALE * C.Q_DOT_MAX)
        return np.stack([q, q_dot])

    def commanded_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) the current plan commands now: where a re-plan starts."""
        return self._plan.state(self._t)

    # ------------------------------------------------------------------ planning
    def _goal(self, option: np.ndarray, q_start: np.ndarray, rest: bool) -> tuple[np.ndarray, np.ndarray]:
        xy = np.clip(option[:2], C.GEOMETRY.option_low, C.GEOMETRY.option_high)
        try:
            q_goal = self.kinematics.ik_table_point(xy, q_init=C.Q_HOME, config=_GOAL_IK)
        except IKError:
            q_goal = self._q_goal if self._q_goal is not None else q_start  # unreachable: stay on the last goal
        q_dot_goal = np.zeros(C.N_JOINTS)
        if not rest:
            rho, eta = float(option[2]), float(np.clip(option[3], 0.0, 1.0))
            try:
                jac = self.kinematics.jacobians(q_goal)[1].ee
                hit = max_hitting_velocity(jac, np.array([np.cos(rho), np.sin(rho), 0.0]), -self._limit, self._limit)
                q_dot_goal = eta * hit.q_dot
            except HittingLPError:
                pass
        return q_goal, q_dot_goal

    @torch.no_grad()
    def _replan(self, option: np.ndarray, rest: bool) -> None:
        start = time.perf_counter()
        q0, q_dot0, q_ddot0 = self.commanded_state()
        q_goal, q_dot_goal = self._goal(option, q0, rest)
        args = tuple(torch.as_tensor(np.asarray(a, dtype=np.float64))[None] for a in (q0, q_dot0, q_ddot0, q_goal, q_dot_goal))
        free, r_ctrl = self.network(*(a.float() for a in args))
        # The boundary solve and the samples in float64: the plan starts at the commanded state
        # to ~1e-12, whatever the network's float32 rounding.
        traj = evaluate(self.basis, control_points(self.basis, *args, free.double(), r_ctrl.double()), r_ctrl.double())
        self._plan = _Plan(*(x[0].numpy() for x in (traj.t, traj.q, traj.q_dot, traj.q_ddot)))
        self._t, self._q_goal = 0.0, q_goal
        self.plans += 1
        self.planning_s.append(time.perf_counter() - start)
