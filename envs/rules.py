"""The rules of a game: what ends an episode and who serves next (pure functions + config).

Goal: the puck centre crosses an end line (|x| > 0.974 m) inside the goal mouth
(|y| < 0.125 m); the player defending that end concedes.
Fault (thesis): a player fails to get the puck from its own half into the opponent's half
within `fault_time_s` (5 s); the clock restarts whenever the puck changes halves.
Stuck: the puck rests (speed < `stuck_speed`) in the unreachable middle band
(|x| < `stuck_half_width`) for `stuck_time_s`; nobody is at fault.
Off table: the puck centre leaves the play area other than through a goal mouth.
Blow-up: a non-finite or absurdly large velocity (the puck's spin has its own, higher bound),
or MuJoCo's own bad-state reset.

`Referee` applies these rules to what the simulator reports each step (the mallets' new
contacts with the puck, the puck's path and velocity) and keeps the clocks they need; the
simulator itself knows no rules.

Serving: the first serve of a match is `RulesConfig.first_server`'s; after a goal the
player who conceded serves; after a fault the other player serves; after any other end
the player in whose half the puck lay serves.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple

from envs import constants as C
from envs.constants import CONTROL_DT_S, ROBOTS, other


class Outcome(enum.Enum):
    """Why an episode ended."""

    GOAL = "goal"
    FAULT = "fault"
    STUCK = "stuck"
    OFF_TABLE = "off_table"
    BLOWUP = "blowup"
    HORIZON = "horizon"


@dataclass(frozen=True)
class RulesConfig:
    fault_time_s: float | None = 5.0
    """Seconds the puck may stay in one half before its owner faults; None: no faults."""
    stuck_speed: float = 0.05
    """Below this speed (m/s) the puck counts as resting for the stuck rule."""
    stuck_time_s: float = 2.0
    """Seconds at rest in the middle band before the puck is declared stuck."""
    stuck_half_width: float = 0.15
    """Half width (m) of the middle band that neither robot can reach."""
    blowup_velocity: float = 100.0
    """Any generalised velocity beyond this (m/s or rad/s) is a numerical blow-up, except the
    puck's spin, which a jam between a mallet and a rim can legitimately make fast."""
    blowup_spin: float = 2000.0
    """The puck's yaw rate (rad/s) beyond which it counts as a blow-up."""
    first_server: str = "home"
    """Who serves the first episode after `reset(seed=...)`."""

    def __post_init__(self) -> None:
        if self.fault_time_s is not None and self.fault_time_s <= 0:
            raise ValueError(f"RulesConfig.fault_time_s must be > 0 or None, got {self.fault_time_s}")
        if self.first_server not in ROBOTS:
            raise ValueError(f"RulesConfig.first_server must be one of {ROBOTS}")

    @property
    def fault_steps(self) -> int | None:
        """Control steps in one half that make a fault."""
        return None if self.fault_time_s is None else round(self.fault_time_s / CONTROL_DT_S)

    @property
    def stuck_steps(self) -> int:
        return round(self.stuck_time_s / CONTROL_DT_S)


class Contact(NamedTuple):
    """A mallet's first touch of the puck, as it came: velocities (world x, y, m/s) at the
    substep before the touch."""

    robot: str
    mallet_vel_world: tuple[float, float]
    puck_vel_world: tuple[float, float]


class StepEvents(NamedTuple):
    """What happened during one control step (an immutable record; a NamedTuple because one
    is built every step and it constructs several times faster than a frozen dataclass)."""

    hits: tuple[str, ...] = ()
    """Robots whose mallet started touching the puck during this step."""
    puck_speed_after_hit: float | None = None
    """Puck speed (m/s) at the end of a step with a hit; None otherwise."""
    scorer: str | None = None
    """The robot that scored a goal this step."""
    faulter: str | None = None
    """The robot that committed a fault this step."""
    stuck: bool = False
    off_table: bool = False
    blowup: bool = False
    contacts: tuple[Contact, ...] = ()
    """One per robot in `hits`, in the same order."""

    @property
    def outcome(self) -> Outcome | None:
        """The rule that ends the episode at this step, if any."""
        if self.blowup:
            return Outcome.BLOWUP
        if self.scorer is not None:
            return Outcome.GOAL
        if self.off_table:
            return Outcome.OFF_TABLE
        if self.faulter is not None:
            return Outcome.FAULT
        if self.stuck:
            return Outcome.STUCK
        return None


class Referee:
    """Applies the rules to the simulator's raw facts, step by step: it owns the clocks
    (how long the puck has been in one half, how long it has rested in the middle band)."""

    def __init__(self, config: RulesConfig) -> None:
        self.config = config
        self.half = "home"
        """Whose half the puck is in."""
        self._steps_in_half = 0
        self._steps_stuck = 0

    def reset(self, puck_x_world: float) -> None:
        self.half = half_of(puck_x_world)
        self._steps_in_half = self._steps_stuck = 0

    def blew_up(self, qvel) -> bool:
        """A runaway velocity in the step's final state: qvel[0:3] is the puck's (x, y, yaw),
        the rest the arms' and mallets'. NaN compares False, so it counts too."""
        rules = self.config
        return not (abs(qvel[3:]).max() <= rules.blowup_velocity
                    and abs(qvel[0]) <= rules.blowup_velocity and abs(qvel[1]) <= rules.blowup_velocity
                    and abs(qvel[2]) <= rules.blowup_spin)

    def events(self, hits: tuple[str, ...], puck_xy_end: list[float], puck_vel_xy: list[float],
               puck_path_xy, contacts: tuple[Contact, ...] = ()) -> StepEvents:
        """The events of one control step from its facts: the robots whose mallet started
        touching the puck (and how: `contacts`), the puck's world position and velocity at the
        step's end and its path (substeps, 2) through the step."""
        rules = self.config
        x_end, y_end = puck_xy_end
        vx, vy = puck_vel_xy
        speed = (vx * vx + vy * vy) ** 0.5
        speed_after_hit = speed if hits else None

        if abs(x_end) > C.TABLE_HALF_LENGTH or abs(y_end) > C.TABLE_HALF_WIDTH:
            # Left the play area during this step: a goal if the first substep outside the
            # end line was inside the goal mouth, else off the table.
            ax, ay = abs(puck_path_xy[:, 0]), abs(puck_path_xy[:, 1])
            goal = (ax > C.TABLE_HALF_LENGTH) & (ay < C.GOAL_HALF_WIDTH)
            out = (ay > C.TABLE_HALF_WIDTH) | ((ax > C.TABLE_HALF_LENGTH) & (ay >= C.GOAL_HALF_WIDTH))
            first_goal = int(goal.argmax()) if goal.any() else len(goal)
            first_out = int(out.argmax()) if out.any() else len(out)
            if first_goal <= first_out:
                scorer = "home" if puck_path_xy[first_goal, 0] > 0 else "away"
                return StepEvents(hits, speed_after_hit, scorer=scorer, contacts=contacts)
            return StepEvents(hits, speed_after_hit, off_table=True, contacts=contacts)

        half = half_of(x_end)
        if half == self.half:
            self._steps_in_half += 1
        else:
            self.half, self._steps_in_half = half, 0
        fault_steps = rules.fault_steps
        faulter = self.half if fault_steps is not None and self._steps_in_half >= fault_steps else None

        resting_in_middle = speed < rules.stuck_speed and abs(x_end) < rules.stuck_half_width
        self._steps_stuck = self._steps_stuck + 1 if resting_in_middle else 0
        stuck = self._steps_stuck >= rules.stuck_steps
        return StepEvents(hits, speed_after_hit, faulter=faulter, stuck=stuck, contacts=contacts)


def half_of(puck_x_world: float) -> str:
    """The player whose half the puck is in (x < 0 is home's)."""
    return "home" if puck_x_world < 0.0 else "away"


def next_server(outcome: Outcome, scorer: str | None, faulter: str | None, puck_half: str) -> str:
    if outcome is Outcome.GOAL:
        assert scorer is not None
        return other(scorer)
    if outcome is Outcome.FAULT:
        assert faulter is not None
        return other(faulter)
    return puck_half
