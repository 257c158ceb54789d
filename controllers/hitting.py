"""The hitting-velocity LP (thesis Eq. 3.1).

    max_{v, alpha} v   s.t.   q_dot_l <= J^+ d v + N alpha <= q_dot_u,   v >= 0

J is the end-effector's linear Jacobian (m x n), d the unit hitting direction (m,), N an
orthonormal basis of J's null space and alpha the null-space joint velocity: the fastest
end-effector speed along d that some joint velocity within the limits achieves exactly.
CNP-B draws its training hitting speeds from it and its controller sets each goal velocity
with it.

{J^+ d v + N alpha} is every q_dot with J q_dot = v d, so the LP asks where the ray along d
leaves the zonotope Z = J [q_dot_l, q_dot_u] (centre c = J (l + u) / 2, generators
g_k = J_k (u_k - l_k) / 2). For m <= 3 and full rank, Z is the intersection of the slabs
|n . (x - c)| <= sum_k |n . g_k| over its facet normals n (g_i x g_j in 3-D, g_i turned by
90 degrees in 2-D), so the answer is a minimum over those slabs and the joint velocity comes
from the face it ends on: exact, and ~30x faster than setting up a solver per call. osqp
(then HiGHS' simplex) solves the LP itself where that is degenerate (a rank-deficient J,
coplanar generators on the face).
"""

from __future__ import annotations

import functools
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
    # The facets need full rank, so any direction is in J's range there; only the LP path can
    # meet a singular pose.
    exact = _ray_exit(jacobian, direction, q_dot_lower, q_dot_upper)
    if exact is not None:
        return exact
    particular = np.linalg.pinv(jacobian) @ direction  # J^+ d
    if np.linalg.norm(jacobian @ particular - direction) > 1e-9:
        raise HittingLPError("the direction is outside the range of the Jacobian (singular pose)")
    return _solve_lp(jacobian, direction, particular, q_dot_lower, q_dot_upper)


@functools.lru_cache(maxsize=8)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs i < j of n generators."""
    return np.triu_indices(n, 1)


def _facet_normals(generators: np.ndarray) -> np.ndarray | None:
    """Unit normals (f, m) of the zonotope's facets, or None where m > 3 or rank < m."""
    m, n = generators.shape
    if m == 1:
        normals = np.ones((1, 1))
    elif m == 2:
        normals = np.stack([-generators[1], generators[0]], axis=1)
    elif m == 3:
        i, j = _pairs(n)
        (ax, ay, az), (bx, by, bz) = generators[:, i], generators[:, j]
        normals = np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=1)  # g_i x g_j
    else:
        return None
    singular = np.linalg.svd(generators, compute_uv=False)  # numpy's matrix_rank, without its wrapper
    if len(singular) < m or singular[-1] <= singular[0] * max(m, n) * np.finfo(float).eps:
        return None  # rank < m (fewer than m generators, or dependent ones)
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > 1e-9 * lengths.max()
    return normals[keep] / lengths[keep, None]


def _ray_exit(jacobian: np.ndarray, direction: np.ndarray, q_dot_lower: np.ndarray,
              q_dot_upper: np.ndarray) -> HittingVelocity | None:
    """The LP's answer from the zonotope's facets (module docstring); None where degenerate
    or infeasible (the LP path then settles it, or says why not)."""
    mid, half = 0.5 * (q_dot_lower + q_dot_upper), 0.5 * (q_dot_upper - q_dot_lower)
    centre, all_generators = jacobian @ mid, jacobian * half
    # A joint that does not move the point (the last wrist joint, whose axis runs through
    # the mallet) is no generator: it stays at its mid velocity.
    lengths = np.linalg.norm(all_generators, axis=0)
    moving = lengths > 1e-12 * lengths.max()
    generators = all_generators[:, moving]
    normals = _facet_normals(generators)
    if normals is None:
        return None
    support = np.abs(normals @ generators).sum(axis=1)  # h_n: n . (x - c) in [-h, h] on Z
    along, offset = normals @ direction, normals @ centre
    tol = 1e-12 * (1.0 + support.max())
    if np.any((np.abs(along) <= tol) & (np.abs(offset) > support + tol)):
        return None  # a slab the ray runs parallel to, outside it: infeasible
    crossed = np.abs(along) > tol  # the slabs the ray crosses
    normals, support, along, offset = normals[crossed], support[crossed], along[crossed], offset[crossed]
    # On each slab v lies between (offset -/+ h) / along; the ray leaves Z at the smallest upper end.
    reach_out = np.sign(along) * support
    uppers, lowers = (offset + reach_out) / along, (offset - reach_out) / along
    face = int(np.argmin(uppers))
    speed = float(uppers[face])
    if speed < max(lowers.max(), 0.0) - 1e-9:
        return None
    # On the face, every generator not parallel to it sits at its bound (on the side the face
    # faces); the generators in its plane make up the rest of the point.
    normal = normals[face] * np.sign(along[face])
    reach = normal @ generators
    in_plane = np.abs(reach) <= 1e-9 * np.abs(reach).max()
    s = np.sign(reach)
    rest = speed * direction - centre - generators[:, ~in_plane] @ s[~in_plane]
    if in_plane.any():
        face_weights = _face_weights(generators[:, in_plane], rest)
        if face_weights is None:
            return None
        s[in_plane] = face_weights
    q_dot = mid.copy()
    q_dot[moving] += half[moving] * np.clip(s, -1.0, 1.0)
    if np.linalg.norm(jacobian @ q_dot - speed * direction) > 1e-9 * (1.0 + speed):
        return None
    return HittingVelocity(speed=speed, q_dot=q_dot)


def _face_weights(face: np.ndarray, point: np.ndarray) -> np.ndarray | None:
    """Weights s in [-1, 1] with face @ s = point for the generators in a face's plane: the
    least-norm solution, moved along the null direction into the box where three generators
    share the plane (joints 1, 3 and 5 of an upright arm move the mallet in one plane); None
    where more share it or no such weights exist (the LP then decides)."""
    weights = np.linalg.lstsq(face, point, rcond=None)[0]
    if np.abs(weights).max() <= 1.0 + 1e-9:
        return weights
    if face.shape[1] != 3:
        return None
    null = np.linalg.svd(face)[2][-1]  # face has rank 2: one null direction
    lo, hi = -np.inf, np.inf
    for w, n in zip(weights, null):
        if abs(n) > 1e-12:
            a, b = sorted(((-1.0 - w) / n, (1.0 - w) / n))
            lo, hi = max(lo, a), min(hi, b)
        elif abs(w) > 1.0 + 1e-9:
            return None
    if lo > hi + 1e-12:
        return None
    return weights + float(np.clip(0.0, lo, hi)) * null


def _solve_lp(jacobian: np.ndarray, direction: np.ndarray, particular: np.ndarray, q_dot_lower: np.ndarray,
              q_dot_upper: np.ndarray) -> HittingVelocity:
    n = jacobian.shape[1]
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
