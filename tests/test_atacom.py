"""ATACOM: the tangent basis, slack, and safe, accurate motion in the real env."""

import numpy as np
import pytest

from agents import HoldAgent
from conftest import sizes
from controllers.atacom import AtacomConfig, AtacomController, constraint_jacobian, tangent_basis
from controllers.constraints import POSITION_INEQUALITY_ROWS, evaluate
from controllers.kinematics import ArmKinematics
from envs import AirHockeyParallelEnv, EnvConfig, RulesConfig, SimConfig
from envs import constants as C


@pytest.fixture(scope="module")
def kin():
    return ArmKinematics()


def _basis_at(kin, controller, q):
    ev = evaluate(kin, q, np.zeros(C.N_JOINTS))
    g = ev.values[POSITION_INEQUALITY_ROWS]
    slack_rate = controller.config.slack_beta * np.maximum(-g, controller.config.slack_min)
    jac_eq, jac_ineq = ev.ee_jacobian[2], ev.d_dq[POSITION_INEQUALITY_ROWS]
    return tangent_basis(jac_eq, jac_ineq, slack_rate, controller._basis_reference), constraint_jacobian(jac_eq, jac_ineq, slack_rate)


def test_basis_spans_the_null_space_of_the_constraint_jacobian(kin):
    controller = AtacomController(kinematics=kin)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = C.Q_HOME + rng.normal(0, 0.3, C.N_JOINTS)
        basis, jac_c = _basis_at(kin, controller, q)
        assert basis.shape == (C.N_JOINTS + len(POSITION_INEQUALITY_ROWS), C.N_JOINTS - 1)
        assert np.abs(jac_c @ basis).max() < 1e-10  # J_c N_c = 0
        np.testing.assert_allclose(basis.T @ basis, np.eye(C.N_JOINTS - 1), atol=1e-10)
        # and it is all of it: rank(J_c) + dim(N_c) = n + k
        assert np.linalg.matrix_rank(jac_c) + basis.shape[1] == jac_c.shape[1]


def test_basis_changes_smoothly_along_a_trajectory(kin):
    controller = AtacomController(kinematics=kin)
    q_end = C.Q_HOME + np.array([0.6, 0.4, -0.3, 0.5, 0.4, -0.4, 1.0])
    previous = None
    for s in np.linspace(0.0, 1.0, 400):
        basis, _ = _basis_at(kin, controller, C.Q_HOME + s * (q_end - C.Q_HOME))
        if previous is not None:
            assert np.abs(basis - previous).max() < 0.05  # a 2.5 mrad joint step moves it a little
            columns_agree = np.einsum("ij,ij->j", basis, previous)
            assert np.all(columns_agree > 0.99)  # no column flips sign or swaps
        previous = basis


def _env():
    rules = RulesConfig(fault_time_s=None)  # long uninterrupted runs
    return AirHockeyParallelEnv(EnvConfig(sim=SimConfig(rules=rules), horizon=10**6))


@pytest.mark.parametrize("held", sizes(50, 200))
def test_driving_toward_targets_never_violates_a_constraint_and_reaches_them(held):
    """`held` targets held 1 s each, then 4 x as many that switch every step, half of them
    outside the option box (1,000 in all in the full run). Zero violations on the observed
    state throughout.

    Reachable, for the 1 s reach check, means: inside the option box, within 1.25 m of the
    base axis (beyond, the arm is close to full extension and near-singular), and at most
    0.4 m from where the end-effector is (farther needs more than 1 s at the joints'
    velocity limits).
    """
    env = _env()
    observations, _ = env.reset(seed=0)
    controller = AtacomController()
    controller.reset(observations["home"][6:13].astype(float))
    opponent = HoldAgent()
    rng = np.random.default_rng(0)
    violations, slack_min, steps = 0, np.inf, 0

    def step(target):
        nonlocal observations, violations, slack_min, steps
        command = controller.command(observations["home"], target)
        observations, _, _, _, infos = env.step({"home": command, "away": opponent.act(None)})
        violations += infos["home"]["violation"]
        slack_min = min(slack_min, controller.last_step.slack.min())
        steps += 1
        assert env.agents, infos["home"]["outcome"]

    reach_steps = []
    for _ in range(held):
        ee = env.sim.site_pos_robot("ee")[0, :2]
        while True:
            target = np.array([rng.uniform(0.61, 1.31), rng.uniform(-0.45, 0.45)])
            if np.linalg.norm(target - ee) <= 0.4 and np.hypot(*target) <= 1.25:
                break
        reached = None
        for k in range(50):
            step(target)
            if reached is None and np.linalg.norm(env.sim.site_pos_robot("ee")[0, :2] - target) < 0.02:
                reached = k + 1
        reach_steps.append(reached)
    for i in range(4 * held):
        if i % 2:
            target = np.array([rng.uniform(-1.0, 3.0), rng.uniform(-1.5, 1.5)])  # far outside the box
        else:
            target = np.array([rng.uniform(0.61, 1.31), rng.uniform(-0.45, 0.45)])
        step(target)
    assert None not in reach_steps, reach_steps
    assert max(reach_steps) <= 50
    assert violations == 0, f"{violations} violations in {steps} steps"
    assert slack_min >= 0.0


def test_option_outside_the_box_is_clipped_to_it():
    cfg = AtacomConfig()
    obs = np.zeros(20)
    obs[6:13] = C.Q_HOME
    outside, corner = AtacomController(cfg), AtacomController(cfg)
    for c in (outside, corner):
        c.reset(C.Q_HOME)
    a = outside.command(obs, np.array([5.0, 7.0]))
    b = corner.command(obs, np.array([cfg.option_x_range[1], cfg.option_y_abs_max]))
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "obs_patch, option, message",
    [
        (None, [np.nan, 0.0], "non-finite"),
        (("q", np.nan), [1.0, 0.0], "non-finite"),
        (None, [1.0, 0.0, 0.0], "option"),
        (("short", None), [1.0, 0.0], "20-float"),
    ],
)
def test_bad_input_raises_value_error(obs_patch, option, message):
    controller = AtacomController()
    controller.reset(C.Q_HOME)
    obs = np.zeros(20)
    obs[6:13] = C.Q_HOME
    if obs_patch is not None:
        kind, value = obs_patch
        obs = obs[:10] if kind == "short" else obs
        if kind == "q":
            obs[8] = value
    with pytest.raises(ValueError, match=message):
        controller.command(obs, np.array(option))


def test_config_rejects_a_slack_that_could_cross_zero():
    with pytest.raises(ValueError, match="slack"):
        AtacomConfig(slack_beta=30.0, action_max=3.0)


def test_joint_reference_integrates_trapezoidally_and_resyncs():
    from controllers.reference import JointReference

    ref = JointReference(q_limit=np.full(C.N_JOINTS, 2.0), resync_threshold=0.05)
    ref.reset(np.zeros(C.N_JOINTS))
    command = ref.advance(np.full(C.N_JOINTS, 1.0))
    # From rest to 1 rad/s in 20 ms: the mean velocity 0.5 rad/s gives 0.01 rad.
    np.testing.assert_allclose(command[0], 0.01)
    np.testing.assert_allclose(command[1], 1.0)
    command = ref.advance(np.full(C.N_JOINTS, 1.0))
    np.testing.assert_allclose(command[0], 0.03)
    # Limits clip the position; a measurement far from the reference takes over.
    assert ref.sync(np.full(C.N_JOINTS, 0.03), np.zeros(C.N_JOINTS)) is ref.q
    q = ref.sync(np.full(C.N_JOINTS, 0.5), np.full(C.N_JOINTS, 0.2))
    np.testing.assert_allclose(q, 0.5)
    np.testing.assert_allclose(ref.q_dot, 0.2)
    ref.reset(np.full(C.N_JOINTS, 1.99))
    np.testing.assert_allclose(ref.advance(np.full(C.N_JOINTS, 2.0))[0], 2.0)
