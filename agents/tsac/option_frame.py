"""Where a TSAC option points: the thesis's absolute target, or an offset from the puck.

TABLE (thesis, default)  the option is the target point (x, y) itself, robot frame (m),
                         inside the option box `envs.constants.TableGeometry.option_low/high`.
PUCK                     the option is an offset (dx, dy, m) from the observed puck, clipped
                         into the option box first (a puck in the opponent's half is followed
                         along the box's front edge); the target is that point plus the offset,
                         clipped into the box. The zero option goes to the puck, so "follow
                         the puck" costs the actor nothing to learn — measured because the
                         thesis-frame agents' options hardly depended on the state (README).

Options beyond (x, y) — CNP-B's hit direction ρ and speed scale η — are the same in both
frames: the frame names only where the target is.

Pure numpy: the acting policy, the demonstrations and the tests share these functions.
"""

from __future__ import annotations

import enum

import numpy as np

from envs import constants as C

PUCK_XY = slice(0, 2)
"""The observed puck (x, y), robot frame, in an observation (thesis Table 4.3)."""

PUCK_OFFSET_LOW: tuple[float, float] = (-0.7, -0.9)
"""Offset box (m): from the box's front edge (x 1.31) back to its rear (0.61), and from
either side rim's reach to the other's."""
PUCK_OFFSET_HIGH: tuple[float, float] = (0.3, 0.9)
"""Up to 0.3 m beyond the puck: a target behind the puck is a strike through it."""


class OptionFrame(enum.Enum):
    TABLE = "table"
    PUCK = "puck"

    @property
    def option_box(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(low, high) of the actor's options in this frame."""
        if self is OptionFrame.PUCK:
            return PUCK_OFFSET_LOW, PUCK_OFFSET_HIGH
        return C.GEOMETRY.option_low, C.GEOMETRY.option_high


def option_box(frame: OptionFrame, extra: tuple[tuple[float, ...], tuple[float, ...]] = ((), ())
               ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(low, high) of options whose first two entries are the frame's (x, y) and whose rest
    have the bounds `extra` (a low level's own, e.g. CNP-B's (ρ, η))."""
    low, high = frame.option_box
    return (*low, *extra[0]), (*high, *extra[1])


def _anchor(obs: np.ndarray) -> np.ndarray:
    return np.clip(np.asarray(obs, dtype=float)[PUCK_XY], C.GEOMETRY.option_low, C.GEOMETRY.option_high)


def option_target(frame: OptionFrame, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
    """The target that `option` names at observation `obs`: the point (x, y, robot frame, m),
    then the option's further entries (ρ, η) unchanged."""
    option = np.asarray(option, dtype=float)
    if frame is OptionFrame.TABLE:
        return option
    xy = np.clip(_anchor(obs) + option[:2], C.GEOMETRY.option_low, C.GEOMETRY.option_high)
    return np.concatenate([xy, option[2:]])


def option_for_target(frame: OptionFrame, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The option that names `target` at `obs` (clipped into the frame's box): how a
    demonstrator's end-effector becomes an option."""
    low, high = frame.option_box
    target = np.clip(np.asarray(target, dtype=float), C.GEOMETRY.option_low, C.GEOMETRY.option_high)
    if frame is OptionFrame.TABLE:
        return target
    return np.clip(target - _anchor(obs), low, high)
