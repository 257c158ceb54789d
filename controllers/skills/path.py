"""End-effector paths in the table plane (pure functions, robot frame, m and s).

A path is a cubic Hermite curve from the end-effector's current position and velocity to a
waypoint reached at a given time with a given velocity, then an optional follow-through; the
motor skills replan it every few steps from where the arm is (receding horizon).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Path:
    """p(t) = cubic Hermite from (p0, v0) at t = 0 to (p1, v1) at t = duration, then a
    follow-through: on at v1 for `coast_s` (a mallet lagging the path still meets the puck at
    speed), then decelerating to rest over `settle_s`."""

    p0: np.ndarray
    v0: np.ndarray
    p1: np.ndarray
    v1: np.ndarray
    duration: float
    settle_s: float = 0.0
    coast_s: float = 0.0

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        T = self.duration
        if t >= T:
            if self.settle_s <= 0.0:
                return self.p1.copy(), np.zeros(2)
            coast = min(t - T, self.coast_s)
            tau = min(t - T - coast, self.settle_s)
            a = -self.v1 / self.settle_s
            return self.p1 + self.v1 * (coast + tau) + 0.5 * a * tau * tau, self.v1 + a * tau
        s = t / T
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        pos = h00 * self.p0 + h10 * T * self.v0 + h01 * self.p1 + h11 * T * self.v1
        vel = (d00 * self.p0 + d01 * self.p1) / T + d10 * self.v0 + d11 * self.v1
        return pos, vel


def clip_to_workspace(p: np.ndarray, x_range: tuple[float, float], y_abs_max: float) -> np.ndarray:
    return np.array([min(max(p[0], x_range[0]), x_range[1]), min(max(p[1], -y_abs_max), y_abs_max)])


def inside_workspace(p: np.ndarray, x_range: tuple[float, float], y_abs_max: float, tol: float = 1e-9) -> bool:
    return x_range[0] - tol <= p[0] <= x_range[1] + tol and abs(p[1]) <= y_abs_max + tol


def line_up_point(hit: np.ndarray, direction: np.ndarray, x_range: tuple[float, float], y_abs_max: float,
                  distance: float = 0.2) -> np.ndarray | None:
    """Where a strike through `hit` along the unit `direction` lines up: `distance` (m)
    behind it, else half that, else 4 cm, the first inside the workspace; None if none is."""
    for behind in (distance, 0.5 * distance, 0.04):
        pre = hit - behind * direction
        if inside_workspace(pre, x_range, y_abs_max):
            return pre
    return None

