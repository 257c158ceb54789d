"""`league export-challenge`: the folder the 2023 challenge's framework loads plays the same
commands as the project's own agent, step for step, for every kind of agent."""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.base import observation_for
from agents.registry import make_agent
from envs import AirHockeyParallelEnv, EnvConfig
from league.challenge_agent import (CHALLENGE_IDS, export_challenge_agent, observation_from_challenge,
                                    observation_to_challenge)
from league.cli import main

STEPS = 120
TOURNAMENT_INFO = {**CHALLENGE_IDS, "env_name": "tournament", "dt": 0.02}
"""The framework's two-player env_info, as far as an agent reads it."""


def _builder(folder: Path):
    spec = importlib.util.spec_from_file_location(f"agent_builder_{folder.name}", folder / "agent_builder.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.build_agent


def _flat_sac_policy(folder: Path) -> Path:
    from agents.algorithms import algorithm
    from agents.tsac import TsacConfig
    from agents.tsac.policy import save_policy

    kind = algorithm("sac")
    learner = kind.new_learner(kind.make_config(TsacConfig()), 0)
    folder.mkdir()
    save_policy(folder, learner.config, learner.policy_tensors(), learner.kind)
    return folder


def _agent_name(kind: str, tmp_path: Path) -> str:
    if kind == "run folder":  # a policy folder as a run leaves it, copied from the zoo's
        from agents.zoo import zoo_folder

        return str(Path(shutil.copytree(zoo_folder("zoo:tsac-fast-375k"), tmp_path / "run" / "best")))
    if kind == "flat sac":
        return str(_flat_sac_policy(tmp_path / "flat"))
    return kind


def test_the_observation_layouts_convert_both_ways():
    obs = np.arange(23, dtype=float)
    challenge = observation_to_challenge(obs, TOURNAMENT_INFO)
    assert np.array_equal(observation_from_challenge(challenge, TOURNAMENT_INFO), obs)
    one_player = {**CHALLENGE_IDS, "opponent_ee_ids": []}
    assert np.array_equal(observation_from_challenge(challenge[:20], one_player), obs[:20])
    with pytest.raises(ValueError, match="does not hold"):
        observation_from_challenge(challenge[:15], one_player)


@pytest.mark.parametrize("kind", ["baseline", "zoo:tsac-skills-prior-22k", "zoo:tsac-fast-375k", "run folder",
                                  "flat sac"])
def test_the_exported_agent_returns_the_native_agents_commands(kind, tmp_path):
    name = _agent_name(kind, tmp_path)
    out = tmp_path / "exported"
    assert main(["export-challenge", name, str(out)]) == 0
    config = yaml.safe_load((out / "agent_config.yml").read_text())
    assert config["env"] == ["tournament"] and config["interpolation_order"] == 3
    exported = _builder(out)(TOURNAMENT_INFO, **config)  # as the framework calls it: the file's keys as kwargs
    native, opponent = make_agent(name), make_agent("baseline")
    env = AirHockeyParallelEnv(EnvConfig(opponent_ee_in_obs=True))
    obs, _ = env.reset(seed=5)
    native.reset(0)
    exported.reset()  # its first episode: seed 0
    opponent.reset(1)
    for _ in range(STEPS):
        command = native.act(observation_for(native, obs["home"]))
        assert np.array_equal(exported.draw_action(observation_to_challenge(obs["home"], TOURNAMENT_INFO)), command)
        obs, _, term, trunc, _ = env.step({"home": command, "away": opponent.act(observation_for(opponent, obs["away"]))})
        if term["home"] or trunc["home"]:
            break
    if kind == "run folder":  # the policy alone travels with the folder, not the run
        assert sorted(p.name for p in (out / "policy").iterdir()) == ["policy.json", "policy.safetensors"]


def test_bad_export_requests_are_one_line_errors(tmp_path, capsys):
    assert main(["export-challenge", "nobody", str(tmp_path / "a")]) == 2
    assert "nobody" in capsys.readouterr().err and not (tmp_path / "a").exists()
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "keep.txt").write_text("mine")
    assert main(["export-challenge", "baseline", str(tmp_path / "b")]) == 2
    assert "not empty" in capsys.readouterr().err
    assert (tmp_path / "b" / "keep.txt").read_text() == "mine"
