"""The home side's totals over a folder's game rows (`league.tournament.COLUMNS`) and the 90 %
interval of its goal difference a match: what `league robustness` reports per condition and
`league select` per epoch.

The interval treats goals and concedes as Poisson counts (their difference is
Skellam-distributed, variance = goals + concedes): a normal interval of ±1.645·sqrt(G + C)/n a
match over n matches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Z90 = 1.6449


def goal_difference_interval(goals: int, concedes: int, matches: int) -> tuple[float, float, float]:
    """The goal difference per match and its 90 % interval (goals, concedes Poisson)."""
    mean = (goals - concedes) / matches
    half = Z90 * math.sqrt(goals + concedes) / matches
    return mean, mean - half, mean + half


@dataclass(frozen=True)
class MatchTotals:
    matches: int
    goals: int
    concedes: int
    faults: int
    violations: int

    @classmethod
    def of(cls, rows: list[dict]) -> MatchTotals:
        """The home side's sums over `rows` (one or more games.csv lines)."""
        if not rows:
            raise ValueError("no match to sum")
        return cls(len(rows), *(sum(int(r[col]) for r in rows)
                                for col in ("goals_home", "goals_away", "faults_home", "violations_home")))

    @property
    def goal_diff_per_match(self) -> float:
        return (self.goals - self.concedes) / self.matches

    @property
    def interval_90(self) -> tuple[float, float]:
        _, low, high = goal_difference_interval(self.goals, self.concedes, self.matches)
        return low, high

    def totals(self) -> dict:
        """The sums as a JSON-ready dict."""
        return {"matches": self.matches, "goals": self.goals, "concedes": self.concedes, "faults": self.faults,
                "violations": self.violations}
