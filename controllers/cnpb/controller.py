"""CNP-B as a low-level `Controller`: plan on a new option, follow the spline, re-plan from
the commanded state on a switch, adopt only plans that keep the rules.

The option is the thesis's [x, y, ρ, η] (target on the table, robot frame; hit direction ρ
in rad from +x; speed scale η ∈ [0, 1]: the goal velocity is η × the hitting LP's along ρ)
or ATACOM's [x, y] (arrive at rest). The goal posture comes from IK at the table's height
started from the home posture, as the training bank's goals are (a warm start from the last
goal drifts toward the joint limits and failed 3 % of the option box in 200 iterations; from
home none fail, in 0.2 ms mean). A new option re-plans from the state the current plan
commands at that instant — (q, q̇, q̈) — so a switch never breaks continuity of the command
(the thesis's CNP-B re-planned from elsewhere and broke the velocity limits under frequent
terminations, §4.2.1). A plan that arrives moving is followed by a stop, made with it: each
joint slows at a constant rate to rest, all together, so the mallet runs on a few centimetres
through the hit (`brake_fraction`); or, with `brake_fraction=None`, the network's plan from
the hit's end back to its target at rest (that return overshot the joint speed limits and
was refused for 126 of 196 full-speed hits from home, whose options then fell back to
arriving at rest; the brake kept all 196).

Verification (`verify`, on by default): a plan is adopted only if every one of its samples
keeps the env's constraints (`envs.constraints`) with a margin, and so does the stop that
follows it. Otherwise the option is tried at rest (η = 0), and if that fails too it is
refused: the arm goes on with the plan it has, which was verified, and the option is tried
again once that plan has come to rest. So what the arm is commanded was always checked;
`refusals` counts the options turned down. With `verify=False` the controller follows
whatever the network plans — the thesis's CNP-B, for the comparison. Commands are clipped
to the limits as a last safety net.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from controllers.cnpb.bspline import SplineBasis, control_points, evaluate
from controllers.cnpb.kinematics_batch import BatchArmKinematics
from controllers.cnpb.losses import ConstraintLosses
from controllers.cnpb.network import CnpbNetwork
from controllers.hitting import HittingLPError, max_hitting_velocity
from controllers.kinematics import ArmKinematics, IKConfig, IKError
from envs import constants as C
from envs.constraints import N_CONSTRAINTS, constraint_slices
from envs.obs_layout import Q_PART
_GOAL_IK = IKConfig(max_iterations=60)


@dataclass(frozen=True)
class CnpbControllerConfig:
    follow_samples: int = 256
    """Phases at which a plan is evaluated for following (interpolated in time between) and checked."""
    velocity_limit_scale: float = 0.8
    """The hitting LP's bounds: this × 0.95 q̇_max (as in training)."""
    verify: bool = True
    """Adopt only plans whose samples keep the constraints with the margins below."""
    margin_m: float = 0.005
    """Margin on the end-effector's x, y, z and the links' heights (m): room for tracking error."""
    margin_joint_fraction: float = 0.03
    """Margin on joint positions and velocities, as a fraction of their limits."""
    acceleration_factor: float = 10.0
    """|q̈| of a verified plan within this × q̇_max per second (ATACOM's bound): the arm's
    tracking lags faster plans by centimetres, off the table's height."""
    brake_fraction: float | None = 0.5
    """The stop after a hit: every joint decelerates at a constant rate to rest in the same
    time, the one with the least room at this × the acceleration bound (0.5: ~6 cm of run-on
    at 0.8 m/s, all of 196 full-speed hits from home kept the rules; at 0.25 the longer
    run-on left the height band in 29, and 1.0 sits on the bound itself). None: the network
    plans the stop, back to the target at rest."""

    def __post_init__(self) -> None:
        if self.follow_samples < 2 or not 0 < self.velocity_limit_scale <= 1:
            raise ValueError("follow_samples must be >= 2 and velocity_limit_scale in (0, 1]")
        if self.margin_m < 0 or not 0 <= self.margin_joint_fraction < 0.5:
            raise ValueError("margin_m must be >= 0 and margin_joint_fraction in [0, 0.5)")
        if self.brake_fraction is not None and not 0 < self.brake_fraction <= 1:
            raise ValueError(f"brake_fraction must be in (0, 1] or None, got {self.brake_fraction}")


def constraint_margins(config: CnpbControllerConfig) -> np.ndarray:
    """(35,) per env constraint the margin a verified plan keeps from it."""
    margins = np.full(N_CONSTRAINTS, config.margin_m)
    for name, sl in constraint_slices().items():
        if name.startswith("joint_pos"):
            margins[sl] = config.margin_joint_fraction * C.Q_MAX
        elif name.startswith("joint_vel"):
            margins[sl] = config.margin_joint_fraction * C.Q_DOT_MAX
    return margins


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
        self._planner = network.frozen()
        """The network's forward pass in numpy on its weights as they are now (later changes to
        `network` do not reach it): planning is ~100 small operations, where torch's dispatch
        would cost more than the arithmetic."""
        self.config = config
        self.basis = SplineBasis(replace(network.config.spline, samples=config.follow_samples), dtype=np.float64)
        self.kinematics = kinematics or ArmKinematics()
        self._constraints = ConstraintLosses(kinematics=BatchArmKinematics(self.kinematics, dtype=np.float32))
        """The env's constraint values of sampled plans (the losses' own, in numpy float32: its
        errors, ~2e-7 m and rad, are far inside the margins; float64's sines cost 10 × more)."""
        self._margins = constraint_margins(config)
        self._q_ddot_max = config.acceleration_factor * C.Q_DOT_MAX
        self._limit = config.velocity_limit_scale * C.LIMIT_SCALE * C.Q_DOT_MAX
        self._plan: _Plan | None = None
        self._then: _Plan | None = None
        """The stop planned with a plan that arrives moving, followed when it ends."""
        self._option: np.ndarray | None = None
        self._pending: np.ndarray | None = None
        """A refused option, tried once more when the current plan has come to rest."""
        self._t = 0.0
        self.plans = 0
        self.refusals = 0
        self.planning_s: list[float] = []
        """Wall time of every new option's planning (IK, LP, network, spline, checks), for the benchmark."""

    def reset(self, q: np.ndarray) -> None:
        self._plan = _hold(np.asarray(q, dtype=float))
        self._then = self._option = self._pending = None
        self._t = 0.0

    def command(self, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
        option = np.asarray(option, dtype=float)
        if option.shape not in ((2,), (4,)) or not np.isfinite(option).all():
            raise ValueError(f"CNP-B takes an option [x, y] or [x, y, rho, eta] (finite), got {option.tolist()}")
        if self._plan is None:
            self.reset(np.asarray(obs)[Q_PART])
        if self._option is None or not np.array_equal(option, self._option):
            self._option = option.copy()
            self._new_option(option)
        elif self._t >= self._plan.duration and self._pending is not None:
            pending, self._pending = self._pending, None  # at rest now: a refused option's second try
            self._new_option(pending, retry=True)
        self._t += C.CONTROL_DT_S
        if self._then is not None and self._t > self._plan.duration:
            # The plan arrived moving: its stop follows, from the time already spent past the
            # end (holding the end's position with its velocity jerked the arm by ~1 rad/s).
            self._t -= self._plan.duration
            self._plan, self._then = self._then, None
        q, q_dot, _ = self._plan.state(self._t)
        q = np.clip(q, -C.LIMIT_SCALE * C.Q_MAX, C.LIMIT_SCALE * C.Q_MAX)
        q_dot = np.clip(q_dot, -C.LIMIT_SCALE * C.Q_DOT_MAX, C.LIMIT_SCALE * C.Q_DOT_MAX)
        return np.stack([q, q_dot])

    def commanded_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) the current plan commands now: where a re-plan starts."""
        return self._plan.state(self._t)

    # ------------------------------------------------------------------ planning
    def _goal(self, option: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """(q_goal, q̇_goal) of an option, or None where the target has no IK solution."""
        xy = np.clip(option[:2], C.GEOMETRY.option_low, C.GEOMETRY.option_high)
        try:
            q_goal = self.kinematics.ik_table_point(xy, q_init=C.Q_HOME, config=_GOAL_IK)
        except IKError:
            return None
        q_dot_goal = np.zeros(C.N_JOINTS)
        if option.shape == (4,):
            rho, eta = float(option[2]), float(np.clip(option[3], 0.0, 1.0))
            try:
                jac = self.kinematics.ee_jacobian(q_goal)[1]
                hit = max_hitting_velocity(jac, np.array([np.cos(rho), np.sin(rho), 0.0]), -self._limit, self._limit)
                q_dot_goal = eta * hit.q_dot
            except HittingLPError:
                pass
        return q_goal, q_dot_goal

    def _new_option(self, option: np.ndarray, retry: bool = False) -> None:
        start = time.perf_counter()
        goal = self._goal(option)
        adopted = goal is not None and self._try_plans(self.commanded_state(), *goal)
        if not adopted:
            self.refusals += 1
            # Tried again from where the current plan comes to rest — unless the arm is at rest
            # already (the same start would give the same plan).
            moving = self._then is not None or bool(np.any(self.commanded_state()[1]))
            self._pending = option.copy() if not retry and moving else None
        self.planning_s.append(time.perf_counter() - start)

    def _try_plans(self, start: tuple, q_goal: np.ndarray, q_dot_goal: np.ndarray) -> bool:
        """Plan to the goal (then its stop), else to the goal at rest; adopt the first that
        passes the checks. False: nothing adopted, the current plan goes on."""
        rest = np.zeros(C.N_JOINTS)
        if not np.any(q_dot_goal):
            candidates = [(self._plans_between(start, q_goal, [rest])[0], None)]
        else:  # the hit and its rest alternative in one network call, then the hit's stop
            hit, *at_rest = self._plans_between(start, q_goal, [q_dot_goal, rest] if self.config.verify else [q_dot_goal])
            stop = self._stop(hit)
            candidates = [(hit, stop)] + [(p, None) for p in at_rest]
        for plan, stop in candidates:
            # each candidate with its stop in one kinematics pass; the rest alternative only
            # where the hit fails
            if not self.config.verify or all(self._keep_rules([plan] if stop is None else [plan, stop])):
                self._plan, self._then = plan, stop
                self._t, self._pending = 0.0, None
                return True
        return False

    def _stop(self, hit: _Plan) -> _Plan:
        """The stop that follows a hit arriving at (q, q̇): a brake (`brake_fraction`) or the
        network's plan back to the hit's target at rest."""
        q, q_dot, q_ddot = hit.q[-1], hit.q_dot[-1], hit.q_ddot[-1]
        if self.config.brake_fraction is None:
            return self._plans_between((q, q_dot, q_ddot), q, [np.zeros(C.N_JOINTS)])[0]
        return brake(q, q_dot, self.config.brake_fraction * self._q_ddot_max, self.config.follow_samples)

    def _plans_between(self, start: tuple, q_goal: np.ndarray, velocities: list[np.ndarray]) -> list[_Plan]:
        """One plan from the start state to q_goal per goal velocity, in one batch."""
        n = len(velocities)
        rows = np.empty((5, n, C.N_JOINTS))  # q0, q̇0, q̈0, q_d, q̇_d per plan: one array, one cast
        rows[:3] = np.asarray(start, dtype=float)[:, None, :]
        rows[3], rows[4] = q_goal, velocities
        free, r_ctrl = (x.astype(float) for x in self._planner(*rows.astype(np.float32)))
        # The boundary solve and the samples in float64: the plan starts at the commanded state
        # to ~1e-12, whatever the network's float32 rounding.
        traj = evaluate(self.basis, control_points(self.basis, *rows, free, r_ctrl), r_ctrl)
        self.plans += n
        return [_Plan(traj.t[k], traj.q[k], traj.q_dot[k], traj.q_ddot[k]) for k in range(n)]

    def _keep_rules(self, plans: list[_Plan]) -> list[bool]:
        """Per plan: every sample within the env's constraints less the margins, and |q̈|
        within the bound."""
        values, _ = self._constraints.constraint_values(np.concatenate([p.q for p in plans], dtype=np.float32),
                                                        np.concatenate([p.q_dot for p in plans], dtype=np.float32))
        within = (values + self._margins <= 0.0).all(axis=1)
        ends = np.cumsum([len(p.q) for p in plans])
        return [bool(ok.all()) and not (np.abs(p.q_ddot) > self._q_ddot_max).any()
                for ok, p in zip(np.split(within, ends[:-1]), plans)]


def brake(q: np.ndarray, q_dot: np.ndarray, q_ddot_max: np.ndarray, samples: int) -> _Plan:
    """From (q, q̇) to rest at constant deceleration, every joint stopping at the same time T,
    the one with the least room at its bound: q(t) = q + q̇ t − q̇ t² / 2T. Joint speeds only
    fall, and the joint-space path is the hit's own direction of motion."""
    duration = max(float(np.max(np.abs(q_dot) / q_ddot_max)), C.CONTROL_DT_S)
    t = np.linspace(0.0, duration, samples)
    s = t[:, None]
    deceleration = q_dot / duration
    return _Plan(t, q + q_dot * s - 0.5 * deceleration * s**2, q_dot * (1.0 - s / duration),
                 np.tile(-deceleration, (samples, 1)))


def _hold(q: np.ndarray) -> _Plan:
    """Standing still at q."""
    zero = np.zeros(C.N_JOINTS)
    return _Plan(np.array([0.0, 1e-9]), np.stack([q, q]), np.stack([zero, zero]), np.stack([zero, zero]))
