"""The serve task's success rate of an agent on seeded serves (thesis serve task: a resting
puck in the agent's half against `hold`; success when the puck reaches the opponent's half)."""

from __future__ import annotations

from collections.abc import Iterable

EVAL_SEEDS = range(1000, 1030)
"""The 30 serves the slow learning test and the low-level comparison judge a policy on."""


def serve_success_rate(agent, seeds: Iterable[int] = EVAL_SEEDS) -> float:
    from agents.simple import HoldAgent
    from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig

    env = AirHockeyTaskEnv(TaskConfig(task=Task.HIT), HoldAgent())
    seeds = list(seeds)
    wins = 0
    for i, seed in enumerate(seeds):
        obs, _ = env.reset(seed=seed)
        agent.reset(seed=i)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(agent.act(obs))
            done = terminated or truncated
        wins += bool(info["success"])
    return wins / len(seeds)
