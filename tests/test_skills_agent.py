"""A TSAC agent over the motor skills: the baseline frame's residual options, demonstrations
from the baseline's calls, the `skills` preset, and a league over the skills end to end."""

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from agents import HoldAgent
from agents.baseline import BaselineAgent
from agents.hierarchical import HierarchicalAgent
from agents.hierarchical.low_level import LowLevel
from agents.tsac import TsacConfig
from agents.tsac.demos import DemoConfig, collect_demos
from agents.tsac.option_frame import BASELINE_EXTRA_BOX, OptionFrame, option_box, option_target, residual_target
from agents.tsac.policy import ActingMode, new_policy
from controllers.skills.controller import MOVE_BELOW, SkillController
from envs.obs_layout import Q_PART
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
from league.service import League, LeagueConfig
from tests.test_league import TINY

LOW, HIGH = option_box(OptionFrame.BASELINE, LowLevel.SKILLS.extra_box)
RESIDUAL = replace(TINY, low_level=LowLevel.SKILLS, option_frame=OptionFrame.BASELINE, option_low=LOW, option_high=HIGH)


def test_a_residual_moves_the_point_turns_and_speeds_a_contact_and_leaves_a_move_a_move():
    strike = np.array([1.0, 0.1, math.pi - 0.1, 0.9])
    np.testing.assert_allclose(residual_target(strike, [0.05, -0.02, 0.3, 0.4]),
                               [1.05, 0.08, -math.pi + 0.2, 1.0])  # wrapped, capped at 1
    np.testing.assert_allclose(residual_target(strike, [0.0, 0.0, 0.0, -1.0])[3], MOVE_BELOW)  # still a contact
    move = np.array([0.65, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(residual_target(move, [0.1, 0.1, 0.5, 0.5]), [0.75, 0.1, 0.0, 0.0])
    assert (LOW, HIGH) == ((-0.15, -0.15, *BASELINE_EXTRA_BOX[0]), (0.15, 0.15, *BASELINE_EXTRA_BOX[1]))


def test_the_baseline_frame_needs_the_skills_and_is_not_a_pure_function():
    with pytest.raises(ValueError, match="skills low level"):
        TsacConfig(option_frame=OptionFrame.BASELINE, option_low=LOW[:2], option_high=HIGH[:2])
    with pytest.raises(ValueError, match="skills low level"):
        option_box(OptionFrame.BASELINE)
    with pytest.raises(ValueError, match="BaselineAnchor"):
        option_target(OptionFrame.BASELINE, np.zeros(20), np.zeros(4))


def test_a_zero_residual_plays_exactly_the_baselines_calls_through_the_skills():
    """A policy whose mean option is zero, acting by its mean, commands what a shadow baseline's
    skill calls given to a SkillController command, step for step."""
    policy = new_policy(RESIDUAL, mode=ActingMode.MEAN, seed=0)
    with torch.no_grad():
        for p in policy.actor.parameters():
            p.zero_()
    agent = HierarchicalAgent(policy, LowLevel.SKILLS.controller())
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    obs, _ = env.reset(seed=2)
    agent.reset(seed=2)
    shadow, controller = BaselineAgent(), SkillController()
    shadow.reset(seed=2)
    controller.reset(obs[Q_PART])
    for _ in range(300):
        command = agent.act(obs)
        shadow.act(obs)
        np.testing.assert_array_equal(command, controller.command(obs[:20], shadow.skills.last_option))
        obs, _, terminated, truncated, info = env.step(command)
        assert not info["violation"]
        if terminated or truncated:
            break


def test_demonstrations_over_the_skills_are_the_baselines_calls():
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), BaselineAgent())
    demos = collect_demos(DemoConfig(steps=300), env, OptionFrame.TABLE, seed=4, low_level=LowLevel.SKILLS)
    assert demos.option.shape == (300, 4)
    # Replaying the same seeded episode gives the baseline's own calls as the options.
    obs, _ = env.reset(seed=4)
    baseline = BaselineAgent()
    baseline.reset(seed=4)
    for t in range(50):
        command = baseline.act(obs)
        np.testing.assert_allclose(demos.option[t].numpy(), baseline.skills.last_option, atol=1e-5)
        obs, *_ = env.step(command)
    assert (demos.option[:, 3] >= 0).all() and (demos.option[:, 3] <= 1).all()
    residual = collect_demos(DemoConfig(steps=50), env, OptionFrame.BASELINE, seed=4, low_level=LowLevel.SKILLS)
    assert (residual.option == 0).all()
    with pytest.raises(ValueError, match="motor skills"):
        collect_demos(DemoConfig(steps=10, demonstrator="hold"), env, OptionFrame.TABLE, seed=0,
                      low_level=LowLevel.SKILLS)


def test_the_skills_preset_starts_from_the_baseline_over_the_skills():
    from tests.test_league import _parsed_league_config

    skills = _parsed_league_config("--preset", "skills")
    assert skills.learner.low_level is LowLevel.SKILLS and skills.learner.option_frame is OptionFrame.BASELINE
    assert (skills.learner.option_low, skills.learner.option_high) == (LOW, HIGH)
    assert skills.demos.steps > 0 and skills.demos.bc_updates > 0
    assert _parsed_league_config("--preset", "skills", "--demos", "0", "--bc-updates", "0", "--bc-weight", "0").demos.steps == 0
    with pytest.raises(ValueError, match="skills low level"):
        _parsed_league_config("--preset", "skills", "--low-level", "atacom")


def test_a_league_over_the_skills_starts_from_the_baseline_and_its_snapshots_play(tmp_path):
    from agents.registry import make_agent
    from league.match import MatchConfig, play_match

    config = LeagueConfig(run_dir=tmp_path / "run", pool_size=2, preset="skills", epochs=1, steps_per_epoch=400,
                          workers=1, local=True, pretrain_epochs=0, eval_episodes=1, horizon=200, publish_every=50,
                          learner=replace(RESIDUAL, critic_warmup=100, actor_warmup=100, termination_warmup=100),
                          demos=DemoConfig(steps=300, bc_updates=20))
    league = League(config, log=lambda *_: None)
    assert league.bc_loss is not None and league.random_option_steps == 0
    rows = league.run()
    assert int(rows[-1]["env_steps"]) >= 400 and int(rows[-1]["violations"]) == 0
    snapshot = make_agent(str(tmp_path / "run" / "pool" / "snapshot-e0001"))
    assert snapshot.policy.config.low_level is LowLevel.SKILLS
    result = play_match(snapshot, make_agent("hold"), MatchConfig(steps=300, seed=0))
    assert result.players["home"].violation_steps == 0 and result.players["home"].hits > 0


def test_league_start_takes_demonstrations_and_refuses_bad_ones(tmp_path, capsys):
    from league.cli import main
    from tests.test_league import _parsed_league_config

    config = _parsed_league_config("--preset", "sl-origin", "--demos", "100", "--bc-updates", "5", "--demo-fraction", "0.25")
    assert (config.demos.steps, config.demos.bc_updates, config.demos.fraction) == (100, 5, 0.25)
    assert _parsed_league_config("--preset", "sl-origin").demos.steps == 0  # the thesis presets take none
    for bad, message in ((["--bc-updates", "5"], "needs demonstrations"),
                         (["--demos", "10", "--low-level", "cnpb", "--option-frame", "table"], "atacom or skills")):
        assert main(["start", "--preset", "sl-origin", "--local", "--run-dir", str(tmp_path / "x"), *bad]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()
