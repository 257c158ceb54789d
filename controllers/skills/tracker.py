"""Puck tracker: a Kalman filter on the observed puck position, and a bounce-aware predictor.

Model (robot frame, SI): state [x, y, x_dot, y_dot]; between observations the puck slides
with linear damping, v(t) = v0 exp(-c t) (c = damping / mass = 0.5 1/s on this table), and
bounces off the long rims (|y| = 0.519 - r_puck) with restitution e. The filter uses the
damped constant-velocity model linearised over one control step; the predictor integrates the
same model in closed form, segment by segment between bounces, so predicting where and when
the puck crosses a line costs a few arithmetic operations per bounce.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from envs.constants import CONTROL_DT_S, PUCK_RADIUS, TABLE_HALF_WIDTH


@dataclass(frozen=True)
class TrackerConfig:
    damping_rate: float = 0.5
    """c (1/s): the puck's velocity decays as exp(-c t)."""
    restitution: float = 0.73
    """Rim restitution of the normal velocity (0.70-0.79, median 0.73, measured on the
    `challenge` profile by `envs.physics_probe` at 0.5-3 m/s and 10-90 degrees)."""
    rim_friction: float = 1.0
    """Coulomb friction of the rims: a bounce takes up to mu (1 + e) |v_y| off |v_x| ..."""
    rim_tangential_loss_max: float = 0.16
    """... but never more than this fraction of it (the puck starts to spin instead): on the
    `challenge` profile every bounce keeps 0.83-0.85 of its tangential speed."""
    position_noise: float = 0.002
    """Std (m) of the observation noise assumed by the filter."""
    process_noise: float = 0.5
    """Std (m/s^2) of the unmodelled acceleration (hits, rim friction)."""
    wall_y: float = TABLE_HALF_WIDTH - PUCK_RADIUS
    """|y| of the puck centre at a long rim (m)."""


@dataclass(frozen=True)
class Crossing:
    y: float
    """Where the puck centre crosses the line (robot-frame y, m)."""
    time_s: float
    """In how long (s)."""
    velocity: tuple[float, float]
    """Its velocity there (m/s)."""
    bounces: int


def predict_crossing(
    pos: tuple[float, float],
    vel: tuple[float, float],
    line_x: float,
    config: TrackerConfig,
    horizon_s: float = 2.0,
    max_bounces: int = 4,
) -> Crossing | None:
    """When and where a puck at `pos` with `vel` crosses x = `line_x`, or None within `horizon_s`."""
    x, y = pos
    vx, vy = vel
    c = config.damping_rate
    wall = config.wall_y
    elapsed = 0.0
    for bounces in range(max_bounces + 1):
        t_line = _time_to_travel(line_x - x, vx, c)
        t_wall = _time_to_rim(y, vy, wall, c)
        t_next = min(t_line, t_wall)
        if elapsed + t_next > horizon_s or math.isinf(t_next):
            return None
        x, y, vx, vy = _slide(x, y, vx, vy, t_next, c)
        elapsed += t_next
        if t_line <= t_wall:
            return Crossing(y=y, time_s=elapsed, velocity=(vx, vy), bounces=bounces)
        y, vx, vy = _bounce(y, vx, vy, config)
    return None


def predict_position(
    pos: tuple[float, float], vel: tuple[float, float], t_s: float, config: TrackerConfig, max_bounces: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """Where the puck is, and how fast it goes, `t_s` seconds from now (same model as above)."""
    x, y = pos
    vx, vy = vel
    c, wall = config.damping_rate, config.wall_y
    remaining = t_s
    for _ in range(max_bounces + 1):
        t_next = min(_time_to_rim(y, vy, wall, c), remaining)
        x, y, vx, vy = _slide(x, y, vx, vy, t_next, c)
        remaining -= t_next
        if remaining <= 0.0:
            break
        y, vx, vy = _bounce(y, vx, vy, config)
    return np.array([x, y]), np.array([vx, vy])


def _time_to_rim(y: float, vy: float, wall: float, c: float) -> float:
    if vy == 0.0:
        return math.inf
    return _time_to_travel(math.copysign(wall, vy) - y, vy, c)


def _slide(x: float, y: float, vx: float, vy: float, t: float, c: float) -> tuple[float, float, float, float]:
    """The damped motion over `t`: v(t) = v0 exp(-c t), so it covers v0 (1 - exp(-c t)) / c."""
    decay = math.exp(-c * t)
    travel = (1.0 - decay) / c if c > 0 else t
    return x + vx * travel, y + vy * travel, vx * decay, vy * decay


def _bounce(y: float, vx: float, vy: float, config: TrackerConfig) -> tuple[float, float, float]:
    """Off a long rim: on it, the tangential speed cut by friction, the normal one reversed."""
    return math.copysign(config.wall_y, y), _rim_friction(vx, vy, config), -config.restitution * vy


def _rim_friction(vx: float, vy: float, config: TrackerConfig) -> float:
    loss = min(config.rim_friction * (1.0 + config.restitution) * abs(vy), config.rim_tangential_loss_max * abs(vx))
    return math.copysign(abs(vx) - loss, vx)


def _time_to_travel(distance: float, speed: float, c: float) -> float:
    """Time for a damped 1-D motion starting at `speed` to cover `distance` (inf if never)."""
    if speed == 0.0 or distance * speed < 0.0:
        return math.inf if distance != 0.0 else 0.0
    if c <= 0.0:
        return distance / speed
    fraction = c * distance / speed  # 1 - exp(-c t)
    if fraction >= 1.0:
        return math.inf  # it stops before getting there
    return -math.log1p(-fraction) / c


class PuckTracker:
    """Kalman filter on the puck's position (robot frame), state [x, y, x_dot, y_dot]."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        dt, c = CONTROL_DT_S, self.config.damping_rate
        decay = math.exp(-c * dt)
        travel = (1.0 - decay) / c if c > 0 else dt
        self._f = np.array([[1, 0, travel, 0], [0, 1, 0, travel], [0, 0, decay, 0], [0, 0, 0, decay]])
        q = self.config.process_noise**2
        g = np.array([[0.5 * dt**2, 0], [0, 0.5 * dt**2], [dt, 0], [0, dt]])
        self._q = q * g @ g.T
        self._h = np.hstack([np.eye(2), np.zeros((2, 2))])
        self._r = self.config.position_noise**2 * np.eye(2)
        self.state = np.zeros(4)
        self.covariance = np.eye(4)
        self._initialised = False

    def reset(self) -> None:
        self._initialised = False

    def update(self, pos: np.ndarray, vel_hint: np.ndarray | None = None) -> np.ndarray:
        """Fold in one observed position (robot frame); returns the filtered state."""
        pos = np.asarray(pos, dtype=float)
        if not self._initialised:
            self.state = np.concatenate([pos, np.zeros(2) if vel_hint is None else vel_hint])
            self.covariance = np.diag([self.config.position_noise**2] * 2 + [1.0, 1.0])
            self._initialised = True
            return self.state
        # Predict; a state beyond a rim is folded back (the bounce happened in between).
        state = self._f @ self.state
        wall = self.config.wall_y
        if abs(state[1]) > wall:
            state[1] = math.copysign(2 * wall, state[1]) - state[1]
            state[2] = _rim_friction(state[2], state[3], self.config)
            state[3] = -self.config.restitution * state[3]
        covariance = self._f @ self.covariance @ self._f.T + self._q
        # Update.
        innovation = pos - state[:2]
        s = covariance[:2, :2] + self._r
        gain = covariance[:, :2] @ np.linalg.inv(s)
        self.state = state + gain @ innovation
        self.covariance = (np.eye(4) - gain @ self._h) @ covariance
        return self.state

    def predict_crossing(self, line_x: float, horizon_s: float = 2.0) -> Crossing | None:
        x, y, vx, vy = self.state.tolist()
        return predict_crossing((x, y), (vx, vy), line_x, self.config, horizon_s)
