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

Options beyond (x, y) — CNP-B's hit direction ρ and speed scale η — are the same in every
frame: the frame names only where the target is.

Pure numpy: the acting policy, the demonstrations and the tests share these functions.
"""

from __future__ import annotations

import enum

import numpy as np

from controllers.skills.tracker import TrackerConfig, predict_crossing
from envs import constants as C
from envs.obs_layout import PUCK_VEL_XY, PUCK_XY

PUCK_OFFSET_LOW: tuple[float, float] = (-0.7, -0.9)
"""Offset box (m): from the box's front edge (x 1.31) back to its rear (0.61), and from
either side rim's reach to the other's."""
PUCK_OFFSET_HIGH: tuple[float, float] = (0.3, 0.9)
"""Up to 0.3 m beyond the puck: a target behind the puck is a strike through it."""


class OptionFrame(enum.Enum):
    TABLE = "table"
    PUCK = "puck"
    INTERCEPT = "intercept"

    @property
    def is_offset(self) -> bool:
        """Whether an option is an offset from an anchor (PUCK, INTERCEPT) rather than the target."""
        return self is not OptionFrame.TABLE

    @property
    def option_box(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(low, high) of the actor's options in this frame."""
        if self.is_offset:
            return PUCK_OFFSET_LOW, PUCK_OFFSET_HIGH
        return C.GEOMETRY.option_low, C.GEOMETRY.option_high


def option_box(frame: OptionFrame, extra: tuple[tuple[float, ...], tuple[float, ...]] = ((), ())
               ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(low, high) of options whose first two entries are the frame's (x, y) and whose rest
    have the bounds `extra` (a low level's own, e.g. CNP-B's (ρ, η))."""
    low, high = frame.option_box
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
