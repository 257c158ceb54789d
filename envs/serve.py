"""Where and how the puck is put into play at the start of an episode.

A `Serve` is for one side: the player who must play the puck. In `REST` mode the puck lies
still in that player's half (the thesis serve/hit task and the game after a goal); in
`LAUNCH` mode it starts in the opponent's half and is shot toward that player's goal (the
defend task). Sampling is a pure function of the config, the side and a Generator.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from envs import constants as C
from envs.constants import GOAL_HALF_WIDTH
from envs.frames import position_robot_to_world, vector_robot_to_world


class ServeMode(enum.Enum):
    REST = "rest"
    LAUNCH = "launch"


@dataclass(frozen=True)
class ServeConfig:
    mode: ServeMode = ServeMode.REST
    """REST: puck at rest in the server's half; LAUNCH: shot at the server's goal."""
    x_range_robot: tuple[float, float] = field(default_factory=lambda: (C.GEOMETRY.x_robot(-0.7),
                                                                          C.GEOMETRY.x_robot(-0.2)))
    """REST: puck x in the server's base frame (m): 0.7 to 0.2 m before the centre line
    (0.81, 1.31), the reference hit task's range."""
    y_abs_max: float = 0.39
    """REST: |puck y| in the server's base frame (m)."""
    launch_x_range_robot: tuple[float, float] = field(default_factory=lambda: (C.GEOMETRY.x_robot(0.19),
                                                                                 C.GEOMETRY.x_robot(0.69)))
    """LAUNCH: start x in the defender's base frame (m): 0.19 to 0.69 m into the opponent's
    half (1.7, 2.2)."""
    launch_y_abs_max: float = 0.35
    """LAUNCH: |start y| (m)."""
    launch_speed_range: tuple[float, float] = (1.0, 2.0)
    """LAUNCH: puck speed (m/s)."""
    launch_aim_y_abs_max: float = GOAL_HALF_WIDTH - 0.02
    """LAUNCH: the aim point's |y| on the defender's goal line (m)."""

    def __post_init__(self) -> None:
        for name in ("x_range_robot", "launch_x_range_robot", "launch_speed_range"):
            low, high = getattr(self, name)
            if not low <= high:
                raise ValueError(f"ServeConfig.{name}: low {low} > high {high}")


@dataclass(frozen=True)
class Serve:
    side: str
    """The player who must play the puck."""
    puck_pos_world: np.ndarray
    """(2,) puck centre, world frame (m)."""
    puck_vel_world: np.ndarray
    """(2,) puck velocity, world frame (m/s)."""


def sample_serve(config: ServeConfig, side: str, rng: np.random.Generator) -> Serve:
    if config.mode is ServeMode.REST:
        pos_robot = np.array(
            [rng.uniform(*config.x_range_robot), rng.uniform(-config.y_abs_max, config.y_abs_max)]
        )
        vel_robot = np.zeros(2)
    else:
        pos_robot = np.array(
            [
                rng.uniform(*config.launch_x_range_robot),
                rng.uniform(-config.launch_y_abs_max, config.launch_y_abs_max),
            ]
        )
        goal_line_x_robot = C.GEOMETRY.own_end_x_robot  # same for both sides
        aim = np.array(
            [goal_line_x_robot, rng.uniform(-config.launch_aim_y_abs_max, config.launch_aim_y_abs_max)]
        )
        direction = (aim - pos_robot) / np.linalg.norm(aim - pos_robot)
        vel_robot = direction * rng.uniform(*config.launch_speed_range)
    return Serve(
        side=side,
        puck_pos_world=position_robot_to_world(pos_robot, side),
        puck_vel_world=vector_robot_to_world(vel_robot, side),
    )
