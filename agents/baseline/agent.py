"""The scripted baseline: tracker -> mode machine -> path -> joint QP.

Modes (DESIGN.md "The scripted baseline"):
    smash    the puck is slow (< 0.4 m/s) and reachable in our half: hit it at the opponent's
             goal (straight, or off a rim when the straight line passes the opponent's home
             spot) at a speed from the hitting-velocity LP, capped by the skill.
    defend   the puck comes at us: intercept it where it crosses the defend line.
    prepare  the puck is slow but by a long rim or too close to our own end: nudge it toward
             the middle of our half, from where a smash is possible.
    ready    otherwise: return to the home spot.
A mode is kept for at least `min_mode_steps` (hysteresis, ~0.3 s) unless the puck is about
to arrive, and every plan is redone from the current state every `replan_steps` steps.
"""

from __future__ import annotations

import enum
import functools
import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from agents.baseline.hit_postures import HitPostureTable
from agents.baseline.joint_qp import JointQPConfig, JointVelocityQP
from agents.baseline.planner import Path, Strike, clip_to_workspace, plan_strike
from agents.baseline.tracker import PuckTracker, TrackerConfig, predict_position
from controllers.hitting import HittingLPError, max_hitting_velocity
from controllers.kinematics import ArmKinematics, IKError
from envs import constants as C
from envs.obs_layout import OBS_SIZE, OBS_SIZE_WITH_OPPONENT_EE, OPPONENT_EE_XY, PUCK_XY, Q_DOT_PART, Q_PART

OWN_HALF_X = C.GEOMETRY.centre_x_robot  # robot-frame x of the centre line (1.51 m)


class Mode(enum.Enum):
    SMASH = "smash"
    DEFEND = "defend"
    PREPARE = "prepare"
    READY = "ready"


@dataclass(frozen=True)
class BaselineSkill:
    """How strong the baseline is; the defaults are the strongest."""

    max_hit_speed: float = 2.2
    """Cap (m/s) of the end-effector speed at a hit; the hitting LP with the height held
    (1.2-2.2 m/s at typical hitting points) and the run-up (`BaselineConfig.hit_acceleration`)
    usually bind first."""
    hit_speed_fraction: float = 1.0
    """Fraction of the LP's maximum speed along the shot actually used."""
    reaction_delay_steps: int = 0
    """The baseline sees the puck this many control steps late."""
    defend_line_x: float = 0.8
    """Robot-frame x (m) of the line where it intercepts incoming pucks."""
    observation_noise: float = 0.0
    """Std (m) of noise added to the observed puck position."""
    bank_shots: bool = True
    defend_error_m: float = 0.0
    """Std (m) of its error in where an incoming puck will cross its defend line, drawn once
    per defence: a weak player misjudges the line. (Observation noise and delay alone barely
    weaken a defence: the tracker filters the noise, and a shot takes ~1 s to arrive.)"""

    def __post_init__(self) -> None:
        if self.max_hit_speed <= 0 or not 0 < self.hit_speed_fraction <= 1:
            raise ValueError("max_hit_speed must be > 0 and hit_speed_fraction in (0, 1]")
        if self.reaction_delay_steps < 0 or self.observation_noise < 0 or self.defend_error_m < 0:
            raise ValueError("reaction_delay_steps, observation_noise and defend_error_m must be >= 0")


#: A weaker baseline for curricula and tests: slow hits, late and noisy sight, and a defence
#: that misjudges the line by 5 cm (std): against `baseline` it concedes ~21 goals in 40
#: minutes (0 to 3 without the misjudgement: delays up to 0.3 s, 2 cm of noise or moves at
#: 0.4 of the speed each left 1-2 goals per 10 minutes).
WEAK_SKILL = BaselineSkill(max_hit_speed=0.5, hit_speed_fraction=0.5, reaction_delay_steps=5,
                           observation_noise=0.01, bank_shots=False, defend_error_m=0.05)


@dataclass(frozen=True)
class BaselineConfig:
    skill: BaselineSkill = field(default_factory=BaselineSkill)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    qp: JointQPConfig = field(default_factory=JointQPConfig)
    prediction_horizon_s: float = 1.5
    """How far ahead (s) the tracker's predictions are trusted (the reference uses ~1 s); a
    puck arriving later than that is not defended yet."""
    urgent_defend_s: float = 0.4
    """A puck arriving sooner than this (s) starts a defence at once, whatever the hysteresis."""
    min_mode_steps: int = 15
    """Hysteresis: a mode is held at least this many steps (0.3 s)."""
    replan_steps: int = 5
    """Receding horizon: replan every this many steps."""
    slow_puck_speed: float = 0.4
    """Below this speed (m/s) the puck may be smashed or prepared."""
    home_xy: tuple[float, float] = (0.65, 0.0)
    workspace_x: tuple[float, float] = (0.62, 1.28)
    workspace_y_abs: float = 0.43
    """The box (robot frame, m) the end-effector's path stays in, inside the constraints."""
    pre_hit_distance: float = 0.2
    """How far behind the hitting point the mallet lines up (m)."""
    line_up_tolerance: float = 0.035
    """Within this distance (m) along the shot of the line-up point the hit starts ..."""
    line_up_lateral_tolerance: float = 0.01
    """... and within this distance (m) across it: a mallet off the line curves into the hit."""
    bank_launch_bias_deg: float = 0.4
    """A bank shot's puck leaves this much steeper than the mallet moves (0.4 +- 0.5 degrees over
    20 seeded serves on the `challenge` profile, `tests/test_baseline.py`; 1.2 +- 0.7 at the
    slower hits before the coasting run-up); the mallet aims that much shallower."""
    move_speed_scale: float = 0.85
    """Joint speed box of every move but a hit, as a fraction of the QP's."""
    hit_joint_speed_fraction: float = 0.8
    """Hits are planned within this fraction of the joint speed limits: the arm overshoots
    the QP's 0.9 when it brakes after a hit, and the constraint is at 0.95."""
    defend_meet_speed: float = 0.3
    """Speed (m/s, toward the opponent) at which the mallet meets a puck at the defend line."""
    corner_clear_speed: float = 1.8
    """Mallet speed (m/s) of a hit that clears a puck out of our own corner (`planner.CORNER_*`):
    after the end rim and the long rim it leaves at ~0.5 of the puck's speed, so a slower one
    dies in the middle band (cleared into the opponent's half from 30 seeded corner spots: 19
    at 1.2 m/s, 24 at 1.5, 26 at 1.8, 25 at 2.0; no own goal)."""
    typical_hit_speed: float = 1.4
    """Mallet speed (m/s) shots are aimed and timed for before the hit's own speed is known
    (the median at contact over 20 seeded serves), or the skill's cap where that is lower."""
    hit_acceleration: float = 14.0
    """Acceleration (m/s^2) of the run-up from the line-up point to the hit."""
    hit_coast_distance: float = 0.06
    """The run-up reaches the hitting speed this far (m) before the contact point and holds it
    from there: the mallet lags its path by about a control step, and one still accelerating at
    contact met the puck ~10 % slower than planned."""
    follow_through_s: float = 0.25
    """After a hit's planned contact time the mallet keeps moving along the shot this long
    (unless the puck is hit before) before it gives up on the hit."""
    shoot_against_defender: bool = True
    """Where the observation carries the opponent's end-effector (23 floats), shots are chosen
    by their margin against it (`planner.defender_margin`); else as without."""
    travel_speed: float = 1.2
    """Mean speed scale (m/s) of repositioning paths."""


@functools.cache
def _posture_table() -> HitPostureTable:
    """The shipped table of fast hitting postures, loaded once per process."""
    return HitPostureTable.load()


class BaselineAgent:
    """The league's permanent scripted opponent, with the agent interface."""

    name = "baseline"
    observes_opponent_ee = True
    """It aims past the opponent's mallet where the observation carries it."""

    def __init__(self, config: BaselineConfig | None = None, kinematics: ArmKinematics | None = None) -> None:
        self.config = config or BaselineConfig()
        self.kinematics = kinematics or ArmKinematics()
        self.tracker = PuckTracker(self.config.tracker)
        self.qp = JointVelocityQP(self.kinematics, self.config.qp)
        self.postures = _posture_table()
        self._rng = np.random.default_rng()
        self.reset()

    # ------------------------------------------------------------------ interface
    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.tracker.reset()
        self.qp.reset()
        self.mode = Mode.READY
        self.mode_changes = 0
        self._mode_steps = 0
        self._step = 0
        self._path: Path | None = None
        self.strike: Strike | None = None
        """The strike the current plan aims (for diagnostics and tests)."""
        self._path_t = 0.0
        self._hit_done = False
        self._lined_up = False
        self._q_rest = C.Q_HOME.copy()
        self._delay = deque(maxlen=self.config.skill.reaction_delay_steps + 1)
        self._follow_through_steps = round(self.config.follow_through_s / C.CONTROL_DT_S)
        self._defender: np.ndarray | None = None
        self._defend_offset_m = 0.0

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=float)
        if obs.ndim != 1 or obs.shape[0] < OBS_SIZE or not np.isfinite(obs).all():
            raise ValueError(f"baseline needs a finite 20- or 23-float observation, got {obs}")
        # The opponent's end-effector, where the env provides it (`EnvConfig.opponent_ee_in_obs`).
        with_defender = self.config.shoot_against_defender and obs.shape[0] >= OBS_SIZE_WITH_OPPONENT_EE
        if not self._lined_up:  # a committed hit keeps the shot it was lined up for
            self._defender = obs[OPPONENT_EE_XY].copy() if with_defender else None
        skill = self.config.skill
        q = obs[Q_PART]
        puck_obs = obs[PUCK_XY].copy()
        if skill.observation_noise > 0:
            puck_obs += self._rng.normal(0.0, skill.observation_noise, 2)
        self._delay.append(puck_obs)
        puck_state = self.tracker.update(self._delay[0])
        puck, puck_vel = puck_state[:2], puck_state[2:]

        ee_pos, ee_vel = self._ee_state(q)
        wanted, urgent = self._wanted_mode(puck, puck_vel, ee_pos)
        self._mode_steps += 1
        if wanted != self.mode and (self._mode_steps >= self.config.min_mode_steps or urgent):
            self._enter(wanted)
        if self._path is None or self._mode_steps % self.config.replan_steps == 1 or self._step == 0:
            self._plan(puck, puck_vel, ee_pos, ee_vel)
        self._step += 1
        self._path_t += C.CONTROL_DT_S
        p_des, v_des = self._path.at(self._path_t)
        p_des = clip_to_workspace(p_des, self.config.workspace_x, self.config.workspace_y_abs)
        # Only a hit runs at the QP's full joint speeds; other moves keep a margin, so the arm's
        # overshoot when it brakes out of a fast hit stays inside the limits.
        speed_scale = 1.0 if self._lined_up else self.config.move_speed_scale
        return self.qp.command(q, obs[Q_DOT_PART], p_des, v_des, self._q_rest, speed_scale)

    # ------------------------------------------------------------------ modes
    def _wanted_mode(self, puck: np.ndarray, puck_vel: np.ndarray, ee_pos: np.ndarray) -> tuple[Mode, bool]:
        cfg = self.config
        speed = float(np.hypot(*puck_vel))
        in_our_half = puck[0] < OWN_HALF_X
        if puck_vel[0] < -0.2:
            crossing = self.tracker.predict_crossing(cfg.skill.defend_line_x, horizon_s=cfg.prediction_horizon_s)
            if crossing is not None:
                return Mode.DEFEND, crossing.time_s < cfg.urgent_defend_s
        if in_our_half and speed < cfg.slow_puck_speed:
            if self.mode in (Mode.SMASH, Mode.PREPARE) and self._lined_up:
                # Committed to a hit: keep following it through (the mallet may lag the path
                # and touch the puck after the path's arrival time), then give up on it.
                follow_through = 0 if self.strike is not None and self.strike.kind == "corner" else self._follow_through_steps
                if self._step - self._arrival_step > follow_through:
                    return Mode.READY, False
                return self.mode, False
            strike = self._strike(puck, puck_vel, ee_pos)
            if strike is None:
                return Mode.READY, False  # out of reach: wait for it
            return (Mode.PREPARE if strike.kind == "prepare" else Mode.SMASH), False
        return Mode.READY, False

    def _strike(self, puck: np.ndarray, puck_vel: np.ndarray, ee_pos: np.ndarray):
        """The strike at the puck where it will be when the mallet gets there (a slow puck
        still drifts: aiming at where it is would line up behind an empty spot)."""
        cfg = self.config
        if self._lined_up:
            lead_s = max(0.0, (self._arrival_step - self._step) * C.CONTROL_DT_S)
        else:
            strike = self._strike_at(puck)
            # A speed the filter reads off observation noise alone is no drift (its p95 is ~13x
            # the noise's std for a resting puck): leading it would shake the aim point.
            if strike is None or float(np.hypot(*puck_vel)) < 0.02 + 13.0 * cfg.skill.observation_noise:
                return strike
            lead_s = (self._travel_time(ee_pos, strike.pre_hit, cfg.travel_speed)
                      + 1.5 * cfg.pre_hit_distance / self._aim_speed)
        puck_then, _ = predict_position(tuple(puck), tuple(puck_vel), lead_s, cfg.tracker)
        # An estimate a hair beyond a rim, moving outward, slides on past it in the model.
        return self._strike_at(clip_to_workspace(puck_then, (-np.inf, np.inf), cfg.tracker.wall_y))

    def _strike_at(self, puck: np.ndarray):
        cfg = self.config
        # A hit sends the puck off at about 1.5x the mallet's speed (measured on this table).
        return plan_strike(puck, cfg.skill.bank_shots, cfg.workspace_x, cfg.workspace_y_abs, cfg.pre_hit_distance,
                           puck_speed=1.5 * self._aim_speed, tracker=cfg.tracker,
                           bank_launch_bias_rad=math.radians(cfg.bank_launch_bias_deg), defender=self._defender)

    @property
    def _aim_speed(self) -> float:
        return min(self.config.skill.max_hit_speed, self.config.typical_hit_speed)

    def _enter(self, mode: Mode) -> None:
        self.mode = mode
        self.mode_changes += 1
        self._mode_steps = 0
        self._path = None
        self.strike = None
        self._hit_done = False
        self._lined_up = False
        self._arrival_step = 0
        self._hit_velocity_scale = 0.0
        self._q_rest = C.Q_HOME.copy()
        error_m = self.config.skill.defend_error_m
        self._defend_offset_m = float(self._rng.normal(0.0, error_m)) if mode is Mode.DEFEND and error_m > 0 else 0.0

    # ------------------------------------------------------------------ planning
    def _plan(self, puck, puck_vel, ee_pos, ee_vel) -> None:
        cfg = self.config
        if self.mode is Mode.READY:
            target = np.array(cfg.home_xy)
            self._new_path(ee_pos, ee_vel, target, np.zeros(2), self._travel_time(ee_pos, target, 0.8))
            return
        if self.mode is Mode.DEFEND:
            crossing = self.tracker.predict_crossing(cfg.skill.defend_line_x, horizon_s=cfg.prediction_horizon_s)
            y = 0.0 if crossing is None else crossing.y + self._defend_offset_m
            target = clip_to_workspace(np.array([cfg.skill.defend_line_x, y]), cfg.workspace_x, 0.3)
            if crossing is None or cfg.defend_meet_speed <= 0.0:
                arrive = 0.15 if crossing is None else max(0.1, crossing.time_s - 0.1)
                self._new_path(ee_pos, ee_vel, target, np.zeros(2), min(arrive, self._travel_time(ee_pos, target, 1.0)))
                return
            # Meet the puck moving forward, at the crossing and when it gets there: a block from a
            # mallet at rest returns it at ~0.45 of its speed on this table's soft mallet contact,
            # one moving into it adds (1 + e) x the mallet's speed. Late, it hurries as it can.
            self._new_path(ee_pos, ee_vel, target, np.array([cfg.defend_meet_speed, 0.0]),
                           max(0.06, crossing.time_s), settle_s=0.15, coast_s=0.04)
            return
        if self._hit_done and self._path is not None:
            return  # follow through, then the mode machine sends us home
        strike = self._strike(puck, puck_vel, ee_pos)
        self.strike = strike
        if strike is None:
            self._new_path(ee_pos, ee_vel, ee_pos, np.zeros(2), 0.1)
            return
        direction, hit = strike.direction, strike.hit
        speed_cap = {"prepare": 0.5, "corner": cfg.corner_clear_speed}.get(strike.kind, cfg.skill.max_hit_speed)
        if not self._lined_up:
            # Line up behind the puck first; once there, commit to the hit (no going back).
            pre = strike.pre_hit
            normal = np.array([-direction[1], direction[0]])
            lateral = abs(float((ee_pos - pre) @ normal))
            along = abs(float((ee_pos - pre) @ direction))
            if (along < cfg.line_up_tolerance and lateral < cfg.line_up_lateral_tolerance
                    and np.linalg.norm(ee_vel) < 0.4 and abs(float(ee_vel @ normal)) < 0.05):
                self._lined_up = True
                # From rest to the hitting speed at a constant acceleration (a Hermite with
                # T = 2 L / v is exactly that), no more than the arm can follow.
                run_up = float(np.linalg.norm(hit - ee_pos))
                coast = self._coast_distance(strike, run_up)
                speed = min(self._hit_speed(hit, direction, speed_cap),
                            math.sqrt(2 * cfg.hit_acceleration * (run_up - coast)))
                duration = max(0.12, (2.0 * (run_up - coast) + coast) / max(speed, 0.1))
                self._arrival_step = self._step + round(duration / C.CONTROL_DT_S)
                self._hit_velocity_scale = speed
            else:
                # On the way to the line-up point, the arm turns (in the task's null space) to the
                # posture from which this hit is fastest.
                self._q_rest = self._hit_posture(hit, direction)
                self._new_path(ee_pos, ee_vel, pre, np.zeros(2), self._travel_time(ee_pos, pre, cfg.travel_speed))
                return
        # Re-aim at the latest estimate, keeping the committed arrival time.
        # The path reaches the hitting speed `coast` before the contact point and holds it. The
        # coast shrinks with the distance left (a third of it), which keeps the path's end ahead
        # of the mallet: fixed at the line-up, a re-plan behind the mallet broke a joint limit.
        speed = self._hit_velocity_scale
        coast = self._coast_distance(strike, float(np.linalg.norm(hit - ee_pos)))
        remaining = (self._arrival_step - self._step) * C.CONTROL_DT_S - coast / max(speed, 0.1)
        if remaining < 0.04:
            self._hit_done = True  # the path's coast and follow-through take over
            return
        corner = strike.kind == "corner"  # no follow-through into the corner: the puck must get out
        self._new_path(ee_pos, ee_vel, hit - coast * direction, direction * speed, remaining,
                       settle_s=0.05 if corner else 0.15, coast_s=coast / max(speed, 0.1) + (0.0 if corner else 0.06))

    def _coast_distance(self, strike: Strike, run_up: float) -> float:
        """How far before contact a hit is at speed: none for a corner clear (it must stop
        short), at most a third of the run-up."""
        return 0.0 if strike.kind == "corner" else min(self.config.hit_coast_distance, run_up / 3.0)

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

    def _hit_speed(self, hit: np.ndarray, direction: np.ndarray, cap: float) -> float:
        skill = self.config.skill
        try:
            # From the posture the arm has reached (the null-space pull toward the table's may
            # not have got all the way): the hit is planned for the arm as it is.
            q_now = self.qp.reference[0]
            q_hit = self.kinematics.ik_table_point(hit, q_init=self._q_rest if q_now is None else q_now)
            _, jac = self.kinematics.jacobians(q_hit)
            # The LP over the full 3-D Jacobian with no vertical speed: the mallet must stay at
            # the table's height (over x-y alone it promises 2-3x what the arm can do here).
            limit = self.config.hit_joint_speed_fraction * C.Q_DOT_MAX
            lp = max_hitting_velocity(jac.ee, np.array([direction[0], direction[1], 0.0]), -limit, limit)
            self._q_rest = q_hit
            return min(cap, skill.hit_speed_fraction * lp.speed)
        except (IKError, HittingLPError, np.linalg.LinAlgError):
            return min(cap, 0.5)

    def _new_path(self, p0, v0, p1, v1, duration, settle_s=0.0, coast_s=0.0) -> None:
        self._path = Path(p0.copy(), v0.copy(), p1, v1, max(duration, 0.06), settle_s, coast_s)
        self._path_t = 0.0

    @staticmethod
    def _travel_time(p0: np.ndarray, p1: np.ndarray, speed: float) -> float:
        return max(0.1, 1.5 * float(np.linalg.norm(p1 - p0)) / speed)

    def _ee_state(self, q_measured: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector (x, y) and velocity of the QP's reference (what the path continues)."""
        q_ref, q_dot_ref = self.qp.reference
        positions, jac = self.kinematics.jacobians(q_measured if q_ref is None else q_ref)
        return positions.ee[:2], jac.ee[:2] @ q_dot_ref
