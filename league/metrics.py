"""The league's own figures as Ray metrics, for Prometheus and the dashboard's metrics view.

The driver exports, through `ray.util.metrics` (Prometheus names gain Ray's `ray_` prefix):

    league_env_steps_per_s, league_updates_per_s   rates over the last `window_s` seconds
    league_env_steps, league_updates               totals (the learner's own counters)
    league_epoch, league_pool_size, league_replay_size
    league_goals / _concedes / _faults             counters, tag `opponent` (a pool entry id)
    league_episodes                                counter, tag `opponent`
    league_win_probability                         P(win) per pool entry (tag `opponent`)
    league_critic_loss, league_alpha, league_beta_mean, league_entropy
                                                   the learner's running means this epoch
    league_lost_calls                              counter: worker calls lost to dead actors

Ray's metrics agent on the driver's node serves them at `http://<node>:<MetricsExportPort>/metrics`
(`ray.nodes()` names the port) every few seconds.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass

GAUGES = {
    "league_env_steps_per_s": "Env steps per second of the learner's side, over the recent window",
    "league_updates_per_s": "Learner updates per second, over the recent window",
    "league_env_steps": "Env steps the learner has seen",
    "league_updates": "Learner updates done",
    "league_epoch": "Epochs completed",
    "league_pool_size": "Entries in the opponent pool (the baseline included)",
    "league_replay_size": "Transitions in the learner's replay buffer",
    "league_critic_loss": "Mean critic loss over this epoch's updates",
    "league_alpha": "Mean entropy temperature over this epoch's updates",
    "league_entropy": "Mean policy entropy over this epoch's updates",
    "league_beta_mean": "Mean termination probability over this epoch's steps",
}
PER_OPPONENT_GAUGES = {"league_win_probability": "The learner's decayed P(win) against a pool entry"}
COUNTERS = {
    "league_goals": "Goals the learner scored, per opponent",
    "league_concedes": "Goals the learner conceded, per opponent",
    "league_faults": "Faults the learner made, per opponent",
    "league_episodes": "Episodes played, per opponent",
}
LOST_CALLS = ("league_lost_calls", "Worker calls lost to dead actors")


@dataclass(frozen=True)
class MetricsConfig:
    window_s: float = 30.0
    """The rates are taken over this many seconds of recent progress."""
    every_s: float = 1.0
    """Gauges are set at most this often (the agent reports every few seconds anyway)."""


class RateWindow:
    """Rates of a growing count over a sliding window of (time, count) samples."""

    def __init__(self, window_s: float) -> None:
        self.window_s = window_s
        self._samples: deque[tuple[float, float]] = deque()

    def add(self, t: float, count: float) -> float:
        """Record `count` at time `t`; the rate since the oldest sample in the window (0 at first)."""
        self._samples.append((t, count))
        while len(self._samples) > 2 and t - self._samples[1][0] >= self.window_s:
            self._samples.popleft()
        t0, c0 = self._samples[0]
        return (count - c0) / (t - t0) if t > t0 else 0.0


class LeagueMetrics:
    """Ray metrics of one league driver; `episode()` per finished episode, `update()` often."""

    def __init__(self, config: MetricsConfig = MetricsConfig()) -> None:
        from ray.util.metrics import Counter, Gauge

        self.config = config
        self._gauges = {name: Gauge(name, description=d) for name, d in GAUGES.items()}
        self._per_opponent = {name: Gauge(name, description=d, tag_keys=("opponent",))
                              for name, d in PER_OPPONENT_GAUGES.items()}
        self._counters = {name: Counter(name, description=d, tag_keys=("opponent",)) for name, d in COUNTERS.items()}
        self._lost = Counter(LOST_CALLS[0], description=LOST_CALLS[1])
        self._steps, self._updates = RateWindow(config.window_s), RateWindow(config.window_s)
        self._last_set = -math.inf

    def episode(self, opponent: str, row: dict) -> None:
        tags = {"opponent": opponent}
        for key in ("goals", "concedes", "faults"):
            if row[key]:
                self._counters[f"league_{key}"].inc(int(row[key]), tags=tags)
        self._counters["league_episodes"].inc(1, tags=tags)

    def lost_call(self) -> None:
        self._lost.inc(1)

    def update(self, league, force: bool = False) -> None:
        """Set the gauges from the league's state (at most every `every_s` unless `force`)."""
        now = time.monotonic()
        if not force and now - self._last_set < self.config.every_s:
            return
        self._last_set = now
        learner, summary = league.learner, league.totals.summary()
        values = {
            "league_env_steps_per_s": self._steps.add(now, learner.steps_seen),
            "league_updates_per_s": self._updates.add(now, learner.updates),
            "league_env_steps": learner.steps_seen, "league_updates": learner.updates,
            "league_epoch": league.epoch, "league_pool_size": len(league.pool.entries),
            "league_replay_size": len(learner.buffer),
            "league_critic_loss": summary["critic_loss"], "league_alpha": summary["alpha"],
            "league_entropy": summary["entropy"], "league_beta_mean": summary["beta_mean"],
        }
        for name, value in values.items():
            if math.isfinite(float(value)):  # no NaN before the first update
                self._gauges[name].set(float(value))
        for entry in league.pool.entries:
            self._per_opponent["league_win_probability"].set(league.pool.win_rate(entry.id), tags={"opponent": entry.id})
