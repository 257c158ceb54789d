"""`SkillController`: the motor skills as a low level driven by a continuous option.

The option is [x, y, ρ, η] (robot frame; thesis Table 3.1's form):

    η < MOVE_BELOW     move: the mallet to (x, y), arriving at rest (`MOVE_SPEED_M_S`);
    otherwise          (x, y) is where the puck is met, ρ (rad from +x) the direction the
                       mallet moves through it and η · SPEED_MAX_M_S its speed there:
        the puck is coming at the player (the tracker predicts it crosses the mallet's line
        within `INCOMING_HORIZON_S`):  meet it: the mallet at (x, y) - contact · (cos ρ, sin ρ)
                                        when the puck gets to that line, at that velocity;
        else:                           strike through it: line up behind, then the run-up,
                                        the speed capped by the hitting LP there (a strike
                                        toward the player's own end stops short).

A changed option re-plans at once from the commanded state; the same option is re-planned
every `REPLAN_STEPS` (the baseline's receding horizon). A change keeps the skill's progress
(a line-up under way, a committed run-up re-aimed at the new point and direction at its
committed speed and time, as the baseline re-aims at a drifting puck) unless it is a new
decision: another skill (a move against a contact) or a contact point more than
`NEW_POINT_M` away. A strike that has been followed through starts over (lines up again) if
the option still asks for it.

`MotorSkills.last_option` is the option that names each skill call, so the scripted baseline's
own choices are options of this controller (its demonstrations).
"""

from __future__ import annotations

import math

import numpy as np

from controllers.kinematics import ArmKinematics
from controllers.skills.motor import CONTACT_DISTANCE, SPEED_MAX_M_S, MotorConfig, MotorSkills, travel_time
from controllers.skills.path import clip_to_workspace, line_up_point
from controllers.skills.tracker import PuckTracker, TrackerConfig
from envs.obs_layout import OBS_SIZE, PUCK_XY, Q_DOT_PART, Q_PART

MOVE_BELOW = 0.05
"""Options with η below this are a move to (x, y) and a stop."""
MOVE_SPEED_M_S = 0.8
"""Mean speed scale (m/s) of a move (the baseline's return home)."""
LINE_UP_SPEED_M_S = 1.2
"""Mean speed scale (m/s) of the way to a strike's line-up point (`BaselineConfig.travel_speed`)."""
PRE_HIT_DISTANCE_M = 0.2
"""How far behind the hitting point a strike lines up (`path.line_up_point`: else half, else
4 cm, as the baseline's `pre_hit_distance`)."""
INCOMING_MIN_SPEED_M_S = 0.2
INCOMING_HORIZON_S = 1.5
FOLLOW_THROUGH_STEPS = 12
"""After a strike's contact time it follows through this long (0.25 s) before it may start over."""
REPLAN_STEPS = 5
NEW_POINT_M = 0.3
"""A contact point this far (m) from the last option's is a new decision (a re-aim is not)."""


def skill_of(eta: float) -> str:
    return "move" if eta < MOVE_BELOW else "contact"


class SkillController:
    """A `controllers.Controller` over `MotorSkills` with options [x, y, ρ, η] (see above)."""

    def __init__(self, config: MotorConfig | None = None, kinematics: ArmKinematics | None = None,
                 tracker: TrackerConfig | None = None) -> None:
        self.skills = MotorSkills(config, kinematics)
        self.tracker = PuckTracker(tracker)
        self._last: np.ndarray | None = None
        self._steps_since_plan = 0
        self.kind: str | None = None
        """The skill the current option runs: 'move', 'meet' or 'strike'."""

    def reset(self, q: np.ndarray) -> None:
        self.skills.reset()
        self.tracker.reset()
        self._last = None
        self._steps_since_plan = 0
        self.kind = None

    def command(self, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
        option = np.asarray(option, dtype=float)
        if option.shape != (4,) or not np.isfinite(option).all():
            raise ValueError(f"a skill option is 4 finite floats [x, y, rho, eta], got {option}")
        obs = np.asarray(obs, dtype=float)
        if obs.ndim != 1 or obs.shape[0] < OBS_SIZE or not np.isfinite(obs[:OBS_SIZE]).all():
            raise ValueError(f"the skills need a finite {OBS_SIZE}-float observation, got shape {obs.shape}")
        self.tracker.update(obs[PUCK_XY])
        q, skills = obs[Q_PART], self.skills
        if self._is_new_decision(option) or (skills.lined_up and skills.step - skills.arrival_step > FOLLOW_THROUGH_STEPS):
            skills.abandon()  # a new decision, or a strike followed through: start over
            self._plan(q, option)
        elif (self._last is not None and not np.array_equal(option, self._last)) or self._steps_since_plan >= REPLAN_STEPS \
                or skills.path is None:
            self._plan(q, option)
        self._steps_since_plan += 1
        self._last = option
        return skills.command(q, obs[Q_DOT_PART])

    def _is_new_decision(self, option: np.ndarray) -> bool:
        last = self._last
        if last is None or skill_of(last[3]) != skill_of(option[3]):
            return True
        return skill_of(option[3]) == "contact" and float(np.linalg.norm(option[:2] - last[:2])) > NEW_POINT_M

    def _plan(self, q: np.ndarray, option: np.ndarray) -> None:
        skills, cfg = self.skills, self.skills.config
        self._steps_since_plan = 0
        ee_pos, ee_vel = skills.ee_state(q)
        point = option[:2]
        if option[3] < MOVE_BELOW:
            self.kind = "move"
            target = clip_to_workspace(point, cfg.workspace_x, cfg.workspace_y_abs)
            skills.move(ee_pos, ee_vel, target, travel_time(ee_pos, target, MOVE_SPEED_M_S))
            return
        direction = np.array([math.cos(option[2]), math.sin(option[2])])
        speed = float(option[3]) * SPEED_MAX_M_S
        mallet = clip_to_workspace(point - CONTACT_DISTANCE * direction, cfg.workspace_x, cfg.workspace_y_abs)
        arrival_s = self._incoming_arrival(mallet[0])
        if arrival_s is not None and not skills.lined_up:
            self.kind = "meet"
            skills.meet(ee_pos, ee_vel, mallet, direction * speed, max(0.06, arrival_s))
            return
        self.kind = "strike"
        pre_hit = line_up_point(mallet, direction, cfg.workspace_x, cfg.workspace_y_abs, PRE_HIT_DISTANCE_M)
        if pre_hit is None:  # no room behind the point: stay where the arm is
            skills.move(ee_pos, ee_vel, ee_pos, 0.1)
            return
        skills.strike(ee_pos, ee_vel, mallet, direction, pre_hit, speed, stop_short=direction[0] < 0.0,
                      travel_speed=LINE_UP_SPEED_M_S)

    def _incoming_arrival(self, line_x: float) -> float | None:
        """In how long (s) the tracked puck crosses x = `line_x` coming at the player, or None."""
        if self.tracker.state[2] > -INCOMING_MIN_SPEED_M_S:
            return None
        crossing = self.tracker.predict_crossing(line_x, horizon_s=INCOMING_HORIZON_S)
        return None if crossing is None else crossing.time_s
