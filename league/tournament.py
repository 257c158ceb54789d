"""Round-robin tournaments: every pair plays each seed twice, sides swapped.

Games run in parallel on Ray (a local Ray by default) or in-process (`executor="local"`);
each finished game is appended to `games.csv` as one flushed and fsynced line, so an
interrupted tournament resumes by skipping the games already there. Ratings, the table and
the plots are made from `games.csv` alone (`league.report`).
"""

from __future__ import annotations

import itertools
import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from agents.registry import make_agent
from agents.tsac.policy import EVAL_MODE, ActingMode
from checkpoints.files import atomic_write_bytes
from envs.parallel_env import AirHockeyParallelEnv, EnvConfig
from league.csv_log import CsvLog
from league.episode import ATTACK_FIGURES
from league.ray_runtime import init_ray

def env_version(config: EnvConfig) -> str:
    """The env's version and the physics it ran ("air_hockey_v1/challenge", "+randomized",
    "+obs-noise", "+delay2"): games of different tables are not one tournament."""
    parts = [f"{AirHockeyParallelEnv.metadata['name']}/{config.physics.value}"]
    parts += ["randomized"] * (config.randomize is not None) + ["obs-noise"] * (config.obs_noise is not None)
    parts += [f"delay{config.obs_delay_steps}"] * (config.obs_delay_steps > 0)
    return "+".join(parts)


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


COLUMNS = [f.name for f in fields(GameRow)] + [f"{name}_{side}" for name in ATTACK_FIGURES for side in ("home", "away")]
"""games.csv: the game's row, then each side's attack figures (`league.match.PlayerStats`)."""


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


def check_resumable(path: Path, rows: list[dict], acting: str, version: str) -> None:
    """A resumed tournament must not mix games played in another acting mode or on another
    table (env version and physics)."""
    for column, wanted, flag in (("acting", acting, "--acting"), ("env_version", version, "env settings")):
        other = sorted({row[column] for row in rows} - {wanted})
        if other:
            raise ValueError(f"{path} holds games with {column} {', '.join(other)}, not {wanted!r}; "
                             f"use another --out or the same {flag}")


def weights_id(agent, name: str) -> str:
    """sha256 of a learned agent's policy file; 'builtin:NAME' for scripted agents."""
    sha = getattr(agent, "weights_sha256", None)
    return f"sha256:{sha}" if sha else f"builtin:{name}"


def play_game(spec: GameSpec, steps: int, env_config: EnvConfig, acting: str = EVAL_MODE.value) -> dict:
    """One game, as its games.csv row."""
    from league.match import MatchConfig, TimedAgent, play_match

    mode = ActingMode(acting)
    home, away = TimedAgent(make_agent(spec.home, acting=mode)), TimedAgent(make_agent(spec.away, acting=mode))
    result = play_match(home, away, MatchConfig(steps=steps, seed=spec.seed, env=env_config))
    h, a = result.players["home"], result.players["away"]
    times = {side: np.array(t.times) * 1e3 for side, t in (("home", home), ("away", away))}
    row = GameRow(
        game_id=spec.game_id, home=spec.home, away=spec.away, seed=spec.seed, steps=steps,
        goals_home=h.goals, goals_away=a.goals, episodes=result.episodes,
        faults_home=h.faults, faults_away=a.faults, hits_home=h.hits, hits_away=a.hits,
        violations_home=h.violation_steps, violations_away=a.violation_steps,
        act_mean_ms_home=round(float(times["home"].mean()), 4), act_p99_ms_home=round(float(np.percentile(times["home"], 99)), 4),
        act_mean_ms_away=round(float(times["away"].mean()), 4), act_p99_ms_away=round(float(np.percentile(times["away"], 99)), 4),
        weights_home=weights_id(home.agent, spec.home), weights_away=weights_id(away.agent, spec.away),
        acting=acting, env_version=env_version(env_config), wall_s=round(result.wall_s, 2),
    )
    attack = {f"{name}_{side}": getattr(p, name) for name in ATTACK_FIGURES for side, p in (("home", h), ("away", a))}
    return asdict(row) | attack


def record_settings(path: Path, settings: dict) -> None:
    """Record a resumable folder's `settings` in the JSON file `path` on first use; a folder
    that recorded others is a ValueError naming the keys that differ."""
    if path.exists():
        recorded = json.loads(path.read_text())
        if recorded != settings:
            differ = sorted(k for k in recorded.keys() | settings.keys() if recorded.get(k) != settings.get(k))
            raise ValueError(f"{path.parent} holds matches with other settings ({', '.join(differ)}); "
                             "use another --out or the same settings")
    else:
        atomic_write_bytes(path, (json.dumps(settings, indent=1) + "\n").encode())


def read_games(path: Path) -> list[dict]:
    """The finished games in games.csv (a line cut short by a kill is ignored)."""
    return CsvLog(path, COLUMNS).rows() if path.exists() else []


def run_tournament(config: TournamentConfig, progress=None) -> list[dict]:
    """Play every missing game of the schedule; returns all rows of games.csv."""
    check_agents(config.agents)
    config.out.mkdir(parents=True, exist_ok=True)
    games = CsvLog(config.out / "games.csv", COLUMNS)
    played = games.rows()
    check_resumable(games.path, played, config.acting, env_version(config.env))
    done = {row["game_id"] for row in played}
    todo = [spec for spec in schedule(config) if spec.game_id not in done]
    if progress is not None:
        progress(len(done), len(done) + len(todo))

    def finished(index: int, row: dict) -> None:
        games.append(row)
        if progress is not None:
            progress(1, None)

    play_games([(spec, config.steps, config.env, config.acting) for spec in todo], config.executor, config.workers,
               finished)
    return games.rows()


Job = tuple[GameSpec, int, EnvConfig, str]
"""A game to play: its spec, steps, table and acting mode (`play_game`'s arguments)."""


def play_games(jobs: list[Job], executor: str, workers: int, finished) -> None:
    """Play every job's game, in-process (`executor="local"`) or as Ray tasks (a Ray already
    joined, RAY_ADDRESS's, or a local one of `workers` CPUs); `finished(index, row)` as each ends."""
    if executor == "local":
        for index, job in enumerate(jobs):
            finished(index, play_game(*job))
        return
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        init_ray(num_cpus=workers, dashboard=False)
    try:
        remote = ray.remote(num_cpus=1, max_retries=1)(play_game)
        pending = {remote.remote(*job): index for index, job in enumerate(jobs)}
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            finished(pending.pop(ref), ray.get(ref))
    finally:
        if started_here:
            ray.shutdown()
