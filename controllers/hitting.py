"""The hitting-velocity LP (thesis Eq. 3.1), solved with osqp.

    max_{v, alpha} v   s.t.   q_dot_l <= J^+ d v + N alpha <= q_dot_u,   v >= 0

J is the end-effector's linear Jacobian (m x n), d the unit hitting direction (m,), N an
orthonormal basis of J's null space and alpha the null-space joint velocity: the fastest
end-effector speed along d that some joint velocity within the limits achieves exactly.
The baseline aims its hits with it; CNP-B draws its training hitting speeds from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
import scipy.linalg
from scipy import sparse


class HittingLPError(RuntimeError):
    """The LP has no solution (infeasible limits) or no bounded one."""


@dataclass(frozen=True)
class HittingVelocity:
    speed: float
    """The largest end-effector speed (m/s) along the direction."""
    q_dot: np.ndarray
    """The joint velocity (n,) that achieves it: J q_dot = speed * d."""


def max_hitting_velocity(
    jacobian: np.ndarray, direction: np.ndarray, q_dot_lower: np.ndarray, q_dot_upper: np.ndarray
) -> HittingVelocity:
    jacobian = np.atleast_2d(np.asarray(jacobian, dtype=float))
    direction = np.asarray(direction, dtype=float)
    q_dot_lower = np.asarray(q_dot_lower, dtype=float)
    q_dot_upper = np.asarray(q_dot_upper, dtype=float)
    m, n = jacobian.shape
    if direction.shape != (m,) or q_dot_lower.shape != (n,) or q_dot_upper.shape != (n,):
        raise ValueError(
            f"shapes: jacobian {jacobian.shape}, direction {direction.shape}, limits "
            f"{q_dot_lower.shape}/{q_dot_upper.shape}"
        )
    norm = np.linalg.norm(direction)
    if not np.isfinite(norm) or norm == 0:
        raise ValueError(f"direction must be a finite non-zero vector, got {direction}")
    if np.any(q_dot_lower > q_dot_upper):
        raise HittingLPError(f"infeasible: lower limits exceed upper ones ({q_dot_lower} > {q_dot_upper})")
    direction = direction / norm
    particular = np.linalg.pinv(jacobian) @ direction  # J^+ d
    if np.linalg.norm(jacobian @ particular - direction) > 1e-9:
        raise HittingLPError("the direction is outside the range of the Jacobian (singular pose)")
    null = scipy.linalg.null_space(jacobian)  # (n, n - rank)
    k = null.shape[1]
    # Variables x = [v, alpha]; rows: the n joint-velocity bounds, then v >= 0.
    a = np.zeros((n + 1, 1 + k))
    a[:n, 0] = particular
    a[:n, 1:] = null
    a[n, 0] = 1.0
    lower = np.concatenate([q_dot_lower, [0.0]])
    upper = np.concatenate([q_dot_upper, [np.inf]])
    cost = np.zeros(1 + k)
    cost[0] = -1.0
    solver = osqp.OSQP()
    solver.setup(
        sparse.csc_matrix((1 + k, 1 + k)), cost, sparse.csc_matrix(a), lower, upper,
        verbose=False, polishing=True, eps_abs=1e-9, eps_rel=1e-9, max_iter=20000,
    )
    result = solver.solve(raise_error=False)
    if result.info.status_val == osqp.SolverStatus.OSQP_SOLVED:
        x = result.x
    else:
        # osqp (first-order) sometimes runs out of iterations on this LP near a singular
        # pose; HiGHS' simplex (2x slower here, ~4 ms) then settles it exactly.
        from scipy.optimize import linprog

        exact = linprog(cost, A_ub=np.vstack([a[:n], -a[:n]]), b_ub=np.concatenate([q_dot_upper, -q_dot_lower]),
                        bounds=[(0.0, None)] + [(None, None)] * k, method="highs")
        if exact.status != 0:
            raise HittingLPError(f"the hitting LP has no bounded solution: osqp status {result.info.status}, "
                                 f"HiGHS: {exact.message}")
        x = exact.x
    speed = float(x[0])
    q_dot = a[:n] @ x
    return HittingVelocity(speed=speed, q_dot=q_dot)
