"""`AirHockeySim`: the two-robot MuJoCo simulation and the rules, without any RL API.

One `step` takes a (2, 2, 7) command — per robot (in `ROBOTS` order) the desired joint
positions and velocities for the end of the 20 ms control interval — and advances 20
physics steps of 1 ms. The desired trajectory is the cubic Hermite curve from the previous
command to this one; it is sampled at every substep and handed to MuJoCo's C rollout as an
open-loop control sequence, so everything that acts at 1 ms (joint PD, gravity and inertia
feed-forward, the mallet's keep-vertical PD) runs inside MuJoCo, and Python runs once per
control step.

Per step it gathers the raw facts — which mallets started touching the puck, the puck's
path over the 20 substeps, its velocity, a numerical blow-up — and its `envs.rules.Referee`
turns them into `StepEvents` (hits, goal, fault, stuck, off-table, blow-up); it reports the
constraint values of both robots and counts constraint violations per episode.
Commands outside the hard joint limits are clipped to them, and, like a real robot's
controller, a joint target further from the previous one than the joint's velocity limit
covers in one control step is moved to that reach (without it, random in-range targets asked
for 100 rad/s of a wrist joint within 20 ms, and the torque limits alone did not stop it);
a clipped command counts as a violation of that step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import math

import mujoco
import numpy as np
from mujoco import rollout

from envs import constants as C
from envs.constraints import STATE_SIZE, constraint_values_from_state
from envs.interpolation import HermiteBasis
from envs.obs_layout import OBS_SIZE, PUCK_PART, Q_DOT_PART, Q_PART
from envs.physics import PROFILES, PhysicsParams, PhysicsProfile, PhysicsWriter
from envs.rules import Contact, Referee, RulesConfig, StepEvents
from envs.scene import build_scene_model
from envs.serve import Serve

_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
_CONTROL_SPEC = int(mujoco.mjtState.mjSTATE_CTRL)
_TWO_PI = 2.0 * math.pi
# The observation code below writes the away frame out by hand (x -> -x, y -> -y, yaw -> yaw - pi).
assert C.BASE_XY_SIGN == {"home": 1.0, "away": -1.0} and C.BASE_YAW == {"home": 0.0, "away": math.pi}
assert C.BASE_POS_WORLD["home"][1] == C.BASE_POS_WORLD["away"][1] == 0.0


@dataclass(frozen=True)
class SimConfig:
    rules: RulesConfig = field(default_factory=RulesConfig)
    """Goal, fault, stuck and blow-up rules."""
    arm_reset_noise: float = 0.0
    """Std (rad) of Gaussian noise added to the home pose at each reset; 0 for none."""


class StepResult(NamedTuple):
    events: StepEvents
    constraint_values: np.ndarray
    """(2, 35) constraint values per robot after the step (see `envs.constraints`)."""
    constraint_max: np.ndarray
    """(2,) the largest constraint value per robot (> 0 is a violation)."""
    command_clipped: np.ndarray
    """(2,) whether each robot's command was outside the hard limits or the one-step reach
    and clipped."""
    violated: np.ndarray
    """(2,) whether each robot violated a constraint (or had its command clipped) this step."""


class AirHockeySim:
    """The MuJoCo scene of two iiwa14 arms and a puck, stepped at 50 Hz."""

    def __init__(self, config: SimConfig | None = None, physics: PhysicsParams | None = None) -> None:
        self.config = config or SimConfig()
        self.model = build_scene_model()
        self.data = mujoco.MjData(self.model)
        self._physics_writer = PhysicsWriter(self.model)
        self.physics = physics or PROFILES[PhysicsProfile.CHALLENGE]
        self._physics_writer.write(self.physics, self.data)
        m = self.model
        assert abs(m.opt.timestep - C.PHYSICS_DT_S) < 1e-12

        def jnt_qpos(names):
            return np.array([m.jnt_qposadr[m.joint(n).id] for n in names])

        def jnt_dof(names):
            return np.array([m.jnt_dofadr[m.joint(n).id] for n in names])

        self._puck_qpos = jnt_qpos(C.PUCK_JOINTS)
        self._puck_dof = jnt_dof(C.PUCK_JOINTS)
        self._arm_qpos = np.stack([jnt_qpos(C.joint_names(r)) for r in C.ROBOTS])  # (2, 7)
        self._arm_dof = np.stack([jnt_dof(C.joint_names(r)) for r in C.ROBOTS])
        self._universal_qpos = np.stack([jnt_qpos(C.universal_joint_names(r)) for r in C.ROBOTS])
        # Per robot the actuators are [7 position, 7 velocity, 7 feed-forward, 2 universal],
        # home's first: then the control matrix is (substeps, 2, 23) with plain slices.
        expected = [
            n
            for r in C.ROBOTS
            for names in (
                C.position_actuator_names,
                C.velocity_actuator_names,
                C.feedforward_actuator_names,
                C.universal_actuator_names,
            )
            for n in names(r)
        ]
        actual = [m.actuator(i).name for i in range(m.nu)]
        if actual != expected:
            raise RuntimeError(f"scene actuators are not in the expected order: {actual}")
        # The arms' dofs are contiguous, so their inertia blocks are plain slices.
        for dof in self._arm_dof:
            assert np.array_equal(dof, np.arange(dof[0], dof[0] + C.N_JOINTS))
        self._arm_dof_slices = [slice(int(dof[0]), int(dof[0]) + C.N_JOINTS) for dof in self._arm_dof]
        # The puck comes first in qpos/qvel (x, y, yaw): the code below reads it with plain slices.
        assert np.array_equal(self._puck_qpos, [0, 1, 2]) and np.array_equal(self._puck_dof, [0, 1, 2])

        self._site = {
            kind: np.array([m.site(f(r)).id for r in C.ROBOTS])
            for kind, f in (("ee", C.ee_site), ("elbow", C.elbow_site), ("wrist", C.wrist_site))
        }
        # Flat indices into site_xpos of [ee x, ee y, ee z, elbow z, wrist z] per robot, with
        # the base offset and axis sign that take each coordinate into the robot's frame.
        self._site_coord_idx = np.array(
            [[3 * self._site["ee"][i] + k for k in range(3)]
             + [3 * self._site["elbow"][i] + 2, 3 * self._site["wrist"][i] + 2] for i in range(2)]
        )
        base = [C.BASE_POS_WORLD[r] for r in C.ROBOTS]
        self._site_coord_base = np.array([[b[0], b[1], b[2], b[2], b[2]] for b in base])
        self._site_coord_sign = np.array([[C.BASE_XY_SIGN[r]] * 2 + [1.0] * 3 for r in C.ROBOTS])
        self._touch_adr = np.array(
            [m.sensor_adr[m.sensor(C.mallet_touch_sensor(r)).id] for r in C.ROBOTS]
        )
        # Columns of the flattened state (time, qpos, qvel, ...) for the puck's x, y.
        self._state_qpos0 = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_TIME)
        self._state_qvel = slice(self._state_qpos0 + m.nq, self._state_qpos0 + m.nq + m.nv)

        self._basis = HermiteBasis.build(C.SUBSTEPS, C.CONTROL_DT_S)
        self._rollout = rollout.Rollout(nthread=0)
        self._models, self._datas = [m], [self.data]
        nstate = mujoco.mj_stateSize(m, _STATE_SPEC)
        self._state0 = np.zeros((1, nstate))
        self._state_now = np.zeros(nstate)
        qpos0, qvel0 = self._state_qpos0, self._state_qpos0 + m.nq
        self._arm_state_idx = np.concatenate([qpos0 + self._arm_qpos, qvel0 + self._arm_dof], axis=1)
        self._ctrl = np.zeros((1, C.SUBSTEPS, m.nu))
        self._ctrl_by_robot = self._ctrl[0].reshape(C.SUBSTEPS, 2, -1)  # a view
        self._states = np.zeros((1, C.SUBSTEPS, nstate))
        self._sensordata = np.zeros((1, C.SUBSTEPS, m.nsensordata))
        self._mass_matrix = np.zeros((m.nv, m.nv))
        # The touch sensors are adjacent in sensordata: read them through one plain view.
        assert self._touch_adr[1] == self._touch_adr[0] + 1
        self._touch_view = self._sensordata[0][:, self._touch_adr[0] : self._touch_adr[0] + 2]
        self._ee_xmat_idx = np.array([9 * i + k for i in self._site["ee"] for k in (6, 7, 8)])
        # World -> robot frame for the six sites (ee, elbow, wrist of home and away).
        self._site_base = np.tile(np.stack([C.BASE_POS_WORLD[r] for r in C.ROBOTS]), (3, 1))
        self._site_sign = np.tile(
            np.array([[C.BASE_XY_SIGN[r]] * 2 + [1.0] for r in C.ROBOTS]), (3, 1)
        )
        self._q_lim = np.broadcast_to(C.Q_MAX, (2, C.N_JOINTS))
        self._q_dot_lim = np.broadcast_to(C.Q_DOT_MAX, (2, C.N_JOINTS))
        self._rng = np.random.default_rng()
        # Views into mjData, taken once: each attribute access on MjData builds a new array.
        self._qpos, self._qvel = self.data.qpos, self.data.qvel
        self._site_xpos, self._site_xmat = self.data.site_xpos, self.data.site_xmat
        self._site_xpos_flat = self._site_xpos.reshape(-1)  # a view
        self._site_xmat_flat = self._site_xmat.reshape(-1)
        assert np.shares_memory(self._site_xpos_flat, self._site_xpos)
        # MuJoCo resets the data itself on a NaN/huge qpos, qvel or qacc and counts a warning.
        self._bad_state_warnings = [
            self.data.warning[w]
            for w in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)
        ]

        self._knots = np.zeros((4, 2, C.N_JOINTS))  # q0, q_dot0 (previous command), q1, q_dot1
        self._command_high = np.stack([self._q_lim, self._q_dot_lim])  # like knots[2:]
        self._command_low = -self._command_high
        self._q_step_max = self._q_dot_lim * C.CONTROL_DT_S  # (2, 7) reach of one control step
        self._robot_state = np.zeros((2, STATE_SIZE))  # see envs.constraints
        self._touching = np.zeros((C.SUBSTEPS + 1, 2), dtype=bool)  # row 0: previous step's last
        self._scratch = mujoco.MjData(m)  # kinematics of a past substep, at a touch
        self._mallet_geom = {r: m.geom(C.mallet_geom(r)).id for r in C.ROBOTS}
        self._object_vel = np.zeros(6)
        self.referee = Referee(self.config.rules)
        self.violation_steps = np.zeros(2, dtype=np.int64)
        self.steps = 0

    # ------------------------------------------------------------------ reset / state
    def seed(self, seed: int | None) -> None:
        """Seed the sim's own randomness (the reset noise of the arms)."""
        self._rng = np.random.default_rng(seed)

    def set_physics(self, params: PhysicsParams) -> None:
        """Contact, friction, damping and puck mass from now on (before a `reset`: writing
        them recomputes the model's constants, which uses the data as scratch)."""
        self.physics = params
        self._physics_writer.write(params, self.data)

    def reset(self, serve: Serve, arm_q: np.ndarray | None = None) -> None:
        """Arms to the home pose (or `arm_q`, (2, 7)), puck as `serve` says; counters to zero."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        if arm_q is None:
            arm_q = np.tile(C.Q_HOME, (2, 1))
            if self.config.arm_reset_noise > 0:
                arm_q = arm_q + self._rng.normal(0.0, self.config.arm_reset_noise, arm_q.shape)
        arm_q = np.clip(np.asarray(arm_q, dtype=float).reshape(2, C.N_JOINTS), -self._q_lim, self._q_lim)
        self._qpos[self._arm_qpos] = arm_q
        mujoco.mj_kinematics(m, d)
        self._qpos[self._universal_qpos] = self._universal_targets()
        self._knots[0] = arm_q
        self._knots[1] = 0.0
        self._touching[:] = False
        self.referee.reset(float(serve.puck_pos_world[0]))
        self.violation_steps[:] = 0
        self.steps = 0
        self.set_puck(serve.puck_pos_world, serve.puck_vel_world)

    def set_puck(self, pos_world: np.ndarray, vel_world: np.ndarray, yaw: float = 0.0) -> None:
        """Place the puck (used by serves and by tests that stage a situation)."""
        self._qpos[0:3] = (pos_world[0], pos_world[1], yaw)
        self._qvel[0:3] = (vel_world[0], vel_world[1], 0.0)
        mujoco.mj_forward(self.model, self.data)
        self._gather_robot_state()

    def set_arms(self, q: np.ndarray, q_dot: np.ndarray) -> None:
        """Put both arms in a state, (2, 7) each (tests stage situations with it).

        The interpolation restarts from there, and the mallets are set vertical.
        """
        self._qpos[self._arm_qpos] = q
        self._qvel[self._arm_dof] = q_dot
        mujoco.mj_kinematics(self.model, self.data)
        self._qpos[self._universal_qpos] = self._universal_targets()
        self._knots[0] = q
        self._knots[1] = q_dot
        mujoco.mj_forward(self.model, self.data)
        self._gather_robot_state()

    # ------------------------------------------------------------------ read-outs
    @property
    def last_controls(self) -> np.ndarray:
        """(20, nu) the control sequence MuJoCo ran in the last step (a copy)."""
        return self._ctrl[0].copy()

    def substep_puck_states(self) -> np.ndarray:
        """(20, 6) the puck's x, y, yaw and their rates (world frame) at each 1 ms substep of
        the last step (a copy): what physics probes read contacts from."""
        q0, v0 = self._state_qpos0, self._state_qvel.start
        rows = self._states[0]
        return np.concatenate([rows[:, q0 : q0 + 3], rows[:, v0 : v0 + 3]], axis=1)

    @property
    def puck_pos_world(self) -> np.ndarray:
        return self._qpos[0:2].copy()

    @property
    def puck_vel_world(self) -> np.ndarray:
        return self._qvel[0:2].copy()

    def arm_q(self) -> np.ndarray:
        """(2, 7) joint positions in `ROBOTS` order."""
        return self._robot_state[:, : C.N_JOINTS].copy()

    def arm_q_dot(self) -> np.ndarray:
        return self._robot_state[:, C.N_JOINTS : 2 * C.N_JOINTS].copy()

    def site_pos_robot(self, kind: str) -> np.ndarray:
        """(2, 3) position of the `ee`, `elbow` or `wrist` site, each in its own robot's frame."""
        return (self._site_xpos[self._site[kind]] - self._site_base[:2]) * self._site_sign[:2]

    def constraint_values(self) -> np.ndarray:
        """(2, 35) constraint values of both robots at the current state."""
        return constraint_values_from_state(self._robot_state)

    def observations(self) -> np.ndarray:
        """(2, 20) float32: per robot, in its own frame, puck x, y, yaw, x_dot, y_dot,
        yaw_dot, then q (7) and q_dot (7)."""
        # The puck part per robot, in Python floats (cheaper than numpy calls at this size):
        # home's frame is the world moved to its base; away's is also turned by pi.
        x, y, yaw = self._qpos[0:3].tolist()
        vx, vy, yaw_rate = self._qvel[0:3].tolist()
        home_x, away_x = C.BASE_POS_WORLD["home"][0], C.BASE_POS_WORLD["away"][0]
        obs = np.empty((2, OBS_SIZE), dtype=np.float32)
        obs[:, PUCK_PART] = [
            [x - home_x, y, (yaw + math.pi) % _TWO_PI - math.pi, vx, vy, yaw_rate],
            [away_x - x, -y, yaw % _TWO_PI - math.pi, -vx, -vy, yaw_rate],
        ]
        obs[:, Q_PART.start : Q_DOT_PART.stop] = self._robot_state[:, : 2 * C.N_JOINTS]
        return obs

    def opponent_ee_pos(self) -> np.ndarray:
        """(2, 3): for each robot, the *opponent's* end-effector in the robot's own frame."""
        ee_world = self._site_xpos[self._site["ee"]][::-1]  # row 0: away's ee, for home
        return (ee_world - self._site_base[:2]) * self._site_sign[:2]

    @property
    def half_owner(self) -> str:
        """Whose half the puck is in."""
        return self.referee.half

    # ------------------------------------------------------------------ step
    def step(self, commands: np.ndarray) -> StepResult:
        """Advance one control step. `commands` is (2, 2, 7): `[robot][q_des, q_dot_des]`.

        Written with ufuncs, operators and plain slices rather than numpy's slower function
        wrappers: this runs once per control step and its cost is the env's Python overhead.
        """
        m, d = self.model, self.data
        knots = self._knots
        wanted = commands.transpose(1, 0, 2)  # [q_des, q_dot_des][robot], like knots[2:]
        np.minimum(np.maximum(wanted, self._command_low), self._command_high, out=knots[2:])
        np.minimum(np.maximum(knots[2], knots[0] - self._q_step_max), knots[0] + self._q_step_max, out=knots[2])
        clipped = (knots[2:] != wanted).any(axis=(0, 2))

        n = C.SUBSTEPS
        desired = (self._basis.stacked @ knots.reshape(4, -1)).reshape(3, n, 2, C.N_JOINTS)
        ctrl = self._ctrl_by_robot  # (20, 2, 23)
        ctrl[:, :, 0:7] = desired[0]
        ctrl[:, :, 7:14] = desired[1]
        mujoco.mj_fullM(m, d, self._mass_matrix)
        for i, dofs in enumerate(self._arm_dof_slices):  # inertia feed-forward M(q) q_ddot_des
            np.matmul(desired[2, :, i], self._mass_matrix[dofs, dofs], out=ctrl[:, i, 14:21])
        ctrl[:, :, 21:23] = self._universal_targets()

        mujoco.mj_getState(m, d, self._state0[0], _STATE_SPEC)
        warnings_before = self._bad_state_warning_count()
        self._rollout.rollout(
            self._models,
            self._datas,
            self._state0,
            self._ctrl,
            control_spec=_CONTROL_SPEC,
            skip_checks=True,
            nstep=n,
            state=self._states,
            sensordata=self._sensordata,
        )
        self.steps += 1
        final = self._states[0, -1]
        if self._blew_up(warnings_before, final):
            # Never propagate a blown-up state: go back to where the step started.
            mujoco.mj_setState(m, d, self._state0[0], _STATE_SPEC)
            mujoco.mj_forward(m, d)
            self._gather_robot_state()
            return self._result(StepEvents(blowup=True), clipped)
        mujoco.mj_kinematics(m, d)
        knots[:2] = knots[2:]
        self._gather_robot_state(final)

        events = self._events()
        return self._result(events, clipped)

    def close(self) -> None:
        self._rollout.close()

    # ------------------------------------------------------------------ internals
    def _gather_robot_state(self, state_row: np.ndarray | None = None) -> None:
        """Fill the (2, 19) constraint state [q, q_dot, ee xyz, z_elbow, z_wrist] per robot.

        `state_row` is the full physics state of now (the rollout's last row); without it the
        state is read from mjData. Site positions must be current (`mj_kinematics`).
        """
        if state_row is None:
            state_row = self._state_now
            mujoco.mj_getState(self.model, self.data, state_row, _STATE_SPEC)
        rs = self._robot_state
        rs[:, 0:14] = state_row[self._arm_state_idx]  # q and q_dot of both arms, one gather
        # One gather of the five site coordinates per robot, then world -> robot frame.
        rs[:, 14:19] = (self._site_xpos_flat[self._site_coord_idx] - self._site_coord_base) * self._site_coord_sign

    def _universal_targets(self) -> list[list[float]]:
        """Per robot the universal joint angles [a, b] that make its mallet hang vertically.

        With R the end-effector's rotation and v = R^T (0, 0, -1) the world's down in its
        frame, the mallet axis R Ry(a) Rx(b) e_z is down for b = -asin(v_y), a = atan2(v_x, v_z).
        Six numbers: Python's math is cheaper than numpy calls at this size.
        """
        r20, r21, r22, s20, s21, s22 = self._site_xmat_flat[self._ee_xmat_idx].tolist()  # -v
        return [
            [math.atan2(-r20, -r22), math.asin(max(-1.0, min(1.0, r21)))],
            [math.atan2(-s20, -s22), math.asin(max(-1.0, min(1.0, s21)))],
        ]

    def _bad_state_warning_count(self) -> int:
        w = self._bad_state_warnings
        return w[0].number + w[1].number + w[2].number

    def _result(self, events: StepEvents, clipped: np.ndarray) -> StepResult:
        values = constraint_values_from_state(self._robot_state)
        worst = values.max(axis=1)
        violated = (worst > 0.0) | clipped
        self.violation_steps += violated
        return StepResult(events, values, worst, clipped, violated)

    def _blew_up(self, warnings_before: int, final_state: np.ndarray) -> bool:
        if self._bad_state_warning_count() != warnings_before:
            return True  # MuJoCo found NaN/inf/huge values and already reset the data
        return self.referee.blew_up(final_state[self._state_qvel])

    def _events(self) -> StepEvents:
        touching = self._touching  # (21, 2): last substep of the previous step, then this step's
        touch = self._touch_view
        if touch.any():
            touching[0] = touching[-1]
            np.greater(touch, 0.0, out=touching[1:])
            rising = touching[1:] > touching[:-1]  # (20, 2) rising edges
            hit_home, hit_away = rising.any(axis=0).tolist()
            hits = ("home",) * hit_home + ("away",) * hit_away
            contacts = tuple(self._contact(robot, int(rising[:, C.ROBOTS.index(robot)].argmax())) for robot in hits)
        else:  # the common case: no mallet touched the puck during this step
            touching[-1] = False
            hits, contacts = (), ()
        puck_path = self._states[0][:, self._state_qpos0 : self._state_qpos0 + 2]  # (20, 2) world
        return self.referee.events(hits, self._qpos[0:2].tolist(), self._qvel[0:2].tolist(), puck_path, contacts)

    def _contact(self, robot: str, substep: int) -> Contact:
        """The mallet's and the puck's velocities (world x, y) just before `robot`'s mallet
        touched the puck at `substep` of this step: read from the state before that substep
        (only on steps with a touch, so the kinematics it needs costs nothing on the others)."""
        row = self._states[0, substep - 1] if substep > 0 else self._state0[0]
        m, scratch = self.model, self._scratch
        mujoco.mj_setState(m, scratch, row, _STATE_SPEC)
        mujoco.mj_kinematics(m, scratch)
        mujoco.mj_comPos(m, scratch)
        mujoco.mj_comVel(m, scratch)
        mujoco.mj_objectVelocity(m, scratch, mujoco.mjtObj.mjOBJ_GEOM, self._mallet_geom[robot], self._object_vel, 0)
        qvel = row[self._state_qvel]
        return Contact(robot, (float(self._object_vel[3]), float(self._object_vel[4])), (float(qvel[0]), float(qvel[1])))
