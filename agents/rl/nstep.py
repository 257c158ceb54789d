"""n-step returns: an episode's 1-step transitions turned into n-step ones as they arrive.

Row t of an n-step episode is (s_t, w_{t-1}, w_t, R_t, s_{t+m}, done_{t+m-1}, w_{t+m-1}, m)
with m = min(n, steps left in the episode) and R_t = sum_{k<m} gamma^k r_{t+k}; the learner
bootstraps it with gamma^m U(s_{t+m}, w_{t+m-1}), the value of arriving at s_{t+m} holding
the option that was held there. The steps in between are the behaviour's own option choices,
uncorrected (as in Rainbow's or D4PG's n-step returns): with n = 1 the rows are exactly the
1-step transitions.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import torch

from agents.rl.replay import Batch


class NStep:
    """Collects one episode at a time: `push` each step's transition, `end_episode` when it
    ends (a true termination ends it by itself); each returns the rows now complete."""

    def __init__(self, n: int, gamma: float) -> None:
        if n < 1:
            raise ValueError(f"n-step returns need n >= 1, got {n}")
        self.n, self.gamma = n, gamma
        self._window: deque[tuple] = deque()

    def push(self, obs, option_prev, option, reward: float, next_obs, done: bool) -> list[Batch]:
        self._window.append((obs, option_prev, option, float(reward), next_obs, bool(done)))
        if done:
            return self.end_episode()
        if len(self._window) < self.n:
            return []
        row = self._row()
        self._window.popleft()
        return [row]

    def end_episode(self) -> list[Batch]:
        """The rows still open (their returns cut at the episode's end), oldest first."""
        rows = []
        while self._window:
            rows.append(self._row())
            self._window.popleft()
        return rows

    def _row(self) -> Batch:
        first, last = self._window[0], self._window[-1]
        ret = 0.0
        for k, step in enumerate(self._window):
            ret += self.gamma**k * step[3]
        return Batch(first[0], first[1], first[2], ret, last[4], float(last[5]), last[2], float(len(self._window)))


def rows_to_batch(rows: list[Batch]) -> Batch:
    """Stack single-transition rows (arrays and floats) into a float32 `Batch`."""
    return Batch(*(torch.as_tensor(np.asarray(column, dtype=np.float32)) for column in zip(*rows)))
