"""TSAC learns the serve (thesis serve task; success = the puck reaches the opponent's half).

Slow (30,000 env steps, 20,000 updates, one thread): at the thesis's termination about 20
minutes on a 2-core AMX Xeon, 50 on a 2-core AMD EPYC (float32); with the termination on every
4th update 19 on the EPYC; with its V from the antithetic pair or a state value 17-18 on the
EPYC with another run on the second core. Run with
`python -m pytest -m slow tests/test_tsac_learning.py`.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from agents.learned import load_learned_agent
from agents.tsac import ActingMode, TerminationValue, TsacConfig
from envs.tasks import Task
from league.train import TrainConfig, Trainer
from league.train.serve_eval import serve_success_rate

def _serve_run(tmp_path: Path, termination_every: int = 1, **learner_overrides) -> None:
    # Warm-ups shortened from the thesis's 20,000: critic, actor and termination learn after
    # 10,000 steps of uniformly random options. The termination is learned in the thesis
    # code's form (TsacForm.CODE, the default) with the thesis's 50 samples for its V: beta
    # dips to ~0.01 and recovers to 0.1-0.3 (in the literal form it collapses to ~1e-9 and the
    # serve stays at 0.1-0.4; with 10 samples this seed's run ended at 0.35 with beta alive:
    # README, "The termination: literal vs code form").
    learner = TsacConfig(critic_warmup=10_000, actor_warmup=10_000, termination_warmup=10_000, buffer_size=100_000,
                         termination_every=termination_every, **learner_overrides)
    config = TrainConfig(run_dir=tmp_path / "serve", task=Task.HIT, opponent="hold", steps=30_000,
                         epoch_steps=2_000, learner=learner, seed=0, torch_threads=1)
    Trainer(config).run(progress=False)
    episodes = pd.read_csv(tmp_path / "serve" / "episodes.csv")
    rolling = episodes["success"].astype(float).rolling(40).mean()
    reached = episodes["env_steps"][rolling >= 0.8]
    # The first 10,000 steps act with uniformly random options: the random-option policy,
    # measured in the same run on the same serves' distribution.
    random_rate = float(episodes["success"][episodes["env_steps"] <= 10_000].mean())
    final_rate = float(episodes["success"].tail(40).mean())
    trained_eval = serve_success_rate(load_learned_agent(tmp_path / "serve", mode=ActingMode.SAMPLE, seed=0))
    beta_late = float(episodes["beta_mean"][episodes["env_steps"] > 20_000].mean())
    print(f"serve success: 40-episode training rate first >= 0.8 at {reached.head(1).tolist()} steps, "
          f"last 40 episodes {final_rate:.2f}; random options {random_rate:.2f}; "
          f"trained policy on 30 seeded serves {trained_eval:.2f}; mean beta after 20,000 steps {beta_late:.3f}")
    assert len(reached) > 0 and int(reached.iloc[0]) <= 30_000 + 600
    assert random_rate <= 0.4 and final_rate - random_rate >= 0.35
    assert trained_eval >= 0.7
    assert beta_late > 0.02  # the learned termination did not collapse


@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason=(
    "passed on the table before its calibration (0.8 reached at 28,432 steps, policy 0.73); on the "
    "`challenge` profile this seed ends at 0.62 over the last 40 episodes, policy 0.40 on 30 serves "
    "(random options 0.22, beta 0.22; 0.375 and 0.23 on a 2-core AMD EPYC in float32): the learning "
    "issue (15) is to bring it back; the termination on every 4th update does (the next test)"))
def test_tsac_learns_the_serve_within_30000_steps(tmp_path: Path):
    _serve_run(tmp_path, termination_every=1, termination_value=TerminationValue.MONTE_CARLO)


@pytest.mark.slow
def test_tsac_with_a_delayed_termination_learns_the_serve_within_30000_steps(tmp_path: Path):
    # The termination (and its V) on every 4th update: measured with `league train ...
    # --termination-every 4`, 0.8 first reached at 29,246 steps, last 40 episodes 0.825,
    # policy 0.87 on 30 serves, beta 0.33 after 20,000 steps (README, "Levers beyond the thesis").
    _serve_run(tmp_path, termination_every=4, termination_value=TerminationValue.MONTE_CARLO)


@pytest.mark.slow
def test_tsac_with_a_state_value_learns_the_serve_within_30000_steps(tmp_path: Path):
    # The termination on every update, its V from a learned state value instead of 50 fresh
    # options (TerminationValue.NETWORK): the serve learned on the thesis's cadence, at the
    # speed of a fixed termination (docs: "The learned termination at a fixed one's speed").
    _serve_run(tmp_path, termination_value=TerminationValue.NETWORK)


@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason=(
    "measured on a 2-core AMD EPYC (float32): the 40-episode rate peaks at 0.78 (epoch at 28,000 steps), never "
    "0.8; last 40 episodes 0.75, the trained policy 0.73 on 30 serves, random options 0.22, beta 0.245 after "
    "20,000 steps (polarised: median 0.016, 10 % above 0.785). The thesis's 50 samples on the same machine: "
    "0.375 and 0.23 (the first test); docs, 'Termination: a state value for V'"))
def test_tsac_with_an_antithetic_value_learns_the_serve_within_30000_steps(tmp_path: Path):
    # The termination on every update, its V the mean of the critic target's fresh option and
    # its mirror (TerminationValue.ANTITHETIC, the default): one critic row a state, not 50.
    _serve_run(tmp_path, termination_value=TerminationValue.ANTITHETIC)

