"""CNP-B's constraint losses (thesis Table 3.2) and their weight schedule (Kicki et al.).

Every term is an integral over the trajectory's time of a Huber of the violation,
∫ huber(max(c(t), 0)) dt, approximated on the sample phases with dt = ds / r(s). The
constraint values c are the env's own (`envs.constraints`: what counts as a violation in a
match), so a plan with zero loss keeps every rule the env checks:

    x_loss       end-effector x behind the table's edge (ee_x_lower)
    y_loss       end-effector |y| beyond the side rims (ee_y_upper/lower)
    z_loss       end-effector height off the table height, any deviation |z − z_table|
                 beyond `z_slack_m` (the env tolerates ±2 cm; the plan aims for the surface)
    q_loss       joint positions beyond 0.95 q_max (joint_pos_upper/lower)
    q_dot_loss   joint velocities beyond 0.95 q̇_max (joint_vel_upper/lower)
    q_ddot_loss  joint accelerations beyond `q_ddot_factor` × q̇_max per second (ATACOM's
                 bound; not a row of Table 3.2 nor a rule of the env, but Kicki et al. have
                 it: without it the plans start with spikes of ~100 q̇_max/s, which the arm
                 tracks centimetres off the table's height)
    link_loss    elbow and wrist below 0.25 m (elbow/wrist_z_lower; not a row of Table 3.2,
                 but a rule of the env)
    t_loss       the duration T (shorter plans are better)
    obstacle     the mallet passing within `obstacle_radius_m` of the goal point before the
                 last `obstacle_tail` of the phase ("intermediate points do not include the
                 target point": a strike must arrive at the puck, not brush it on the way)

Total loss Σ_i exp(α_i) L_i, and after each step α_i += γ clip(log(L_i / ε_i), ±10) (Kicki
et al.'s schedule, pkicki/cnp-b `alpha_update`, there once per epoch with γ = 0.01): a term
above its threshold ε_i weighs more and more, one below it falls back — never below its
start, never above `alpha_max`. (A first version only ever raised α by a fixed step: the
weights reached e^20–e^24 in 2,000 steps and would overflow float32 in a long run — thesis
Fig. 4.3's rising loss under strict thresholds.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from controllers.cnpb.arrays import as_array, namespace
from controllers.cnpb.bspline import Trajectory
from controllers.cnpb.kinematics_batch import BatchArmKinematics
from envs import constants as C
from envs.constraints import CONSTRAINT_MATRIX, CONSTRAINT_OFFSET, constraint_slices

LOSS_TERMS: tuple[str, ...] = ("x_loss", "y_loss", "z_loss", "q_loss", "q_dot_loss", "q_ddot_loss", "link_loss", "t_loss",
                               "obstacle")


@dataclass(frozen=True)
class LossConfig:
    huber_delta: float = 0.01
    z_slack_m: float = 0.0
    obstacle_radius_m: float = 0.05
    obstacle_tail: float = 0.15
    q_ddot_factor: float = 8.0
    thresholds: dict[str, float] = field(default_factory=lambda: {
        "x_loss": 1e-6, "y_loss": 1e-6, "z_loss": 1e-5, "q_loss": 1e-6, "q_dot_loss": 1e-6, "q_ddot_loss": 1e-5,
        "link_loss": 1e-6, "t_loss": float("inf"), "obstacle": 1e-6})
    """Above its threshold a term's weight grows; t_loss never (time is minimised, not bounded)."""
    alpha_rate: float = 1e-2
    """γ: the log-weights' step per unit of log(L / ε) (clipped to ±`alpha_log_clip`)."""
    alpha_log_clip: float = 10.0
    alpha_max: float = 30.0
    initial_alpha: dict[str, float] = field(default_factory=lambda: {"t_loss": -5.0})
    """log-weights at the start (0 where not given), also their floor."""

    def __post_init__(self) -> None:
        unknown = sorted((set(self.thresholds) | set(self.initial_alpha)) - set(LOSS_TERMS))
        if unknown:
            raise ValueError(f"unknown CNP-B loss terms {unknown}; terms: {', '.join(LOSS_TERMS)}")
        if self.huber_delta <= 0 or self.alpha_rate < 0 or self.alpha_log_clip <= 0 or not 0 <= self.obstacle_tail < 1:
            raise ValueError("huber_delta and alpha_log_clip must be > 0, alpha_rate >= 0 and obstacle_tail in [0, 1)")


def huber(x: torch.Tensor, delta: float) -> torch.Tensor:
    ax = x.abs()
    return torch.where(ax <= delta, 0.5 * x**2, delta * (ax - 0.5 * delta))


class ConstraintLosses:
    """The terms of `LOSS_TERMS` for a batch of sampled trajectories."""

    def __init__(self, config: LossConfig = LossConfig(), kinematics: BatchArmKinematics | None = None) -> None:
        """In the kinematics' dtype: torch for training, numpy for `constraint_values` of plans."""
        self.config = config
        self.kinematics = kinematics or BatchArmKinematics()
        dtype = self.kinematics.dtype
        self._a_t = as_array(CONSTRAINT_MATRIX.T, dtype)
        self._b = as_array(CONSTRAINT_OFFSET, dtype)
        self._slices = constraint_slices()
        self.q_ddot_max = as_array(config.q_ddot_factor * C.Q_DOT_MAX, dtype)
        """(7,) the acceleration term's bound (rad/s²)."""

    def constraint_values(self, q: torch.Tensor, q_dot: torch.Tensor) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The env's 35 constraint values at each sample (..., 35) of joint positions and
        velocities (..., 7), and the sites' positions."""
        sites = self.kinematics.forward(q)
        state = namespace(q).concatenate([q, q_dot, sites["ee"], sites["elbow"][..., 2:3], sites["wrist"][..., 2:3]],
                                         axis=-1)
        return state @ self._a_t + self._b, sites

    def terms(self, traj: Trajectory, goal_xy: torch.Tensor) -> dict[str, torch.Tensor]:
        """Each term's batch mean (a scalar each); `goal_xy` (B, 2) is the plan's target."""
        return self.terms_and_values(traj, goal_xy)[0]

    def terms_and_values(self, traj: Trajectory, goal_xy: torch.Tensor,
                         phases: torch.Tensor | None = None) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """`terms`, and the constraint values (B, S, 35) they were computed from; `phases`
        (S,) are the samples' phases (default uniform from 0 to 1)."""
        cfg = self.config
        c, sites = self.constraint_values(traj.q, traj.q_dot)
        ds = torch.diff(traj.t, dim=1)
        dt = torch.cat([ds[:, :1] * 0.5, 0.5 * (ds[:, 1:] + ds[:, :-1]), ds[:, -1:] * 0.5], dim=1)  # trapezoid weights

        def integral(violation: torch.Tensor) -> torch.Tensor:  # violation (B, S, k) >= 0
            return (huber(violation, cfg.huber_delta).sum(dim=-1) * dt).sum(dim=1).mean()

        relu = torch.relu
        group = lambda *names: torch.cat([c[..., self._slices[n]] for n in names], dim=-1)  # noqa: E731
        z_off = (sites["ee"][..., 2:3] - C.EE_Z_DESIRED).abs() - cfg.z_slack_m
        q_ddot_over = traj.q_ddot.abs() - self.q_ddot_max
        s = torch.linspace(0.0, 1.0, traj.t.shape[1], dtype=traj.t.dtype) if phases is None else phases.to(traj.t.dtype)
        before_tail = (s < 1.0 - cfg.obstacle_tail).to(traj.t.dtype)
        distance = torch.linalg.norm(sites["ee"][..., :2] - goal_xy[:, None, :], dim=-1)
        return {
            "x_loss": integral(relu(group("ee_x_lower"))),
            "y_loss": integral(relu(group("ee_y_upper", "ee_y_lower"))),
            "z_loss": integral(relu(z_off)),
            "q_loss": integral(relu(group("joint_pos_upper", "joint_pos_lower"))),
            "q_dot_loss": integral(relu(group("joint_vel_upper", "joint_vel_lower"))),
            "q_ddot_loss": integral(relu(q_ddot_over)),
            "link_loss": integral(relu(group("elbow_z_lower", "wrist_z_lower"))),
            "t_loss": traj.duration.mean(),
            "obstacle": integral((relu(cfg.obstacle_radius_m - distance) * before_tail)[..., None]),
        }, c


class LossWeights:
    """log-weights α_i of the terms; `total` weighs them, `step` raises those above threshold."""

    def __init__(self, config: LossConfig = LossConfig(), alpha: dict[str, float] | None = None) -> None:
        self.config = config
        self.alpha = {name: float(config.initial_alpha.get(name, 0.0)) for name in LOSS_TERMS}
        if alpha is not None:
            self.alpha.update({k: float(v) for k, v in alpha.items() if k in self.alpha})

    def total(self, terms: dict[str, torch.Tensor]) -> torch.Tensor:
        return sum(torch.exp(torch.tensor(self.alpha[n], dtype=terms[n].dtype)) * terms[n] for n in LOSS_TERMS)

    def step(self, terms: dict[str, torch.Tensor]) -> list[str]:
        """Move every α by γ log(L / ε) within [its start, alpha_max]; returns the names of
        the terms above their threshold (those whose α rose, unless at the cap)."""
        cfg, raised = self.config, []
        for name in LOSS_TERMS:
            value, threshold = float(terms[name].detach()), cfg.thresholds.get(name, float("inf"))
            with np.errstate(divide="ignore"):
                log_ratio = float(np.clip(np.log(value / threshold), -cfg.alpha_log_clip, cfg.alpha_log_clip))
            floor = float(cfg.initial_alpha.get(name, 0.0))
            self.alpha[name] = float(np.clip(self.alpha[name] + cfg.alpha_rate * log_ratio, floor, max(cfg.alpha_max, floor)))
            if value > threshold:
                raised.append(name)
        return raised
