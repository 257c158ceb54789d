"""TSAC learns the serve (thesis serve task; success = the puck reaches the opponent's half).

Slow: about 12 minutes on this 2-core machine (30,000 env steps, ~20,000 updates). Run with
`python -m pytest -m slow tests/test_tsac_learning.py`.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from agents.hierarchical import HierarchicalAgent
from agents.learned import load_learned_agent
from agents.simple import HoldAgent
from agents.tsac import TsacConfig, TsacLearner, TsacOptionPolicy
from controllers.atacom import AtacomController
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
from league.train import Trainer, TrainConfig

EVAL_SEEDS = range(1000, 1030)


def success_rate(agent, seeds=EVAL_SEEDS) -> float:
    env = AirHockeyTaskEnv(TaskConfig(task=Task.HIT), HoldAgent())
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


@pytest.mark.slow
def test_tsac_learns_the_serve_within_30000_steps(tmp_path: Path):
    # Warm-ups shortened from the thesis's 20,000: critic and actor learn after 10,000 steps
    # of uniformly random options. The termination keeps its initial network (beta ~ 0.047,
    # options of ~20 steps) for the whole test: with the thesis's A = Q - V + bonus and a
    # critic that is still flat, A ~ the bonus everywhere and a learned beta collapses to ~0
    # within ~1,000 updates, ending exploration before the actor has learned (measured: a
    # run learning beta from 10,000 steps stayed at 0-11 % success).
    learner = TsacConfig(critic_warmup=10_000, actor_warmup=10_000, termination_warmup=40_000, buffer_size=100_000)
    config = TrainConfig(run_dir=tmp_path / "serve", task=Task.HIT, opponent="hold", steps=30_000,
                         epoch_steps=2_000, learner=learner, seed=0, torch_threads=1)
    Trainer(config).run(progress=False)
    episodes = pd.read_csv(tmp_path / "serve" / "episodes.csv")
    rolling = episodes["success"].astype(float).rolling(40).mean()
    reached = episodes["env_steps"][rolling >= 0.8]
    trained_eval = success_rate(load_learned_agent(tmp_path / "serve", deterministic=False, seed=0))

    fresh = TsacLearner(learner)
    random_policy = TsacOptionPolicy(learner, fresh.actor, fresh.termination, seed=0)
    random_policy.random_options = True
    random_eval = success_rate(HierarchicalAgent(random_policy, AtacomController(), name="random-options"))
    print(f"serve success: 40-episode training rate first >= 0.8 at {reached.head(1).tolist()} steps; "
          f"trained policy on 30 seeded serves {trained_eval:.2f}; random options {random_eval:.2f}")
    assert len(reached) > 0 and int(reached.iloc[0]) <= 30_000 + 600
    assert random_eval <= 0.5
    assert trained_eval - random_eval >= 0.3
