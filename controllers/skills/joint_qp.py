"""Joint commands from a desired end-effector motion, through a small QP (osqp).

Each control step solves, for the joint velocity q_dot (7),

    min  |J q_dot - v_c|^2 + w_p |N (q_dot - k_p (q_rest - q))|^2 + w_s |q_dot - q_dot_prev|^2
    s.t. |q_dot| <= 0.9 q_dot_max,  q + q_dot dt within 0.92 q_max,  |q_dot - q_dot_prev| <= a_max dt,
         J_h q_dot >= -gamma (h - margin)   for the end-effector box, height band, elbow and wrist,

with J the end-effector's 3-D Jacobian and v_c = v_desired + K (p_desired - p) (x, y from the
path, z held at the table height). The last rows are control-barrier conditions on the
constraints h(q) >= 0 of DESIGN.md: they let the arm approach a bound only exponentially.
The posture term pulls toward `q_rest` inside the task's null space N; the
smoothing term keeps the commands smooth across replans. The matrices' sparsity never
changes, so osqp is set up once and only its numbers are updated (warm-started).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import osqp
from scipy import sparse

from controllers.constraints import evaluate
from controllers.kinematics import ArmKinematics
from controllers.reference import JointReference
from envs import constants as C
from envs.constraints import constraint_slices

_N = C.N_JOINTS
_S = constraint_slices()
#: Cartesian constraint rows kept by the barrier (values <= 0 hold).
_CARTESIAN_ROWS = np.concatenate(
    [np.arange(35)[_S[n]] for n in ("ee_x_lower", "ee_y_upper", "ee_y_lower", "ee_z_upper", "ee_z_lower",
                                     "elbow_z_lower", "wrist_z_lower")]
)


@dataclass(frozen=True)
class JointQPConfig:
    position_fraction: float = 0.92
    """Joint positions stay within this fraction of the limits (DESIGN: 0.92)."""
    velocity_fraction: float = 0.9
    """Joint velocities stay within this fraction of the limits (DESIGN: 0.9)."""
    acceleration_factor: float = 10.0
    """Joint accelerations within this multiple of the velocity limits per second."""
    position_gain: float = 15.0
    """K (1/s) pulling the end-effector back onto the path."""
    posture_weight: float = 0.2
    posture_gain: float = 3.0
    smoothing_weight: float = 0.01
    cross_track_weight: float = 9.0
    """Extra weight of velocity errors across the direction of motion."""
    barrier_rate: float = 8.0
    """gamma (1/s) of the Cartesian barriers."""
    margin: float = 0.012
    """Margin (m) kept inside the Cartesian constraints."""


class JointVelocityQP:
    """Maps a desired end-effector position/velocity to [q_desired, q_dot_desired]."""

    def __init__(self, kinematics: ArmKinematics, config: JointQPConfig | None = None) -> None:
        self.config = config or JointQPConfig()
        self.kinematics = kinematics
        cfg = self.config
        self._q_dot_max = cfg.velocity_fraction * C.Q_DOT_MAX
        self._q_max = cfg.position_fraction * C.Q_MAX
        self._dq_max = cfg.acceleration_factor * C.Q_DOT_MAX * C.CONTROL_DT_S
        k = len(_CARTESIAN_ROWS)
        # P: full upper triangle (dense 7 x 7); A: identity rows (boxes) then k barrier rows.
        self._p_pattern = sparse.triu(np.ones((_N, _N)), format="csc")
        self._a_dense = np.vstack([np.eye(_N), np.ones((k, _N))])
        self._a_pattern = sparse.csc_matrix(self._a_dense)
        self._solver = self._new_solver()
        # Where the numbers of a dense matrix go in the csc data arrays (column-major).
        self._p_index = np.triu_indices(_N)
        order = np.lexsort((self._p_index[0], self._p_index[1]))
        self._p_rows, self._p_cols = self._p_index[0][order], self._p_index[1][order]
        a_coo = self._a_pattern.tocoo()
        order = np.lexsort((a_coo.row, a_coo.col))
        self._a_rows, self._a_cols = a_coo.row[order], a_coo.col[order]
        self._reference = JointReference(self._q_max)
        self.failures = 0

    def reset(self, q: np.ndarray | None = None) -> None:
        """Forget the reference (and osqp's warm start): the next command starts from `q`
        or, without it, from the measurement."""
        self._reference.reset(q)
        # A new workspace, not a warm start from zero: osqp keeps state across solves (its
        # adapted step size among it) that a warm start does not clear, so a seeded episode
        # played differently after other episodes than first (and the league's paired
        # evaluations did not pair). A setup of this 7-variable QP costs ~0.1 ms.
        self._solver = self._new_solver()

    def _new_solver(self) -> osqp.OSQP:
        k = len(_CARTESIAN_ROWS)
        solver = osqp.OSQP()
        # Copies: osqp's updates write into the matrices' buffers, and a setup on the last
        # step's numbers would scale (equilibrate) the problem differently from a fresh one.
        solver.setup(
            self._p_pattern.copy(), np.zeros(_N), self._a_pattern.copy(), -np.ones(_N + k), np.ones(_N + k),
            verbose=False, warm_starting=True, polishing=False, eps_abs=1e-5, eps_rel=1e-5, max_iter=200,
        )
        return solver

    @property
    def reference(self) -> tuple[np.ndarray | None, np.ndarray]:
        """The joint reference the commands integrate (None before the first) and its velocity."""
        return self._reference.q, self._reference.q_dot

    def command(
        self,
        q_measured: np.ndarray,
        q_dot_measured: np.ndarray,
        ee_pos_desired: np.ndarray,
        ee_vel_desired: np.ndarray,
        q_rest: np.ndarray,
        speed_scale: float = 1.0,
    ) -> np.ndarray:
        """(2, 7) [q_desired, q_dot_desired] that move the end-effector along the path;
        `speed_scale` (<= 1) shrinks the joint speed box for moves that need no top speed."""
        cfg = self.config
        q_dot_max = self._q_dot_max * min(max(speed_scale, 0.0), 1.0)
        q = self._reference.sync(q_measured, q_dot_measured)
        q_dot_prev = self._reference.q_dot
        ev = evaluate(self.kinematics, q, np.zeros(_N))
        jac = ev.ee_jacobian
        target = np.array([ee_pos_desired[0], ee_pos_desired[1], C.EE_Z_DESIRED])
        velocity = np.array([ee_vel_desired[0], ee_vel_desired[1], 0.0])
        # The position error is the *measured* end-effector's: the reference then leads the
        # arm by its tracking lag, and the mallet itself follows the path (which is what
        # aims a hit); the constraints are kept on the reference, which the arm tracks.
        ee_measured = self.kinematics.ee_pos(q_measured)
        v_c = velocity + cfg.position_gain * (target - ee_measured)

        # The posture term acts in the task's null space only (N = I - J^+ J, a projector),
        # so it never pulls the end-effector off the path.
        q_dot_posture = cfg.posture_gain * (q_rest - q)
        null = np.eye(_N) - jac.T @ np.linalg.solve(jac @ jac.T + 1e-6 * np.eye(3), jac)
        # Errors across the direction of motion cost more than errors along it: when a limit
        # binds, the mallet keeps its heading (which aims a hit) and gives up speed instead.
        weight = np.eye(3)
        speed = math.hypot(velocity[0], velocity[1])
        if speed > 0.1:
            heading = velocity / speed
            weight += cfg.cross_track_weight * (np.diag([1.0, 1.0, 0.0]) - np.outer(heading, heading))
        jtw = jac.T @ weight
        hessian = jtw @ jac + cfg.posture_weight * null + cfg.smoothing_weight * np.eye(_N)
        gradient = -(jtw @ v_c + cfg.posture_weight * (null @ q_dot_posture) + cfg.smoothing_weight * q_dot_prev)

        # Boxes: velocity limits, position limits over one step, acceleration bound.
        dt = C.CONTROL_DT_S
        low = np.maximum.reduce([-q_dot_max, (-self._q_max - q) / dt, q_dot_prev - self._dq_max])
        high = np.minimum.reduce([q_dot_max, (self._q_max - q) / dt, q_dot_prev + self._dq_max])
        bad = low > high  # the acceleration bound must give way to the limits
        low[bad] = np.maximum(-q_dot_max, (-self._q_max - q) / dt)[bad]
        high[bad] = np.minimum(q_dot_max, (self._q_max - q) / dt)[bad]
        # Barriers: c_i(q) <= -margin kept by  dc/dq q_dot <= -gamma (c_i + margin).
        values = ev.values[_CARTESIAN_ROWS]
        barrier_jac = ev.d_dq[_CARTESIAN_ROWS]
        barrier_high = -cfg.barrier_rate * (values + cfg.margin)
        self._a_dense[_N:] = barrier_jac
        self._solver.update(
            Px=hessian[self._p_rows, self._p_cols],
            Ax=self._a_dense[self._a_rows, self._a_cols],
            q=gradient,
            l=np.concatenate([low, np.full(len(values), -np.inf)]),
            u=np.concatenate([high, barrier_high]),
        )
        result = self._solver.solve(raise_error=False)
        if result.info.status_val in (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE):
            q_dot = np.clip(result.x, low, high)
        else:  # infeasible barriers (e.g. pushed out by a collision): brake within the boxes
            self.failures += 1
            q_dot = np.clip(np.zeros(_N), low, high)
        return self._reference.advance(q_dot)
