"""The hitting-velocity LP on configurations whose answer is computable on paper."""

import numpy as np
import pytest

from controllers.hitting import HittingLPError, max_hitting_velocity
from controllers.kinematics import ArmKinematics
from envs import constants as C


def test_redundant_pair_of_joints():
    # J = [1, 1]: v = q1_dot + q2_dot, with |q1_dot| <= 1, |q2_dot| <= 2, so v* = 3.
    result = max_hitting_velocity([[1.0, 1.0]], [1.0], [-1.0, -2.0], [1.0, 2.0])
    assert result.speed == pytest.approx(3.0, abs=1e-6)
    assert result.q_dot == pytest.approx([1.0, 2.0], abs=1e-6)


def test_planar_direction_limited_by_one_joint():
    # J picks joints 1 and 2; d = (1, 0): only joint 1 contributes, v* = its limit, 2.
    jac = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    result = max_hitting_velocity(jac, [1.0, 0.0], [-2.0, -1.0, -1.0], [2.0, 1.0, 1.0])
    assert result.speed == pytest.approx(2.0, abs=1e-6)
    # Along (1, 1)/sqrt(2) both joints move equally: v / sqrt(2) <= 1, so v* = sqrt(2).
    diagonal = max_hitting_velocity(jac, [1.0, 1.0], [-2.0, -1.0, -1.0], [2.0, 1.0, 1.0])
    assert diagonal.speed == pytest.approx(np.sqrt(2.0), abs=1e-6)


def test_real_arm_speed_is_consistent_with_its_joint_velocity():
    kin = ArmKinematics()
    _, jac = kin.jacobians(C.Q_HOME)
    result = max_hitting_velocity(jac.ee[:2], [1.0, 0.0], -C.Q_DOT_MAX, C.Q_DOT_MAX)
    assert 0.5 < result.speed < 5.0
    np.testing.assert_allclose(jac.ee[:2] @ result.q_dot, [result.speed, 0.0], atol=1e-6)
    assert np.all(np.abs(result.q_dot) <= C.Q_DOT_MAX + 1e-6)
    # One joint at its limit is what stops it going faster.
    assert np.max(np.abs(result.q_dot) / C.Q_DOT_MAX) == pytest.approx(1.0, abs=1e-5)


def test_infeasibility_is_an_error_not_a_number():
    with pytest.raises(HittingLPError):
        max_hitting_velocity([[1.0, 0.0]], [1.0], [-1.0, -1.0], [-0.5, 1.0])  # q1_dot < 0 forced
    with pytest.raises(HittingLPError):
        max_hitting_velocity([[1.0, 1.0]], [1.0], [1.0, 2.0], [0.0, 3.0])  # lower > upper
    with pytest.raises(ValueError):
        max_hitting_velocity([[1.0, 1.0]], [0.0], [-1.0, -1.0], [1.0, 1.0])  # no direction


def test_lp_matches_an_exact_simplex_solve_on_random_table_poses():
    """osqp's answer (or, where it runs out of iterations near a singular pose, the HiGHS
    fallback's) is the LP's optimum: checked against scipy's simplex on 30 seeded poses."""
    import scipy.linalg
    from scipy.optimize import linprog

    from controllers.hitting import _ray_exit, max_hitting_velocity
    from controllers.kinematics import ArmKinematics, IKError
    from envs import constants as C

    kinematics, rng, checked = ArmKinematics(), np.random.default_rng(7), 0
    limit = 0.8 * C.Q_DOT_MAX
    for _ in range(30):
        try:
            q = kinematics.ik_table_point(np.array([rng.uniform(0.7, 1.25), rng.uniform(-0.4, 0.4)]),
                                          q_init=C.Q_HOME + rng.normal(0, 0.4, C.N_JOINTS))
        except IKError:
            continue
        _, jac = kinematics.jacobians(q)
        angle = rng.uniform(-1.2, 1.2)
        direction = np.array([np.cos(angle), np.sin(angle), 0.0])
        result = max_hitting_velocity(jac.ee, direction, -limit, limit)
        assert _ray_exit(jac.ee, direction, -limit, limit) is not None  # the exact path, not the fallback
        a = np.hstack([(np.linalg.pinv(jac.ee) @ direction)[:, None], scipy.linalg.null_space(jac.ee)])
        exact = linprog(np.r_[-1.0, np.zeros(a.shape[1] - 1)], A_ub=np.vstack([a, -a]), b_ub=np.r_[limit, limit],
                        bounds=[(0, None)] + [(None, None)] * (a.shape[1] - 1), method="highs")
        assert result.speed == pytest.approx(exact.x[0], rel=1e-4)
        assert np.all(np.abs(result.q_dot) <= limit + 1e-6)
        np.testing.assert_allclose(jac.ee @ result.q_dot, result.speed * direction, atol=1e-6)
        checked += 1
    assert checked >= 20


def test_facet_solution_equals_the_simplex_on_random_boxes_and_is_the_path_taken():
    """The zonotope-facet answer (`_ray_exit`) against HiGHS on random 1-, 2- and 3-row
    Jacobians with asymmetric limits (the box's centre off zero); it must be what
    `max_hitting_velocity` returns for generic problems, not a silent fallback."""
    from scipy.optimize import linprog

    from controllers.hitting import _ray_exit

    rng, solved = np.random.default_rng(3), 0
    for trial in range(90):
        m = 1 + trial % 3
        jac = rng.normal(size=(m, 7))
        lower = -rng.uniform(0.5, 2.0, 7)
        upper = rng.uniform(0.5, 2.0, 7)
        direction = rng.normal(size=m)
        direction /= np.linalg.norm(direction)
        fast = _ray_exit(jac, direction, lower, upper)
        # The LP in q_dot directly: max v s.t. J q_dot = v d, l <= q_dot <= u, v >= 0.
        exact = linprog(np.r_[-1.0, np.zeros(7)], A_eq=np.hstack([-direction[:, None], jac]), b_eq=np.zeros(m),
                        bounds=[(0, None)] + list(zip(lower, upper)), method="highs")
        assert fast is not None, f"trial {trial}: generic problem fell back to the LP"
        assert fast.speed == pytest.approx(exact.x[0], rel=1e-9, abs=1e-12)
        assert np.all(fast.q_dot >= lower - 1e-12) and np.all(fast.q_dot <= upper + 1e-12)
        np.testing.assert_allclose(jac @ fast.q_dot, fast.speed * direction, atol=1e-9)
        assert max_hitting_velocity(jac, direction, lower, upper).speed == pytest.approx(fast.speed, rel=1e-12)
        solved += 1
    assert solved == 90


def test_rank_deficient_jacobians_still_get_the_lp_answer():
    # Rows 1 and 2 equal: the facet form does not apply (rank 1 < 2), osqp/HiGHS answer.
    jac = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    result = max_hitting_velocity(jac, [1.0, 1.0], [-1.0, -2.0, -1.0], [1.0, 2.0, 1.0])
    assert result.speed == pytest.approx(3.0 * np.sqrt(2.0), abs=1e-6)


def test_fewer_moving_joints_than_dimensions_take_the_lp_path():
    # Two joints move a 3-D point: a flat zonotope with no facets in 3-D (rank 2 < 3), so the
    # facet form stands aside (a rank test on two singular values alone would not see it).
    from controllers.hitting import _ray_exit

    jac = np.array([[1.0, 0.0, 0.3], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    lower, upper = np.array([-1.0, -2.0, 0.0]), np.array([1.0, 2.0, 0.0])  # joint 3 locked
    assert _ray_exit(jac, np.array([1.0, 0.0, 0.0]), lower, upper) is None
    with pytest.raises(HittingLPError, match="outside the range"):
        max_hitting_velocity(jac, [0.0, 0.0, 1.0], lower, upper)
    result = max_hitting_velocity(jac, [1.0, 1.0, 0.0], lower, upper)
    assert result.speed == pytest.approx(np.sqrt(2.0), abs=1e-6)  # joint 1 binds at 1 rad/s
