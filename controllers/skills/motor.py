"""The motor skills every player acts through: move and stop, meet, line up and strike.

One `MotorSkills` per arm holds the plan being executed: an end-effector path
(`controllers.skills.path.Path`, robot frame), the posture the arm turns to in the task's null
space, and the state of a strike (lined up, committed, done). Each control step `command`
follows the path through the joint-velocity QP (`controllers.skills.joint_qp`), which keeps
every constraint; the skills only (re)plan the path, every few steps, from the QP's commanded
state (a replan continues the motion the arm is making, it does not start from rest):

    move    to a point, arriving at rest after a given time;
    meet    a point at a given time with a given velocity (a block of an incoming puck), then
            coast and settle;
    strike  through a hitting point in a direction: first line up behind it (at rest, on the
            shot's line) while the arm turns to the table's fastest posture for the hit
            (`controllers.skills.hit_postures`), then commit to a run-up at constant
            acceleration to the speed asked, capped by the hitting LP's maximum there
            (`controllers.hitting`), re-aimed at every replan, with a follow-through.

Who decides which skill, where and how fast is above this: the scripted baseline's modes
(`agents.baseline`) or a learned option (`controllers.skills.controller.SkillController`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from controllers.hitting import HittingLPError, max_hitting_velocity
from controllers.kinematics import ArmKinematics, IKError
from controllers.skills.hit_postures import HitPostureTable
from controllers.skills.joint_qp import JointQPConfig, JointVelocityQP
from controllers.skills.path import Path, clip_to_workspace
from envs import constants as C

CONTACT_DISTANCE = C.PUCK_RADIUS + C.MALLET_RADIUS
"""Mallet centre to puck centre at contact (m)."""
SPEED_MAX_M_S = 2.2
"""The speed (m/s) an option's η = 1 names: the baseline's cap on a smash
(`BaselineSkill.max_hit_speed`)."""


@dataclass(frozen=True)
class MotorConfig:
    qp: JointQPConfig = field(default_factory=JointQPConfig)
    workspace_x: tuple[float, float] = (0.62, 1.28)
    workspace_y_abs: float = 0.43
    """The box (robot frame, m) the end-effector's path stays in, inside the constraints."""
    line_up_tolerance: float = 0.035
    """Within this distance (m) along the shot of the line-up point the hit starts ..."""
    line_up_lateral_tolerance: float = 0.01
    """... and within this distance (m) across it: a mallet off the line curves into the hit."""
    move_speed_scale: float = 0.85
    """Joint speed box of every move but a hit, as a fraction of the QP's."""
    hit_joint_speed_fraction: float = 0.8
    """Hits are planned within this fraction of the joint speed limits: the arm overshoots
    the QP's 0.9 when it brakes after a hit, and the constraint is at 0.95."""
    hit_acceleration: float = 14.0
    """Acceleration (m/s^2) of the run-up from the line-up point to the hit."""
    hit_coast_distance: float = 0.06
    """The run-up reaches the hitting speed this far (m) before the contact point and holds it
    from there: the mallet lags its path by about a control step, and one still accelerating at
    contact met the puck ~10 % slower than planned."""
    fallback_hit_speed: float = 0.5
    """Speed (m/s) of a hit whose IK or LP fails (at the workspace's edge)."""


@functools.cache
def _posture_table() -> HitPostureTable:
    """The shipped table of fast hitting postures, loaded once per process."""
    return HitPostureTable.load()


class MotorSkills:
    """One arm's skills and the plan it executes (see the module's docstring)."""

    def __init__(self, config: MotorConfig | None = None, kinematics: ArmKinematics | None = None) -> None:
        self.config = config or MotorConfig()
        self.kinematics = kinematics or ArmKinematics()
        self.qp = JointVelocityQP(self.kinematics, self.config.qp)
        self.postures = _posture_table()
        self.reset()

    def reset(self) -> None:
        """A new episode: forget the plan, the QP's reference and the step count."""
        self.qp.reset()
        self.step = 0
        """Control steps commanded since the reset (what `arrival_step` counts in)."""
        self.abandon()

    def abandon(self) -> None:
        """Drop the plan (a new decision): no path, no strike, the home posture."""
        self.path: Path | None = None
        self.path_t = 0.0
        self.lined_up = False
        """A strike is committed: the mallet lined up and the run-up started."""
        self.hit_done = False
        """The committed strike's path has reached its contact point (follow-through now)."""
        self.arrival_step = 0
        """The step at which a committed strike meets the puck."""
        self.hit_speed = 0.0
        """The committed strike's planned speed at contact (m/s)."""
        self.q_rest = C.Q_HOME.copy()
        self.last_option: np.ndarray | None = None
        """[x, y, ρ, η] naming the last skill call as a `SkillController` option (robot frame):
        what makes a scripted player's choices demonstrations for a learner."""

    # ------------------------------------------------------------------ state
    def ee_state(self, q_measured: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector (x, y) and velocity of the QP's reference (what a new path continues)."""
        q_ref, q_dot_ref = self.qp.reference
        positions, jac = self.kinematics.jacobians(q_measured if q_ref is None else q_ref)
        return positions.ee[:2], jac.ee[:2] @ q_dot_ref

    # ------------------------------------------------------------------ skills
    def move(self, ee_pos: np.ndarray, ee_vel: np.ndarray, target: np.ndarray, duration_s: float) -> None:
        """To `target`, arriving at rest after `duration_s`."""
        self.last_option = np.array([target[0], target[1], 0.0, 0.0])
        self._new_path(ee_pos, ee_vel, target, np.zeros(2), duration_s)

    def meet(self, ee_pos: np.ndarray, ee_vel: np.ndarray, target: np.ndarray, velocity: np.ndarray,
             duration_s: float, settle_s: float = 0.15, coast_s: float = 0.04) -> None:
        """At `target` after `duration_s` with `velocity` (m/s), then on for `coast_s` and to
        rest over `settle_s`."""
        speed = float(np.linalg.norm(velocity))
        direction = velocity / speed if speed > 0 else np.array([1.0, 0.0])
        self.last_option = _contact_option(target, direction, speed)
        self._new_path(ee_pos, ee_vel, target, velocity, duration_s, settle_s, coast_s)

    def strike(self, ee_pos: np.ndarray, ee_vel: np.ndarray, hit: np.ndarray, direction: np.ndarray,
               pre_hit: np.ndarray, speed_cap: float, speed_fraction: float = 1.0, stop_short: bool = False,
               travel_speed: float = 1.2) -> None:
        """One replan of a strike through `hit` (mallet centre at contact) along the unit
        `direction`, lined up at `pre_hit`: at most `speed_cap` (m/s) and `speed_fraction` of
        the hitting LP's maximum there. `stop_short`: no coast through the contact and only a
        short settle (a clear into our own corner must not follow the puck in)."""
        cfg = self.config
        self.last_option = _contact_option(hit, direction, min(speed_cap, SPEED_MAX_M_S))
        if self.hit_done and self.path is not None:
            return  # the follow-through runs; the caller decides what comes next
        if not self.lined_up:
            # Line up behind the puck first; once there, commit to the hit (no going back).
            normal = np.array([-direction[1], direction[0]])
            lateral = abs(float((ee_pos - pre_hit) @ normal))
            along = abs(float((ee_pos - pre_hit) @ direction))
            if (along < cfg.line_up_tolerance and lateral < cfg.line_up_lateral_tolerance
                    and np.linalg.norm(ee_vel) < 0.4 and abs(float(ee_vel @ normal)) < 0.05):
                self.lined_up = True
                # From rest to the hitting speed at a constant acceleration (a Hermite with
                # T = 2 L / v is exactly that), no more than the arm can follow.
                run_up = float(np.linalg.norm(hit - ee_pos))
                coast = self._coast_distance(stop_short, run_up)
                speed = min(self._lp_speed(hit, direction, speed_cap, speed_fraction),
                            math.sqrt(2 * cfg.hit_acceleration * (run_up - coast)))
                duration = max(0.12, (2.0 * (run_up - coast) + coast) / max(speed, 0.1))
                self.arrival_step = self.step + round(duration / C.CONTROL_DT_S)
                self.hit_speed = speed
            else:
                # On the way to the line-up point, the arm turns (in the task's null space) to the
                # posture from which this hit is fastest.
                self.q_rest = self._hit_posture(hit, direction)
                self._new_path(ee_pos, ee_vel, pre_hit, np.zeros(2), travel_time(ee_pos, pre_hit, travel_speed))
                return
        # Re-aim at the latest estimate, keeping the committed arrival time.
        # The path reaches the hitting speed `coast` before the contact point and holds it. The
        # coast shrinks with the distance left (a third of it), which keeps the path's end ahead
        # of the mallet: fixed at the line-up, a re-plan behind the mallet broke a joint limit.
        speed = self.hit_speed
        coast = self._coast_distance(stop_short, float(np.linalg.norm(hit - ee_pos)))
        remaining = (self.arrival_step - self.step) * C.CONTROL_DT_S - coast / max(speed, 0.1)
        if remaining < 0.04:
            self.hit_done = True  # the path's coast and follow-through take over
            return
        self._new_path(ee_pos, ee_vel, hit - coast * direction, direction * speed, remaining,
                       settle_s=0.05 if stop_short else 0.15, coast_s=coast / max(speed, 0.1) + (0.0 if stop_short else 0.06))

    # ------------------------------------------------------------------ execution
    def command(self, q_measured: np.ndarray, q_dot_measured: np.ndarray) -> np.ndarray:
        """The (2, 7) joint command of this control step along the current path."""
        if self.path is None:
            raise RuntimeError("MotorSkills.command before any skill planned a path")
        self.step += 1
        self.path_t += C.CONTROL_DT_S
        p_des, v_des = self.path.at(self.path_t)
        p_des = clip_to_workspace(p_des, self.config.workspace_x, self.config.workspace_y_abs)
        # Only a hit runs at the QP's full joint speeds; other moves keep a margin, so the arm's
        # overshoot when it brakes out of a fast hit stays inside the limits.
        speed_scale = 1.0 if self.lined_up else self.config.move_speed_scale
        return self.qp.command(q_measured, q_dot_measured, p_des, v_des, self.q_rest, speed_scale)

    # ------------------------------------------------------------------ helpers
    def _coast_distance(self, stop_short: bool, run_up: float) -> float:
        """How far before contact a hit is at speed: none for a stop-short hit, at most a third
        of the run-up."""
        return 0.0 if stop_short else min(self.config.hit_coast_distance, run_up / 3.0)

    def _hit_posture(self, hit: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """The table's fastest posture for this hit, put exactly on the hitting point by IK
        (the home pose where the table has none or the IK fails)."""
        seed = self.postures.posture_for(hit, direction)
        if seed is None:
            return C.Q_HOME.copy()
        try:
            return self.kinematics.ik_table_point(hit, q_init=seed)
        except IKError:
            return C.Q_HOME.copy()

    def _lp_speed(self, hit: np.ndarray, direction: np.ndarray, cap: float, fraction: float) -> float:
        try:
            # From the posture the arm has reached (the null-space pull toward the table's may
            # not have got all the way): the hit is planned for the arm as it is.
            q_now = self.qp.reference[0]
            q_hit = self.kinematics.ik_table_point(hit, q_init=self.q_rest if q_now is None else q_now)
            _, jac = self.kinematics.jacobians(q_hit)
            # The LP over the full 3-D Jacobian with no vertical speed: the mallet must stay at
            # the table's height (over x-y alone it promises 2-3x what the arm can do here).
            limit = self.config.hit_joint_speed_fraction * C.Q_DOT_MAX
            lp = max_hitting_velocity(jac.ee, np.array([direction[0], direction[1], 0.0]), -limit, limit)
            self.q_rest = q_hit
            return min(cap, fraction * lp.speed)
        except (IKError, HittingLPError, np.linalg.LinAlgError):
            return min(cap, self.config.fallback_hit_speed)

    def _new_path(self, p0, v0, p1, v1, duration, settle_s=0.0, coast_s=0.0) -> None:
        self.path = Path(p0.copy(), v0.copy(), p1, v1, max(duration, 0.06), settle_s, coast_s)
        self.path_t = 0.0


def _contact_option(mallet: np.ndarray, direction: np.ndarray, speed: float) -> np.ndarray:
    """The option of a contact skill: the puck's point, the direction's angle, η."""
    point = mallet + CONTACT_DISTANCE * direction
    return np.array([point[0], point[1], math.atan2(direction[1], direction[0]), speed / SPEED_MAX_M_S])


def travel_time(p0: np.ndarray, p1: np.ndarray, speed: float) -> float:
    """The duration (s) of a reposition from `p0` to `p1` at a mean speed scale (m/s)."""
    return max(0.1, 1.5 * float(np.linalg.norm(p1 - p0)) / speed)
