"""A user's first check: uniformly random in-range actions (the action space's own `sample()`)
never blow the simulation up; what the robot could not follow counts as a violation."""

import numpy as np
import pytest

from agents import HoldAgent
from envs import AirHockeyParallelEnv, EnvConfig
from envs import constants as C
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig

EPISODES, HORIZON = 50, 100  # the blow-ups came within ~3 steps


@pytest.mark.parametrize("task", list(Task), ids=lambda t: t.value)
def test_random_actions_on_a_task_view_never_blow_up(task):
    env = AirHockeyTaskEnv(TaskConfig(task=task, env=EnvConfig(horizon=HORIZON)), opponent=HoldAgent())
    env.action_space.seed(0)
    outcomes, violations, steps = [], 0, 0
    for episode in range(EPISODES):
        env.reset(seed=episode)
        while True:
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            violations += info["violation"]
            steps += 1
            if terminated or truncated:
                break
        outcomes.append(info["outcome"])
    assert outcomes.count("blowup") == 0, outcomes
    assert steps >= EPISODES * 10
    assert violations > steps / 2  # random targets mostly exceed the one-step reach: clipped, counted
    env.close()


def test_random_actions_on_the_two_player_env_never_blow_up():
    env = AirHockeyParallelEnv(EnvConfig(horizon=HORIZON))
    for side in C.ROBOTS:
        env.action_space(side).seed(C.ROBOTS.index(side))
    blowups, clipped = 0, np.zeros(2)
    for episode in range(EPISODES):
        env.reset(seed=episode)
        while env.agents:
            actions = {side: env.action_space(side).sample() for side in env.agents}
            _, _, terminations, _, infos = env.step(actions)
            blowups += infos["home"]["outcome"] == "blowup"
            clipped += [infos[side]["command_clipped"] for side in C.ROBOTS]
    assert blowups == 0
    assert (clipped > 0).all()
    env.close()


def test_a_command_within_one_steps_reach_is_followed_as_given(sim):
    """The reach limit leaves a feasible command alone: no clip, no violation."""
    from conftest import rest_serve

    sim.reset(rest_serve())
    commands = np.zeros((2, 2, C.N_JOINTS))
    commands[:, 0] = C.Q_HOME + 0.9 * C.Q_DOT_MAX * C.CONTROL_DT_S
    result = sim.step(commands)
    assert not result.command_clipped.any()
    commands[:, 0] = C.Q_HOME + 3 * C.Q_DOT_MAX * C.CONTROL_DT_S  # beyond it: clipped and counted
    result = sim.step(commands)
    assert result.command_clipped.all() and result.violated.all()


def test_random_actions_keep_every_observation_in_its_space():
    """With the arms free to go anywhere in range (no blow-up ends the episode), every
    observation, the opponent's end-effector included, stays inside the observation space."""
    env = AirHockeyParallelEnv(EnvConfig(horizon=HORIZON, opponent_ee_in_obs=True))
    space = env.observation_space("home")
    env.action_space("home").seed(3)
    env.action_space("away").seed(4)
    for episode in range(10):
        observations, _ = env.reset(seed=episode)
        while env.agents:
            for side in C.ROBOTS:
                assert space.contains(observations[side]), (side, observations[side])
            observations, _, _, _, _ = env.step({side: env.action_space(side).sample() for side in env.agents})
    # The far end of that reach: the away arm stretched out flat behind its base.
    env.reset(seed=0)
    stretched = np.zeros(C.N_JOINTS)
    stretched[0], stretched[1] = 2.9, 1.5
    env.sim.set_arms(np.stack([C.Q_HOME, stretched]), np.zeros((2, C.N_JOINTS)))
    seen = env._observations()["home"]
    assert seen[20] > 2 * C.GEOMETRY.base_x + 1.0 and space.contains(seen), seen[20:]
    env.close()
