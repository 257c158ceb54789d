"""An agent's goal difference against one opponent across table conditions (`league.conditions`),
with intervals: `league robustness AGENT --opponent baseline-weak`.

Each (condition, seed) is one match with the agent at home; the observation's noise and delay
act on the agent's view only unless `observed="both"`. Finished matches are appended to
`OUT/games.csv` (flushed and fsynced lines, so a killed run resumes by skipping them); the
summary, its table and its figure are made from that file alone.

The interval of a condition's goal difference per match treats goals and concedes as Poisson
counts (`league.match_totals`). "kept" is the condition's goal difference over the nominal one.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

from agents.tsac.policy import EVAL_MODE, ActingMode
from checkpoints.files import atomic_write_bytes
from envs import EnvConfig
from league.conditions import CONDITIONS, JUDGED, condition
from league.csv_log import CsvLog
from league.match_totals import MatchTotals
from league.tournament import COLUMNS as GAME_COLUMNS
from league.tournament import GameSpec, check_agents, play_games, record_settings

COLUMNS = ["condition", *GAME_COLUMNS]
"""games.csv: the condition, then the tournament's game row (`league.tournament.GameRow`)."""
KEPT_TARGET = 0.8
"""The share of the nominal goal difference a robust agent keeps under each condition."""


@dataclass(frozen=True)
class RobustnessConfig:
    agent: str
    opponent: str = "baseline-weak"
    conditions: tuple[str, ...] = JUDGED
    steps: int = 120_000
    seeds: tuple[int, ...] = (0, 1, 2)
    workers: int = 2
    out: Path = Path("robustness")
    executor: str = "ray"
    acting: str = EVAL_MODE.value
    observed: str = "agent"
    """Whose observation the noise and delay act on: 'agent' (the judged one) or 'both'."""
    env: EnvConfig = field(default_factory=EnvConfig)

    def __post_init__(self) -> None:
        ActingMode(self.acting)
        for name in self.conditions:
            condition(name)
        if "nominal" not in self.conditions:
            raise ValueError("the conditions must include 'nominal', the goal difference the others are kept against")
        if len(set(self.conditions)) != len(self.conditions) or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"conditions and seeds must not repeat, got {list(self.conditions)} and {list(self.seeds)}")
        if not self.seeds or min(self.seeds) < 0:
            raise ValueError(f"seeds must be >= 0 and at least one, got {list(self.seeds)}")
        if self.steps <= 0 or self.workers <= 0:
            raise ValueError("steps and workers must be positive")
        if self.agent == self.opponent:
            raise ValueError(f"the agent and its opponent must differ, got {self.agent!r} twice")
        if self.observed not in ("agent", "both"):
            raise ValueError(f"observed must be 'agent' or 'both', got {self.observed!r}")
        if self.executor not in ("ray", "local"):
            raise ValueError(f"executor must be 'ray' or 'local', got {self.executor!r}")

    def settings(self) -> dict:
        """What a resumed run must share with the matches already played."""
        return {"agent": self.agent, "opponent": self.opponent, "steps": self.steps, "acting": self.acting,
                "observed": self.observed}


def env_for(config: RobustnessConfig, name: str) -> EnvConfig:
    sides = ("home",) if config.observed == "agent" else ("home", "away")
    return condition(name).env_config(config.env, sides)


def game_id(name: str, spec: GameSpec) -> str:
    return f"{name}/{spec.game_id}"


def run_robustness(config: RobustnessConfig, progress=None) -> list[dict]:
    """Play every missing (condition, seed) match; returns every row of games.csv."""
    check_agents((config.agent, config.opponent))
    config.out.mkdir(parents=True, exist_ok=True)
    record_settings(config.out / "robustness.json", config.settings())
    games = CsvLog(config.out / "games.csv", COLUMNS)
    done = {row["game_id"] for row in games.rows()}
    schedule = [(name, GameSpec(config.agent, config.opponent, seed)) for name in config.conditions
                for seed in config.seeds]
    todo = [(name, spec) for name, spec in schedule if game_id(name, spec) not in done]
    if progress is not None:
        progress(len(schedule) - len(todo), len(schedule))

    def finished(index: int, row: dict) -> None:
        name, spec = todo[index]
        games.append({"condition": name} | row | {"game_id": game_id(name, spec)})
        if progress is not None:
            progress(1, None)

    jobs = [(spec, config.steps, env_for(config, name), config.acting) for name, spec in todo]
    play_games(jobs, config.executor, config.workers, finished)
    return games.rows()


@dataclass(frozen=True)
class ConditionResult(MatchTotals):
    condition: str = ""
    kept: float | None = None
    """This condition's goal difference over the nominal one (None where the nominal one is <= 0)."""

    @property
    def meets_target(self) -> bool | None:
        return None if self.kept is None else self.kept >= KEPT_TARGET


def summarise(rows: list[dict], conditions: tuple[str, ...] | None = None) -> list[ConditionResult]:
    """Per condition (in `conditions`' order, else the rows'), the matches summed."""
    order = list(conditions) if conditions else list(dict.fromkeys(r["condition"] for r in rows))
    totals = {name: MatchTotals.of(mine) for name in order if (mine := [r for r in rows if r["condition"] == name])}
    nominal = totals.get("nominal")
    return [ConditionResult(**t.totals(), condition=name,
                            kept=t.goal_diff_per_match / nominal.goal_diff_per_match
                            if nominal is not None and nominal.goal_diff_per_match > 0 else None)
            for name, t in totals.items()]


def table_markdown(results: list[ConditionResult], agent: str, opponent: str) -> str:
    lines = [f"`{agent}` against `{opponent}`", "",
             "| condition | matches | goals : concedes | goal difference a match [90 %] | kept | faults | violation steps |",
             "|---|---|---|---|---|---|---|"]
    for r in results:
        kept = "—" if r.kept is None else f"{r.kept:.0%}" + ("" if r.meets_target else " (< 80 %)")
        lines.append(f"| {r.condition} | {r.matches} | {r.goals} : {r.concedes} | {r.goal_diff_per_match:+.1f} "
                     f"[{r.interval_90[0]:+.1f}, {r.interval_90[1]:+.1f}] | {kept} | {r.faults} | {r.violations} |")
    return "\n".join(lines)


def summary_csv(results: list[ConditionResult]) -> str:
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(["condition", "matches", "goals", "concedes", "faults", "violations", "goal_diff_per_match",
                     "interval_90_low", "interval_90_high", "kept", "what"])
    for r in results:
        writer.writerow([r.condition, r.matches, r.goals, r.concedes, r.faults, r.violations,
                         f"{r.goal_diff_per_match:.4f}", f"{r.interval_90[0]:.4f}", f"{r.interval_90[1]:.4f}",
                         "" if r.kept is None else f"{r.kept:.4f}", CONDITIONS[r.condition].what])
    return out.getvalue()


def plot(results: list[ConditionResult], agent: str, opponent: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6))
    names = [r.condition for r in results]
    means = [r.goal_diff_per_match for r in results]
    errors = [[r.goal_diff_per_match - r.interval_90[0] for r in results],
              [r.interval_90[1] - r.goal_diff_per_match for r in results]]
    ax.bar(names, means, yerr=errors, capsize=4, color=["#4c72b0" if n == "nominal" else "#8fa8d0" for n in names])
    nominal = next((r for r in results if r.condition == "nominal"), None)
    if nominal is not None and nominal.goal_diff_per_match > 0:
        ax.axhline(KEPT_TARGET * nominal.goal_diff_per_match, color="#c44e52", ls="--", lw=1,
                   label=f"{KEPT_TARGET:.0%} of nominal")
        ax.legend(loc="lower right")
    ax.axhline(0, color="black", lw=0.8)
    ax.set_ylabel("goal difference a match (90 %)")
    ax.set_title(f"{agent} against {opponent}")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())


def write_report(config: RobustnessConfig, rows: list[dict]) -> list[ConditionResult]:
    """summary.csv, table.md and robustness.png in `config.out`, from the rows alone."""
    results = summarise(rows, config.conditions)
    atomic_write_bytes(config.out / "summary.csv", summary_csv(results).encode())
    atomic_write_bytes(config.out / "table.md", (table_markdown(results, config.agent, config.opponent) + "\n").encode())
    plot(results, config.agent, config.opponent, config.out / "robustness.png")
    return results

