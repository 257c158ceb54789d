"""Clamped B-splines for CNP-B (Kicki et al., IEEE T-RO 2024; thesis §2.4), in phase s ∈ [0, 1].

A joint trajectory is q(s) = Σ_i N_i(s) P_i with degree-k basis functions N_i on a clamped
uniform knot vector; time enters through a second, positive spline r(s) = ds/dt, so

    q̇ = q'(s) r,   q̈ = q''(s) r² + q'(s) r'(s) r,   t(s) = ∫_0^s dσ / r(σ).

The basis and its first two derivatives at the sample phases are constant matrices (built
once with scipy's `BSpline`); evaluating a trajectory is then a few matmuls — in torch, so the
constraint losses differentiate through it, or in numpy for the controller (`dtype`). The first three control points are fixed by
(q₀, q̇₀, q̈₀) and the last two by (q_d, q̇_d): with clamped knots, q(0), q'(0), q''(0) depend on
P₀..P₂ only and q(1), q'(1) on P_{n-2}, P_{n-1} only, so each end is a small triangular
solve (`BoundarySolve`). r(s) has positive control points, hence r > 0 everywhere (a B-spline
lies in the convex hull of its control points).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import torch
from scipy.interpolate import BSpline

from controllers.cnpb.arrays import as_array, namespace


def clamped_knots(n_ctrl: int, degree: int) -> np.ndarray:
    """The clamped uniform knot vector on [0, 1]: degree + 1 repeated knots at each end."""
    if degree < 1 or n_ctrl < degree + 1:
        raise ValueError(f"a degree-{degree} B-spline needs at least {degree + 1} control points, got {n_ctrl}")
    inner = np.linspace(0.0, 1.0, n_ctrl - degree + 1)
    return np.concatenate([np.zeros(degree), inner, np.ones(degree)])


def basis_matrices(n_ctrl: int, degree: int, s: np.ndarray, derivatives: int = 2) -> list[np.ndarray]:
    """[N(s), N'(s), ...] each (len(s), n_ctrl): the basis functions and their phase derivatives."""
    spline = BSpline(clamped_knots(n_ctrl, degree), np.eye(n_ctrl), degree)
    s = np.asarray(s, dtype=float)
    return [spline(s)] + [spline.derivative(nu)(s) for nu in range(1, derivatives + 1)]


@dataclass(frozen=True)
class SplineConfig:
    degree: int = 7
    """Degree of the joint spline (Kicki et al.: 7)."""
    n_ctrl: int = 15
    """Control points of the joint spline (15-20); 3 fixed by the start, 2 by the goal."""
    time_degree: int = 7
    time_n_ctrl: int = 20
    """Control points of r(s) = ds/dt (≈ 20)."""
    samples: int = 64
    """Phases at which losses and the controller evaluate the trajectory (uniform in s)."""

    def __post_init__(self) -> None:
        if self.n_ctrl < max(self.degree + 1, 6):
            raise ValueError(f"the joint spline needs >= max(degree + 1, 6) control points, got {self.n_ctrl}")
        if self.time_n_ctrl < self.time_degree + 1:
            raise ValueError(f"the time spline needs >= {self.time_degree + 1} control points, got {self.time_n_ctrl}")
        if self.samples < 2:
            raise ValueError(f"samples must be >= 2, got {self.samples}")

    @property
    def n_free(self) -> int:
        """Joint control points the network chooses (the rest are fixed by the boundaries)."""
        return self.n_ctrl - 5


class SplineBasis:
    """The constant matrices of one `SplineConfig`: basis values and derivatives at the sample
    phases for both splines, and the boundary rows."""

    def __init__(self, config: SplineConfig = SplineConfig(), dtype: torch.dtype | type = torch.float32,
                 phases: np.ndarray | None = None) -> None:
        """`dtype`: a torch dtype gives tensors; a numpy one (np.float64) arrays, which
        `control_points` and `evaluate` then take and give."""
        self.config = config
        s = np.linspace(0.0, 1.0, config.samples) if phases is None else np.asarray(phases, dtype=float)
        if s.shape != (config.samples,) or s[0] != 0.0 or s[-1] != 1.0 or np.any(np.diff(s) <= 0):
            raise ValueError(f"phases must be {config.samples} increasing values from 0 to 1")
        self.s = as_array(s, dtype)
        self.n_stacked = as_array(np.concatenate(basis_matrices(config.n_ctrl, config.degree, s)), dtype)
        """(3S, n): N, N', N'' stacked, so q and its phase derivatives are one matmul."""
        r, dr = basis_matrices(config.time_n_ctrl, config.time_degree, s, derivatives=1)
        self.r_stacked = as_array(np.concatenate([r, dr]), dtype)
        """(2S, R): the time spline's r and r' rows."""
        self._dr_start = as_array(dr[0, :2], dtype)  # N'_0(0), N'_1(0): r'(0) needs only c₀, c₁
        ends = basis_matrices(config.n_ctrl, config.degree, np.array([0.0, 1.0]))
        # start: rows q, q', q'' at s = 0 over P0..P2 (lower triangular); goal: q, q' at s = 1 over P_{n-2}, P_{n-1}.
        self.start_rows = np.stack([ends[0][0, :3], ends[1][0, :3], ends[2][0, :3]])
        self.goal_rows = np.stack([ends[0][1, -2:], ends[1][1, -2:]])
        self.dtype = dtype

    def jittered(self, rng: np.random.Generator) -> SplineBasis:
        """The same splines sampled at 0, 1 and one random phase in each of the `samples` − 2
        equal strata between: a stratified Monte Carlo estimate of the losses' integrals, so
        a plan cannot hide a spike between fixed samples (on a fixed grid of 64, a trained
        planner put accelerations of ~30 q̇_max/s inside the first interval)."""
        strata = self.config.samples - 2
        interior = (np.arange(strata) + rng.uniform(1e-6, 1.0 - 1e-6, strata)) / strata
        return SplineBasis(self.config, self.dtype, np.concatenate([[0.0], interior, [1.0]]))

    @cached_property
    def _start_inverse(self) -> torch.Tensor:
        return as_array(np.linalg.inv(self.start_rows), self.dtype)

    @cached_property
    def _goal_inverse(self) -> torch.Tensor:
        return as_array(np.linalg.inv(self.goal_rows), self.dtype)

    def start_points(self, q0: torch.Tensor, dq0_ds: torch.Tensor, ddq0_ds: torch.Tensor) -> torch.Tensor:
        """P₀..P₂ (B, 3, J) meeting q(0), q'(0), q''(0) (phase derivatives, each (B, J))."""
        xp = namespace(q0)
        return xp.einsum("ik,bkj->bij", self._start_inverse, xp.stack([q0, dq0_ds, ddq0_ds], axis=1))

    def goal_points(self, qd: torch.Tensor, dqd_ds: torch.Tensor) -> torch.Tensor:
        """P_{n-2}, P_{n-1} (B, 2, J) meeting q(1), q'(1)."""
        xp = namespace(qd)
        return xp.einsum("ik,bkj->bij", self._goal_inverse, xp.stack([qd, dqd_ds], axis=1))

    def time_at_ends(self, r_ctrl: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(r(0), r'(0), r(1)) each (B,) from the time spline's control points (B, R): a clamped
        spline's value at an end is its end control point; r'(0) = N'_0(0) c₀ + N'_1(0) c₁."""
        return r_ctrl[:, 0], r_ctrl[:, :2] @ self._dr_start, r_ctrl[:, -1]


@dataclass
class Trajectory:
    """A sampled trajectory, each tensor or array (B, S, J) or (B, S)."""

    q: torch.Tensor
    q_dot: torch.Tensor
    """rad/s."""
    q_ddot: torch.Tensor
    t: torch.Tensor
    """Time (s) at each sample phase; t[:, -1] is the duration."""
    r: torch.Tensor
    """ds/dt at each sample (1/s)."""

    @property
    def duration(self) -> torch.Tensor:
        return self.t[:, -1]


def control_points(basis: SplineBasis, q0, q_dot0, q_ddot0, qd, q_dotd, free: torch.Tensor,
                   r_ctrl: torch.Tensor) -> torch.Tensor:
    """All joint control points (B, n, J): P₀..P₂ from the start state, the network's `free`
    points (B, n - 5, J), P_{n-2}, P_{n-1} from the goal — with phase derivatives from the
    time derivatives through r: q' = q̇ / r, q'' = (q̈ − q' r' r) / r²."""
    r0, dr0, r1 = basis.time_at_ends(r_ctrl)
    dq0 = q_dot0 / r0[:, None]
    ddq0 = (q_ddot0 - dq0 * (dr0 * r0)[:, None]) / (r0**2)[:, None]
    start = basis.start_points(q0, dq0, ddq0)
    goal = basis.goal_points(qd, q_dotd / r1[:, None])
    return namespace(free).concatenate([start, free, goal], axis=1)


def evaluate(basis: SplineBasis, points: torch.Tensor, r_ctrl: torch.Tensor) -> Trajectory:
    """Sample q, q̇, q̈ and t at the basis's phases from control points (B, n, J) and the
    time spline's (B, R) positive control points."""
    xp, samples = namespace(points), basis.config.samples
    stacked = (basis.n_stacked @ points).reshape(-1, 3, samples, points.shape[-1])
    q, dq, ddq = stacked[:, 0], stacked[:, 1], stacked[:, 2]
    r_both = r_ctrl @ basis.r_stacked.T
    r, dr = r_both[:, :samples], r_both[:, samples:]
    q_dot = dq * r[..., None]
    q_ddot = ddq * (r**2)[..., None] + dq * (dr * r)[..., None]
    ds = basis.s[1:] - basis.s[:-1]
    inv = 1.0 / r
    t = xp.concatenate([xp.zeros_like(r[:, :1]), xp.cumsum(0.5 * (inv[:, 1:] + inv[:, :-1]) * ds, axis=1)], axis=1)
    return Trajectory(q=q, q_dot=q_dot, q_ddot=q_ddot, t=t, r=r)
