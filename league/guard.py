"""Guarded progress: each epoch's evaluation against the teacher on the same seeds, judged
against the start and the best epoch so far with paired intervals; the best evaluated
policy is kept, a regression is rolled back to it (the exploit step of population-based
training, Jaderberg et al. 2017), and the best, not the last, is what the run ships.

Four episodes cannot see a collapse (they saw 0 : 1 where 15,000 steps showed 0 : 14,
issue 48): the evaluation plays the same `eval_episodes` seeds every epoch, so two epochs'
per-episode goal differences pair up and their difference has a t interval (the episodes'
seeds, not the policies, carry most of the variance).

`judge` is pure; `Guard` holds the state a checkpoint carries.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class GuardConfig:
    enabled: bool = False
    """Evaluate the start before the first epoch, keep the best evaluated policy and ship it
    (`runs/X/best`); off: the evaluation is only reported (thesis)."""
    confidence: float = 0.9
    """Two-sided confidence of the intervals (vs the start, vs the best)."""
    rollback: bool = True
    """Put the best policy back into the learner when an epoch is worse than it with that
    confidence (the actor and the termination, their Adam moments reset; the critics keep what
    they learned of the regression)."""

    def __post_init__(self) -> None:
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"guard confidence must be in (0, 1), got {self.confidence}")


@dataclass(frozen=True)
class Interval:
    mean: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.mean:+.3f} [{self.low:+.3f}, {self.high:+.3f}]"


def mean_interval(values: Sequence[float], confidence: float) -> Interval:
    """The mean of `values` and its two-sided Student-t interval (infinite with one value;
    a point where every value is the same)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        raise ValueError("an interval needs at least one value")
    mean = float(x.mean())
    if x.size == 1:
        return Interval(mean, -math.inf, math.inf)
    half = float(stats.t.ppf(0.5 + confidence / 2, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return Interval(mean, mean - half, mean + half)


def paired_interval(a: Sequence[float], b: Sequence[float], confidence: float) -> Interval:
    """mean(a - b) over paired episodes (the same seeds) and its interval."""
    if len(a) != len(b):
        raise ValueError(f"paired evaluations need the same episodes, got {len(a)} and {len(b)}")
    return mean_interval(np.asarray(a, dtype=float) - np.asarray(b, dtype=float), confidence)


class Action(enum.Enum):
    BEST = "best"
    """Measurably better than the best so far (its interval above zero): its policy is kept
    and shipped."""
    KEPT = "kept"
    """Not measurably better than the best, not measurably worse: training goes on from it."""
    ROLLBACK = "rollback"
    """Measurably worse than the best: the learner goes back to the best policy."""


@dataclass(frozen=True)
class Evaluation:
    """One evaluation on the guard's seeds: per-episode goal difference and faults."""

    diffs: tuple[float, ...]
    faults: tuple[float, ...]

    @classmethod
    def of(cls, episodes) -> Evaluation:
        """From `league.workers.EpisodeStats` in seed order."""
        return cls(tuple(float(e.goals - e.concedes) for e in episodes), tuple(float(e.faults) for e in episodes))

    def to_json(self) -> dict:
        return {"diffs": list(self.diffs), "faults": list(self.faults)}

    @classmethod
    def from_json(cls, obj: dict) -> Evaluation:
        return cls(tuple(float(v) for v in obj["diffs"]), tuple(float(v) for v in obj["faults"]))


@dataclass(frozen=True)
class Verdict:
    action: Action
    vs_start: Interval
    """Goal difference per episode, this epoch minus the start (paired)."""
    vs_best: Interval
    """The same against the best epoch before this one."""
    vs_teacher: Interval
    """This epoch's own goal difference per episode against the teacher."""


def judge(now: Evaluation, start: Evaluation, best: Evaluation, config: GuardConfig) -> Verdict:
    """What the guard does after an epoch evaluated as `now`: the best changes only on evidence
    (the paired interval against it above zero), so the shipped policy is never one that a
    higher mean on a few goals picked. (The first rule, the highest mean, shipped an epoch that
    24 episodes put at +0.08 goals an episode over the start and three 40-minute matches at
    12 : 16 against the start's 4 : 2: docs/experiments/beat-the-teacher.md.)"""
    vs_best = paired_interval(now.diffs, best.diffs, config.confidence)
    if config.rollback and vs_best.high < 0:
        action = Action.ROLLBACK
    elif vs_best.low > 0:
        action = Action.BEST
    else:
        action = Action.KEPT
    return Verdict(action, paired_interval(now.diffs, start.diffs, config.confidence), vs_best,
                   mean_interval(now.diffs, config.confidence))


def _copy(tensors: dict) -> dict:
    return {k: v.detach().clone() for k, v in tensors.items()}


class Guard:
    """The start's and the best epoch's evaluations and the best policy's tensors."""

    def __init__(self, config: GuardConfig, start: Evaluation, best_epoch: int = 0,
                 best: Evaluation | None = None, best_policy: dict | None = None) -> None:
        self.config = config
        self.start = start
        self.best_epoch = best_epoch
        self.best = best or start
        self.best_policy = None if best_policy is None else _copy(best_policy)
        """The best policy's tensors (`policy_tensors()`: actor and termination), a copy (on
        the CPU a learner's `policy_tensors()` are its live weights)."""

    def judge(self, epoch: int, now: Evaluation, policy: dict) -> Verdict:
        verdict = judge(now, self.start, self.best, self.config)
        if verdict.action is Action.BEST:
            self.best_epoch, self.best = epoch, now
            self.best_policy = _copy(policy)
        return verdict

    def state(self) -> dict:
        """What a checkpoint records (the tensors go in a file beside it)."""
        return {"start": self.start.to_json(), "best_epoch": self.best_epoch, "best": self.best.to_json()}

    @classmethod
    def from_state(cls, config: GuardConfig, state: dict, best_policy: dict) -> Guard:
        return cls(config, Evaluation.from_json(state["start"]), int(state["best_epoch"]),
                   Evaluation.from_json(state["best"]), best_policy)
