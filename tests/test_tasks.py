"""Gymnasium single-agent views: conformance and task outcomes."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from agents import HoldAgent
from envs import constants as C
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig


@pytest.mark.parametrize("task", list(Task))
@pytest.mark.parametrize("side", C.ROBOTS)
def test_tasks_pass_gymnasium_env_checker(task, side):
    check_env(AirHockeyTaskEnv(TaskConfig(task=task, side=side), HoldAgent()), skip_render_check=True)


@pytest.mark.parametrize("task", list(Task))
def test_tasks_pass_stable_baselines3_env_checker_with_plain_python_types(task):
    env = AirHockeyTaskEnv(TaskConfig(task=task), HoldAgent())
    assert env.action_space.shape == (2 * C.N_JOINTS,)
    # warn=False: SB3's only remark is its advice to normalise the action box to [-1, 1].
    sb3_check_env(env, warn=False)
    env.reset(seed=0)
    _, reward, terminated, truncated, _ = env.step(env.action_space.sample())
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool


def test_hit_task_serves_at_rest_in_the_learners_half_and_succeeds_in_the_opponents():
    env = AirHockeyTaskEnv(TaskConfig(task=Task.HIT, side="away"), HoldAgent())
    obs, _ = env.reset(seed=4)
    assert 0.81 <= obs[0] <= 1.31 and abs(obs[1]) <= 0.39 and np.all(obs[3:5] == 0)
    hold = HoldAgent().act(obs)
    _, _, terminated, _, info = env.step(hold)
    assert not terminated and not info["success"]
    # Stage the puck sliding into the opponent's half: the task is achieved.
    env.env.sim.set_puck(np.array([0.05, 0.3]), np.array([-1.0, 0.0]))
    for _ in range(10):
        _, _, terminated, _, info = env.step(hold)
        if terminated:
            break
    assert terminated and info["success"]


def test_defend_task_shoots_at_the_learner_and_a_goal_against_is_a_failure():
    env = AirHockeyTaskEnv(TaskConfig(task=Task.DEFEND), HoldAgent())
    obs, _ = env.reset(seed=1)
    assert obs[0] > 1.51 and obs[3] < -0.5  # in the opponent's half, coming at us
    env.env.sim.set_puck(np.array([-0.7, 0.1]), np.array([-2.0, 0.0]))  # past the mallet
    hold = HoldAgent().act(obs)
    for _ in range(30):
        _, reward, terminated, _, info = env.step(hold)
        if terminated:
            break
    assert terminated and not info["success"] and info["outcome"] == "goal"
    assert reward == -200.0
