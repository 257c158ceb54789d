"""A policy that observes the opponent's end-effector (`--opponent-ee`, 23 floats): trained,
checkpointed and played, while the scripted agents keep the thesis's 20 unless a match shares it."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from agents import HoldAgent
from agents.base import observation_for
from agents.learned import load_learned_agent
from agents.registry import make_agent
from agents.tsac import TsacConfig
from agents.tsac.algorithm import acting
from envs import constants as C
from envs.parallel_env import EnvConfig
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
from league.cli import main
from league.match import MatchConfig, play_match

SMALL_23 = TsacConfig(obs_dim=23, hidden=(32, 32), batch_size=32, buffer_size=5_000, critic_warmup=150,
                      actor_warmup=150, termination_warmup=150, mc_samples=8)


class Recorder:
    """Wraps an agent and keeps every observation it was given."""

    def __init__(self, agent) -> None:
        self.agent, self.name, self.seen = agent, agent.name, []
        for flag in ("observes_opponent_ee", "needs_opponent_ee"):
            if hasattr(agent, flag):
                setattr(self, flag, getattr(agent, flag))

    def reset(self, seed=None):
        self.agent.reset(seed)

    def act(self, obs):
        self.seen.append(np.array(obs))
        return self.agent.act(obs)


def test_observation_widths_follow_what_each_agent_takes():
    obs = np.arange(23.0)
    learned = acting(SMALL_23, name="learned").agent
    baseline, hold = make_agent("baseline"), HoldAgent()
    assert learned.needs_opponent_ee and not getattr(baseline, "needs_opponent_ee", False)
    assert len(observation_for(learned, obs, share_opponent_ee=False)) == 23
    assert len(observation_for(baseline, obs, share_opponent_ee=True)) == 23
    assert len(observation_for(baseline, obs, share_opponent_ee=False)) == 20
    assert len(observation_for(hold, obs, share_opponent_ee=True)) == 20
    with pytest.raises(ValueError, match="opponent's end-effector"):
        observation_for(learned, obs[:20])
    assert not TsacConfig().observes_opponent_ee and SMALL_23.observes_opponent_ee


@pytest.mark.parametrize("share", [False, True])
def test_a_match_gives_the_policy_the_opponents_end_effector_and_the_baseline_only_when_shared(share):
    learned = Recorder(acting(SMALL_23, name="learned", seed=0).agent)
    baseline = Recorder(make_agent("baseline"))
    result = play_match(learned, baseline, MatchConfig(steps=150, seed=3, env=EnvConfig(opponent_ee_in_obs=share)))
    assert result.players["home"].violation_steps == 0
    assert {len(o) for o in learned.seen} == {23} and {len(o) for o in baseline.seen} == {23 if share else 20}
    # Floats 20-22 are the away arm's end-effector in home's frame: on the far half, at the
    # mallet's height (x beyond the centre line, z near the table's 0.1645 m).
    ee = np.array([o[20:23] for o in learned.seen])
    assert np.all(ee[:, 0] > C.GEOMETRY.centre_x_robot) and np.allclose(ee[:, 2], C.EE_Z_DESIRED, atol=0.03)
    # The ends of the world frame agree: the baseline's view of home's mallet mirrors it.
    if share:
        assert np.all(np.array([o[20] for o in baseline.seen]) > C.GEOMETRY.centre_x_robot)


def test_the_task_env_gives_a_snapshot_that_needs_it_the_learners_end_effector_and_the_baseline_not():
    env_config = EnvConfig(opponent_ee_in_obs=True)
    for opponent, width in ((Recorder(acting(SMALL_23, name="snapshot").agent), 23), (Recorder(make_agent("baseline")), 20)):
        env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME, env=env_config), opponent)
        obs, _ = env.reset(seed=1)
        assert obs.shape == (23,)
        for _ in range(20):
            obs, *_ = env.step(HoldAgent().act(obs))
        assert {len(o) for o in opponent.seen} == {width}
        env.close()
    # Without the learner's end-effector in the env, such a snapshot cannot play: a clear error.
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), acting(SMALL_23, name="snapshot").agent)
    obs, _ = env.reset(seed=1)
    with pytest.raises(ValueError, match="snapshot acts on the opponent's end-effector"):
        env.step(HoldAgent().act(obs))
    env.close()


def test_league_train_with_opponent_ee_trains_checkpoints_and_plays(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "--task", "game", "--opponent", "baseline", "--steps", "400", "--epoch-steps", "200",
                 "--warmup", "150", "--opponent-ee", "--hidden", "32,32", "--batch-size", "32", "--mc-samples", "8",
                 "--threads", "1", "--seed", "2", "--run-dir", str(run)]) == 0
    capsys.readouterr()
    agent = load_learned_agent(run)
    assert agent.needs_opponent_ee and agent.policy.config.obs_dim == 23
    assert agent.policy.actor.net.weights[0].shape[1] == 23  # (members, fan_in, fan_out)
    assert main(["play", str(run), "hold", "--steps", "200", "--json"]) == 0
    played = json.loads(capsys.readouterr().out)
    assert played["steps"] == 200 and played["opponent_ee"] is False  # not shared: the policy alone sees it


def test_a_league_learner_on_the_opponents_end_effector_plays_its_own_snapshots(tmp_path):
    from league.service import League, LeagueConfig

    config = LeagueConfig(run_dir=tmp_path / "run", pool_size=2, preset="sl-origin", epochs=2, steps_per_epoch=600,
                          workers=1, pretrain_epochs=1, eval_episodes=1, learner=replace(SMALL_23, buffer_size=20_000),
                          horizon=150, publish_every=100, local=True)
    rows = League(config, log=lambda *_: None).run()
    played = {part.split()[0] for part in rows[-1]["per_opponent"].split(";")}
    assert "snapshot-e0001" in played  # a 23-float snapshot, as an opponent inside the task env
    snapshot = load_learned_agent(tmp_path / "run" / "pool" / "snapshot-e0001")
    assert snapshot.needs_opponent_ee
