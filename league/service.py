"""The league service: a central TSAC learner fed by match workers playing against the pool.

    League(LeagueConfig(run_dir=Path("runs/league"), pool_size=4, preset="sl-cl-line")).run()

Loop: every idle worker gets a few episodes (opponents drawn from the pool, or only the
fixed opponents before self-learning starts), each result's transitions go into the replay
buffer and the learner takes the updates the update-to-data ratio owes, publishing new
weights every `publish_every` updates. An epoch is `steps_per_epoch` env steps; at its end:
a short evaluation against the baseline (the policy in `eval_mode`), the learner's snapshot into the pool,
one row of `epochs.csv`, and a checkpoint.

Run directory
    league.json     the `LeagueConfig` (what `--resume` continues)
    epochs.csv      one row per epoch (`EPOCH_FIELDS`)
    pool/           the opponent pool (`league.pool`)
    checkpoints/    ckpt-eNNNN[-sSTEPS]/ (learner + optimisers + alpha + replay buffer + RNG,
                    `league.json` with counters, curriculum, RNG and the pool's state) and
                    `latest`, the name of the newest complete one.

Crash safety: a checkpoint folder is written under a temporary name and renamed, `latest` is
replaced atomically, and only then is the pool manifest written (from the state recorded in
the checkpoint); on resume the pool is restored from the checkpoint, so a kill at any moment
leaves a consistent run whose finished epochs are all there exactly once. Ctrl-C saves a
mid-epoch checkpoint first (the calls in flight are discarded). A worker that dies mid-call
loses that call's episodes (counted as `lost_calls`); Ray restarts it and the epoch goes on.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from agents.algorithms import algorithm
from checkpoints.config_json import from_json, to_json
from checkpoints.files import CheckpointError, atomic_write_json, read_json
from agents.rl.runtime import resolve_device
from agents.tsac import TerminalValue, TsacConfig
from agents.tsac.demos import DEMO_SEED_OFFSET, DemoConfig, check_demos, random_option_steps, start_from_demos
from agents.tsac.learner import LEGACY_FIELDS
from agents.hierarchical.low_level import LowLevel
from agents.tsac.option_frame import OptionFrame, option_box
from agents.tsac.policy import EVAL_MODE, ActingMode, save_policy
from league.curriculum import Curriculum, CurriculumConfig, CurriculumKind
from league.episode import EpochTotals
from league.guard import Action, Evaluation, Guard, GuardConfig, Verdict
from league.metrics import LeagueMetrics
from league.pool import BASELINE_ID, OpponentPool, PoolError, PoolState, Sampling, WinBy
from league.ray_runtime import RayAddressError, init_ray
from league.run_dir import RunDir
from league.select import keep_policy
from league.tensorboard_log import TensorBoardLog
from league.workers import EpisodeStats, LocalExecutor, OpponentSpec, RayExecutor

#: The thesis's six agent recipes: (self-learning, curriculum).
PRESETS: dict[str, tuple[bool, CurriculumKind]] = {
    "origin": (False, CurriculumKind.NONE),
    "sl-origin": (True, CurriculumKind.NONE),
    "cl-line": (False, CurriculumKind.LINE),
    "sl-cl-line": (True, CurriculumKind.LINE),
    "cl-r": (False, CurriculumKind.REWARD),
    "sl-cl-r": (True, CurriculumKind.REWARD),
    "fast": (True, CurriculumKind.NONE),
    "skills": (True, CurriculumKind.NONE),
}

#: What `league start` trains when no --preset is given: the best recipe measured here
#: (docs/experiments/beat-the-teacher.md, "The default run against the thesis's": for the same
#: budget 14 : 2 against the baseline where the thesis's settings scored 1 : 517). The
#: dataclasses' own defaults stay the thesis's (`LeagueConfig.preset`, `TsacConfig`), so a
#: config built in code is the thesis's unless it says otherwise.
DEFAULT_PRESET = "skills"

#: Recipes beyond the thesis: the settings a preset changes besides its (self-learning,
#: curriculum) entry above, league fields and, under "learner", `TsacConfig` fields (JSON
#: values). Flags given on the command line win. `fast` is the best combination measured
#: on this 2-core machine (README, "A recipe").
RECIPES: dict[str, dict] = {
    "fast": {
        "epochs": 35,
        "pretrain_epochs": 7,
        "steps_per_epoch": 10_000,
        "fixed": ["baseline", "baseline-weak", "hold"],
        "sampling": "pfsp-hard",
        "learner": {"fixed_beta": 0.5, "critic_warmup": 10_000, "actor_warmup": 10_000, "termination_warmup": 10_000,
                    "option_frame": OptionFrame.PUCK.value, "option_low": list(OptionFrame.PUCK.option_box[0]),
                    "option_high": list(OptionFrame.PUCK.option_box[1]), "terminal_value": TerminalValue.PLAY_ON.value},
        "reward": {"fault": -66.7},
    },
    # Over the baseline's motor skills, starting from its play: options are offsets from the
    # scripted baseline's own skill calls (the zero option is the baseline), its transitions
    # are mixed into every minibatch, and the actor's mean is cloned onto them (zero) so the
    # league starts at the baseline's level (docs/experiments/skills.md).
    "skills": {
        "epochs": 8,
        "pretrain_epochs": 2,
        "steps_per_epoch": 10_000,
        "fixed": ["baseline", "baseline-weak", "hold"],
        "sampling": "pfsp-hard",
        # Options are held ~20 steps (β fixed at 0.05): re-drawn every other step (β 0.5, or the
        # learned termination, which rose to 0.59 within an epoch of its start) even small
        # offsets keep a strike from lining up. A lower target entropy keeps the exploration at
        # the actor's initial spread (~0.2 of the box) instead of raising it toward the whole
        # box (measured: docs/experiments/skills.md).
        # The actor and the termination wait 20,000 steps (the critic learns the baseline's play
        # first: moved at 2,000 by an untrained critic, the mean left the baseline's play within
        # the first epoch, 1 : 10 in it).
        # The actor is held near the baseline's calls by a KL to a prior on the zero offset in
        # place of the entropy bonus, on every row (TD3+BC held only the demonstration rows: the
        # mean left the prior within 2,000 actor updates, 2 : 0 -> 0 : 14 against `baseline`,
        # issue 48). Its temperature is the multiplier that holds the KL at 0.5 nats; it starts
        # at 2, above what the critic's slopes at the zero offset need (0.6 median, 2 at p90:
        # from 0.05 the KL reached 12 nats in 1,500 updates), and stays out of the critic target
        # (values of the plain return). The guard keeps the best evaluated policy.
        "learner": {"fixed_beta": 0.05, "prior": "zero-offset", "prior_std": 0.2, "prior_kl_target": 0.5,
                    "entropy_bonus": "none", "initial_alpha": 2.0, "alpha_lr": 3e-4,
                    "critic_warmup": 2_000, "actor_warmup": 20_000,
                    "termination_warmup": 20_000, "bc_weight": 0.0,
                    "option_frame": OptionFrame.BASELINE.value, "low_level": LowLevel.SKILLS.value,
                    "option_low": list(option_box(OptionFrame.BASELINE, LowLevel.SKILLS.extra_box)[0]),
                    "option_high": list(option_box(OptionFrame.BASELINE, LowLevel.SKILLS.extra_box)[1]),
                    "terminal_value": TerminalValue.PLAY_ON.value},
        "reward": {"fault": -66.7},
        "demos": {"steps": 20_000, "bc_updates": 500},
        "eval_episodes": 24,
        "guard": {"enabled": True},
        "select_steps": 120_000,
    },
}

EPOCH_FIELDS = (
    "epoch", "env_steps", "episodes", "goals", "concedes", "faults", "hits", "violations", "eval_goals",
    "eval_concedes", "eval_faults", "eval_episodes", "eval_mode", "updates", "weight_version", "steps_per_s", "updates_per_s",
    "lost_calls", "opponents", "curriculum", "critic_loss", "alpha", "entropy", "beta_mean", "wall_s",
    "crossings", "terminations_per_episode", "reward_mean", "option_x_mean", "option_y_mean", "option_spread",
    "q_mean", "advantage_mean", "termination_loss", "actor_loss", "per_opponent",
    "eval_diff", "eval_diff_low", "eval_diff_high", "vs_start", "vs_start_low", "vs_start_high", "guard", "best_epoch",
    "prior_kl",
)
"""Per epoch: the learner's episodes (sums; beta_mean is the beta it acted with, per step),
the end-of-epoch evaluation, the pool, the update metrics (means per update) and, per
opponent, `id episodes goals:concedes faults` separated by semicolons; with the guard
(`league.guard`), the evaluation's goal difference per episode against the baseline and
against the start (paired, with their intervals), what the guard did and the best epoch. The
columns after wall_s came later: an older run's epochs.csv gains them, empty, on resume."""


GUARD_POLICY = "guard-best"
"""The best evaluated policy inside a checkpoint folder (`league.guard`)."""


class LeagueError(RuntimeError):
    """A league run cannot start or resume (the message says why)."""


@dataclass(frozen=True)
class LeagueConfig:
    run_dir: Path = Path("runs/league")
    pool_size: int = 4
    """Snapshots kept in the pool besides the baseline (thesis 4)."""
    preset: str = "sl-origin"
    epochs: int = 10
    steps_per_epoch: int = 20_000
    """Env steps per epoch (thesis 20,000)."""
    workers: int = 2
    episodes_per_call: int = 1
    """Episodes a worker plays per call (the learner consumes each call's transitions)."""
    pretrain_epochs: int = 100
    """Self-learning presets: epochs against the fixed opponents (the baseline) only before
    the pool's snapshots are drawn too (thesis: 100)."""
    sampling: Sampling = Sampling.UNIFORM
    fixed: tuple[str, ...] = (BASELINE_ID,)
    """The permanent opponents (agent names, the baseline always among them): an opponent
    ladder, e.g. ("baseline", "baseline-weak", "hold"), which PFSP sampling lets fade as the
    learner beats them."""
    win_by: WinBy = WinBy.RESULT
    """What beats an opponent in the win rates PFSP reads (`league.pool.WinBy`)."""
    win_rate_decay: float = 0.99
    win_rate_prior_games: float = 2.0
    """PFSP reads each opponent's win rate with this many pseudo-games at 0.5 added. Without
    them one lucky episode set P = 1: in the recipe over CNP-B (seed 0, the brake) the
    learner's one episode against `baseline-weak` in epoch 1, a 0:0 it won on the
    opponent's fault, gave it PFSP-hard weight 0, and it was not drawn again in 18 epochs.
    Runs from before this setting resume with 0."""
    permanent_share: float = 0.0
    """Each permanent opponent's (the baseline, the fixed ones, external copies) least share of
    the learner's draw; the rest follows `sampling`. PFSP-hard stops drawing an opponent the
    learner beats (`hold` after the first epochs), and with it the reason to keep what wins
    there: its weights can then drift off the open goal (docs/experiments/beat-the-teacher.md,
    "What an open goal needs"). 0 (thesis): none."""
    publish_every: int = 50
    """Updates between weight publications to the workers."""
    eval_episodes: int = 4
    """Evaluation episodes against the baseline at each epoch's end (0: none)."""
    eval_mode: ActingMode = EVAL_MODE
    """How the learner acts in those (`ActingMode`; default: termination sampled, mean option)."""
    guard: GuardConfig = field(default_factory=GuardConfig)
    """Guarded progress (`league.guard`): the evaluation's seeds judged against the start and
    the best epoch, the best policy kept (`run_dir/best`), a regression rolled back."""
    select_steps: int = 0
    """After the last epoch `league start` picks the run's agent on full matches: every kept epoch
    policy in a match of this many steps against the baseline (`league.select`, seed 100), the
    pick copied to `run_dir/selected`; 0: none (thesis). The guard's few episodes tell a collapse
    from the start, not a gain of a few goals in 40 minutes (120,000 steps)."""
    horizon: int = 600
    condition: str = "nominal"
    """The table the workers play (`league.conditions`: physics, randomisation; the observation's
    noise and delay on the learner's side), the evaluation included: training for it."""
    algo: str = "tsac"
    """The learner's algorithm (`agents.algorithms`)."""
    learner: TsacConfig = field(default_factory=TsacConfig)
    """The learner settings; the algorithm makes its config from them."""
    demos: DemoConfig = field(default_factory=DemoConfig)
    """The baseline's play turned into options, mixed into every minibatch and, with
    `bc_updates`, cloned into the actor before the first epoch (`agents.tsac.demos`; TSAC
    over ATACOM or the skills). The driver collects them again on resume (the same seed gives
    the same rows); the clone is not redone."""
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    """Its `kind` is set by the preset."""
    seed: int = 0
    local: bool = False
    """Run the workers in this process instead of on Ray."""
    address: str | None = None
    """A Ray cluster to join (host:port or 'auto'); None: the RAY_ADDRESS variable, else an
    embedded local Ray."""
    worker_cpus: float = 1.0
    dashboard_host: str = "127.0.0.1"
    device: str = "auto"
    """The learner's device in the driver (`agents.rl.runtime.resolve_device`): auto is CUDA
    where present; the workers act on the CPU with published copies either way."""
    torch_threads: int = 2
    """Torch threads of the learner in the driver (`league start --learner-threads`); at the
    thesis settings two make the league 1.4-1.65 x faster on 2 cores (benchmarks/league_throughput.py)."""

    def __post_init__(self) -> None:
        if self.preset not in PRESETS:
            raise ValueError(f"unknown preset {self.preset!r}; presets: {', '.join(PRESETS)}")
        for name in ("pool_size", "epochs", "steps_per_epoch", "workers", "episodes_per_call", "publish_every",
                     "horizon", "torch_threads"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name.replace('_', '-')} must be > 0, got {getattr(self, name)}")
        if self.pretrain_epochs < 0 or self.eval_episodes < 0 or self.select_steps < 0:
            raise ValueError("pretrain-epochs, eval-episodes and select-steps must be >= 0")
        if self.guard.enabled and self.eval_episodes < 2:
            raise ValueError(f"the guard judges epochs by a paired interval: it needs eval-episodes >= 2, got {self.eval_episodes}")
        if not 0.0 < self.win_rate_decay <= 1.0:
            raise ValueError(f"win_rate_decay must be in (0, 1], got {self.win_rate_decay}")
        n_permanent = len(dict.fromkeys((BASELINE_ID, *self.fixed)))
        if not 0.0 <= self.permanent_share * n_permanent <= 1.0:  # also NaN
            raise ValueError(f"permanent_share x the permanent opponents must be in [0, 1], got {self.permanent_share} "
                             f"for {n_permanent}")
        if not 0.0 <= self.win_rate_prior_games < float("inf"):
            raise ValueError(f"win_rate_prior_games must be finite and >= 0, got {self.win_rate_prior_games}")
        algorithm(self.algo)  # an unknown algorithm is a ValueError here
        from league.conditions import condition

        condition(self.condition)  # an unknown condition too
        resolve_device(self.device)  # an unknown or absent device too
        check_demos(self.demos, self.algo, self.learner)
        if BASELINE_ID not in self.fixed:
            raise ValueError(f"fixed opponents must include {BASELINE_ID!r}, got {list(self.fixed)}")
        from league.pool import check_fixed

        for name in self.fixed:
            check_fixed(name)  # an unknown agent names the known ones; a path must hold a policy

    @property
    def self_learning(self) -> bool:
        return PRESETS[self.preset][0]

    def curriculum_config(self) -> CurriculumConfig:
        return replace(self.curriculum, kind=PRESETS[self.preset][1])

    def to_json(self) -> dict:
        return to_json(self)

    @classmethod
    def from_json(cls, obj: dict) -> LeagueConfig:
        try:
            return from_json(cls, obj, missing={"learner": LEGACY_FIELDS, "win_rate_prior_games": 0.0})
        except ValueError as exc:
            raise LeagueError(f"league.json holds an invalid league config ({exc})") from None


def start_ray(config: LeagueConfig) -> str | None:
    """Join the cluster at `config.address` (or RAY_ADDRESS), else start an embedded local
    Ray with its dashboard on `dashboard_host`; returns the dashboard URL (None when local)."""
    if config.local:
        return None
    try:
        return init_ray(config.address, dashboard_host=config.dashboard_host)
    except RayAddressError as exc:
        raise LeagueError(str(exc)) from None


class League:
    def __init__(self, config: LeagueConfig, resume: bool = False, log=None) -> None:
        from agents.rl.runtime import configure_torch

        self.config = config
        self.algorithm = algorithm(config.algo)
        self.log = log or logging.getLogger(__name__).info  # the CLI passes print
        self.run_dir = Path(config.run_dir)
        self.run_folder = RunDir(self.run_dir, "league.json", what="league run")
        self.checkpoints = self.run_folder.checkpoints
        configure_torch(config.torch_threads)
        self.device = resolve_device(config.device)
        if resume:
            self._restore()
        else:
            try:
                self.run_folder.create(config.to_json())
            except FileExistsError as exc:
                raise LeagueError(str(exc)) from None
            self.pool = OpponentPool.create(self.run_dir / "pool", config.pool_size, config.fixed)
            self.learner = self.algorithm.new_learner(self.algorithm.make_config(config.learner), config.seed, self.device)
            self.rng = np.random.default_rng(config.seed)
            self.curriculum = Curriculum(config.curriculum_config())
            self.epoch = 0
            self.epoch_steps = 0
            self.version = 0
            self.totals = EpochTotals()
            self.guard: Guard | None = None
            """Set by the start's evaluation (`run`) when the guard is on."""
        self.epoch_log = self.run_folder.log("epochs.csv", EPOCH_FIELDS, keep_rows=self.epoch if resume else None)
        self.scalars = TensorBoardLog(self.run_dir, purge_step=self.learner.steps_seen + 1 if resume else None)
        self.bc_loss: tuple[float, float] | None = None
        """(first, last) behaviour-cloning loss of a new run with `demos.bc_updates`."""
        if config.demos.steps:
            self.bc_loss = self._start_from_demos(clone=not resume)
        self.executor = None
        self.metrics = self._make_metrics()
        self.worker_version: list[int] = []
        self.last_worker: int | None = None
        """The worker whose result was handled last (its next call is in flight)."""

    def _make_metrics(self) -> LeagueMetrics | None:
        """Ray metrics of this driver when it runs on Ray (none for in-process workers)."""
        import ray

        return None if self.config.local or not ray.is_initialized() else LeagueMetrics()

    # ------------------------------------------------------------------ state
    def _restore(self) -> None:
        try:
            folder = self.run_folder.latest()
        except CheckpointError as exc:
            raise LeagueError(str(exc)) from None
        try:
            state = read_json(folder / "league.json")
            self.learner = self.algorithm.load_learner(folder, self.device)
            pool_state = PoolState.from_json(state["pool"], str(folder / "league.json"))
            self.rng = np.random.default_rng()
            self.rng.bit_generator.state = state["rng"]
            self.curriculum = Curriculum(self.config.curriculum_config(), state["curriculum"])
            self.epoch, self.epoch_steps = int(state["epoch"]), int(state["epoch_steps"])
            self.version = int(state["version"])
            self.totals = EpochTotals(state["totals"])
            self.guard = self._restore_guard(folder, state.get("guard"))
        except (CheckpointError, KeyError, TypeError, ValueError) as exc:
            raise LeagueError(f"cannot resume from {folder}: {exc}") from None
        # The pool as the checkpoint recorded it (a later, unrecorded snapshot is dropped).
        self.pool = OpponentPool(self.run_dir / "pool", pool_state)
        try:
            self.pool.verify()
        except PoolError as exc:
            raise LeagueError(f"cannot resume: {exc}") from None
        self.pool.commit(pool_state)

    def _restore_guard(self, folder: Path, state: dict | None) -> Guard | None:
        if state is None:  # the guard off, or killed before the start's evaluation
            return None
        from checkpoints.files import load_tensors

        meta = read_json(folder / GUARD_POLICY / "policy.json")
        tensors = load_tensors(folder / GUARD_POLICY / meta["policy"]["file"], meta["policy"]["sha256"])
        return Guard.from_state(self.config.guard, state, tensors)

    def save_checkpoint(self, pool_state: PoolState | None = None) -> Path:
        """Checkpoint (which points `latest` at it), then write the pool manifest."""
        pool_state = pool_state or self.pool.state
        mid = f"-s{self.epoch_steps:08d}" if self.epoch_steps else ""

        guard = self.guard

        def fill(folder: Path) -> None:
            self.learner.save(folder)
            if guard is not None:  # the best policy travels with the checkpoint that names it
                save_policy(folder / GUARD_POLICY, self.learner.config, guard.best_policy, self.learner.kind)
            atomic_write_json(folder / "league.json", {
                "epoch": self.epoch, "epoch_steps": self.epoch_steps, "version": self.version,
                "rng": self.rng.bit_generator.state, "curriculum": self.curriculum.state(),
                "pool": pool_state.to_json(), "totals": self.totals.s,
                **({"guard": guard.state()} if guard is not None else {}),
            })

        final = self.run_folder.checkpoint(f"ckpt-e{self.epoch:04d}{mid}", fill)
        self.pool.commit(pool_state)
        if guard is not None:
            self._export_best(final)
        return final

    def _export_best(self, checkpoint: Path) -> None:
        """`run_dir/best`: the best evaluated policy as an agent (`league play runs/X/best`),
        copied from the checkpoint that records it (so a kill between the two is repaired by
        the next checkpoint or the resume)."""
        import shutil

        from checkpoints.files import commit_checkpoint

        commit_checkpoint(self.run_dir / "best", f"ckpt-e{self.guard.best_epoch:04d}",
                          lambda folder: shutil.copytree(checkpoint / GUARD_POLICY, folder, dirs_exist_ok=True), keep=1)

    # ------------------------------------------------------------------ workers
    def _start_workers(self) -> None:
        cfg = self.config
        learner_json = self.algorithm.config_to_json(self.learner.config)
        if cfg.local:
            self.executor = LocalExecutor(cfg.workers, learner_json, cfg.horizon, kind=cfg.algo,
                                          condition=cfg.condition)
        else:
            self.executor = RayExecutor(cfg.workers, learner_json, cfg.horizon, run_name=self.run_dir.name,
                                        cpus=cfg.worker_cpus, kind=cfg.algo, condition=cfg.condition)
        self.worker_version = [-1] * cfg.workers
        self._publish()

    def _publish(self) -> None:
        self._weights = {k: v.clone() for k, v in self.learner.policy_tensors().items()}
        self._weights_ref = self.executor.put(self._weights)

    def _candidates(self) -> list:
        fixed = [e for e in self.pool.entries if e.kind != "snapshot"]
        if self.config.self_learning and self.epoch >= self.config.pretrain_epochs:
            return list(self.pool.entries)
        return fixed

    def _spec(self, entry) -> OpponentSpec:
        path = self.pool.agent_path(entry)
        return OpponentSpec(entry.id, None if path is None else str(path.resolve()))

    def _start_from_demos(self, clone: bool) -> tuple[float, float] | None:
        """The baseline plays the learner's side of the league's game against the baseline."""
        from agents.registry import make_agent
        from envs.parallel_env import EnvConfig
        from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig

        env = EnvConfig(horizon=self.config.horizon, reward=self.config.curriculum.base_reward,
                        opponent_ee_in_obs=self.learner.config.observes_opponent_ee)
        task_env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME, env=env), make_agent(BASELINE_ID))
        self.log(f"demonstrations: {self.config.demos.steps} steps of the baseline's play")
        return start_from_demos(self.learner, self.config.demos, task_env, self.config.seed + DEMO_SEED_OFFSET, clone)

    @property
    def random_option_steps(self) -> int:
        return random_option_steps(self.config.demos, self.learner.config.random_option_steps)

    def _submit(self, worker: int, learn: bool = True, eval_indices: range | None = None) -> None:
        cfg = self.config
        if learn:
            candidates = self._candidates()
            plan = [(self._spec(self.pool.sample(self.rng, cfg.sampling, candidates, cfg.win_rate_prior_games,
                                                         cfg.permanent_share)),
                     int(self.rng.integers(2**31)))
                    for _ in range(cfg.episodes_per_call)]
        else:
            plan = [(OpponentSpec(BASELINE_ID), 10_000 + i) for i in eval_indices]
        stale = self.worker_version[worker] != self.version
        self.executor.submit(worker, plan=plan, reward=self.curriculum.reward_config(), version=self.version,
                             weights=self._weights_ref if stale else None,
                             random_options=self.learner.steps_seen < self.random_option_steps,
                             learn=learn, eval_mode=cfg.eval_mode.value)

    # ------------------------------------------------------------------ loop
    def run(self, progress=None) -> list[dict]:
        """Play until `config.epochs` epochs are done; returns the epoch rows."""
        cfg = self.config
        self._start_workers()
        try:
            if cfg.guard.enabled and self.guard is None:
                self._evaluate_start()
            while self.epoch < cfg.epochs:
                self._play_epoch(progress)
                self._end_epoch()
        except KeyboardInterrupt:
            self.totals.add_updates(self.learner.drain_metrics())  # updates cut short in a result's loop
            self.save_checkpoint()
            raise
        finally:
            self.executor.shutdown()
            self.scalars.close()
        return self.epoch_log.rows()

    def _play_epoch(self, progress) -> None:
        cfg = self.config
        start = time.perf_counter()
        for w in range(cfg.workers):
            if self.epoch_steps < cfg.steps_per_epoch:
                self._submit(w)
        try:
            self._drain(progress)
        finally:  # also when interrupted: a resumed epoch's rates count its whole wall time
            self.totals.s["wall_s"] += time.perf_counter() - start

    def _drain(self, progress) -> None:
        cfg = self.config
        while self.executor.in_flight():
            worker, result = self.executor.wait_one()
            if result is None:  # the actor died: its episodes are lost, Ray restarts it
                self.totals.s["lost_calls"] += 1
                self.worker_version[worker] = -1
                if self.metrics is not None:
                    self.metrics.lost_call()
            else:
                self.worker_version[worker] = result.version
            # The worker's next call goes out before this result is learned from, so that it
            # plays (with weights one publication older) while the learner updates.
            steps_in_flight = (0 if result is None or result.batch is None else result.batch.obs.shape[0])
            if self.epoch_steps + steps_in_flight < cfg.steps_per_epoch:
                self._submit(worker)
            if result is not None:
                self._consume(result)
            self.last_worker = worker
            if self.metrics is not None:
                self.metrics.update(self)
            if progress is not None:
                progress(self)

    def _consume(self, result) -> None:
        cfg = self.config
        if result.batch is not None:
            n = result.batch.obs.shape[0]
            self.learner.add_batch(result.batch)
            self.epoch_steps += n
            due = self.learner.due_updates()
            for _ in range(due):
                self.learner.update_async()
                if self.learner.updates % cfg.publish_every == 0:
                    self.version += 1
                    self._publish()
            if due:
                self.totals.add_updates(self.learner.drain_metrics())
        for ep in result.episodes:
            self.totals.add_episode(ep.row, opponent=ep.opponent)
            self.pool.record(ep.opponent, ep.score(cfg.win_by), cfg.win_rate_decay)
            self.curriculum.record(ep.crossed)
            if self.metrics is not None:
                self.metrics.episode(ep.opponent, ep.row)

    def _evaluate(self) -> list[EpisodeStats]:
        """The evaluation episodes against the baseline, the same seeds every epoch (in seed
        order), shared out among the workers; a call lost with its worker is played again."""
        n, workers = self.config.eval_episodes, self.config.workers
        if n == 0:
            return []
        shares = {w: range(n)[w::workers] for w in range(min(workers, n))}
        done: dict[int, list[EpisodeStats]] = {}
        for w, share in shares.items():
            self._submit(w, learn=False, eval_indices=share)
        while self.executor.in_flight():
            worker, result = self.executor.wait_one()
            if result is None:
                self.worker_version[worker] = -1
                self._submit(worker, learn=False, eval_indices=shares[worker])
            else:
                self.worker_version[worker] = result.version
                done[worker] = result.episodes
        by_index = {i: ep for w, share in shares.items() for i, ep in zip(share, done[w])}
        return [by_index[i] for i in range(n)]

    def _evaluate_start(self) -> None:
        """The guard's reference: the policy the league starts from (the clone of the
        demonstrations, or the initial actor), on the evaluation's seeds; checkpointed."""
        start = Evaluation.of(self._evaluate())
        self.guard = Guard(self.config.guard, start, best_policy=self.learner.policy_tensors())
        self.save_checkpoint()
        self.log(f"guard: the start against {BASELINE_ID}, {len(start.diffs)} episodes, goal difference "
                 f"{sum(start.diffs):+.0f}, faults {sum(start.faults):.0f}")

    def _guard(self, evaluation: list[EpisodeStats]) -> Verdict | None:
        """Judge the epoch; after a regression put the best policy back into the learner."""
        if self.guard is None:
            return None
        verdict = self.guard.judge(self.epoch, Evaluation.of(evaluation), self.learner.policy_tensors())
        if verdict.action is Action.ROLLBACK:
            self.learner.restore_policy(self.guard.best_policy)
            self.version += 1
            self._publish()
        return verdict

    def _end_epoch(self) -> None:
        evaluation = self._evaluate()
        self.epoch += 1
        learner = self.learner
        new_pool, evicted = self.pool.with_snapshot(
            self.epoch, lambda folder: save_policy(folder, learner.config, learner.policy_tensors(), learner.kind))
        snapshot = next(e for e in new_pool.entries if e.kind == "snapshot" and e.epoch == self.epoch)
        keep_policy(self.run_dir, self.epoch, self.pool.folder / snapshot.path)  # for `league select`
        verdict = self._guard(evaluation)
        row = epoch_row(self.totals, self.epoch, learner, self.version, evaluation,
                        opponents=";".join(e.id for e in new_pool.entries), curriculum=self.curriculum.describe(),
                        eval_mode=self.config.eval_mode.value, verdict=verdict,
                        best_epoch=None if self.guard is None else self.guard.best_epoch)
        self.epoch_log.append(row)
        self.epoch_steps = 0
        self.totals = EpochTotals()
        self._log_scalars(row, new_pool)  # before the checkpoint: a resume re-logs from there
        self.save_checkpoint(new_pool)
        if self.metrics is not None:
            self.metrics.update(self, force=True)
        self.log(f"epoch {row['epoch']}: {row['episodes']} episodes, goals {row['goals']}:{row['concedes']}, "
                 f"vs baseline (eval, {row['eval_mode']}) {row['eval_goals']}:{row['eval_concedes']}, "
                 f"{row['steps_per_s']:.1f} steps/s, {row['updates_per_s']:.1f} updates/s, β {row['beta_mean']:.3g}, "
                 f"pool {row['opponents']}"
                 + (f", evicted {', '.join(e.id for e in evicted)}" if evicted else "")
                 + (f"; guard {verdict.action.value} (vs best {verdict.vs_best}, vs start {verdict.vs_start} goals/episode; "
                    f"best epoch {self.guard.best_epoch})" if verdict is not None else ""))

    def _log_scalars(self, row: dict, pool: PoolState) -> None:
        """The epoch's row, each pool entry's P(win) and the β of the epoch's replay rows."""
        win = {f"vs/{e.id}/win_probability": self.pool.win_rate(e.id) for e in pool.entries}
        self.scalars.epoch(row, self.learner, self.config.steps_per_epoch, win)


def epoch_row(totals: EpochTotals, epoch: int, learner, version: int, evaluation: list[EpisodeStats],
              opponents: str, curriculum: str, eval_mode: str, verdict: Verdict | None = None,
              best_epoch: int | None = None) -> dict:
    """The league's `EPOCH_FIELDS` row: the epoch's totals, its evaluation, the guard's verdict
    (blank without the guard) and the pool."""
    summary = totals.summary()
    guard = dict.fromkeys(("eval_diff", "eval_diff_low", "eval_diff_high", "vs_start", "vs_start_low", "vs_start_high",
                           "guard", "best_epoch"), "")
    if verdict is not None:
        guard = {"eval_diff": verdict.vs_teacher.mean, "eval_diff_low": verdict.vs_teacher.low,
                 "eval_diff_high": verdict.vs_teacher.high, "vs_start": verdict.vs_start.mean,
                 "vs_start_low": verdict.vs_start.low, "vs_start_high": verdict.vs_start.high,
                 "guard": verdict.action.value, "best_epoch": best_epoch}
    return {
        **guard,
        **{k: summary[k] for k in EPOCH_FIELDS if k in summary}, "epoch": epoch, "env_steps": learner.steps_seen,
        "eval_goals": sum(e.goals for e in evaluation), "eval_concedes": sum(e.concedes for e in evaluation),
        "eval_faults": sum(e.faults for e in evaluation), "eval_episodes": len(evaluation), "eval_mode": eval_mode,
        "weight_version": version, "opponents": opponents, "curriculum": curriculum,
    }


def resume_league_config(run_dir: Path, epochs: int | None = None, address: str | None = None,
                         local: bool | None = None) -> LeagueConfig:
    path = Path(run_dir) / "league.json"
    if not path.is_file():
        raise LeagueError(f"{run_dir} holds no league run (no league.json)")
    try:
        config = LeagueConfig.from_json(read_json(path))
    except CheckpointError as exc:
        raise LeagueError(str(exc)) from None
    config = replace(config, run_dir=Path(run_dir), address=address)
    if epochs is not None:
        config = replace(config, epochs=epochs)
    if local is not None:
        config = replace(config, local=local)
    return config
