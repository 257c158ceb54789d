"""CNP-B as a Controller: the protocol, re-planning continuity, limits, bad options."""

import numpy as np
import pytest

from controllers.base import Controller
from controllers.cnpb.controller import CnpbController, CnpbControllerConfig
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


def _play_episode(seed: int, switches_per_s: float) -> tuple[int, int]:
    """(violation steps, steps) of one episode of the game against hold with the shipped
    planner under random [x, y, rho, eta] options switching at `switches_per_s`."""
    from agents import HoldAgent
    from controllers.cnpb.shipped import load_shipped_planner
    from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig

    from envs.parallel_env import EnvConfig

    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME, env=EnvConfig(horizon=300)), HoldAgent())
    controller = CnpbController(load_shipped_planner())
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
    return violations, steps


@pytest.mark.xfail(strict=True, reason="the shipped planner (2,000 steps, strategy 3) still breaks a constraint in "
                   "~18 % of control steps of these episodes (the end-effector's height and x edge, README CNP-B); "
                   "issue 17 stays open until it plays them clean")
def test_the_shipped_planner_plays_episodes_without_violations():
    results = [_play_episode(seed, switches_per_s=1.0) for seed in range(10)]
    assert sum(steps for _, steps in results) > 500
    assert [v for v, _ in results] == [0] * 10
