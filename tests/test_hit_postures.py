"""The baseline's shipped table of fast hitting postures."""

import math

import numpy as np
import pytest

from controllers.skills.hit_postures import TABLE_PATH, HitPostureTable, PostureGrid, best_posture
from controllers.hitting import max_hitting_velocity
from controllers.kinematics import ArmKinematics
from envs import constants as C


@pytest.fixture(scope="module")
def table():
    return HitPostureTable.load()


def test_the_shipped_table_covers_its_grid_and_puts_the_mallet_on_each_point(table):
    kinematics = ArmKinematics()
    xs, ys, angles = table.grid.axes()
    assert table.postures.shape == (len(xs), len(ys), len(angles), C.N_JOINTS)
    assert np.isfinite(table.postures).all() and (table.speeds > 0).all()
    rng = np.random.default_rng(0)
    for _ in range(20):
        i, j, k = rng.integers(len(xs)), rng.integers(len(ys)), rng.integers(len(angles))
        ee = kinematics.ee_pos(table.postures[i, j, k])
        np.testing.assert_allclose(ee, [xs[i], ys[j], C.EE_Z_DESIRED], atol=1e-3)
        assert np.all(np.abs(table.postures[i, j, k]) <= 0.9 * C.Q_MAX)


def test_a_table_posture_hits_faster_than_the_ik_solution_nearest_home(table):
    kinematics, limit = ArmKinematics(), 0.8 * C.Q_DOT_MAX
    gains = []
    for hit, angle in (((0.9, 0.0), 0.0), ((1.0, 0.2), -30.0), ((1.1, -0.2), 30.0), ((0.8, 0.3), -45.0)):
        direction = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle)), 0.0])
        home_branch = kinematics.ik_table_point(np.array(hit), q_init=C.Q_HOME)
        fast = kinematics.ik_table_point(np.array(hit), q_init=table.posture_for(np.array(hit), direction[:2]))
        speeds = [max_hitting_velocity(kinematics.jacobians(q)[1].ee, direction, -limit, limit).speed
                  for q in (home_branch, fast)]
        gains.append(speeds[1] / speeds[0])
    assert min(gains) >= 0.95 and np.median(gains) > 1.1, gains


def test_best_posture_keeps_to_the_home_branch():
    grid = PostureGrid(seeds=8)
    q, speed = best_posture(ArmKinematics(), np.array([1.0, 0.1]), np.array([1.0, 0.0]), grid, np.random.default_rng(1))
    nearest = ArmKinematics().ik_table_point(np.array([1.0, 0.1]), q_init=C.Q_HOME)
    assert speed > 0 and np.linalg.norm(q - nearest) <= grid.max_turn_rad


def test_a_table_of_another_shape_is_refused(tmp_path):
    table = HitPostureTable.load()
    bad = HitPostureTable(PostureGrid(x=(0.62, 1.28, 3)), table.postures, table.speeds)
    bad.save(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match="do not match the grid"):
        HitPostureTable.load(tmp_path / "bad.npz")
    assert TABLE_PATH.exists()
