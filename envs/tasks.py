"""Single-agent Gymnasium views of the two-player env, with a fixed opponent.

The learner plays one side (`TaskConfig.side`); the opponent is any object with the agent
interface (`reset(seed)`, `act(obs) -> (2, 7)`) and plays the other side on its own
observations. Observation and action spaces are those of `AirHockeyParallelEnv`.

Tasks
    hit     (thesis serve task) the puck rests in the learner's half; success — and
            termination — when the puck reaches the opponent's half.
    defend  the puck is shot at the learner's goal from the opponent's half at 1-2 m/s;
            success when the learner has touched it and it is either back in the opponent's
            half or slower than `TaskConfig.stopped_speed` in the learner's half; failure on
            a goal against.
    game    the full game; the episode ends by the rules of `envs.rules`.
Every task also ends on the env's own terminations (fault, stuck, off table, blow-up) and is
truncated at the horizon. `info["success"]` says whether the task was achieved.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace
from typing import Protocol

import gymnasium
import numpy as np

from envs import constants as C
from envs.obs_layout import PUCK_VEL_XY, PUCK_X
from envs.parallel_env import AirHockeyParallelEnv, EnvConfig, observation_for
from envs.serve import ServeMode


class Task(enum.Enum):
    HIT = "hit"
    DEFEND = "defend"
    GAME = "game"


class Opponent(Protocol):
    def reset(self, seed: int | None = None) -> None: ...

    def act(self, obs: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class TaskConfig:
    task: Task = Task.HIT
    side: str = "home"
    """The side the learner plays."""
    env: EnvConfig = field(default_factory=EnvConfig)
    """The two-player env; its serve mode is set by the task (hit: rest, defend: launch)."""
    stopped_speed: float = 0.1
    """defend: a touched puck slower than this (m/s) in the learner's half counts as stopped."""

    def __post_init__(self) -> None:
        if self.side not in C.ROBOTS:
            raise ValueError(f"TaskConfig.side must be one of {C.ROBOTS}, got {self.side!r}")


def _env_config_for(config: TaskConfig) -> EnvConfig:
    if config.task is Task.HIT:
        return replace(config.env, serve=replace(config.env.serve, mode=ServeMode.REST))
    if config.task is Task.DEFEND:
        return replace(config.env, serve=replace(config.env.serve, mode=ServeMode.LAUNCH))
    return config.env


class AirHockeyTaskEnv(gymnasium.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": round(1.0 / C.CONTROL_DT_S)}

    def __init__(self, config: TaskConfig, opponent: Opponent, render_mode: str | None = None) -> None:
        self.config = config
        self.opponent = opponent
        self.render_mode = render_mode
        self.env = AirHockeyParallelEnv(_env_config_for(config), render_mode=render_mode)
        self.side = config.side
        self.opponent_side = C.other(config.side)
        self.observation_space = self.env.observation_space(self.side)
        self.action_space = self.env.action_space(self.side)
        self._opponent_obs: np.ndarray | None = None
        self._touched = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        # hit and defend always start with the learner's serve; the game follows the rules
        # unless `options={"server": ...}` names a side (a seeded training run that resets
        # with a fresh seed each episode passes the rules' server on).
        if self.config.task is Task.GAME:
            server_options = {"server": options["server"]} if options and "server" in options else None
        else:
            server_options = {"server": self.side}
        observations, infos = self.env.reset(seed=seed, options=server_options)
        self.opponent.reset(seed=None if seed is None else seed + 1)
        self._opponent_obs = observations[self.opponent_side]
        self._touched = False
        return observations[self.side], infos[self.side]

    def step(self, action):
        if self._opponent_obs is None:
            raise RuntimeError("step() before reset()")
        # The opponent plays on the thesis observation unless it needs the learner's
        # end-effector (a snapshot trained on it): the env appends that for the learner.
        opponent_obs = observation_for(self.opponent, self._opponent_obs, share_opponent_ee=False)
        actions = {self.side: action, self.opponent_side: self.opponent.act(opponent_obs)}
        observations, rewards, terminations, truncations, infos = self.env.step(actions)
        self._opponent_obs = observations[self.opponent_side]
        obs, info = observations[self.side], dict(infos[self.side])
        events = info["events"]
        if self.side in events.hits:
            self._touched = True
        success, done = self._success(obs, events)
        info["success"] = success
        # Plain Python types, as Gymnasium's API (and Stable-Baselines3's checker) asks.
        terminated = bool(terminations[self.side] or done)
        truncated = bool(truncations[self.side]) and not terminated
        return obs, float(rewards[self.side]), terminated, truncated, info

    def render(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()

    def _success(self, obs: np.ndarray, events) -> tuple[bool, bool]:
        """(success, task over) after this step."""
        in_opponent_half = float(obs[PUCK_X]) > C.GEOMETRY.centre_x_robot
        task = self.config.task
        if task is Task.HIT:
            return in_opponent_half, in_opponent_half
        if task is Task.DEFEND:
            if events.scorer is not None:
                return events.scorer == self.side, True
            speed = float(np.hypot(*obs[PUCK_VEL_XY]))
            stopped = not in_opponent_half and speed < self.config.stopped_speed
            achieved = self._touched and (in_opponent_half or stopped)
            return achieved, achieved
        return events.scorer == self.side, False
