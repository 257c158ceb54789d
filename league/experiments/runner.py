"""Run an experiment: train its arms (each a `league start` run), then what it measures
beyond the curves (the learned beta's histogram, the tournament), then its report.

    run_experiment(ExperimentConfig("beta", out=Path("runs/experiments"), budget=scaled(100_000)))

Output folder (`out`)
    arms/<key>-s<seed>/   one league run per arm and training seed (`Arm.key`), shared by
                          every experiment run into this folder
    <name>/experiment.json   the `ExperimentConfig` that `--resume` continues
    <name>/tournament/       play-games: the round robin's games.csv, ratings and table
    <name>/*.csv, *.png, report.md   the report (`league.experiments.report`)

Crash safety is the parts': a league run checkpoints atomically and resumes where it stopped,
an arm whose epochs.csv holds all its epochs is not started again, the tournament appends one
fsynced game at a time and skips the games already played, and the report is rewritten from
those files (atomically) at every run's end and by `league experiment report`.
"""

from __future__ import annotations

import contextlib
import dataclasses
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from checkpoints.config_json import from_json, to_json
from checkpoints.files import CheckpointError, atomic_write_json, read_json
from league.experiments.budget import Budget, scaled
from league.experiments.catalog import Arm, Experiment, experiment

EXPERIMENT_FILE = "experiment.json"
BETA_HISTOGRAM_FILE = "beta_histogram.json"
BETA_STATES = 20_000
"""At most this many of the last epoch's replay rows for the learned beta's histogram (Fig. 4.7)."""
BETA_BINS = 20
ARM_TASK_CPUS = 1.0
"""The CPUs an arm's Ray task asks for (its learner; its workers ask for their own)."""
RUN_ONLY = ("run_dir", "address", "local", "workers", "worker_cpus", "dashboard_host", "device", "torch_threads")
"""LeagueConfig fields that say where and how fast an arm runs, not what it learns: an arm
shared by two experiments may differ in them."""


class ExperimentError(RuntimeError):
    """An experiment cannot start, resume or report (the message says why)."""


@dataclass(frozen=True)
class ExperimentConfig:
    name: str
    out: Path = Path("runs/experiments")
    budget: Budget = dataclasses.field(default_factory=lambda: scaled(100_000))
    seeds: int = 1
    """Training seeds per arm (0 .. seeds-1)."""
    low_level: str = "atacom"
    """The low level of every TSAC arm that does not name its own (low-levels names its own)."""
    match_steps: int = 120_000
    """play-games: control steps per game (thesis: 120,000, a 40-minute match)."""
    match_seeds: int = 3
    """play-games: seeds per pairing, each played from both sides (thesis: three matches)."""
    workers: int = 2
    eval_episodes: int = 4
    horizon: int = 600
    hidden: tuple[int, ...] = (256, 256, 256)
    """Every network's hidden layers (thesis Table 4.4)."""
    local: bool = False
    """In-process workers and games instead of Ray."""
    address: str | None = None
    """A Ray cluster to join (host:port or 'auto'); None: RAY_ADDRESS, else an embedded local Ray."""
    parallel_arms: int = 1
    """Arms trained at once, each a Ray task holding its learner (`ARM_TASK_CPUS`) with its
    workers as actors: for a cluster (the output folder on storage every node sees)."""

    def __post_init__(self) -> None:
        experiment(self.name)  # an unknown name is a ValueError naming the known ones
        from agents.hierarchical.low_level import LowLevel

        LowLevel(self.low_level)
        for name in ("seeds", "match_steps", "match_seeds", "workers", "horizon", "parallel_arms"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name.replace('_', '-')} must be > 0, got {getattr(self, name)}")
        if self.eval_episodes < 0:
            raise ValueError(f"eval-episodes must be >= 0, got {self.eval_episodes}")
        if self.parallel_arms > 1 and self.local:
            raise ValueError("--parallel-arms runs arms as Ray tasks: it cannot be combined with --local")

    @property
    def folder(self) -> Path:
        return Path(self.out) / self.name

    @property
    def experiment(self) -> Experiment:
        return experiment(self.name)

    def to_json(self) -> dict:
        return to_json(replace(self, local=False, address=None, parallel_arms=1))

    @classmethod
    def from_json(cls, obj: dict) -> ExperimentConfig:
        return from_json(cls, obj)


def arm_dir(config: ExperimentConfig, arm: Arm, seed: int) -> Path:
    return Path(config.out) / "arms" / f"{arm.key(config.low_level)}-s{seed}"


def arm_league_config(config: ExperimentConfig, arm: Arm, seed: int):
    """The `LeagueConfig` of one arm: its preset at the experiment's budget, the thesis's
    learner (Table 4.4) with the budget's warm-ups, the arm's termination and low level."""
    from agents.hierarchical.low_level import LowLevel
    from agents.tsac import TsacConfig
    from agents.tsac.option_frame import OptionFrame, option_box
    from league.service import LeagueConfig

    b = config.budget
    low_level = LowLevel(arm.low_level or config.low_level) if arm.algo == "tsac" else LowLevel.ATACOM
    low, high = option_box(OptionFrame.TABLE, low_level.extra_box)
    learner = TsacConfig(fixed_beta=arm.beta, low_level=low_level, option_low=low, option_high=high,
                         critic_warmup=b.warmup, actor_warmup=b.warmup, termination_warmup=b.warmup,
                         hidden=config.hidden)
    return LeagueConfig(run_dir=arm_dir(config, arm, seed), preset=arm.preset, epochs=b.epochs,
                        steps_per_epoch=b.steps_per_epoch, pretrain_epochs=b.pretrain_epochs,
                        workers=config.workers, eval_episodes=config.eval_episodes, horizon=config.horizon,
                        algo=arm.algo, learner=learner, seed=seed, local=config.local, address=config.address)


def _what_it_learns(league_json: dict) -> dict:
    return {k: v for k, v in league_json.items() if k not in RUN_ONLY}


def arm_state(league_config) -> str:
    """'new', 'partial' or 'done'; a folder holding another recipe is an ExperimentError."""
    from league.csv_log import CsvLog
    from league.service import EPOCH_FIELDS, LeagueConfig, LeagueError

    folder = Path(league_config.run_dir)
    if not (folder / "league.json").is_file():
        return "new"
    try:  # read back through the config, so that a field added since is its default, not a difference
        held = LeagueConfig.from_json(read_json(folder / "league.json")).to_json()
    except (CheckpointError, LeagueError) as exc:
        raise ExperimentError(str(exc)) from None
    wanted = league_config.to_json()
    if _what_it_learns(held) != _what_it_learns(wanted):
        differ = sorted(k for k in (set(held) | set(wanted)) - set(RUN_ONLY) if held.get(k) != wanted.get(k))
        raise ExperimentError(f"{folder} holds a run with other settings ({', '.join(differ)}): it was started by "
                              "an experiment at another budget or version; use another --out")
    rows = CsvLog(folder / "epochs.csv", EPOCH_FIELDS).rows() if (folder / "epochs.csv").is_file() else []
    return "done" if len(rows) >= league_config.epochs else "partial"


def final_agent(run_dir: Path) -> Path:
    """The newest snapshot in a finished arm's pool (its agent after the last epoch)."""
    from league.pool import OpponentPool, PoolError

    try:
        pool = OpponentPool.load(Path(run_dir) / "pool")
    except PoolError as exc:
        raise ExperimentError(str(exc)) from None
    snapshots = pool.snapshots()
    if not snapshots:
        raise ExperimentError(f"{run_dir} has no snapshot in its pool yet")
    return pool.agent_path(max(snapshots, key=lambda e: e.epoch))


class ExperimentRun:
    """One `league experiment run`: `ExperimentRun.open(...)` (new, or resumed), then `run()`."""

    def __init__(self, config: ExperimentConfig, log=print) -> None:
        self.config = config
        self.log = log

    @classmethod
    def open(cls, name: str, out: Path, resume: bool, config: ExperimentConfig | None, log=print,
             local: bool | None = None, address: str | None = None, parallel_arms: int = 1) -> ExperimentRun:
        """A new run with `config`, or (resume) the one recorded in out/name."""
        path = Path(out) / name / EXPERIMENT_FILE
        if resume:
            if not path.is_file():
                raise ExperimentError(f"{path.parent} holds no {name} experiment to resume (no {EXPERIMENT_FILE})")
            try:
                saved = ExperimentConfig.from_json(read_json(path))
            except (CheckpointError, ValueError, TypeError) as exc:
                raise ExperimentError(f"{path} holds no valid experiment config ({exc})") from None
            return cls(replace(saved, out=Path(out), local=bool(local), address=address, parallel_arms=parallel_arms), log)
        if path.exists():
            raise ExperimentError(f"{path.parent} already holds a {name} experiment; add --resume or choose another --out")
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_json(path, config.to_json())
        return cls(config, log)

    def run(self) -> Path:
        """Train what is missing, measure, report; returns the report's folder."""
        from league.experiments.report import write_report

        cfg, exp = self.config, self.config.experiment
        started_ray = self._start_ray()
        try:
            plan = [(arm, seed) for arm in exp.arms for seed in range(cfg.seeds)]
            todo = self._to_train(plan)
            if cfg.parallel_arms > 1:
                self._train_in_parallel(todo)
            else:
                for arm_to_train in todo:
                    self._train(*arm_to_train)
            for arm, seed in plan:
                if exp.beta_histogram and arm.learns_termination:
                    write_beta_histogram(arm_dir(cfg, arm, seed))
            if exp.tournament:
                self._tournament()
        finally:
            if started_ray:
                import ray

                ray.shutdown()
        return write_report(cfg)

    def _start_ray(self) -> bool:
        if self.config.local:
            return False
        import ray

        from league.ray_runtime import RayAddressError, init_ray

        if ray.is_initialized():
            return False
        try:
            dashboard = init_ray(self.config.address)
        except RayAddressError as exc:
            raise ExperimentError(str(exc)) from None
        if dashboard:
            self.log(f"dashboard {dashboard}")
        return True

    def _to_train(self, plan: list[tuple[Arm, int]]) -> list[tuple[str, Arm, int, object, str]]:
        """(name, arm, seed, LeagueConfig, 'new' | 'partial') of every arm of `plan` not done
        yet; each finished one is logged as not redone."""
        todo = []
        for i, (arm, seed) in enumerate(plan, 1):
            league_config = arm_league_config(self.config, arm, seed)
            state = arm_state(league_config)
            name = f"[{i}/{len(plan)}] {arm.label} (seed {seed}, {league_config.run_dir})"
            if state == "done":
                self.log(f"{name}: done before, not redone")
            else:
                todo.append((name, arm, seed, league_config, state))
        return todo

    def _train(self, name: str, arm: Arm, seed: int, league_config, state: str) -> None:
        from league.pool import PoolError
        from league.service import League, LeagueError

        self.log(f"{name}: {'resumed' if state == 'partial' else 'started'}, {self.config.budget.describe()}")
        try:
            league = League(league_config, resume=state == "partial", log=self.log)
        except (LeagueError, PoolError, ValueError) as exc:  # e.g. a damaged checkpoint of a partial arm
            raise ExperimentError(f"arm {arm.label} (seed {seed}): {exc}") from None
        league.run()

    def _train_in_parallel(self, todo: list) -> None:
        """Up to `parallel_arms` of `_to_train`'s arms at once as Ray tasks. Ctrl-C cancels
        them, which each arm's league answers as it does Ctrl-C: a checkpoint, then it stops."""
        import ray

        task = ray.remote(num_cpus=ARM_TASK_CPUS, max_retries=0)(train_arm)
        todo = list(todo)
        pending: dict = {}
        try:
            while todo or pending:
                while todo and len(pending) < self.config.parallel_arms:
                    name, arm, seed, league_config, state = todo.pop(0)
                    config_json = league_config.to_json() | {"run_dir": str(Path(league_config.run_dir).resolve())}
                    pending[task.remote(config_json, state == "partial")] = (arm, seed)
                    self.log(f"{name}: {state}, training as a Ray task ({len(pending)} at once)")
                (ref,), _ = ray.wait(list(pending), num_returns=1)
                arm, seed = pending.pop(ref)
                try:
                    epochs = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    raise ExperimentError(f"arm {arm.label} (seed {seed}) failed: {exc}") from None
                self.log(f"{arm.label} (seed {seed}): {epochs} epochs done")
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref)
            ray.wait(list(pending), num_returns=len(pending), timeout=120)
            raise

    def agents(self) -> dict[str, tuple[Arm, int]]:
        """The tournament's agents: final snapshot path -> (arm, seed)."""
        return {str(final_agent(arm_dir(self.config, arm, seed))): (arm, seed)
                for arm in self.config.experiment.arms for seed in range(self.config.seeds)}

    def _tournament(self) -> None:
        from league.pool import BASELINE_ID
        from league.tournament import TournamentConfig, run_tournament, schedule

        cfg = self.config
        tournament = TournamentConfig(agents=(BASELINE_ID, *self.agents()), steps=cfg.match_steps,
                                      seeds=cfg.match_seeds, workers=cfg.workers, out=cfg.folder / "tournament",
                                      executor="local" if cfg.local else "ray")
        self.log(f"tournament: {len(tournament.agents)} agents, {len(schedule(tournament))} games of "
                 f"{cfg.match_steps:,} steps in {tournament.out}")
        try:
            run_tournament(tournament)
        except ValueError as exc:  # games of another acting mode or table already there
            raise ExperimentError(str(exc)) from None


def train_arm(league_config_json: dict, resume: bool) -> int:
    """Train one arm to its last epoch (the body of an arm's Ray task); returns its epochs."""
    from league.service import League, LeagueConfig

    league = League(LeagueConfig.from_json(league_config_json), resume=resume, log=lambda line: None)
    with contextlib.suppress(KeyboardInterrupt):  # ray.cancel: League.run saved a checkpoint first
        league.run()
    return league.epoch


def write_beta_histogram(run_dir: Path) -> dict:
    """The learned termination's beta(s, w) at the arm's latest checkpoint on the replay rows
    of its last epoch (the states and held options its own play visited last; at most
    `BETA_STATES`), as a histogram, with the mean over the whole replay beside it (early rows
    hold the warm-up's random options). Written next to the run; recomputed only when the
    checkpoint is newer."""
    import pandas as pd
    import torch

    from agents.algorithms import algorithm
    from checkpoints.files import latest_checkpoint

    run_dir = Path(run_dir)
    folder = latest_checkpoint(run_dir / "checkpoints")
    if folder is None:
        raise ExperimentError(f"{run_dir} has no checkpoint to measure beta on")
    path = run_dir / BETA_HISTOGRAM_FILE
    if path.is_file():
        held = read_json(path)
        if held.get("checkpoint") == folder.name and held.get("rows") == "last epoch":
            return held
    learner = algorithm("tsac").load_learner(folder)
    if len(learner.buffer) == 0:
        raise ExperimentError(f"{folder} holds an empty replay buffer")
    seen = pd.read_csv(run_dir / "epochs.csv")["env_steps"].tolist()
    last_epoch = seen[-1] - (seen[-2] if len(seen) > 1 else 0)
    with torch.no_grad():
        rows = learner.buffer.newest(len(learner.buffer))
        beta_all = learner.beta(rows.obs, rows.option_prev).cpu().numpy().astype(float)
    beta = beta_all[:min(last_epoch, BETA_STATES)]  # newest first
    counts, edges = np.histogram(beta, bins=BETA_BINS, range=(0.0, 1.0))
    result = {"checkpoint": folder.name, "rows": "last epoch", "states": int(beta.shape[0]),
              "mean": float(beta.mean()), "median": float(np.median(beta)),
              "share_below_0.1": float((beta < 0.1).mean()), "share_above_0.9": float((beta > 0.9).mean()),
              "mean_whole_replay": float(beta_all.mean()), "states_whole_replay": int(beta_all.shape[0]),
              "bin_edges": [float(e) for e in edges], "counts": [int(c) for c in counts]}
    atomic_write_json(path, result)
    return result
