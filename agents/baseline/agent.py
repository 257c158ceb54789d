"""The scripted baseline: tracker -> mode machine -> path -> joint QP.

A scripted high level over the shared motor skills (`controllers.skills.motor.MotorSkills`):
its modes choose a skill and its parameters; the skills plan the path and the joint QP follows it.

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
import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from agents.baseline.planner import Strike, plan_strike
from controllers.kinematics import ArmKinematics
from controllers.skills.motor import MotorConfig, MotorSkills, travel_time
from controllers.skills.path import clip_to_workspace
from controllers.skills.tracker import PuckTracker, TrackerConfig, predict_position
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
    motor: MotorConfig = field(default_factory=MotorConfig)
    """The motor skills it acts through (workspace, line-up, run-up, the joint QP)."""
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
    pre_hit_distance: float = 0.2
    """How far behind the hitting point the mallet lines up (m)."""
    bank_launch_bias_deg: float = 0.4
    """A bank shot's puck leaves this much steeper than the mallet moves (0.4 +- 0.5 degrees over
    20 seeded serves on the `challenge` profile, `tests/test_baseline.py`; 1.2 +- 0.7 at the
    slower hits before the coasting run-up); the mallet aims that much shallower."""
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
    follow_through_s: float = 0.25
    """After a hit's planned contact time the mallet keeps moving along the shot this long
    (unless the puck is hit before) before it gives up on the hit."""
    shoot_against_defender: bool = True
    """Where the observation carries the opponent's end-effector (23 floats), shots are chosen
    by their margin against it (`planner.defender_margin`); else as without."""
    travel_speed: float = 1.2
    """Mean speed scale (m/s) of repositioning paths."""


class BaselineAgent:
    """The league's permanent scripted opponent, with the agent interface."""

    name = "baseline"
    observes_opponent_ee = True
    """It aims past the opponent's mallet where the observation carries it."""

    def __init__(self, config: BaselineConfig | None = None, kinematics: ArmKinematics | None = None) -> None:
        self.config = config or BaselineConfig()
        self.tracker = PuckTracker(self.config.tracker)
        self.skills = MotorSkills(self.config.motor, kinematics)
        self._rng = np.random.default_rng()
        self.reset()

    # ------------------------------------------------------------------ interface
    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.tracker.reset()
        self.skills.reset()
        self.mode = Mode.READY
        self.mode_changes = 0
        self._mode_steps = 0
        self.strike: Strike | None = None
        """The strike the current plan aims (for diagnostics and tests)."""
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
        if not self.skills.lined_up:  # a committed hit keeps the shot it was lined up for
            self._defender = obs[OPPONENT_EE_XY].copy() if with_defender else None
        skill = self.config.skill
        q = obs[Q_PART]
        puck_obs = obs[PUCK_XY].copy()
        if skill.observation_noise > 0:
            puck_obs += self._rng.normal(0.0, skill.observation_noise, 2)
        self._delay.append(puck_obs)
        puck_state = self.tracker.update(self._delay[0])
        puck, puck_vel = puck_state[:2], puck_state[2:]

        ee_pos, ee_vel = self.skills.ee_state(q)
        wanted, urgent = self._wanted_mode(puck, puck_vel, ee_pos)
        self._mode_steps += 1
        if wanted != self.mode and (self._mode_steps >= self.config.min_mode_steps or urgent):
            self._enter(wanted)
        if self.skills.path is None or self._mode_steps % self.config.replan_steps == 1 or self.skills.step == 0:
            self._plan(puck, puck_vel, ee_pos, ee_vel)
        return self.skills.command(q, obs[Q_DOT_PART])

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
            if self.mode in (Mode.SMASH, Mode.PREPARE) and self.skills.lined_up:
                # Committed to a hit: keep following it through (the mallet may lag the path
                # and touch the puck after the path's arrival time), then give up on it.
                follow_through = 0 if self.strike is not None and self.strike.kind == "corner" else self._follow_through_steps
                if self.skills.step - self.skills.arrival_step > follow_through:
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
        if self.skills.lined_up:
            lead_s = max(0.0, (self.skills.arrival_step - self.skills.step) * C.CONTROL_DT_S)
        else:
            strike = self._strike_at(puck)
            # A speed the filter reads off observation noise alone is no drift (its p95 is ~13x
            # the noise's std for a resting puck): leading it would shake the aim point.
            if strike is None or float(np.hypot(*puck_vel)) < 0.02 + 13.0 * cfg.skill.observation_noise:
                return strike
            lead_s = (travel_time(ee_pos, strike.pre_hit, cfg.travel_speed)
                      + 1.5 * cfg.pre_hit_distance / self._aim_speed)
        puck_then, _ = predict_position(tuple(puck), tuple(puck_vel), lead_s, cfg.tracker)
        # An estimate a hair beyond a rim, moving outward, slides on past it in the model.
        return self._strike_at(clip_to_workspace(puck_then, (-np.inf, np.inf), cfg.tracker.wall_y))

    def _strike_at(self, puck: np.ndarray):
        cfg = self.config
        # A hit sends the puck off at about 1.5x the mallet's speed (measured on this table).
        return plan_strike(puck, cfg.skill.bank_shots, cfg.motor.workspace_x, cfg.motor.workspace_y_abs,
                           cfg.pre_hit_distance, puck_speed=1.5 * self._aim_speed, tracker=cfg.tracker,
                           bank_launch_bias_rad=math.radians(cfg.bank_launch_bias_deg), defender=self._defender)

    @property
    def _aim_speed(self) -> float:
        return min(self.config.skill.max_hit_speed, self.config.typical_hit_speed)

    def _enter(self, mode: Mode) -> None:
        self.mode = mode
        self.mode_changes += 1
        self._mode_steps = 0
        self.strike = None
        self.skills.abandon()
        error_m = self.config.skill.defend_error_m
        self._defend_offset_m = float(self._rng.normal(0.0, error_m)) if mode is Mode.DEFEND and error_m > 0 else 0.0

    # ------------------------------------------------------------------ planning: a skill per mode
    def _plan(self, puck, puck_vel, ee_pos, ee_vel) -> None:
        cfg, skills = self.config, self.skills
        if self.mode is Mode.READY:
            target = np.array(cfg.home_xy)
            skills.move(ee_pos, ee_vel, target, travel_time(ee_pos, target, 0.8))
            return
        if self.mode is Mode.DEFEND:
            crossing = self.tracker.predict_crossing(cfg.skill.defend_line_x, horizon_s=cfg.prediction_horizon_s)
            y = 0.0 if crossing is None else crossing.y + self._defend_offset_m
            target = clip_to_workspace(np.array([cfg.skill.defend_line_x, y]), cfg.motor.workspace_x, 0.3)
            if crossing is None or cfg.defend_meet_speed <= 0.0:
                arrive = 0.15 if crossing is None else max(0.1, crossing.time_s - 0.1)
                skills.move(ee_pos, ee_vel, target, min(arrive, travel_time(ee_pos, target, 1.0)))
                return
            # Meet the puck moving forward, at the crossing and when it gets there: a block from a
            # mallet at rest returns it at ~0.45 of its speed on this table's soft mallet contact,
            # one moving into it adds (1 + e) x the mallet's speed. Late, it hurries as it can.
            skills.meet(ee_pos, ee_vel, target, np.array([cfg.defend_meet_speed, 0.0]), max(0.06, crossing.time_s))
            return
        if skills.hit_done and skills.path is not None:
            return  # follow through, then the mode machine sends us home
        strike = self._strike(puck, puck_vel, ee_pos)
        self.strike = strike
        if strike is None:
            skills.move(ee_pos, ee_vel, ee_pos, 0.1)
            return
        speed_cap = {"prepare": 0.5, "corner": cfg.corner_clear_speed}.get(strike.kind, cfg.skill.max_hit_speed)
        # No follow-through into our own corner: the puck must get out.
        skills.strike(ee_pos, ee_vel, strike.hit, strike.direction, strike.pre_hit, speed_cap,
                      cfg.skill.hit_speed_fraction, stop_short=strike.kind == "corner", travel_speed=cfg.travel_speed)
