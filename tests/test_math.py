"""Hand-computed values for the pure pieces: frames, constraints, reward terms."""

import numpy as np
import pytest

from envs import constants as C
from envs.constraints import N_CONSTRAINTS, constraint_slices, constraint_values
from envs.frames import position_robot_to_world, position_world_to_robot, vector_world_to_robot, wrap_angle
from envs.rewards import REWARD_TERMS, RewardConfig, RewardEvents, reward_terms, total_reward


def test_frames_by_hand_and_round_trip():
    assert position_world_to_robot(np.array([-0.5, 0.2, 0.0]), "home") == pytest.approx([1.01, 0.2, 0.1])
    assert position_world_to_robot(np.array([0.5, 0.2, 0.0]), "away") == pytest.approx([1.01, -0.2, 0.1])
    assert vector_world_to_robot(np.array([1.0, 2.0]), "away") == pytest.approx([-1.0, -2.0])
    rng = np.random.default_rng(0)
    points = rng.normal(size=(10, 3))
    for robot in C.ROBOTS:
        np.testing.assert_allclose(position_robot_to_world(position_world_to_robot(points, robot), robot), points)
    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2)


def test_constraint_values_by_hand():
    q = np.zeros(7)
    q[0] = 2.9  # beyond 0.95 * 2.96706 = 2.818707
    q_dot = np.zeros(7)
    q_dot[6] = -2.5  # beyond -0.95 * 135 deg/s = -2.23838 rad/s
    values = constraint_values(q, q_dot, [0.60, 0.48, 0.19], [0, 0, 0.30], [0, 0, 0.20])
    s = constraint_slices()
    assert values.shape == (N_CONSTRAINTS,)
    assert values[s["joint_pos_upper"]][0] == pytest.approx(2.9 - 2.818707)
    assert values[s["joint_pos_lower"]][0] == pytest.approx(-2.9 - 2.818707)
    assert values[s["joint_vel_lower"]][6] == pytest.approx(2.5 - 0.95 * np.deg2rad(135))
    assert values[s["ee_x_lower"]][0] == pytest.approx(0.58415 - 0.60)
    assert values[s["ee_y_upper"]][0] == pytest.approx(0.48 - 0.47085)
    assert values[s["ee_z_upper"]][0] == pytest.approx(0.19 - 0.1845)
    assert values[s["ee_z_lower"]][0] == pytest.approx(0.1445 - 0.19)
    assert values[s["elbow_z_lower"]][0] == pytest.approx(0.25 - 0.30)
    assert values[s["wrist_z_lower"]][0] == pytest.approx(0.25 - 0.20)
    violated = {name for name, sl in s.items() if (values[sl] > 0).any()}
    assert violated == {"joint_pos_upper", "joint_vel_lower", "ee_y_upper", "ee_z_upper", "wrist_z_lower"}
    # Batched over leading axes, the same numbers.
    batch = constraint_values(np.stack([q, q]), np.stack([q_dot, q_dot]), [[0.60, 0.48, 0.19]] * 2,
                              [[0, 0, 0.30]] * 2, [[0, 0, 0.20]] * 2)
    np.testing.assert_array_equal(batch[1], values)


def test_reward_terms_by_hand():
    config = RewardConfig(line_crossing=7.0)
    terms = reward_terms(config, RewardEvents(first_hit=True, puck_vel_robot=(1.5, -0.4), crossed_line=True))
    assert terms == {"hit": 10.0, "hit_velocity": 30 * 1.5 + 5 * 0.4, "own_zone": 0.0, "goal": 0.0,
                     "concede": 0.0, "line_crossing": 7.0, "fault": 0.0}
    assert total_reward(terms) == pytest.approx(10 + 47 + 7)
    conceded = reward_terms(config, RewardEvents(conceded=True, entered_own_zone=True))
    assert total_reward(conceded) == -220.0
    # The fault term is 0 unless weighted (the thesis), its weight when the player faults.
    assert reward_terms(config, RewardEvents(faulted=True))["fault"] == 0.0
    assert total_reward(reward_terms(RewardConfig(fault=-66.0), RewardEvents(faulted=True))) == -66.0
    assert tuple(terms) == REWARD_TERMS


def test_curriculum_reward_scales_base_and_line_terms():
    cfg = RewardConfig().curriculum(eta=0.7, line_bonus=20.0)
    assert (cfg.hit, cfg.hit_velocity_x, cfg.hit_velocity_y) == pytest.approx((7.0, 21.0, 3.5))
    assert cfg.line_crossing == pytest.approx(6.0)
    assert cfg.goal == 200.0 and cfg.concede == -200.0
    with pytest.raises(ValueError):
        RewardConfig().curriculum(eta=1.5, line_bonus=1.0)
