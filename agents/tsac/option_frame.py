"""Where a TSAC option points: the thesis's absolute target, or an offset from the puck.

TABLE (thesis, default)  the option is the target point (x, y) itself, robot frame (m),
                         inside the option box `envs.constants.TableGeometry.option_low/high`.
PUCK                     the option is an offset (dx, dy, m) from the observed puck, clipped
                         into the option box first (a puck in the opponent's half is followed
                         along the box's front edge); the target is that point plus the offset,
                         clipped into the box. The zero option goes to the puck, so "follow
                         the puck" costs the actor nothing to learn — measured because the
                         thesis-frame agents' options hardly depended on the state (README).
INTERCEPT                the same offsets, from the puck while it is not coming at the player;
                         while it is (moving toward the player's end faster than
                         `INTERCEPT_MIN_SPEED_M_S`, still beyond `INTERCEPT_LINE_X`, and
                         predicted to cross that line within `INTERCEPT_HORIZON_S`), from
                         the point where it will cross the line (the scripted baseline's
                         defend line, predicted with its bounce-aware tracker model). The
                         zero option then blocks the shot where the baseline would, instead of
                         chasing a puck that is already past the target when the mallet
                         gets there: aimed at the defence the PUCK-frame recipe lacks (README).

BASELINE (skills only)   the option is an offset [dx, dy, dρ, dη] from the scripted
                         baseline's own skill call at this step (`BaselineAnchor`: a shadow
                         baseline plays the same observations): the zero option plays exactly
                         as the baseline, a learned one moves where it strikes, meets or
                         stands (dx, dy), the direction (dρ) and the speed (dη) of its contacts;
                         which skill (a move, or a contact) stays the baseline's. A
                         residual policy over a scripted prior (Silver et al. 2018, Johannink
                         et al. 2019): the exact form of starting from the baseline's play,
                         where a behaviour-cloned actor was not (docs/experiments/skills.md).

Options beyond (x, y) — the hit direction ρ and speed scale η of CNP-B and the skills — are
the same in every frame but BASELINE: the frame names only where the target is.

Pure numpy (but `BaselineAnchor`, which holds the shadow baseline): the acting policy, the
demonstrations and the tests share these functions.
"""

from __future__ import annotations

import enum
import math

import numpy as np

from controllers.skills.controller import MOVE_BELOW
from controllers.skills.tracker import TrackerConfig, predict_crossing
from envs import constants as C
from envs.obs_layout import PUCK_VEL_XY, PUCK_XY

PUCK_OFFSET_LOW: tuple[float, float] = (-0.7, -0.9)
"""Offset box (m): from the box's front edge (x 1.31) back to its rear (0.61), and from
either side rim's reach to the other's."""
PUCK_OFFSET_HIGH: tuple[float, float] = (0.3, 0.9)
"""Up to 0.3 m beyond the puck: a target behind the puck is a strike through it."""


BASELINE_OFFSET_LOW: tuple[float, float] = (-0.15, -0.15)
BASELINE_OFFSET_HIGH: tuple[float, float] = (0.15, 0.15)
"""Offset box (m) of the baseline frame's (x, y): a correction of where it plays, not another plan."""
BASELINE_EXTRA_BOX: tuple[tuple[float, float], tuple[float, float]] = ((-0.5, -0.5), (0.5, 0.5))
"""(dρ rad, dη) box of the baseline frame, in place of the low level's own (ρ, η) box."""


class OptionFrame(enum.Enum):
    TABLE = "table"
    PUCK = "puck"
    INTERCEPT = "intercept"
    BASELINE = "baseline"

    @property
    def is_offset(self) -> bool:
        """Whether an option is an offset from an anchor (PUCK, INTERCEPT) rather than the target."""
        return self is not OptionFrame.TABLE

    @property
    def option_box(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(low, high) of the actor's options in this frame."""
        if self is OptionFrame.BASELINE:
            return BASELINE_OFFSET_LOW, BASELINE_OFFSET_HIGH
        if self.is_offset:
            return PUCK_OFFSET_LOW, PUCK_OFFSET_HIGH
        return C.GEOMETRY.option_low, C.GEOMETRY.option_high


def option_box(frame: OptionFrame, extra: tuple[tuple[float, ...], tuple[float, ...]] = ((), ())
               ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(low, high) of options whose first two entries are the frame's (x, y) and whose rest
    have the bounds `extra` (a low level's own, e.g. CNP-B's (ρ, η))."""
    low, high = frame.option_box
    if frame is OptionFrame.BASELINE:
        if len(extra[0]) != 2:
            raise ValueError("the baseline frame's options are offsets of a skill call [x, y, rho, eta]: "
                             "it takes the skills low level")
        extra = BASELINE_EXTRA_BOX
    return (*low, *extra[0]), (*high, *extra[1])


INTERCEPT_LINE_X = 0.8
"""Robot-frame x (m) of the line an incoming puck is met on: `BaselineSkill.defend_line_x`'s
value, as a literal so that retuning the baseline does not move a trained agent's frame
(a test keeps the two equal)."""
INTERCEPT_MIN_SPEED_M_S = 0.2
"""A puck comes at the player only when faster than this toward its end: the observed
velocity is a finite difference of noisy positions (~0.05 m/s std), and a puck drifting
slower is better met where it is."""
INTERCEPT_HORIZON_S = 1.5
"""How far ahead a crossing counts (the baseline's `prediction_horizon_s`)."""
_TRACKER = TrackerConfig()


def incoming_crossing_y(obs: np.ndarray) -> float | None:
    """Where (robot-frame y, m) the observed puck will cross `INTERCEPT_LINE_X`, if it is
    coming at the player (the INTERCEPT frame's rule above), else None."""
    x, y = obs[PUCK_XY]
    vx, vy = obs[PUCK_VEL_XY]
    if x <= INTERCEPT_LINE_X or vx > -INTERCEPT_MIN_SPEED_M_S:
        return None
    crossing = predict_crossing((x, y), (vx, vy), INTERCEPT_LINE_X, _TRACKER, horizon_s=INTERCEPT_HORIZON_S)
    return None if crossing is None else crossing.y


def frame_anchor(frame: OptionFrame, obs: np.ndarray) -> np.ndarray:
    """The point (x, y, robot frame, m) an offset frame's options are offsets from, clipped
    into the option box."""
    if frame is OptionFrame.BASELINE:
        raise ValueError("the baseline frame's anchor is the shadow baseline's skill call (BaselineAnchor), "
                         "not a function of the observation")
    obs = np.asarray(obs, dtype=float)
    anchor = obs[PUCK_XY]
    if frame is OptionFrame.INTERCEPT and (y := incoming_crossing_y(obs)) is not None:
        anchor = np.array([INTERCEPT_LINE_X, y])
    return np.clip(anchor, C.GEOMETRY.option_low, C.GEOMETRY.option_high)


def option_target(frame: OptionFrame, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
    """The target that `option` names at observation `obs`: the point (x, y, robot frame, m),
    then the option's further entries (ρ, η) unchanged."""
    option = np.asarray(option, dtype=float)
    if frame is OptionFrame.TABLE:
        return option
    xy = np.clip(frame_anchor(frame, obs) + option[:2], C.GEOMETRY.option_low, C.GEOMETRY.option_high)
    return np.concatenate([xy, option[2:]])


def option_for_target(frame: OptionFrame, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The option that names `target` at `obs` (clipped into the frame's box): how a
    demonstrator's end-effector becomes an option."""
    low, high = frame.option_box
    target = np.clip(np.asarray(target, dtype=float), C.GEOMETRY.option_low, C.GEOMETRY.option_high)
    if frame is OptionFrame.TABLE:
        return target
    return np.clip(target - frame_anchor(frame, obs), low, high)


def wrap_angle(angle: float) -> float:
    """`angle` (rad) in [-π, π)."""
    return (angle + math.pi) % math.tau - math.pi


def residual_target(scripted: np.ndarray, option: np.ndarray) -> np.ndarray:
    """The skill option [x, y, ρ, η] that a baseline-frame `option` [dx, dy, dρ, dη] names
    over the baseline's own call `scripted`: the point moved by (dx, dy); for a contact, ρ
    turned by dρ (wrapped) and η moved by dη (kept a contact: within [MOVE_BELOW, 1]); a move
    stays a move."""
    scripted, option = np.asarray(scripted, dtype=float), np.asarray(option, dtype=float)
    target = scripted.copy()
    target[:2] += option[:2]
    if scripted[3] >= MOVE_BELOW:
        target[2] = wrap_angle(scripted[2] + option[2])
        target[3] = min(max(scripted[3] + option[3], MOVE_BELOW), 1.0)
    return target


class BaselineAnchor:
    """The baseline frame's anchor: a shadow scripted baseline that plays every observation
    the agent sees (its commands are dropped) and names its skill call as an option. Call
    `option` exactly once per control step."""

    def __init__(self) -> None:
        from agents.baseline import BaselineAgent

        self.baseline = BaselineAgent()

    def reset(self, seed: int | None = None) -> None:
        self.baseline.reset(seed)

    def option(self, obs: np.ndarray) -> np.ndarray:
        self.baseline.act(obs)
        return self.baseline.skills.last_option.copy()

