"""A league run's agent picked on enough play: `league select RUN_DIR`.

The guard judges each epoch on its evaluation's few episodes (24 in `--preset skills`), which
tell a collapse from the start but not a gain of a few goals in 40 minutes: in the run of
docs/experiments/beat-the-teacher.md the guard kept the start through 14 epochs, while epoch
4's policy beat `baseline` 14 : 2 over three 40-minute matches where the start played 2 : 3.
A league run keeps every epoch's policy (`RUN_DIR/policies/epoch-NNNN`, `league.service`);
this plays each against one opponent in full matches and ships the one with the highest goal
difference as `RUN_DIR/selected`.

Finished matches are appended to `OUT/games.csv` (resumable: a killed selection skips them).
The rule: the highest goal difference summed over the seeds; a tie goes to fewer concedes,
then the earlier epoch. Picking the best of many on the same matches flatters it: a report
of the pick's strength plays it again on other seeds (`league play RUN_DIR/selected ...`).
"""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from agents.tsac.policy import EVAL_MODE, POLICY_JSON, ActingMode
from checkpoints.files import atomic_write_bytes
from envs import EnvConfig
from league.conditions import condition
from league.csv_log import CsvLog
from league.match_totals import MatchTotals
from league.tournament import COLUMNS as GAME_COLUMNS
from league.tournament import GameSpec, check_agents, play_games, record_settings

POLICIES = "policies"
"""Every epoch's policy inside a league run (`league.service.League`)."""
SELECTED = "selected"
"""The selection's pick inside a league run, a policy folder (`league play RUN_DIR/selected`)."""
SELECT_SEEDS = (100,)
"""The selection's match seeds: apart from the 0, 1, 2 that agents are judged on, so a judged
pick is not flattered by having been picked on the same matches."""
COLUMNS = ["epoch", *GAME_COLUMNS]
_EPOCH_FOLDER = re.compile(r"^epoch-(\d{4,})$")


def epoch_folder(run_dir: Path, epoch: int) -> Path:
    return Path(run_dir) / POLICIES / f"epoch-{epoch:04d}"


def keep_policy(run_dir: Path, epoch: int, source: Path) -> Path:
    """Keep a copy of epoch `epoch`'s policy folder `source` (its pool snapshot, which the pool
    evicts later) as RUN_DIR/policies/epoch-NNNN: copied beside it, then renamed, so a kill
    leaves no half folder under the name; an epoch replayed after a resume replaces its copy."""
    target = epoch_folder(run_dir, epoch)
    staged = target.with_name(target.name + ".new")
    shutil.rmtree(staged, ignore_errors=True)
    shutil.copytree(source, staged)
    if target.exists():
        shutil.rmtree(target)
    staged.rename(target)
    return target


def kept_policies(run_dir: Path) -> dict[int, Path]:
    """Epoch -> policy folder of every finished epoch policy of the run (a folder without its
    policy.json, cut short by a kill, is not one)."""
    folder = Path(run_dir) / POLICIES
    found = {}
    for path in sorted(folder.glob("epoch-*")) if folder.is_dir() else ():
        match = _EPOCH_FOLDER.match(path.name)
        if match and (path / POLICY_JSON).is_file():
            found[int(match.group(1))] = path
    return found


@dataclass(frozen=True)
class SelectConfig:
    run_dir: Path
    opponent: str = "baseline"
    steps: int = 120_000
    seeds: tuple[int, ...] = SELECT_SEEDS
    epochs: tuple[int, ...] | None = None
    """The candidates; None: every kept epoch policy."""
    workers: int = 2
    out: Path | None = None
    """Where games.csv and the table go (default RUN_DIR/select)."""
    executor: str = "ray"
    acting: str = EVAL_MODE.value
    condition: str = "nominal"
    """The table the matches are played on (`league.conditions`); its noise and delay on the
    candidate's view only, as under `league robustness`."""
    ship: bool = True
    """Copy the pick to RUN_DIR/selected."""

    def __post_init__(self) -> None:
        ActingMode(self.acting)
        if self.steps <= 0 or self.workers <= 0:
            raise ValueError("steps and workers must be positive")
        if not self.seeds or min(self.seeds) < 0 or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be >= 0, differ and be at least one, got {list(self.seeds)}")
        if self.executor not in ("ray", "local"):
            raise ValueError(f"executor must be 'ray' or 'local', got {self.executor!r}")
        condition(self.condition)  # an unknown one is a ValueError

    @property
    def out_dir(self) -> Path:
        return Path(self.out) if self.out is not None else Path(self.run_dir) / "select"

    def settings(self) -> dict:
        """What a resumed selection must share with the matches already played."""
        settings = {"opponent": self.opponent, "steps": self.steps, "acting": self.acting}
        # A nominal selection records no condition, as before conditions existed: its folders resume.
        return settings if self.condition == "nominal" else settings | {"condition": self.condition}

    def candidates(self) -> dict[int, Path]:
        kept = kept_policies(self.run_dir)
        if not kept:
            raise ValueError(f"{self.run_dir} keeps no epoch policies ({Path(self.run_dir) / POLICIES}/epoch-NNNN); "
                             "league runs keep one per finished epoch")
        if self.epochs is None:
            return kept
        missing = sorted(set(self.epochs) - set(kept))
        if missing:
            raise ValueError(f"{self.run_dir} keeps no policy of epoch {', '.join(map(str, missing))}; "
                             f"kept: {', '.join(map(str, kept))}")
        return {e: kept[e] for e in sorted(set(self.epochs))}


def check_selection(config: SelectConfig) -> dict[int, Path]:
    """The candidates, once the opponent loads and the output folder holds no matches of other
    settings (recorded in its select.json on first use); any of these is a ValueError."""
    candidates = config.candidates()
    check_agents((config.opponent,))
    out = config.out_dir
    out.mkdir(parents=True, exist_ok=True)
    record_settings(out / "select.json", config.settings())
    return candidates


def run_selection(config: SelectConfig, progress=None, candidates: dict[int, Path] | None = None) -> list[dict]:
    """Play every missing (candidate, seed) match; returns every row of games.csv. `candidates`:
    what `check_selection(config)` returned, where the caller has checked already."""
    candidates = check_selection(config) if candidates is None else candidates
    games = CsvLog(config.out_dir / "games.csv", COLUMNS)
    done = {(int(row["epoch"]), int(row["seed"])) for row in games.rows()}
    todo = [(epoch, GameSpec(str(path), config.opponent, seed)) for epoch, path in candidates.items()
            for seed in config.seeds if (epoch, seed) not in done]
    if progress is not None:
        progress(len(candidates) * len(config.seeds) - len(todo), len(candidates) * len(config.seeds))

    def finished(index: int, row: dict) -> None:
        games.append({"epoch": todo[index][0]} | row)
        if progress is not None:
            progress(1, None)

    env = condition(config.condition).env_config(EnvConfig(), ("home",))
    play_games([(spec, config.steps, env, config.acting) for _, spec in todo], config.executor,
               config.workers, finished)
    wanted = set(candidates)
    return [row for row in games.rows() if int(row["epoch"]) in wanted and int(row["seed"]) in config.seeds]


@dataclass(frozen=True)
class Candidate(MatchTotals):
    epoch: int = 0


def summarise(rows: list[dict]) -> list[Candidate]:
    """Per epoch, its matches summed, in epoch order."""
    return [Candidate(**MatchTotals.of([r for r in rows if int(r["epoch"]) == epoch]).totals(), epoch=epoch)
            for epoch in sorted({int(r["epoch"]) for r in rows})]


def pick(results: list[Candidate]) -> Candidate:
    """The highest goal difference; then fewer concedes; then the earlier epoch."""
    if not results:
        raise ValueError("no candidate has played a match")
    return min(results, key=lambda c: (-(c.goals - c.concedes), c.concedes, c.epoch))


def table_markdown(results: list[Candidate], chosen: Candidate, opponent: str) -> str:
    lines = [f"Every kept epoch policy against `{opponent}`", "",
             "| epoch | matches | goals : concedes | goal difference a match [90 %] | faults | violation steps |",
             "|---|---|---|---|---|---|"]
    for c in results:
        mark = " **(selected)**" if c is chosen else ""
        lines.append(f"| {c.epoch}{mark} | {c.matches} | {c.goals} : {c.concedes} | {c.goal_diff_per_match:+.1f} "
                     f"[{c.interval_90[0]:+.1f}, {c.interval_90[1]:+.1f}] | {c.faults} | {c.violations} |")
    return "\n".join(lines)


def ship(run_dir: Path, epoch: int) -> Path:
    """Copy epoch `epoch`'s policy to RUN_DIR/selected, replacing a previous pick whole (a copy
    beside it, then two renames: a kill leaves the old pick or the new one)."""
    source, target = epoch_folder(run_dir, epoch), Path(run_dir) / SELECTED
    staged, old = target.with_name(SELECTED + ".new"), target.with_name(SELECTED + ".old")
    for stale in (staged, old):
        shutil.rmtree(stale, ignore_errors=True)
    shutil.copytree(source, staged)
    (staged / "selected.json").write_text(json.dumps({"epoch": epoch, "source": source.name}) + "\n")
    if target.exists():
        target.rename(old)
    staged.rename(target)
    shutil.rmtree(old, ignore_errors=True)
    return target


def write_report(config: SelectConfig, rows: list[dict]) -> tuple[list[Candidate], Candidate]:
    """table.md and selection.json in the output folder; the pick shipped with `config.ship`."""
    results = summarise(rows)
    chosen = pick(results)
    out = config.out_dir
    atomic_write_bytes(out / "table.md", (table_markdown(results, chosen, config.opponent) + "\n").encode())
    record = {"selected_epoch": chosen.epoch, "rule": "highest goal difference, then fewer concedes, then earlier",
              **config.settings(), "seeds": list(config.seeds),
              "candidates": [{"epoch": c.epoch, **c.totals()} for c in results]}
    atomic_write_bytes(out / "selection.json", (json.dumps(record, indent=1) + "\n").encode())
    if config.ship:
        ship(config.run_dir, chosen.epoch)
    return results, chosen
