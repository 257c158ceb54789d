"""Single-process training of a learned agent on a task against a fixed opponent.

    Trainer(TrainConfig(task=Task.HIT, opponent="hold", steps=30_000, run_dir=Path("runs/x"))).run()

Each env step: the learned agent (TSAC over ATACOM, or flat SAC) acts, the task env steps,
the transition (s, w_prev, w, r, s', done) goes into the learner's replay buffer and the
learner takes the updates its update-to-data ratio owes. Every episode is seeded from the
run's generator, so a run is reproducible from its seed.

Run directory
    run.json        the `TrainConfig` (how `--resume` knows what to continue)
    episodes.csv    one row per episode (`EPISODE_FIELDS`)
    epochs.csv      one row per epoch of `epoch_steps` env steps (`EPOCH_FIELDS`)
    checkpoints/    ckpt-<env steps>/ folders (learner, optimisers, alpha, replay buffer,
                    RNG states, counters; safetensors + JSON) and `latest`, the name of the
                    newest complete one; the two newest are kept.

Checkpoints are taken at episode ends (epoch ends and the end of the run), where the whole
state is in memory, so resuming from one continues exactly as the uninterrupted run would
have. A checkpoint folder is written under a temporary name and renamed into place, and
`latest` is replaced atomically after it: a kill at any moment leaves the previous complete
checkpoint. The CSVs are appended row by row (flushed, fsynced); on resume rows written
after the checkpoint are dropped, so no episode is counted twice. Ctrl-C (KeyboardInterrupt)
saves a checkpoint at the point reached; the episode in progress is cut short (its steps are
kept in the replay buffer) and the next run starts a new episode.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from agents.algorithms import algorithm
from checkpoints.config_json import from_json, to_json
from agents.registry import make_agent
from agents.rl.nstep import NStep
from agents.rl.runtime import resolve_device
from checkpoints.files import CheckpointError, atomic_write_json, read_json
from agents.tsac import TsacConfig
from agents.tsac.demos import DEMO_SEED_OFFSET, DemoConfig, check_demos, random_option_steps, start_from_demos
from agents.tsac.learner import LEGACY_FIELDS
from envs.parallel_env import EnvConfig
from envs.rewards import REWARD_TERMS, RewardConfig
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
from league.csv_log import fmt
from league.episode import EPISODE_FIELDS, UPDATE_FIELDS, EpochTotals, episode_row, play_episode
from league.run_dir import RunDir
from league.tensorboard_log import TensorBoardLog


POLICY_REFRESH_UPDATES = 50
"""A learner on an accelerator publishes its policy to the acting copy every this many
updates (the league's `publish_every`): a copy per update would sync the device each step."""


@dataclass(frozen=True)
class TrainConfig:
    run_dir: Path
    task: Task = Task.HIT
    opponent: str = "baseline"
    """A registered agent name (`agents.registry`)."""
    algo: str = "tsac"
    """A registered algorithm (`agents.algorithms`): 'tsac' (TSAC options over ATACOM) or
    'sac' (flat SAC over joint-velocity directions through ATACOM, thesis Fig. 4.5)."""
    steps: int = 100_000
    """Env steps to train; the episode in progress at that count is finished."""
    seed: int = 0
    epoch_steps: int = 20_000
    """Env steps per epoch: one epochs.csv row and one checkpoint each (thesis: 20,000)."""
    learner: TsacConfig = field(default_factory=TsacConfig)
    """The learner settings; the algorithm makes its config from them (flat SAC applies its
    own on top)."""
    torch_threads: int = 2
    device: str = "auto"
    """The learner's device (`agents.rl.runtime.resolve_device`): auto is CUDA where present."""
    demos: DemoConfig = field(default_factory=DemoConfig)
    """Demonstrations mixed into every minibatch (`agents.tsac.demos`; TSAC only): the
    demonstrator's play of this task against this opponent, collected at the start (and
    again, identically, on resume)."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """The learner's reward (the thesis's unless a term is reweighted, e.g. `fault`)."""
    success_window: int = 50
    """Episodes in the running success rate of the progress bar."""

    def __post_init__(self) -> None:
        if self.steps <= 0:
            raise ValueError(f"steps must be > 0, got {self.steps}")
        if self.epoch_steps <= 0:
            raise ValueError(f"epoch_steps must be > 0, got {self.epoch_steps}")
        if self.torch_threads <= 0:
            raise ValueError(f"torch_threads must be > 0, got {self.torch_threads}")
        self.algorithm()  # an unknown algorithm is a ValueError here
        resolve_device(self.device)  # an unknown or absent device too
        check_demos(self.demos, self.algo, self.learner)

    def algorithm(self):
        return algorithm(self.algo)

    def learner_config(self):
        return self.algorithm().make_config(self.learner)

    def to_json(self) -> dict:
        return to_json(self)

    @classmethod
    def from_json(cls, obj: dict) -> TrainConfig:
        try:
            return from_json(cls, obj, missing={"learner": LEGACY_FIELDS})
        except ValueError as exc:
            raise CheckpointError(f"run.json holds an invalid training config ({exc})") from None


EPOCH_FIELDS = (
    "epoch", "env_steps", "episodes", "reward_mean", *(f"reward_{t}" for t in REWARD_TERMS), "success_rate",
    "goals", "concedes", "faults", "hits", "crossings", "violations", "terminations_per_episode", "beta_mean",
    "option_x_mean", "option_y_mean", "option_spread", "updates", *UPDATE_FIELDS, "steps_per_s",
    "updates_per_s", "wall_s",
)
"""Per epoch (`EpochTotals.summary`): sums of the episode counts, means of the rest (reward
terms per episode, options per step, update metrics per update)."""


class Trainer:
    def __init__(self, config: TrainConfig, resume: bool = False) -> None:
        from agents.rl.runtime import configure_torch

        self.config = config
        configure_torch(config.torch_threads)
        self.device = resolve_device(config.device)
        run_dir = Path(config.run_dir)
        self.run_folder = RunDir(run_dir, "run.json")
        self.checkpoints = self.run_folder.checkpoints
        self.opponent = make_agent(config.opponent)  # an unknown name fails here, before anything is written
        if resume:
            self._restore(run_dir)
        else:
            self.run_folder.create(config.to_json())
            self.learner = config.algorithm().new_learner(config.learner_config(), config.seed, self.device)
            self.rng = np.random.default_rng(config.seed)
            self.env_steps = self.episodes = self.epoch = 0
            self.next_server = "home"
            self.totals = EpochTotals()
        self.episode_log = self.run_folder.log("episodes.csv", EPISODE_FIELDS, keep_rows=self.episodes if resume else None)
        self.epoch_log = self.run_folder.log("epochs.csv", EPOCH_FIELDS, keep_rows=self.epoch if resume else None)
        self.scalars = TensorBoardLog(run_dir, purge_step=self.env_steps + 1 if resume else None)
        env = EnvConfig(reward=config.reward, opponent_ee_in_obs=self.learner.config.observes_opponent_ee)
        task = TaskConfig(task=config.task, env=env)
        self.env = AirHockeyTaskEnv(task, self.opponent)
        self.bc_loss: tuple[float, float] | None = None
        """(first, last) behaviour-cloning loss of a new run with `demos.bc_updates`."""
        if config.demos.steps:  # a resumed run's actor is already past its cloning
            self.bc_loss = start_from_demos(self.learner, config.demos, AirHockeyTaskEnv(task, make_agent(config.opponent)),
                                            config.seed + DEMO_SEED_OFFSET, clone=not resume)
        self.agent = self._make_agent()
        self.recent_success: deque[bool] = deque(maxlen=config.success_window)

    # ------------------------------------------------------------------ setup
    def _make_agent(self):
        acting = self.config.algorithm().acting(self.learner.config, learner=self.learner, name=self.config.algo)
        self.policy = acting.policy
        # On the CPU the policy acts on the learner's own networks; elsewhere on copies.
        self._refresh_policy = None if self.learner.device.type == "cpu" else lambda: acting.load(self.learner.policy_tensors())
        if self._refresh_policy is not None:
            self._refresh_policy()
        return acting.agent

    @property
    def random_option_steps(self) -> int:
        return random_option_steps(self.config.demos, self.learner.config.random_option_steps)

    def _restore(self, run_dir: Path) -> None:
        folder = self.run_folder.latest()
        self.learner = self.config.algorithm().load_learner(folder, self.device)
        state = read_json(folder / "trainer.json")
        try:
            self.rng = np.random.default_rng()
            self.rng.bit_generator.state = state["rng"]
            self.env_steps, self.episodes, self.epoch = int(state["env_steps"]), int(state["episodes"]), int(state["epoch"])
            self.next_server = state["next_server"]
            self.totals = EpochTotals(state["epoch_totals"])
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(f"{folder / 'trainer.json'} is invalid ({exc})") from None

    # ------------------------------------------------------------------ loop
    def run(self, progress: bool = True) -> dict:
        """Train up to `config.steps` env steps (finishing the last episode); returns the
        last epoch row (or the running totals if no epoch completed)."""
        from tqdm import tqdm

        cfg = self.config
        bar = tqdm(total=cfg.steps, initial=min(self.env_steps, cfg.steps), unit="step", disable=not progress,
                   dynamic_ncols=True, mininterval=1.0, desc=f"{cfg.algo} {cfg.task.value}")
        try:
            while self.env_steps < cfg.steps:
                row = self._episode(bar)
                self.recent_success.append(bool(row["success"]))
                if progress:
                    bar.set_postfix(ep=self.episodes, success=f"{np.mean(self.recent_success):.2f}",
                                    reward=f"{row['reward']:.1f}", upd=self.learner.updates, refresh=False)
                epoch_end = self.env_steps >= (self.epoch + 1) * cfg.epoch_steps
                if epoch_end:
                    row = self.epoch_row(self.epoch + 1)
                    self.epoch_log.append(row)
                    self.scalars.epoch(row, self.learner, cfg.epoch_steps)
                    self.epoch += 1
                    self.totals = EpochTotals()
                if epoch_end or self.env_steps >= cfg.steps:
                    self.save_checkpoint()
        except KeyboardInterrupt:
            self.totals.add_updates(self.learner.drain_metrics())  # the cut episode's updates
            self.save_checkpoint()
            raise
        finally:
            bar.close()
            self.scalars.close()
        rows = self.epoch_log.rows()
        return rows[-1] if rows else self.epoch_row(self.epoch)

    def epoch_row(self, epoch: int) -> dict:
        summary = self.totals.summary()
        return {**{k: summary[k] for k in EPOCH_FIELDS if k in summary}, "epoch": epoch, "env_steps": self.env_steps}

    def _episode(self, bar) -> dict:
        cfg = self.config
        seed = int(self.rng.integers(2**31))
        options = {"server": self.next_server} if cfg.task is Task.GAME else None
        random_steps = self.random_option_steps

        def before_act() -> None:
            self.policy.random_options = self.learner.steps_seen < random_steps

        n_step = NStep(self.learner.config.n_step, self.learner.config.gamma)

        def add(rows) -> None:
            for row in rows:
                self.learner.add(*row)
            due = self.learner.due_updates()
            for _ in range(due):
                self.learner.update_async()
                if self._refresh_policy is not None and self.learner.updates % POLICY_REFRESH_UPDATES == 0:
                    self._refresh_policy()

        def learn(obs, choice, reward, next_obs, terminated) -> None:
            add(n_step.push(obs, choice.option_prev, choice.option, reward, next_obs, terminated))
            self.env_steps += 1
            if self.env_steps <= cfg.steps:
                bar.update(1)

        start = time.perf_counter()
        tally = play_episode(self.env, self.agent, seed, options, learn, before_act)
        add(n_step.end_episode())  # rows cut at a truncation (a termination has flushed them)
        self.totals.add_updates(self.learner.drain_metrics())
        self.next_server = self.env.env.next_server
        self.episodes += 1
        row = episode_row(tally, self.episodes, self.env_steps)
        self.totals.add_episode(row)
        self.totals.s["wall_s"] += time.perf_counter() - start
        self.episode_log.append(row)
        self.scalars.row(row, "episode")
        return row

    # ------------------------------------------------------------------ checkpoints
    def save_checkpoint(self) -> Path:
        def fill(folder: Path) -> None:
            self.learner.save(folder)
            atomic_write_json(folder / "trainer.json", {
                "env_steps": self.env_steps, "episodes": self.episodes, "epoch": self.epoch,
                "rng": self.rng.bit_generator.state, "next_server": self.next_server, "epoch_totals": self.totals.s,
            })

        return self.run_folder.checkpoint(f"ckpt-{self.env_steps:09d}", fill)


def resume_config(run_dir: Path, steps: int | None = None) -> TrainConfig:
    """The config of the run in `run_dir`, with a new step total if given."""
    config = TrainConfig.from_json(read_json(Path(run_dir) / "run.json"))
    config = replace(config, run_dir=Path(run_dir))
    return replace(config, steps=steps) if steps is not None else config


def summary_line(row: dict) -> str:
    keys = ("epoch", "env_steps", "episodes", "success_rate", "reward_mean", "goals", "concedes", "faults", "alpha",
            "entropy", "beta_mean", "steps_per_s", "updates_per_s")
    return "  ".join(f"{k}={fmt(row[k]) if not isinstance(row[k], str) else row[k]}" for k in keys if k in row)
