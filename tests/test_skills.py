"""The motor skills as a low level: the option's meaning on the real table, constraints under
random options, the baseline's skill calls as options, bad input."""

import math

import numpy as np
import pytest

from agents import HoldAgent
from agents.baseline import BaselineAgent
from agents.baseline.planner import OPPONENT_GOAL_X
from controllers.kinematics import ArmKinematics
from controllers.skills.controller import MOVE_BELOW, SkillController
from controllers.skills.motor import CONTACT_DISTANCE, SPEED_MAX_M_S, MotorConfig
from controllers.skills.path import line_up_point
from envs import constants as C
from envs.obs_layout import PUCK_VEL_XY, PUCK_XY, Q_DOT_PART, Q_PART
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
from league.episode import AttackTally

KINEMATICS = ArmKinematics()


def _drive(env, controller, option_of, steps, seed=0):
    """Run `controller` with `option_of(obs, t)` on `env`; yields (obs, info) after each step."""
    obs, _ = env.reset(seed=seed)
    controller.reset(obs[Q_PART])
    for t in range(steps):
        obs, _, terminated, truncated, info = env.step(controller.command(obs[:20], option_of(obs, t)))
        yield obs, info
        if terminated or truncated:
            return


def test_a_move_option_brings_the_mallet_to_the_point_and_stops_it():
    env = AirHockeyTaskEnv(TaskConfig(task=Task.DEFEND), HoldAgent())
    controller = SkillController()
    target = np.array([0.75, -0.25])
    # The defend task's serve comes at the player: the move ignores the puck (η = 0).
    for obs, info in _drive(env, controller, lambda obs, t: np.array([*target, 2.0, 0.0]), 60):
        assert not info["violation"]
    ee = KINEMATICS.ee_pos(obs[Q_PART])[:2]
    assert np.linalg.norm(ee - target) < 0.02, ee
    assert np.abs(obs[Q_DOT_PART]).max() < 0.2
    assert controller.kind == "move"


def test_a_strike_option_at_a_resting_puck_sends_it_along_rho_at_the_arms_speed():
    """The serve: the puck at rest in the player's half, the option the puck's point, ρ at the
    opponent's goal, η = 1: it lines up, commits and the puck leaves along ρ fast (1.1-1.8 m/s
    measured: straight ahead is the arm's slow direction; the baseline's bank shots leave at a
    median >= 2 m/s)."""
    env = AirHockeyTaskEnv(TaskConfig(task=Task.HIT), HoldAgent())
    out, headings = [], []
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        puck = obs[PUCK_XY].copy()
        rho = math.atan2(-puck[1], OPPONENT_GOAL_X - puck[0])
        controller = SkillController()
        attack = AttackTally("home")
        heading = None
        for obs, info in _drive(env, controller, lambda obs, t: np.array([*puck, rho, 1.0]), 200, seed=seed):
            assert not info["violation"]
            attack.add_step(info)
            if heading is None and "home" in info["events"].hits:
                heading = "next"
            elif heading == "next":
                heading = math.atan2(*obs[PUCK_VEL_XY][::-1])
            if attack.strike_out_speeds:
                break
        assert attack.strike_out_speeds, seed
        out.append(attack.strike_out_speeds[0])
        headings.append(abs(math.degrees(heading - rho)))
    assert np.median(out) >= 1.5, out
    assert max(headings) < 6.0, headings


def test_random_options_keep_every_constraint():
    """Random options over the whole box (any direction and speed; the point anywhere on the
    table or near the puck), switched at random: the joint QP under the skills keeps every
    constraint, and the mallet does meet the puck."""
    env = AirHockeyTaskEnv(TaskConfig(task=Task.HIT), HoldAgent())
    rng = np.random.default_rng(3)
    low, high = np.array([0.5, -0.6, -math.pi, 0.0]), np.array([1.4, 0.6, math.pi, 1.0])
    held = {"option": None}
    steps = hits = 0

    def option_of(obs, t):
        if held["option"] is None or rng.random() < 0.1:
            option = rng.uniform(low, high)
            if rng.random() < 0.5:  # near the puck, so that strikes and meets happen
                option[:2] = obs[PUCK_XY] + rng.uniform(-0.1, 0.1, 2)
            held["option"] = option
        return held["option"]

    for seed in range(8):
        held["option"] = None
        for _, info in _drive(env, SkillController(), option_of, 300, seed=seed):
            assert not info["violation"], info
            steps += 1
            hits += "home" in info["events"].hits
    assert steps > 1000 and hits >= 3, (steps, hits)


def test_the_baselines_skill_calls_are_options_that_name_them():
    """A defence is a meet at the defend line moving forward at 0.3 m/s: its option is the
    puck's point one contact distance ahead of the mallet, ρ 0, η 0.3 / 2.2; a return home is a
    move to the home spot with η 0."""
    env = AirHockeyTaskEnv(TaskConfig(task=Task.DEFEND), HoldAgent())
    agent = BaselineAgent()
    obs, _ = env.reset(seed=1)
    agent.reset(seed=1)
    kinds = set()
    for _ in range(150):
        command = agent.act(obs)
        option = agent.skills.last_option
        if agent.mode.value == "defend" and option[3] > 0:
            np.testing.assert_allclose(option[[0, 2, 3]], [0.8 + CONTACT_DISTANCE, 0.0, 0.3 / SPEED_MAX_M_S], atol=1e-9)
            kinds.add("meet")
        if agent.mode.value == "ready":
            np.testing.assert_allclose(option, [*agent.config.home_xy, 0.0, 0.0])
            kinds.add("move")
        obs, _, terminated, truncated, _ = env.step(command)
        if terminated or truncated:
            break
    assert "meet" in kinds


def test_the_baselines_options_through_the_controller_play_like_the_baseline():
    """A shadow baseline's skill calls given to a SkillController: against a resting serve it
    strikes as the baseline does (same skill, at the same pace), no violation."""
    env = AirHockeyTaskEnv(TaskConfig(task=Task.HIT), HoldAgent())
    speeds = {}
    for who in ("baseline", "replayed"):
        out = []
        for seed in range(3):
            obs, _ = env.reset(seed=seed)
            shadow, controller = BaselineAgent(), SkillController()
            shadow.reset(seed=seed)
            controller.reset(obs[Q_PART])
            attack = AttackTally("home")
            for _ in range(250):
                command = shadow.act(obs)
                if who == "replayed":
                    command = controller.command(obs[:20], shadow.skills.last_option)
                obs, _, terminated, truncated, info = env.step(command)
                assert not info["violation"]
                attack.add_step(info)
                if attack.strike_out_speeds or terminated or truncated:
                    break
            assert attack.strike_out_speeds, (who, seed)
            out.append(attack.strike_out_speeds[0])
        speeds[who] = np.median(out)
    assert speeds["replayed"] >= 0.85 * speeds["baseline"], speeds


@pytest.mark.parametrize("option", [np.array([0.8, 0.0, 0.0]), np.array([0.8, np.nan, 0.0, 1.0]),
                                    np.array([[0.8, 0.0, 0.0, 1.0]])])
def test_a_bad_option_is_a_value_error(option):
    controller = SkillController()
    controller.reset(C.Q_HOME)
    obs = np.zeros(20)
    obs[Q_PART] = C.Q_HOME
    with pytest.raises(ValueError, match="4 finite floats"):
        controller.command(obs, option)
    with pytest.raises(ValueError, match="20-float observation"):
        controller.command(obs[:12], np.array([0.8, 0.0, 0.0, 1.0]))


def test_a_strike_lines_up_as_far_behind_as_the_workspace_allows():
    config = MotorConfig()
    direction = np.array([1.0, 0.0])

    def pre(hit):
        return line_up_point(hit, direction, config.workspace_x, config.workspace_y_abs)

    np.testing.assert_allclose(pre(np.array([1.0, 0.0])), [0.8, 0.0])
    np.testing.assert_allclose(pre(np.array([0.75, 0.0])), [0.65, 0.0])
    np.testing.assert_allclose(pre(np.array([0.67, 0.0])), [0.63, 0.0])
    assert pre(np.array([0.63, 0.0])) is None
    assert MOVE_BELOW > 0


def test_a_reset_qp_commands_exactly_as_a_fresh_one():
    """osqp keeps state across solves that a warm start does not clear: the QP's reset makes a
    new workspace, so a seeded episode plays the same first or after other episodes."""
    from controllers.skills.joint_qp import JointVelocityQP

    rng = np.random.default_rng(0)
    kinematics = ArmKinematics()

    def drive(qp, steps, seed):
        g = np.random.default_rng(seed)
        q, out = C.Q_HOME.copy(), []
        for _ in range(steps):
            target = np.array([0.9, 0.0]) + g.uniform(-0.3, 0.3, 2)
            cmd = qp.command(q, np.zeros(C.N_JOINTS), target, g.uniform(-1.0, 1.0, 2), C.Q_HOME)
            q = cmd[0]
            out.append(cmd)
        return np.array(out)

    used = JointVelocityQP(kinematics)
    drive(used, 200, int(rng.integers(1 << 30)))
    used.reset()
    np.testing.assert_array_equal(drive(used, 100, 7), drive(JointVelocityQP(kinematics), 100, 7))


def test_a_seeded_episode_plays_the_same_after_other_episodes():
    """The league's evaluation pairs epochs by seed: a worker's episode against the baseline
    must not depend on the episodes it played before (it did, through the QP's workspace)."""
    from agents.tsac import TsacConfig, TsacLearner
    from agents.tsac.learner import config_to_json
    from checkpoints.config_json import from_json
    from envs.rewards import RewardConfig
    from league.service import RECIPES
    from league.workers import MatchWorker, OpponentSpec

    config = from_json(TsacConfig, RECIPES["skills"]["learner"])
    learner = TsacLearner(config)

    def worker():
        w = MatchWorker(0, config_to_json(config), 600)
        w.set_weights(0, learner.policy_tensors())
        return w

    def lengths(w, seeds):
        result = w.play([(OpponentSpec("baseline"), s) for s in seeds], RewardConfig(), 0, learn=False)
        return [(e.row["length"], e.row["hits"], e.row["goals"], e.row["concedes"]) for e in result.episodes]

    alone = lengths(worker(), [10_004])
    after = lengths(worker(), [10_000, 10_002, 10_004])[-1:]  # the case found: 534 steps here, 600 alone
    assert after == alone
