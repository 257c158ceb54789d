"""CNP-B as a Controller: the protocol, re-planning continuity, limits, bad options."""

import numpy as np
import pytest

from controllers.base import Controller
from controllers.cnpb.controller import CnpbController, CnpbControllerConfig, brake
from controllers.cnpb.network import CnpbNetwork, PlannerConfig
from envs import constants as C


def _obs(q):
    obs = np.zeros(20)
    obs[6:13] = q
    return obs


def test_replanning_on_a_switch_starts_at_the_commanded_state_and_stays_within_limits():
    # Unverified: an untrained network's plans are followed whatever they do, so every switch re-plans.
    controller = CnpbController(CnpbNetwork(PlannerConfig(hidden=(32, 32))), CnpbControllerConfig(verify=False))
    assert isinstance(controller, Controller)
    controller.reset(C.Q_HOME)
    rng = np.random.default_rng(0)
    options = [np.array([*rng.uniform(C.GEOMETRY.option_low, C.GEOMETRY.option_high), rng.uniform(-1, 1),
                         rng.uniform(0, 1)]) for _ in range(6)]
    commands = []
    for k in range(120):
        option = options[k // 20]  # a switch every 20 steps (2.5 per s), mid-plan
        if k and k % 20 == 0:
            before = controller.commanded_state()
        commands.append(controller.command(_obs(C.Q_HOME), option))
        if k and k % 20 == 0:
            start = controller._plan.state(0.0)
            for a, b in zip(before, start):
                np.testing.assert_allclose(a, b, atol=1e-6)  # q, q_dot, q_ddot continuous across the switch
    commands = np.array(commands)
    assert controller.plans >= 6
    assert (np.abs(commands[:, 1]) <= C.LIMIT_SCALE * C.Q_DOT_MAX + 1e-12).all()
    assert (np.abs(commands[:, 0]) <= C.LIMIT_SCALE * C.Q_MAX + 1e-12).all()


def test_bad_options_are_errors():
    controller = CnpbController(CnpbNetwork(PlannerConfig(hidden=(32, 32))))
    controller.reset(C.Q_HOME)
    for bad in ([1.0, np.nan], [1.0, 0.0, 0.0], [[1.0, 0.0]]):
        with pytest.raises(ValueError, match="CNP-B takes an option"):
            controller.command(_obs(C.Q_HOME), np.array(bad))


def _play_episode(seed: int, switches_per_s: float, verify: bool = True) -> tuple[int, int, int, int]:
    """(violating steps, steps, options refused, options planned) of one episode of the game
    against hold with the shipped planner under random [x, y, rho, eta] options switching at
    `switches_per_s`."""
    from agents import HoldAgent
    from controllers.cnpb.shipped import load_shipped_planner
    from envs.parallel_env import EnvConfig
    from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig

    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME, env=EnvConfig(horizon=300)), HoldAgent())
    controller = CnpbController(load_shipped_planner(), CnpbControllerConfig(verify=verify))
    rng = np.random.default_rng(seed)
    draw = lambda: np.array([*rng.uniform(C.GEOMETRY.option_low, C.GEOMETRY.option_high),  # noqa: E731
                             rng.uniform(-1.0, 1.0), rng.uniform(0.0, 1.0)])
    obs, _ = env.reset(seed=seed)
    controller.reset(obs[6:13].astype(float))
    option, violations, steps, done = draw(), 0, 0, False
    while not done:
        if rng.random() < switches_per_s * C.CONTROL_DT_S:
            option = draw()
        obs, _, terminated, truncated, info = env.step(controller.command(obs, option))
        violations += bool(info["violation"])
        steps += 1
        done = terminated or truncated
    return violations, steps, controller.refusals, len(controller.planning_s)


def test_the_shipped_planner_plays_episodes_without_violations():
    results = [_play_episode(seed, switches_per_s=1.0) for seed in range(10)]
    assert sum(r[1] for r in results) > 2000
    assert [r[0] for r in results] == [0] * 10
    # Clean because its plans keep the rules, not because it refuses to move: most options are
    # adopted (measured: 5 of 69 refused), and the planner alone is nearly clean too.
    refused, planned = sum(r[2] for r in results), sum(r[3] for r in results)
    assert planned >= 50 and refused <= 0.2 * planned
    raw = [_play_episode(seed, switches_per_s=1.0, verify=False) for seed in range(10)]
    assert sum(r[0] for r in raw) <= 0.005 * sum(r[1] for r in raw) and sum(r[2] for r in raw) == 0


def test_a_plan_that_arrives_moving_hands_over_to_its_stop_without_a_jerk():
    """Position and velocity commands stay consistent (Δq = dt × mean q̇, trapezoid) through a
    hit's arrival and the stop that follows: carrying the time past the plan's end into the
    stop matters (holding the end's position with its velocity kicked a joint by 1 rad/s)."""
    from controllers.cnpb.shipped import load_shipped_planner

    controller = CnpbController(load_shipped_planner())
    controller.reset(C.Q_HOME)
    option = np.array([1.1, 0.1, 0.3, 1.0])  # a full-speed hit toward the far side
    commands = np.array([controller.command(_obs(C.Q_HOME), option) for _ in range(120)])
    assert controller.refusals == 0 and controller._then is None  # the hit, then its stop, both followed
    assert np.abs(commands[:, 1]).max() > 0.5  # it moved fast
    q, q_dot = commands[:, 0], commands[:, 1]
    mismatch = np.abs(np.diff(q, axis=0) - C.CONTROL_DT_S * 0.5 * (q_dot[1:] + q_dot[:-1]))
    assert mismatch.max() < 2e-3
    np.testing.assert_allclose(q_dot[-1], 0.0, atol=1e-9)  # at rest at the end


def test_the_brake_stops_every_joint_together_at_its_bound():
    q = np.linspace(-0.3, 0.3, 7)
    q_dot = np.array([1.0, -0.5, 0.0, 0.25, 2.0, -1.0, 0.1])
    q_ddot_max = np.full(7, 4.0)
    stop = brake(q, q_dot, q_ddot_max, samples=65)
    # Joint 5 has the least room: T = 2.0 / 4.0 = 0.5 s; it runs on q_dot T / 2.
    assert stop.duration == pytest.approx(0.5)
    np.testing.assert_allclose(stop.q[0], q)
    np.testing.assert_allclose(stop.q_dot[0], q_dot)
    np.testing.assert_allclose(stop.q[-1], q + 0.25 * q_dot, atol=1e-12)
    np.testing.assert_allclose(stop.q_dot[-1], 0.0, atol=1e-12)
    np.testing.assert_allclose(stop.q_ddot, np.broadcast_to(-q_dot / 0.5, (65, 7)))
    assert np.abs(stop.q_ddot).max() == pytest.approx(4.0)
    assert (np.diff(np.abs(stop.q_dot), axis=0) <= 1e-12).all()  # speeds only fall
    mid_q, mid_q_dot, _ = stop.state(0.25)
    np.testing.assert_allclose(mid_q, q + q_dot * 0.25 - q_dot * 0.25**2 / 1.0)
    np.testing.assert_allclose(mid_q_dot, 0.5 * q_dot)
    with pytest.raises(ValueError, match="brake_fraction"):
        CnpbControllerConfig(brake_fraction=0.0)


def _full_speed_hits_adopted(config: CnpbControllerConfig) -> int:
    """Of 20 full-speed hits from home toward the opponent's goal (the shipped planner), how
    many the controller adopts as hits (a plan arriving moving, its stop queued)."""
    from controllers.cnpb.shipped import load_shipped_planner

    controller = CnpbController(load_shipped_planner(), config)
    rng = np.random.default_rng(0)
    adopted = 0
    for _ in range(20):
        x, y = rng.uniform(0.75, 1.25), rng.uniform(-0.35, 0.35)
        option = np.array([x, y, np.arctan2(-y, C.GEOMETRY.opponent_end_x_robot - x), 1.0])
        controller.reset(C.Q_HOME)
        controller.command(_obs(C.Q_HOME), option)
        adopted += controller._then is not None
    return adopted


def test_the_brake_lets_full_speed_hits_through_that_the_planned_return_lost():
    # The network's stop, back to the hit's target at rest, overshoots the joint speed limits,
    # and the option falls back to arriving at rest (measured: 126 of 196 hits lost).
    braked, returned = _full_speed_hits_adopted(CnpbControllerConfig()), _full_speed_hits_adopted(
        CnpbControllerConfig(brake_fraction=None))
    assert braked >= 19 and returned <= 12


def test_options_whose_plans_break_the_rules_are_refused_and_the_arm_stays_safe():
    # An untrained network plans the straight joint line to the goal in 1 s: the mallet leaves
    # the table's height on the way, so verification refuses it and the arm holds still.
    controller = CnpbController(CnpbNetwork(PlannerConfig(hidden=(32, 32))))
    controller.reset(C.Q_HOME)
    commands = [controller.command(_obs(C.Q_HOME), np.array([1.25, 0.4])) for _ in range(5)]
    commands += [controller.command(_obs(C.Q_HOME), np.array([0.7, -0.4, 0.0, 0.5])) for _ in range(5)]
    assert controller.refusals == 2
    np.testing.assert_allclose(np.array(commands)[:, 0], np.broadcast_to(C.Q_HOME, (10, 7)), atol=1e-12)
    assert np.abs(np.array(commands)[:, 1]).max() == 0.0
    with pytest.raises(ValueError, match="margin"):
        CnpbControllerConfig(margin_m=-0.01)


def test_the_numpy_form_of_the_network_gives_the_torch_networks_outputs():
    import torch

    from controllers.cnpb.shipped import load_shipped_planner

    rng = np.random.default_rng(2)
    rows = (rng.normal(size=(5, 3, 7)) * [[[1.0]], [[2.0]], [[20.0]], [[1.0]], [[2.0]]]).astype(np.float32)
    for network in (load_shipped_planner(), CnpbNetwork(PlannerConfig(hidden=(32, 16)))):
        torch.nn.init.normal_(network.time_head.weight)  # the untrained heads start at zero
        frozen = network.frozen()
        with torch.no_grad():
            expected = network(*torch.from_numpy(rows))
        for got, want in zip(frozen(*rows), expected):
            assert isinstance(got, np.ndarray)
            np.testing.assert_allclose(got, want.numpy(), rtol=1e-5, atol=1e-5)
