"""Match workers: each owns a game env and plays the learner's current policy (home side)
against opponents from the pool, returning the learner's transitions and per-episode stats.

`MatchWorker` is plain Python; `RayExecutor` runs copies of it as named Ray actors
(`league-<run>-worker-<i>`, visible on the Ray dashboard, restarted by Ray whenever their
process dies; the call in flight is lost and counted), `LocalExecutor` in-process
(`--local`, for debugging and fast tests). Weights travel as a dict of tensors with a
version number; a worker loads them only when the version changes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import torch

from agents.rl.nstep import NStep, rows_to_batch
from agents.rl.replay import Batch
from agents.tsac.policy import EVAL_MODE, ActingMode
from league.episode import episode_row, play_episode
from league.pool import WinBy, episode_score
from envs.rewards import RewardConfig


@dataclass(frozen=True)
class OpponentSpec:
    id: str
    """Pool entry id; for the built-in baseline its agent name."""
    path: str | None = None
    """Snapshot folder (absolute), None for a built-in agent."""


@dataclass(frozen=True)
class EpisodeStats:
    """One of the learner's episodes as a worker reports it: its row plus what the row does
    not hold."""

    opponent: str
    row: dict
    """The episode's row (`league.episode.episode_row`), which the epoch totals add up."""
    opponent_faults: int
    crossed: bool
    """The curriculum's success signal: the learner's puck crossed the line this episode."""

    @property
    def goals(self) -> int:
        return self.row["goals"]

    @property
    def concedes(self) -> int:
        return self.row["concedes"]

    @property
    def faults(self) -> int:
        return self.row["faults"]

    def score(self, win_by: WinBy) -> float:
        """For the win-rate table (`league.pool.episode_score`)."""
        return episode_score(self.goals, self.concedes, self.faults, self.opponent_faults, win_by)


class WorkerResult(NamedTuple):
    worker: int
    batch: Batch | None
    """The learner's transitions (None for an evaluation call)."""
    episodes: list[EpisodeStats]
    version: int
    wall_s: float


class MatchWorker:
    def __init__(self, index: int, learner_config: dict, horizon: int = 600, kind: str = "tsac",
                 condition: str = "nominal") -> None:
        from agents.algorithms import algorithm
        from envs.parallel_env import EnvConfig
        from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
        from league.conditions import condition as named_condition

        torch.set_num_threads(1)
        self.index = index
        algo = algorithm(kind)  # the learner's algorithm builds the acting agent
        self.config = algo.config_from_json(learner_config)
        self._acting = algo.acting(self.config, name="learner")
        self.policy, self.agent = self._acting.policy, self._acting.agent
        env = EnvConfig(horizon=horizon, opponent_ee_in_obs=self.config.observes_opponent_ee)
        # The table under `condition`; its noise and delay on the learner's side (home) only.
        env = named_condition(condition).env_config(env, ("home",))
        self.env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME, env=env), opponent=None)
        self.version = -1
        self._opponents: dict[str, object] = {}

    def ping(self) -> int:
        return self.index

    def node_id(self) -> str:
        import ray

        return ray.get_runtime_context().get_node_id()

    def set_weights(self, version: int, tensors: dict[str, torch.Tensor]) -> None:
        self._acting.load(tensors)
        self.version = version

    def _opponent(self, spec: OpponentSpec):
        if spec.id not in self._opponents:
            from agents.learned import load_learned_agent
            from agents.registry import make_agent

            self._opponents[spec.id] = (make_agent(spec.id) if spec.path is None
                                        else load_learned_agent(Path(spec.path), mode=ActingMode.SAMPLE, name=spec.id))
        return self._opponents[spec.id]

    def play(self, plan: list[tuple[OpponentSpec, int]], reward: RewardConfig, version: int,
             weights: dict[str, torch.Tensor] | None = None, random_options: bool = False,
             learn: bool = True, eval_mode: str = EVAL_MODE.value) -> WorkerResult:
        """Play one episode per (opponent, seed) of `plan`; `learn=False` is an evaluation:
        the policy acts in `eval_mode` (an `ActingMode` value), no transitions returned.
        Pool snapshots play as they were trained (`ActingMode.SAMPLE`)."""
        start = time.perf_counter()
        if weights is not None and version != self.version:
            self.set_weights(version, weights)
        self.policy.mode = ActingMode.SAMPLE if learn else ActingMode(eval_mode)
        self.policy.random_options = random_options and learn
        self.env.env.set_reward_config("home", reward)
        rows: list[Batch] = []
        n_step = NStep(self.config.n_step, self.config.gamma)

        def collect(obs, choice, r, next_obs, terminated) -> None:
            rows.extend(n_step.push(obs, choice.option_prev, choice.option, r, next_obs, terminated))

        stats = []
        for spec, seed in plan:
            self.env.opponent = self._opponent(spec)
            t = play_episode(self.env, self.agent, seed, {"server": "home" if seed % 2 == 0 else "away"},
                             collect if learn else None)
            rows.extend(n_step.end_episode())
            stats.append(EpisodeStats(opponent=spec.id, row=episode_row(t), opponent_faults=t.opponent_faults,
                                      crossed=t.line_crossed))
        batch = None
        if learn and rows:
            batch = rows_to_batch(rows)
        return WorkerResult(self.index, batch, stats, self.version, time.perf_counter() - start)


class LocalExecutor:
    """Workers in this process, called one at a time (deterministic, easy to debug)."""

    def __init__(self, n_workers: int, learner_config: dict, horizon: int, kind: str = "tsac",
                 condition: str = "nominal") -> None:
        self.workers = [MatchWorker(i, learner_config, horizon, kind, condition) for i in range(n_workers)]
        self._pending: list[tuple[int, dict]] = []
        self.failures = 0

    def submit(self, worker: int, **kwargs) -> None:
        self._pending.append((worker, kwargs))

    def in_flight(self) -> set[int]:
        return {w for w, _ in self._pending}

    def wait_one(self) -> tuple[int, WorkerResult | None]:
        worker, kwargs = self._pending.pop(0)
        return worker, self.workers[worker].play(**kwargs)

    def put(self, tensors):
        return tensors

    def shutdown(self) -> None:
        self._pending.clear()


class WorkerError(RuntimeError):
    """A match worker that cannot play: gone for good, not restarted in time, or losing call after call."""


MAX_FAILURES_IN_ROW = 5
"""Calls of one worker lost in a row before the league gives up on it: a process killed now and
then is restarted and plays on; one that dies at every call is an error."""
RESTART_TIMEOUT_S = 300.0
"""How long a lost call waits for Ray to bring its worker back (a fresh process imports torch,
MuJoCo and pinocchio and builds its env: seconds, minutes on a starved machine)."""


class RayExecutor:
    """Named Ray actors; a call whose actor died returns None, once Ray has restarted the actor
    to take the next call, and is counted in `failures`. The restarts are unbounded by default:
    a league runs for hours, and a bound of 3 left a worker dead for good after its fourth kill
    in a soak, the driver resubmitting to it in a busy loop (5 env steps/s where ~100 were due).
    Nor is a call sent while the actor restarts (Ray fails it at once): the lost call waits for
    the actor to answer first. A worker gone for good, one not back within `RESTART_TIMEOUT_S`,
    or one whose calls fail `MAX_FAILURES_IN_ROW` times in a row is a `WorkerError`."""

    def __init__(self, n_workers: int, learner_config: dict, horizon: int, run_name: str, cpus: float,
                 max_restarts: int = -1, kind: str = "tsac", condition: str = "nominal") -> None:
        import ray

        remote = ray.remote(MatchWorker)
        self.actors = [
            remote.options(name=f"league-{run_name}-worker-{i}", num_cpus=cpus, max_restarts=max_restarts,
                           max_task_retries=0).remote(i, learner_config, horizon, kind, condition)
            for i in range(n_workers)
        ]
        ray.get([a.ping.remote() for a in self.actors])
        self._refs: dict = {}
        self.failures = 0
        self._failures_in_row = [0] * n_workers

    def submit(self, worker: int, **kwargs) -> None:
        self._refs[self.actors[worker].play.remote(**kwargs)] = worker

    def in_flight(self) -> set[int]:
        return set(self._refs.values())

    def wait_one(self) -> tuple[int, WorkerResult | None]:
        import ray
        from ray.exceptions import RayActorError

        (ready,), _ = ray.wait(list(self._refs), num_returns=1)
        worker = self._refs.pop(ready)
        try:
            result = ray.get(ready)
        except RayActorError:
            self.failures += 1
            self._failures_in_row[worker] += 1
            if self._failures_in_row[worker] >= MAX_FAILURES_IN_ROW:
                raise WorkerError(f"match worker {worker} lost {MAX_FAILURES_IN_ROW} calls in a row; "
                                  "its log is in the Ray session's logs folder") from None
            self._wait_until_back(worker)
            return worker, None
        self._failures_in_row[worker] = 0
        return worker, result

    def _wait_until_back(self, worker: int, timeout_s: float = RESTART_TIMEOUT_S) -> None:
        """Block until Ray has restarted `worker` (it answers a ping); a `WorkerError` if it is
        gone for good or not back in time."""
        import ray
        from ray.exceptions import ActorUnavailableError, GetTimeoutError, RayActorError

        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            try:
                ray.get(self.actors[worker].ping.remote(), timeout=left)
                return
            except ActorUnavailableError:  # restarting: Ray fails calls at once until it is up
                time.sleep(min(0.5, left))
            except GetTimeoutError:
                break
            except RayActorError as error:  # dead for good: killed without restart, or it cannot start
                cause = (str(error).strip().splitlines() or [type(error).__name__])[0]
                raise WorkerError(f"match worker {worker} is gone ({cause}); its log is in the Ray session's "
                                  "logs folder") from None
        raise WorkerError(f"match worker {worker} was not restarted within {timeout_s:.0f} s; its log is in "
                          "the Ray session's logs folder")

    def put(self, tensors):
        import ray

        return ray.put(tensors)

    def shutdown(self) -> None:
        import ray

        for actor in self.actors:
            ray.kill(actor, no_restart=True)
        self._refs.clear()
