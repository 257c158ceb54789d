"""The algorithm registry: every learner is found by its checkpoint kind."""

from __future__ import annotations

from pathlib import Path

import pytest

from agents.algorithms import algorithm, algorithm_names, checkpoint_kind
from agents.tsac import TsacConfig
from league.train import TrainConfig


def test_the_registry_knows_tsac_and_flat_sac_and_refuses_others():
    assert algorithm_names() == ("sac", "tsac")
    for kind in algorithm_names():
        algo = algorithm(kind)
        assert algo.kind == kind
        config = algo.make_config(TsacConfig(hidden=(8,)))
        learner = algo.new_learner(config, 0)
        assert learner.kind == kind and learner.config == config
        acting = algo.acting(config)
        acting.load(learner.policy_tensors())  # a learner's tensors fit its acting agent
    assert algorithm("sac").make_config(TsacConfig()).option_dim == 7
    with pytest.raises(ValueError, match="unknown algorithm 'ppo'; known: sac, tsac"):
        algorithm("ppo")
    with pytest.raises(ValueError, match="unknown algorithm"):
        TrainConfig(run_dir=Path("x"), algo="ppo")


def test_flat_sac_checkpoints_from_before_their_own_kind_are_recognised():
    assert checkpoint_kind({"kind": "tsac", "config": {"option_low": [-1.0] * 7}}) == "sac"
    assert checkpoint_kind({"kind": "tsac", "config": {"option_low": [0.61, -0.45]}}) == "tsac"
    assert checkpoint_kind({"kind": "sac", "config": {}}) == "sac"
