"""The baseline's puck tracker against the real simulator."""

import math

import numpy as np
import pytest

from controllers.skills.tracker import PuckTracker, TrackerConfig, predict_crossing, predict_position
from envs import constants as C
from envs.sim import AirHockeySim

from conftest import ARMS_ASIDE, hold_commands, rest_serve


@pytest.mark.parametrize("y0, vy", [(0.1, 0.9), (-0.2, -1.0), (0.0, 1.2), (0.3, 0.6), (-0.1, -0.8)])
def test_crossing_prediction_with_one_rim_bounce_is_within_3_cm(y0, vy):
    sim = AirHockeySim()
    sim.reset(rest_serve(0.4, y0, -1.5, vy), arm_q=ARMS_ASIDE)  # toward home's goal, at a side rim
    tracker = PuckTracker()
    line = 0.75  # robot frame x of the line in front of home's goal
    for _ in range(6):  # the filter sees positions only, for 0.1 s
        tracker.update(sim.observations()[0, 0:2].astype(float))
        sim.step(hold_commands(ARMS_ASIDE))
    tracker.update(sim.observations()[0, 0:2].astype(float))
    prediction = tracker.predict_crossing(line)
    assert prediction is not None and prediction.bounces == 1
    previous = sim.observations()[0, 0:2].astype(float)
    for step in range(1, 100):
        sim.step(hold_commands(ARMS_ASIDE))
        current = sim.observations()[0, 0:2].astype(float)
        if current[0] < line:
            f = (previous[0] - line) / (previous[0] - current[0])
            actual_y = previous[1] + f * (current[1] - previous[1])
            actual_t = (step - 1 + f) * C.CONTROL_DT_S
            break
        previous = current
    assert abs(prediction.y - actual_y) <= 0.03
    assert abs(prediction.time_s - actual_t) <= 0.04


def test_prediction_by_hand_without_bounce_or_damping():
    config = TrackerConfig(damping_rate=0.0)
    crossing = predict_crossing((1.5, 0.0), (-1.0, 0.2), 0.5, config)
    assert crossing.time_s == pytest.approx(1.0) and crossing.y == pytest.approx(0.2) and crossing.bounces == 0
    # A damped puck that stops short never arrives: v0 / c = 1 / 0.5 = 2 m < 3 m.
    assert predict_crossing((3.5, 0.0), (-1.0, 0.0), 0.5, TrackerConfig(damping_rate=0.5), horizon_s=60) is None


def test_a_bounce_mirrors_the_path():
    config = TrackerConfig(damping_rate=0.0, restitution=1.0, rim_friction=0.0)
    wall = config.wall_y
    crossing = predict_crossing((1.5, wall - 0.1), (-1.0, 0.2), 0.5, config)
    # 0.5 s to the wall, 0.5 s back: 0.1 m below it again, reflected velocity.
    assert crossing.bounces == 1
    assert crossing.y == pytest.approx(wall - 0.1) and crossing.velocity[1] == pytest.approx(-0.2)


def test_predicted_position_by_hand_with_one_bounce():
    config = TrackerConfig(damping_rate=0.0, restitution=1.0, rim_friction=0.0)
    wall = config.wall_y
    # From y = 0.4 at 0.5 m/s the rim (0.48735) is reached after 0.1747 s; 0.5 s in, the puck
    # has come back by the rest of the way: y = 2 wall - 0.65.
    pos, vel = predict_position((1.0, 0.4), (1.0, 0.5), 0.5, config)
    assert pos == pytest.approx([1.5, 2 * wall - 0.65], abs=1e-12)
    assert vel == pytest.approx([1.0, -0.5], abs=1e-12)


def test_predicted_position_decays_as_the_damping_says():
    config = TrackerConfig(damping_rate=0.5)
    pos, vel = predict_position((1.0, 0.0), (0.4, 0.1), 1.2, config)
    decay = math.exp(-0.5 * 1.2)
    assert pos == pytest.approx([1.0 + 0.4 * (1 - decay) / 0.5, 0.1 * (1 - decay) / 0.5], abs=1e-12)
    assert vel == pytest.approx([0.4 * decay, 0.1 * decay], abs=1e-12)
    # Where predict_crossing says the puck crosses a line, predict_position puts it on it.
    crossing = predict_crossing((1.0, 0.3), (-1.2, 0.9), 0.7, config)
    assert crossing is not None and crossing.bounces == 1
    pos, _ = predict_position((1.0, 0.3), (-1.2, 0.9), crossing.time_s, config)
    assert pos == pytest.approx([0.7, crossing.y], abs=1e-9)


def test_predicted_position_matches_the_simulator_across_a_bounce():
    sim = AirHockeySim()
    sim.reset(rest_serve(0.4, 0.1, -1.2, 0.9), arm_q=ARMS_ASIDE)
    start = sim.observations()[0]
    pos, _ = predict_position((start[0], start[1]), (start[3], start[4]), 0.6, TrackerConfig())
    for _ in range(30):  # 0.6 s
        sim.step(hold_commands(ARMS_ASIDE))
    actual = sim.observations()[0, 0:2]
    assert abs(actual[1]) < TrackerConfig().wall_y and start[1] + 0.9 * 0.6 > TrackerConfig().wall_y  # it bounced
    assert np.linalg.norm(pos - actual) <= 0.03
