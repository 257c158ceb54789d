"""ATACOM: acting on the tangent space of the constraint manifold (Liu et al., CoRL 2021;
"Safe Reinforcement Learning on the Constraint Manifold", 2024), velocity-controlled.

The arm q_dot = u_q is constrained by an equality f(q) = 0 (end-effector at table height)
and k inequalities g(q) <= 0 (`controllers.constraints.POSITION_INEQUALITY_ROWS`). Each
inequality becomes an equality with a slack variable mu >= 0,

    c(q, mu) = [f(q); g(q) + mu] = 0,   slack dynamics  mu_dot = A(mu) u_mu,  A = diag(beta mu),

so that the slack can never cross zero. With J_c = [[J_f, 0], [J_g, A(mu)]] the control is

    [q_dot; mu_dot] = N_c alpha - K_c J_c^+ c(q, mu),

where N_c is an orthonormal basis of the null space of J_c (the manifold's tangent space)
and alpha the action in it. Since |alpha| is bounded, |d g_i/dt| <= beta mu_i |alpha|: a
constraint is approached at most exponentially and never crossed; the error-correction
term pulls back any drift (and the equality). The slack is re-read from the measured state
every step from the controller's reference state (which the robot tracks within a few
mrad), mu = max(-(g(q) + margin), mu_min), with a small margin inside each constraint so
that the tracking error cannot carry the measured state across it.

Smooth basis: N_c is built from a fixed reference basis B of the equality's null space at
the home pose, projected, lifted to the slack coordinates and orthonormalised by a
Cholesky factor — a continuous function of (q, mu), so it never flips between steps.

The option (target x, y) becomes an end-effector velocity v = clip(gain (w - ee_xy), +-v_max)
(thesis: gain 30, v_max 1.5 m/s); alpha is the least-squares tangent action that realises v,
plus a null-space pull toward the start posture, bounded in norm. The joint velocity is then
scaled into the velocity limits and integrated inside the position limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy.linalg import lapack

from controllers.constraints import POSITION_INEQUALITY_ROWS, evaluate
from controllers.kinematics import ArmKinematics
from controllers.reference import JointReference
from envs import constants as C
from envs.obs_layout import OBS_SIZE, Q_DOT_PART, Q_PART

_N = C.N_JOINTS


@dataclass(frozen=True)
class AtacomConfig:
    ee_velocity_gain: float = 30.0
    """Gain (1/s) from the option's position error to the end-effector velocity (thesis 30)."""
    ee_speed_max: float = 1.5
    """Clip (m/s) of each component of that velocity (thesis 1.5)."""
    error_gain: float = 20.0
    """K_c (1/s) of the error correction -K_c J_c^+ c; 20 settles a drift in ~50 ms at 50 Hz."""
    slack_beta: float = 4.0
    """Slack dynamics A(mu) = beta mu; with |alpha| <= action_max a constraint decays by at most
    a factor (1 - beta action_max dt) per step, so beta action_max dt must stay < 1."""
    slack_min: float = 1e-3
    """Floor of the slack (keeps A(mu) invertible at an active constraint)."""
    action_max: float = 2.5
    """Bound on |alpha|, the tangent-space action (rad/s scale)."""
    posture_gain: float = 2.0
    """Null-space pull (1/s) toward the posture at `reset`, inside the task's null space."""
    velocity_fraction: float = 0.85
    """Commands stay within this fraction of the 0.95 x velocity limits (tracking margin)."""
    acceleration_factor: float = 10.0
    """Joint accelerations stay within this multiple of the velocity limits (per second);
    the iiwa's are about 10x. Bounding the change of the command keeps the PD from
    overshooting the velocity limits when the option jumps."""
    task_damping: float = 1e-4
    """Damping of the least-squares map from the end-effector velocity to alpha."""
    joint_margin: float = 0.02
    """Extra margin (rad) inside the 0.95 x joint position limits kept by the manifold."""
    cartesian_margin: float = 0.01
    """Extra margin (m) inside the end-effector box and the elbow/wrist heights."""
    resync_threshold: float = 0.05
    """If the measured joints are further (rad) from the controller's reference, restart
    the reference from the measurement (after a collision or a reset of the env)."""
    option_x_range: tuple[float, float] = field(
        default_factory=lambda: (C.GEOMETRY.option_low[0], C.GEOMETRY.option_high[0]))
    """The option box, robot frame (m): the table's (`envs.constants.TableGeometry`)."""
    option_y_abs_max: float = field(default_factory=lambda: C.GEOMETRY.option_high[1])

    def __post_init__(self) -> None:
        if self.slack_beta * self.action_max * C.CONTROL_DT_S >= 1.0:
            raise ValueError("slack_beta * action_max * dt must be < 1 for the slack to stay positive")
        for name in ("ee_velocity_gain", "ee_speed_max", "error_gain", "slack_beta", "slack_min", "action_max"):
            if getattr(self, name) <= 0:
                raise ValueError(f"AtacomConfig.{name} must be > 0")


@dataclass(frozen=True)
class AtacomStep:
    """What one `command` computed (for tests and diagnostics)."""

    slack: np.ndarray
    basis: np.ndarray
    """N_c, (7 + k, 6)."""
    jacobian: np.ndarray
    """J_c, (1 + k, 7 + k)."""
    alpha: np.ndarray
    q_dot: np.ndarray
    ee_velocity_desired: np.ndarray


class _Manifold(NamedTuple):
    q: np.ndarray
    ee_pos: np.ndarray
    ee_jacobian_xy: np.ndarray
    slack: np.ndarray
    basis: np.ndarray
    jacobian: np.ndarray
    residual: np.ndarray
    """c(q, mu): the equality's error, then g(q) + margin + mu."""


def tangent_basis(
    jac_eq: np.ndarray, jac_ineq: np.ndarray, slack_rate: np.ndarray, reference: np.ndarray
) -> np.ndarray:
    """Orthonormal basis (n + k, n - 1) of the null space of [[j_eq, 0], [J_ineq, diag(slack_rate)]].

    `jac_eq` is the one equality row (n,); `reference` (n, n - 1) a fixed basis of its null
    space at a reference configuration. Projecting it onto the current null space of j_eq,
    lifting it to the slack coordinates (mu_dot = -diag(slack_rate)^-1 J_ineq q_dot) and
    orthonormalising with a Cholesky factor gives a basis that varies continuously with its
    inputs. (LAPACK is called directly: numpy's wrappers cost more than these 6 x 6 solves.)
    """
    n = jac_eq.shape[0]
    q_part = reference - jac_eq[:, None] * ((jac_eq @ reference) / (jac_eq @ jac_eq))
    lifted = np.empty((n + jac_ineq.shape[0], reference.shape[1]))
    lifted[:n] = q_part
    np.divide(jac_ineq @ q_part, -slack_rate[:, None], out=lifted[n:])
    chol, info = lapack.dpotrf(lifted.T @ lifted, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError("tangent basis: the projected reference basis lost rank")
    basis_t, info = lapack.dtrtrs(chol, lifted.T, lower=1)  # L^-1 lifted^T
    return basis_t.T


def constraint_jacobian(jac_eq: np.ndarray, jac_ineq: np.ndarray, slack_rate: np.ndarray) -> np.ndarray:
    """J_c = [[j_eq, 0], [J_ineq, diag(slack_rate)]], (1 + k, n + k)."""
    n = jac_eq.shape[0]
    k = jac_ineq.shape[0]
    out = np.zeros((1 + k, n + k))
    out[0, :n] = jac_eq
    out[1:, :n] = jac_ineq
    out.reshape(-1)[(n + k) * 1 + n :: n + k + 1] = slack_rate  # the diagonal of out[1:, n:]
    return out


def least_norm(jacobian: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """J^+ r for a full-row-rank J, through the SPD normal equations (J J^T) y = r."""
    y, info = lapack.dposv(jacobian @ jacobian.T, residual)[1:]
    if info != 0:
        raise np.linalg.LinAlgError("least_norm: J J^T is not positive definite")
    return jacobian.T @ y


def clip_option(option: np.ndarray, config: AtacomConfig) -> np.ndarray:
    return np.array(
        [
            min(max(option[0], config.option_x_range[0]), config.option_x_range[1]),
            min(max(option[1], -config.option_y_abs_max), config.option_y_abs_max),
        ]
    )


class AtacomController:
    """ATACOM as a `Controller`: option (target x, y) -> [q_desired, q_dot_desired]."""

    def __init__(self, config: AtacomConfig | None = None, kinematics: ArmKinematics | None = None) -> None:
        self.config = config or AtacomConfig()
        self.kinematics = kinematics or ArmKinematics()
        # The equality's null space at the home pose: the fixed reference of the smooth basis.
        _, home_jac = self.kinematics.jacobians(C.Q_HOME)
        _, _, vt = np.linalg.svd(home_jac.ee[2:3])  # rows 1..6 of V^T span its null space
        self._basis_reference = vt[1:].T  # (7, 6)
        self._q_dot_limit = self.config.velocity_fraction * C.LIMIT_SCALE * C.Q_DOT_MAX
        self._q_limit = C.LIMIT_SCALE * C.Q_MAX
        self._q_dot_change_max = self.config.acceleration_factor * C.Q_DOT_MAX * C.CONTROL_DT_S
        self._posture = C.Q_HOME.copy()
        rows = POSITION_INEQUALITY_ROWS
        n_joint_rows = 2 * _N  # the first 14 rows are the joint position limits
        self._margin = np.where(np.arange(len(rows)) < n_joint_rows, self.config.joint_margin, self.config.cartesian_margin)
        self.reference = JointReference(self._q_limit, self.config.resync_threshold)
        self._zeros = np.zeros(_N)  # the reference's velocity plays no part in position constraints
        self.last_step: AtacomStep | None = None

    def reset(self, q: np.ndarray) -> None:
        """Start from joint state `q`, which also becomes the posture to return to."""
        q = np.asarray(q, dtype=float)
        if q.shape != (_N,) or not np.all(np.isfinite(q)):
            raise ValueError(f"reset needs 7 finite joint angles, got {q}")
        self._posture = q.copy()
        self.reference.reset(q)
        self.last_step = None

    def command(self, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
        option = np.asarray(option, dtype=float)
        if option.shape != (2,):
            raise ValueError(f"option must be a target (x, y), got shape {option.shape}")
        if not np.isfinite(option).all():
            raise ValueError(f"ATACOM got a non-finite option {option.tolist()}")
        cfg = self.config
        m = self._manifold(obs)
        target = clip_option(option, cfg)
        # Task: the end-effector velocity toward the option, in the table plane.
        v_des = np.minimum(np.maximum(cfg.ee_velocity_gain * (target - m.ee_pos[:2]), -cfg.ee_speed_max), cfg.ee_speed_max)
        task = m.ee_jacobian_xy @ m.basis[:_N]  # (2, 6)
        (a, b), (_, d) = (task @ task.T).tolist()  # damped 2 x 2 inverse, by hand
        a, d = a + cfg.task_damping, d + cfg.task_damping
        task_inv = task.T @ (np.array([[d, -b], [-b, a]]) / (a * d - b * b))
        alpha = task_inv @ v_des
        norm = math.sqrt(alpha @ alpha)
        if norm > cfg.action_max:
            alpha *= cfg.action_max / norm
        # Posture, inside the task's null space (orthogonal to alpha), with what is left of
        # the action bound: the task comes first.
        alpha_posture = m.basis[:_N].T @ (cfg.posture_gain * (self._posture - m.q))
        alpha_posture -= task_inv @ (task @ alpha_posture)
        budget = math.sqrt(max(cfg.action_max**2 - alpha @ alpha, 0.0))
        posture_norm = math.sqrt(alpha_posture @ alpha_posture)
        if posture_norm > budget:
            alpha_posture *= budget / posture_norm
        return self._advance(m, alpha + alpha_posture, v_des)

    def command_joint_velocity(self, obs: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """Flat (non-hierarchical) control: a joint-velocity direction in [-1, 1]^7, scaled
        to the command's velocity limits, becomes the tangent action that realises it best
        (least squares on the manifold's joint part), bounded by `action_max`."""
        direction = np.asarray(direction, dtype=float)
        if direction.shape != (_N,):
            raise ValueError(f"joint-velocity direction must have shape ({_N},), got {direction.shape}")
        if not np.isfinite(direction).all():
            raise ValueError(f"ATACOM got a non-finite joint-velocity direction {direction.tolist()}")
        m = self._manifold(obs)
        q_dot_desired = np.clip(direction, -1.0, 1.0) * self._q_dot_limit
        alpha = np.linalg.lstsq(m.basis[:_N], q_dot_desired, rcond=None)[0]
        norm = math.sqrt(alpha @ alpha)
        if norm > self.config.action_max:
            alpha *= self.config.action_max / norm
        return self._advance(m, alpha, np.zeros(2))

    def _manifold(self, obs: np.ndarray) -> _Manifold:
        """The constraint manifold at the controller's reference state."""
        obs = np.asarray(obs, dtype=float)
        if obs.ndim != 1 or obs.shape[0] < OBS_SIZE:
            raise ValueError(f"ATACOM needs the 20-float observation, got shape {obs.shape}")
        if not np.isfinite(obs).all():
            raise ValueError(f"ATACOM got a non-finite observation {obs.tolist()}")
        cfg = self.config
        # The controller integrates its own reference, which the env's interpolation and PD
        # track closely; it re-syncs to the measurement when the two drift apart.
        q = self.reference.sync(obs[Q_PART], obs[Q_DOT_PART])
        ev = evaluate(self.kinematics, q, self._zeros)
        jac_eq = ev.ee_jacobian[2]
        g = ev.values[POSITION_INEQUALITY_ROWS] + self._margin
        jac_ineq = ev.d_dq[POSITION_INEQUALITY_ROWS]
        slack = np.maximum(-g, cfg.slack_min)
        slack_rate = cfg.slack_beta * slack
        basis = tangent_basis(jac_eq, jac_ineq, slack_rate, self._basis_reference)
        jac_c = constraint_jacobian(jac_eq, jac_ineq, slack_rate)
        residual = np.concatenate([[ev.ee_pos[2] - C.EE_Z_DESIRED], g + slack])
        return _Manifold(q, ev.ee_pos, ev.ee_jacobian[:2], slack, basis, jac_c, residual)

    def _advance(self, m: _Manifold, alpha: np.ndarray, v_des: np.ndarray) -> np.ndarray:
        """Tangent action plus error correction -> a joint command inside the limits."""
        cfg = self.config
        q_dot_prev = self.reference.q_dot
        u = m.basis @ alpha - cfg.error_gain * least_norm(m.jacobian, m.residual)
        q_dot_cmd = u[:_N]
        scale = (np.abs(q_dot_cmd) / self._q_dot_limit).max()
        if scale > 1.0:
            q_dot_cmd = q_dot_cmd / scale
        change = q_dot_cmd - q_dot_prev  # scaled as a whole: its direction is kept
        scale = (np.abs(change) / self._q_dot_change_max).max()
        if scale > 1.0:
            q_dot_cmd = q_dot_prev + change / scale
        self.last_step = AtacomStep(m.slack, m.basis, m.jacobian, alpha, q_dot_cmd, v_des)
        return self.reference.advance(q_dot_cmd)
