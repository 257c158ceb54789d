"""Helpers the league benchmarks share: one timed league epoch, and its two bounds.

Imported by `rllib_vs_league.py` and `league_throughput.py` (run from the repository root:
`python benchmarks/NAME.py` puts this folder on the import path).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path


def thesis_learner():
    """The thesis learner these benchmarks time: TSAC's defaults with the thesis's 50-sample
    V for a learned termination (flags may change either)."""
    from agents.tsac import TerminationValue, TsacConfig

    return replace(TsacConfig(), termination_value=TerminationValue.MONTE_CARLO)


def league_epoch(steps: int, workers: int, seed: int, algo: str = "tsac", overrides: dict | None = None,
                 league_overrides: dict | None = None) -> dict:
    """One timed league epoch of `steps` env steps after a warm-up epoch of as many (embedded
    Ray, `workers` match workers against the baseline); its rates from its epochs.csv."""
    from league.service import League, LeagueConfig

    learner = replace(thesis_learner(), critic_warmup=steps, actor_warmup=steps, termination_warmup=steps,
                      **(overrides or {}))
    with tempfile.TemporaryDirectory() as tmp:
        config = LeagueConfig(run_dir=Path(tmp) / "league", epochs=2, steps_per_epoch=steps, workers=workers,
                              eval_episodes=0, algo=algo, learner=learner, seed=seed, **(league_overrides or {}))
        rows = League(config, log=lambda *_: None).run()
    row = rows[-1]
    return {"env_steps_per_s": float(row["steps_per_s"]), "updates_per_s": float(row["updates_per_s"]),
            "updates_per_step": float(row["updates_per_s"]) / max(float(row["steps_per_s"]), 1e-9),
            "beta_mean": float(row["beta_mean"])}


def learner_rate(updates: int, threads: int, overrides: dict | None = None, device: str = "cpu") -> float:
    """The learner's bare updates/s: the league's learner config over a buffer filled with
    random transitions (`learner_update.project_learner`; the update's cost does not depend
    on the data)."""
    from agents.rl.runtime import configure_torch
    from learner_update import project_learner

    configure_torch(threads)
    learner = project_learner(replace(thesis_learner(), **(overrides or {})), device)
    for _ in range(8):  # allocator and kernels warm (on CUDA: the graph's warm-ups and capture)
        learner.update_async()
    learner.drain_metrics()
    start = time.perf_counter()
    for _ in range(updates):
        learner.update_async()  # as the league calls it: no host sync per update
    learner.drain_metrics()  # one sync at the end, so the timing is real
    return updates / (time.perf_counter() - start)


def worker_rate(steps: int, workers: int, seed: int, algo: str = "tsac", overrides: dict | None = None,
                horizon: int = 600) -> float:
    """The match workers' bare env steps/s: the league's Ray actors playing the learner's
    (fresh) policy with ATACOM against the baseline, episodes back to back, nothing learned."""
    from agents.algorithms import algorithm
    from envs.rewards import RewardConfig
    from league.workers import OpponentSpec, RayExecutor

    kind = algorithm(algo)
    config = kind.make_config(replace(thesis_learner(), **(overrides or {})))
    learner = kind.new_learner(config, seed)
    executor = RayExecutor(workers, kind.config_to_json(config), horizon, run_name="throughput", cpus=1, kind=algo)
    weights = executor.put(learner.policy_tensors())
    episode = [seed]

    def submit(worker: int) -> None:
        episode[0] += 1
        executor.submit(worker, plan=[(OpponentSpec("baseline"), episode[0])], reward=RewardConfig(), version=0,
                        weights=weights, random_options=False, learn=True)

    try:
        for w in range(workers):  # a first episode each: actors up, weights loaded
            submit(w)
        for _ in range(workers):
            executor.wait_one()
        for w in range(workers):
            submit(w)
        played, start = 0, time.perf_counter()
        while played < steps:
            worker, result = executor.wait_one()
            played += result.batch.obs.shape[0]
            submit(worker)
        wall = time.perf_counter() - start
        for _ in executor.in_flight():
            executor.wait_one()
    finally:
        executor.shutdown()
    return played / wall
