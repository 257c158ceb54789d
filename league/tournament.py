"""Round-robin tournaments: every pair plays each seed twice, sides swapped.

Games run in parallel on Ray (a local Ray by default) or in-process (`executor="local"`);
each finished game is appended to `games.csv` as one flushed and fsynced line, so an
interrupted tournament resumes by skipping the games already there. Ratings, the table and
the plots are made from `games.csv` alone (`league.report`).
"""

from __future__ import annotations

import csv
import itertools
import os
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from agents.registry import make_agent
from agents.tsac.policy import EVAL_MODE, ActingMode
from envs.parallel_env import AirHockeyParallelEnv, EnvConfig

ENV_VERSION = AirHockeyParallelEnv.metadata["name"]


@dataclass(frozen=True)
class TournamentConfig:
    agents: tuple[str, ...]
    steps: int = 120_000
    """Control steps per game (thesis: 120,000, a 40-minute match)."""
    seeds: int = 3
    workers: int = 2
    out: Path = Path("tournament")
    executor: str = "ray"
    """'ray' (a local Ray unless RAY_ADDRESS is set) or 'local' (in-process, for debugging)."""
    env: EnvConfig = field(default_factory=EnvConfig)
    acting: str = EVAL_MODE.value
    """How learned agents act (an `agents.tsac.ActingMode` value); recorded in every game row."""

    def __post_init__(self) -> None:
        ActingMode(self.acting)  # ValueError for an unknown mode
        if len(set(self.agents)) < 2:
            raise ValueError(f"a tournament needs at least two different agents, got {list(self.agents)}")
        if self.steps <= 0 or self.seeds <= 0 or self.workers <= 0:
            raise ValueError("steps, seeds and workers must be positive")
        if self.executor not in ("ray", "local"):
            raise ValueError(f"executor must be 'ray' or 'local', got {self.executor!r}")


@dataclass(frozen=True)
class GameSpec:
    home: str
    away: str
    seed: int

    @property
    def game_id(self) -> str:
        return f"{self.home}|{self.away}|{self.seed}"


@dataclass(frozen=True)
class GameRow:
    """One line of games.csv."""

    game_id: str
    home: str
    away: str
    seed: int
    steps: int
    goals_home: int
    goals_away: int
    episodes: int
    faults_home: int
    faults_away: int
    hits_home: int
    hits_away: int
    violations_home: int
    violations_away: int
    act_mean_ms_home: float
    act_p99_ms_home: float
    act_mean_ms_away: float
    act_p99_ms_away: float
    weights_home: str
    weights_away: str
    acting: str
    """The `ActingMode` learned agents played in."""
    env_version: str
    wall_s: float


COLUMNS = [f.name for f in fields(GameRow)]


def schedule(config: TournamentConfig) -> list[GameSpec]:
    specs = []
    for a, b in itertools.combinations(config.agents, 2):
        for seed in range(config.seeds):
            specs += [GameSpec(a, b, seed), GameSpec(b, a, seed)]
    return specs


def check_agents(names: tuple[str, ...]) -> None:
    """Load every agent once before any game, so a bad name fails the tournament up front."""
    for name in names:
        make_agent(name)


def games_of_other_modes(rows: list[dict], acting: str) -> int:
    """Finished games played in another acting mode than `acting` (a resumed tournament must
    not mix them)."""
    return sum(row["acting"] != acting for row in rows)


def weights_id(agent, name: str) -> str:
    """sha256 of a learned agent's policy file; 'builtin:NAME' for scripted agents."""
    sha = getattr(agent, "weights_sha256", None)
    return f"sha256:{sha}" if sha else f"builtin:{name}"


def play_game(spec: GameSpec, steps: int, env_config: EnvConfig, acting: str = EVAL_MODE.value) -> GameRow:
    from league.match import MatchConfig, TimedAgent, play_match

    mode = ActingMode(acting)
    home, away = TimedAgent(make_agent(spec.home, acting=mode)), TimedAgent(make_agent(spec.away, acting=mode))
    result = play_match(home, away, MatchConfig(steps=steps, seed=spec.seed, env=env_config))
    h, a = result.players["home"], result.players["away"]
    times = {side: np.array(t.times) * 1e3 for side, t in (("home", home), ("away", away))}
    return GameRow(
        game_id=spec.game_id, home=spec.home, away=spec.away, seed=spec.seed, steps=steps,
        goals_home=h.goals, goals_away=a.goals, episodes=result.episodes,
        faults_home=h.faults, faults_away=a.faults, hits_home=h.hits, hits_away=a.hits,
        violations_home=h.violation_steps, violations_away=a.violation_steps,
        act_mean_ms_home=round(float(times["home"].mean()), 4), act_p99_ms_home=round(float(np.percentile(times["home"], 99)), 4),
        act_mean_ms_away=round(float(times["away"].mean()), 4), act_p99_ms_away=round(float(np.percentile(times["away"], 99)), 4),
        weights_home=weights_id(home.agent, spec.home), weights_away=weights_id(away.agent, spec.away),
        acting=acting, env_version=ENV_VERSION, wall_s=round(result.wall_s, 2),
    )


def read_games(path: Path) -> list[dict]:
    """The finished games in games.csv; a line cut short by a kill is ignored."""
    if not path.exists():
        return []
    rows = []
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            if None in row.values() or len(row) != len(COLUMNS) or None in row:
                continue  # a torn last line
            rows.append(row)
    return rows


def _drop_torn_tail(path: Path) -> None:
    """A kill during a write can leave a last line without its newline: cut it off, so the
    next appended game starts on a line of its own (the torn game is played again)."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)
            f.flush()
            os.fsync(f.fileno())


def _append(path: Path, row: GameRow) -> None:
    new = not path.exists() or path.stat().st_size == 0
    with path.open("a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        if new:
            writer.writeheader()
        writer.writerow(asdict(row))
        f.flush()
        os.fsync(f.fileno())


def run_tournament(config: TournamentConfig, progress=None) -> list[dict]:
    """Play every missing game of the schedule; returns all rows of games.csv."""
    check_agents(config.agents)
    config.out.mkdir(parents=True, exist_ok=True)
    games_path = config.out / "games.csv"
    _drop_torn_tail(games_path)
    finished = read_games(games_path)
    if games_of_other_modes(finished, config.acting):
        raise ValueError(f"{games_path} holds games played in another acting mode than {config.acting!r}; "
                         f"use another --out or the same --acting")
    done = {row["game_id"] for row in finished}
    todo = [spec for spec in schedule(config) if spec.game_id not in done]
    if progress is not None:
        progress(len(done), len(done) + len(todo))
    if config.executor == "local":
        for spec in todo:
            _append(games_path, play_game(spec, config.steps, config.env, config.acting))
            if progress is not None:
                progress(1, None)
    else:
        _run_on_ray(config, todo, games_path, progress)
    return read_games(games_path)


def _run_on_ray(config: TournamentConfig, todo: list[GameSpec], games_path: Path, progress) -> None:
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if os.environ.get("RAY_ADDRESS"):
            ray.init(log_to_driver=False)  # join the cluster it names
        else:
            # address="local": a new embedded Ray, never an unrelated one found on this machine
            ray.init(address="local", num_cpus=config.workers, include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1, max_retries=1)(play_game)
        pending = [remote.remote(spec, config.steps, config.env, config.acting) for spec in todo]
        while pending:
            finished, pending = ray.wait(pending, num_returns=1)
            _append(games_path, ray.get(finished[0]))
            if progress is not None:
                progress(1, None)
    finally:
        if started_here:
            ray.shutdown()
