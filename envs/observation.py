"""What a player sees of the puck: the real system tracks it by motion capture, so its
observed position and yaw carry measurement noise, its velocities are finite differences of
those noisy positions, and the whole puck part may arrive whole control steps late.

`PuckObserver` turns the sim's true puck part of one side's observation (x, y, yaw, x_dot,
y_dot, yaw_rate, in the side's frame) into the observed one. Pure numpy; one Generator per
side, so each side's noise is its own and seeded.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from envs import constants as C
from envs.frames import wrap_angle


@dataclass(frozen=True)
class PuckNoise:
    """Gaussian noise on the observed puck pose. Defaults: the variances identified on the
    real table for the 2023 challenge baseline's Kalman filter."""

    x_var_m2: float = 5.07e-7
    y_var_m2: float = 8.40e-7
    yaw_var_rad2: float = 1.66e-3

    def __post_init__(self) -> None:
        for name in ("x_var_m2", "y_var_m2", "yaw_var_rad2"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"PuckNoise.{name} must be >= 0, got {getattr(self, name)}")

    @property
    def std(self) -> np.ndarray:
        return np.sqrt([self.x_var_m2, self.y_var_m2, self.yaw_var_rad2])


class PuckObserver:
    """The observed puck part of one side's observation, step by step."""

    def __init__(self, noise: PuckNoise | None, delay_steps: int, rng: np.random.Generator) -> None:
        if delay_steps < 0:
            raise ValueError(f"obs_delay_steps must be >= 0, got {delay_steps}")
        self.noise, self.delay_steps, self.rng = noise, delay_steps, rng
        self._std = noise.std if noise is not None else None
        self._previous_pose = np.zeros(3)
        self._queue: deque[np.ndarray] = deque(maxlen=delay_steps + 1)

    def reset(self, true_puck: np.ndarray) -> np.ndarray:
        """Start an episode from the true puck part (6,); returns the observed one."""
        if self._std is not None:
            # A pose one step back along the true velocity, measured with its own noise, so the
            # first finite difference is as noisy as every later one.
            self._previous_pose = self._measure(true_puck[0:3] - true_puck[3:6] * C.CONTROL_DT_S)
        observed = self._observe(true_puck)
        self._queue.clear()
        self._queue.extend([observed] * (self.delay_steps + 1))
        return observed.copy()

    def step(self, true_puck: np.ndarray) -> np.ndarray:
        """The observed puck part after a step: the one measured `delay_steps` steps ago."""
        self._queue.append(self._observe(true_puck))
        return self._queue[0].copy()

    def _measure(self, pose: np.ndarray) -> np.ndarray:
        measured = pose + self.rng.normal(0.0, 1.0, 3) * self._std
        measured[2] = wrap_angle(measured[2])
        return measured

    def _observe(self, true_puck: np.ndarray) -> np.ndarray:
        if self._std is None:
            return np.array(true_puck, dtype=np.float64)
        pose = self._measure(true_puck[0:3])
        rates = (pose - self._previous_pose) / C.CONTROL_DT_S
        rates[2] = wrap_angle(pose[2] - self._previous_pose[2]) / C.CONTROL_DT_S
        self._previous_pose = pose
        return np.concatenate([pose, rates])
