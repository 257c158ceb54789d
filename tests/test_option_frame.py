"""Options as offsets from the puck (`OptionFrame.PUCK`) or from an incoming puck's crossing
of the defend line (`OptionFrame.INTERCEPT`): the target they name, the inverse
the demonstrations use, the config's checks and the agent giving the low level the target —
ATACOM's (x, y), and CNP-B's [x, y, rho, eta] whose (rho, eta) no frame changes."""

import numpy as np
import pytest

from agents import HoldAgent
from agents.baseline import BaselineSkill
from controllers.skills.tracker import TrackerConfig, predict_crossing
from agents.hierarchical import HierarchicalAgent
from agents.hierarchical.low_level import HIT_ANGLE_MAX_RAD, LowLevel
from agents.tsac import TsacConfig
from agents.tsac.demos import DemoConfig, collect_demos
from agents.tsac.option_frame import (
    INTERCEPT_LINE_X,
    OptionFrame,
    frame_anchor,
    option_box,
    option_for_target,
    option_target,
)
from agents.tsac.policy import ActingMode, new_policy
from controllers.atacom import AtacomController
from controllers.cnpb.controller import CnpbController
from controllers.cnpb.shipped import load_shipped_planner
from controllers.kinematics import ArmKinematics
from envs import constants as C
from envs.obs_layout import PUCK_VEL_XY, Q_PART
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig

LOW, HIGH = np.array(C.GEOMETRY.option_low), np.array(C.GEOMETRY.option_high)


def _obs(puck_xy):
    obs = np.zeros(20)
    obs[0:2] = puck_xy
    return obs


def test_table_options_are_the_target_itself():
    option = np.array([0.8, -0.2])
    np.testing.assert_array_equal(option_target(OptionFrame.TABLE, _obs([2.0, 0.3]), option), option)


def test_puck_options_are_offsets_from_the_puck_clipped_into_the_box():
    # Hand-computed: puck (0.90, 0.10) + (0.10, -0.20) = (1.00, -0.10), inside the box.
    np.testing.assert_allclose(option_target(OptionFrame.PUCK, _obs([0.9, 0.1]), [0.1, -0.2]), [1.0, -0.1])
    # A puck in the opponent's half is followed along the box's front edge.
    np.testing.assert_allclose(option_target(OptionFrame.PUCK, _obs([2.0, 0.3]), [0.0, 0.0]), [HIGH[0], 0.3])
    # From there the offset box reaches the box's rear edge, and no target leaves the box.
    np.testing.assert_allclose(option_target(OptionFrame.PUCK, _obs([2.0, 0.3]), [-0.7, 0.0]), [LOW[0], 0.3], atol=1e-9)
    rng = np.random.default_rng(0)
    low, high = OptionFrame.PUCK.option_box
    for _ in range(200):
        target = option_target(OptionFrame.PUCK, _obs(rng.uniform([0.5, -0.5], [2.5, 0.5])), rng.uniform(low, high))
        assert (target >= LOW - 1e-12).all() and (target <= HIGH + 1e-12).all()


def test_a_cnpb_option_in_the_puck_frame_moves_only_its_target():
    # Hand-computed: puck (0.90, 0.10) + (0.10, -0.20) = (1.00, -0.10); rho 0.5 rad and eta 0.8 as given.
    np.testing.assert_allclose(option_target(OptionFrame.PUCK, _obs([0.9, 0.1]), [0.1, -0.2, 0.5, 0.8]),
                               [1.0, -0.1, 0.5, 0.8])
    np.testing.assert_array_equal(option_target(OptionFrame.TABLE, _obs([0.9, 0.1]), [0.8, 0.2, -0.3, 1.0]),
                                  [0.8, 0.2, -0.3, 1.0])
    assert option_box(OptionFrame.PUCK, LowLevel.CNPB.extra_box) == ((-0.7, -0.9, -HIT_ANGLE_MAX_RAD, 0.0),
                                                                     (0.3, 0.9, HIT_ANGLE_MAX_RAD, 1.0))
    assert option_box(OptionFrame.TABLE, LowLevel.CNPB.extra_box) == LowLevel.CNPB.option_box
    assert option_box(OptionFrame.PUCK, LowLevel.ATACOM.extra_box) == OptionFrame.PUCK.option_box


def test_option_for_target_inverts_option_target():
    rng = np.random.default_rng(1)
    for frame in (f for f in OptionFrame if f is not OptionFrame.BASELINE):  # its anchor is a shadow player
        low, high = frame.option_box
        for _ in range(100):
            obs = _obs(rng.uniform([0.5, -0.5], [2.5, 0.5]))
            obs[3:5] = rng.uniform(-2.0, 2.0, size=2)  # incoming or not: both INTERCEPT anchors
            target = option_target(frame, obs, rng.uniform(low, high))  # a target the frame can name here
            option = option_for_target(frame, obs, target)
            assert (option >= np.array(low) - 1e-12).all() and (option <= np.array(high) + 1e-12).all()
            np.testing.assert_allclose(option_target(frame, obs, option), target, atol=1e-12)


def test_a_puck_frame_config_needs_an_offset_box_around_zero():
    with pytest.raises(ValueError, match="must contain 0"):
        TsacConfig(option_frame=OptionFrame.PUCK)  # the table's box of absolute targets
    low, high = OptionFrame.PUCK.option_box
    assert TsacConfig(option_frame=OptionFrame.PUCK, option_low=low, option_high=high).option_dim == 2
    # CNP-B's eta box [0, 1] need not contain 0 strictly: only the offsets must.
    low, high = option_box(OptionFrame.PUCK, LowLevel.CNPB.extra_box)
    assert TsacConfig(option_frame=OptionFrame.PUCK, low_level=LowLevel.CNPB, option_low=low, option_high=high).option_dim == 4
    with pytest.raises(ValueError, match="cnpb low level takes 4-D options"):
        TsacConfig(option_frame=OptionFrame.PUCK, low_level=LowLevel.CNPB, option_low=(-0.7, -0.9), option_high=(0.3, 0.9))


class _Recording(AtacomController):
    def command(self, obs, option):
        self.given = np.array(option)
        return super().command(obs, option)


@pytest.mark.parametrize("frame", [OptionFrame.PUCK, OptionFrame.INTERCEPT])
def test_the_agent_gives_the_low_level_the_target_its_option_names(frame):
    low, high = frame.option_box
    config = TsacConfig(option_frame=frame, option_low=low, option_high=high, hidden=(16, 16))
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    obs, _ = env.reset(seed=3)
    controller = _Recording()
    agent = HierarchicalAgent(new_policy(config, ActingMode.MEAN, seed=0), controller)
    agent.reset(seed=0)
    for _ in range(20):
        action = agent.act(obs)
        expected = option_target(frame, obs, agent.last_option)
        np.testing.assert_allclose(controller.given, expected)
        assert not np.allclose(controller.given, agent.last_option)  # an offset is not a target
        obs, *_ = env.step(action)


def test_puck_frame_demos_are_the_end_effector_a_step_ahead_as_an_offset_from_the_puck():
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    demos = collect_demos(DemoConfig(steps=200), env, OptionFrame.PUCK, seed=5)
    kinematics = ArmKinematics()
    for t in (0, 50, 199):
        ee = kinematics.ee_pos(demos.next_obs[t, Q_PART].double().numpy())[:2]
        named = option_target(OptionFrame.PUCK, demos.obs[t].double().numpy(), demos.option[t].double().numpy())
        np.testing.assert_allclose(named, np.clip(ee, LOW, HIGH), atol=1e-5)


class _RecordingCnpb(CnpbController):
    def command(self, obs, option):
        self.given = np.array(option)
        return super().command(obs, option)


def test_a_puck_frame_cnpb_agent_gives_cnpb_the_target_and_plays_clean():
    low, high = option_box(OptionFrame.PUCK, LowLevel.CNPB.extra_box)
    config = TsacConfig(option_frame=OptionFrame.PUCK, low_level=LowLevel.CNPB, option_low=low, option_high=high,
                        hidden=(16, 16))
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    obs, _ = env.reset(seed=3)
    controller = _RecordingCnpb(load_shipped_planner())
    agent = HierarchicalAgent(new_policy(config, ActingMode.SAMPLE, seed=0), controller)
    agent.reset(seed=0)
    violations = 0
    for _ in range(150):
        action = agent.act(obs)
        option = agent.last_option
        assert option.shape == (4,) and (option >= np.array(low)).all() and (option <= np.array(high)).all()
        expected = option_target(OptionFrame.PUCK, obs, option)
        np.testing.assert_allclose(controller.given, expected)
        np.testing.assert_array_equal(controller.given[2:], option[2:])  # rho, eta pass through
        obs, _, terminated, truncated, info = env.step(action)
        violations += bool(info["violation"])
        if terminated or truncated:
            obs, _ = env.reset(seed=4)
            agent.reset(seed=1)
    assert controller.plans > 0 and violations == 0  # the verified controller planned it all


def _moving(puck_xy, puck_vel_xy):
    obs = _obs(puck_xy)
    obs[PUCK_VEL_XY] = puck_vel_xy
    return obs


def test_intercept_options_are_offsets_from_where_an_incoming_puck_crosses_the_defend_line():
    assert INTERCEPT_LINE_X == BaselineSkill().defend_line_x  # the baseline's line, by design
    # Hand-computed: a puck at (1.2, 0.1) coming straight at 1 m/s slides v0 (1 - exp(-c t)) / c
    # (c = 0.5 1/s), so it covers the 0.4 m to x = 0.8 in t = -2 ln(0.8) = 0.446 s < 1.5 s, at y 0.1.
    incoming = _moving([1.2, 0.1], [-1.0, 0.0])
    np.testing.assert_allclose(frame_anchor(OptionFrame.INTERCEPT, incoming), [0.8, 0.1])
    np.testing.assert_allclose(option_target(OptionFrame.INTERCEPT, incoming, [0.05, -0.2]), [0.85, -0.1])
    np.testing.assert_allclose(option_target(OptionFrame.PUCK, incoming, [0.05, -0.2]), [1.25, -0.1])
    # Angled: y at the crossing is the tracker's (bounce-aware) prediction, here off the rim.
    angled = _moving([1.3, 0.3], [-1.0, 1.0])
    crossing = predict_crossing((1.3, 0.3), (-1.0, 1.0), 0.8, TrackerConfig(), horizon_s=1.5)
    assert crossing.bounces == 1
    np.testing.assert_allclose(frame_anchor(OptionFrame.INTERCEPT, angled), [0.8, crossing.y])
    # Not coming: moving away, too slow, already past the line, or not reaching it within 1.5 s:
    # the anchor is the puck, as in the puck frame.
    for obs in (_moving([1.2, 0.1], [1.0, 0.0]), _moving([1.2, 0.1], [-0.15, 0.0]),
                _moving([0.7, 0.1], [-1.0, 0.0]), _moving([2.3, 0.1], [-0.25, 0.0])):
        np.testing.assert_allclose(frame_anchor(OptionFrame.INTERCEPT, obs), frame_anchor(OptionFrame.PUCK, obs))
    # The anchor is continuous where the puck crosses the line: the crossing is the puck there.
    at_line = frame_anchor(OptionFrame.INTERCEPT, _moving([0.8 + 1e-6, 0.1], [-1.0, 0.0]))
    np.testing.assert_allclose(at_line, [0.8, 0.1], atol=1e-5)


def test_an_intercept_frame_config_takes_the_offset_box():
    with pytest.raises(ValueError, match="intercept frame"):
        TsacConfig(option_frame=OptionFrame.INTERCEPT)
    low, high = OptionFrame.INTERCEPT.option_box
    assert (low, high) == OptionFrame.PUCK.option_box
    assert TsacConfig(option_frame=OptionFrame.INTERCEPT, option_low=low, option_high=high).option_dim == 2
