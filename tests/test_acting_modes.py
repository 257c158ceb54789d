"""How a TSAC option policy acts (`ActingMode`), and that evaluation keeps the switching
rate the policy was trained with."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from agents.learned import load_learned_agent
from conftest import sizes
from agents.rl.networks import SquashedGaussianActor, TerminationNet
from agents.simple import HoldAgent
from agents.tsac import EVAL_MODE, ActingMode, TsacConfig, TsacOptionPolicy
from league.match import MatchConfig, play_match

#: A policy trained by `league train --task game --opponent hold --warmup 10000 --steps 50000
#: --mc-samples 10 --threads 1 --seed 0` (thesis code's form, learned beta), policy tensors only.
TRAINED = Path(__file__).parent / "data" / "tsac-game-hold-50k"


def policy_with_fixed_beta(beta: float, mode: ActingMode) -> TsacOptionPolicy:
    config = TsacConfig(fixed_beta=beta, hidden=(16,))
    torch.manual_seed(0)
    actor = SquashedGaussianActor(config.obs_dim, config.option_low, config.option_high, config.hidden)
    termination = TerminationNet(config.obs_dim, config.option_dim, config.hidden, config.termination_bias_init)
    return TsacOptionPolicy(config, actor, termination, mode=mode, seed=1)


def run(policy: TsacOptionPolicy, steps: int = 2000) -> np.ndarray:
    obs = np.zeros(20, dtype=np.float32)
    policy.reset(seed=0)
    return np.array([policy.option(obs) for _ in range(steps)])


@pytest.mark.parametrize("mode", list(ActingMode))
def test_each_mode_terminates_and_picks_options_as_documented(mode):
    policy = policy_with_fixed_beta(0.3, mode)
    options = run(policy)
    rate = policy.switches / (len(options) - 1)
    mean_option = policy.actor.mode(torch.zeros(1, 20))[0].detach().numpy()
    if mode is ActingMode.THRESHOLD:  # beta 0.3 <= 0.5: the first option is never left
        assert policy.switches == 0
    else:  # the termination is sampled: a switch with probability 0.3 per step
        assert rate == pytest.approx(0.3, abs=0.04)
    if mode is ActingMode.SAMPLE:  # fresh draws from pi: the options differ
        assert len(np.unique(options[:, 0])) > 100
    else:  # always the squashed mean
        assert np.allclose(options, mean_option, atol=1e-6)


def test_evaluation_is_the_default_of_loaded_agents_and_a_mode_can_be_asked_for():
    assert load_learned_agent(TRAINED).policy.mode is EVAL_MODE is ActingMode.MEAN
    assert load_learned_agent(TRAINED, mode=ActingMode.THRESHOLD).policy.mode is ActingMode.THRESHOLD


def switches_per_s(mode: ActingMode, steps: int = 3000) -> float:
    agent = load_learned_agent(TRAINED, mode=mode, seed=0)
    play_match(agent, HoldAgent(), MatchConfig(steps=steps, seed=3))
    return agent.policy.switches / (steps * 0.02)


@pytest.mark.parametrize("steps", sizes(1000, 3000))
def test_evaluation_switches_options_at_the_trained_rate(steps):
    """On a trained checkpoint, against the opponent it was trained on: evaluation (`EVAL_MODE`)
    switches options within a factor of 2 of training's rate (`ActingMode.SAMPLE`)."""
    trained = switches_per_s(ActingMode.SAMPLE, steps)
    evaluation = switches_per_s(EVAL_MODE, steps)
    print(f"option switches per s: training {trained:.2f}, evaluation {evaluation:.2f}")
    assert trained > 0.5  # the learned termination is alive
    assert 0.5 <= evaluation / trained <= 2.0
