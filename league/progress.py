"""The progress line's rate and time left: the learner-bound rate since the warm-up ended.

During the learner's warm-ups the league runs at the workers' speed (~1,000 env steps/s on
2 cores: no updates yet); after them it runs at the learner's (10-90 env steps/s). A rate
smoothed over both — tqdm's — promised "35:44 left" three minutes into a run that had five
hours to go. So the line says "warm-up" while it lasts, then shows the rate measured since
it ended and the time left at that rate.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Seconds of steady running before a rate is shown (a rate over a second or two is noise).
MIN_SECONDS = 5.0


def learner_warmup_steps(learner) -> int:
    """Env steps before every part of the learner updates (`TsacConfig`): the critic's and
    the actor's warm-ups, and a learned termination's, which is the costly part."""
    warmups = [learner.critic_warmup, learner.actor_warmup]
    if learner.fixed_beta is None:
        warmups.append(learner.termination_warmup)
    return max(warmups)


@dataclass(frozen=True)
class Estimate:
    warming_up: bool
    rate: float | None
    """Env steps/s since the warm-up ended; None during it and its first `MIN_SECONDS`."""
    seconds_left: float | None

    def text(self) -> str:
        if self.warming_up:
            return "warm-up"
        if self.rate is None:
            return "measuring the rate"
        return f"{self.rate:.1f} steps/s, {format_seconds(self.seconds_left)} left"


class SteadyRate:
    """Feed it (env steps, time) as the run goes; it keeps the first point past the warm-up
    (or the first point of a resumed run, already past it) and measures from there."""

    def __init__(self, warmup_steps: int) -> None:
        self.warmup_steps = warmup_steps
        self._start: tuple[int, float] | None = None

    def estimate(self, steps: int, total: int, now: float) -> Estimate:
        if steps < self.warmup_steps:
            return Estimate(True, None, None)
        if self._start is None:
            self._start = (steps, now)
        steps0, t0 = self._start
        elapsed = now - t0
        if elapsed < MIN_SECONDS or steps <= steps0:
            return Estimate(False, None, None)
        rate = (steps - steps0) / elapsed
        return Estimate(False, rate, max(total - steps, 0) / rate)


def format_seconds(seconds: float) -> str:
    """h:mm:ss, or m:ss under an hour."""
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"
