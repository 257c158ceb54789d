"""The baseline's paths and shot aiming (pure functions)."""

import math

import numpy as np
import pytest

from agents.baseline.planner import (
    BANK_CORNER_Y,
    CONTACT_DISTANCE,
    OPPONENT_GOAL_X,
    OPPONENT_HOME,
    shot_directions,
)
from controllers.skills.path import Path
from controllers.skills.tracker import TrackerConfig, predict_crossing
from envs import constants as C


def test_path_meets_its_end_states_and_follows_through():
    p0, v0, p1, v1 = np.array([0.8, 0.1]), np.array([0.2, -0.1]), np.array([1.0, -0.1]), np.array([1.5, 0.5])
    path = Path(p0, v0, p1, v1, duration=0.3, settle_s=0.15, coast_s=0.06)
    assert path.at(0.0)[0] == pytest.approx(p0) and path.at(0.0)[1] == pytest.approx(v0)
    assert path.at(0.3)[0] == pytest.approx(p1) and path.at(0.3)[1] == pytest.approx(v1)
    # Coasting at v1 for 0.06 s, then braking to rest over 0.15 s (0.5 v1 0.15 further).
    assert path.at(0.33)[0] == pytest.approx(p1 + 0.03 * v1) and path.at(0.33)[1] == pytest.approx(v1)
    assert path.at(0.36 + 0.075)[1] == pytest.approx(0.5 * v1)
    end = p1 + 0.06 * v1 + 0.5 * 0.15 * v1
    assert path.at(0.51)[0] == pytest.approx(end) and path.at(2.0)[0] == pytest.approx(end)
    assert path.at(2.0)[1] == pytest.approx(np.zeros(2))


def test_run_up_from_rest_with_t_2l_over_v_is_constant_acceleration_on_a_line():
    direction = np.array([math.cos(0.4), math.sin(0.4)])
    start, length, speed = np.array([0.9, -0.1]), 0.2, 1.5
    path = Path(start, np.zeros(2), start + length * direction, speed * direction, duration=2 * length / speed)
    for t in np.linspace(0.0, 2 * length / speed, 9)[:-1]:  # (at T the path has stopped: no settle)
        pos, vel = path.at(t)
        offset = pos - start
        assert abs(offset[0] * direction[1] - offset[1] * direction[0]) < 1e-12  # on the line
        assert vel == pytest.approx(speed**2 / (2 * length) * t * direction)  # a = v^2 / 2L


@pytest.mark.parametrize("puck", [(0.9, 0.0), (1.0, 0.25), (1.1, -0.3), (1.25, 0.1)])
def test_bank_shots_are_aimed_at_the_middle_of_the_scoring_window(puck):
    config = TrackerConfig()
    shots = {name: direction for name, direction, _ in shot_directions(np.array(puck), True, 2.5, config)}
    for name, sign in (("bank_left", 1.0), ("bank_right", -1.0)):
        crossing = predict_crossing(puck, tuple(2.5 * shots[name]), OPPONENT_GOAL_X, config, horizon_s=4.0)
        assert crossing is not None and crossing.bounces == 1
        assert crossing.y == pytest.approx(sign * BANK_CORNER_Y, abs=1e-3)
        # The window at this arrival angle: clear of the goal's corner (|y| = 0.125) by a puck
        # radius, and of a mallet waiting at the opponent's home spot by a contact distance.
        angle = math.atan2(abs(crossing.velocity[1]), abs(crossing.velocity[0]))
        corner_limit = C.GOAL_HALF_WIDTH - C.PUCK_RADIUS / math.cos(angle)
        mallet_limit = CONTACT_DISTANCE / math.cos(angle) - (OPPONENT_GOAL_X - OPPONENT_HOME[0]) * math.tan(angle)
        assert mallet_limit + 0.01 < BANK_CORNER_Y < corner_limit - 0.01, (angle, mallet_limit, corner_limit)


def test_defender_margin_by_hand():
    from agents.baseline.planner import (CONTACT_DISTANCE, COVERED_MARGIN, DEFENDER_COVER_MARGIN, DEFENDER_SPEED,
                                         defender_margin)
    from controllers.skills.tracker import TrackerConfig

    model = TrackerConfig(damping_rate=0.0)
    puck, direction = np.array([1.5, 0.0]), np.array([1.0, 0.0])
    # At 1 m/s the puck crosses x = 2.5 at y = 0 after 1 s; a defender 0.3 m aside needs
    # (0.3 - contact - cover margin) / speed to get there.
    reach = 0.3 - CONTACT_DISTANCE - DEFENDER_COVER_MARGIN
    assert defender_margin(puck, direction, 1.0, np.array([2.5, 0.3]), model) == pytest.approx(reach / DEFENDER_SPEED - 1.0)
    # One standing in the way covers it: below every open shot, the nearer its edge the higher.
    covered = defender_margin(puck, direction, 1.0, np.array([2.5, 0.05]), model)
    assert covered == pytest.approx(COVERED_MARGIN + 0.05 - CONTACT_DISTANCE - DEFENDER_COVER_MARGIN)
    assert covered < defender_margin(puck, direction, 1.0, np.array([2.5, 0.3]), model)
