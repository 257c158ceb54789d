"""Names and facts of the air hockey scene, in one place.

Every body, site, joint, actuator and sensor name used in code comes from here; nothing
indexes `qpos` with magic slices. Numbers are the facts of shared/DESIGN.md (SI units,
radians). World frame: table centre at the origin, table top at z = 0, x along the length.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

ASSETS_DIR = Path(__file__).resolve().parent / "assets"
SCENE_XML = ASSETS_DIR / "scene.xml"
ROBOT_XML = ASSETS_DIR / "iiwa14.xml"

#: The two players. `home` defends the goal at x < 0, `away` the goal at x > 0.
ROBOTS: tuple[str, str] = ("home", "away")
N_JOINTS = 7

# --- timing -------------------------------------------------------------------------------
PHYSICS_DT_S = 0.001
SUBSTEPS = 20
CONTROL_DT_S = PHYSICS_DT_S * SUBSTEPS  # 50 Hz

# --- geometry: a few primitives, everything else derived -----------------------------------
def round_length(x: float) -> float:
    """A derived length to the nanometre: 1.51 - 0.7 is then exactly the float 0.81, so a
    derived bound equals the literal it replaces and seeded runs stay bit for bit the same."""
    return round(x, 9)


@dataclass(frozen=True)
class TableGeometry:
    """The table and where the robots stand: the primitives every bound of the game is
    derived from (one definition each, below). Lengths in m; world frame unless named."""

    half_length: float = 0.974
    """Inner edge of the end rims, |x|."""
    half_width: float = 0.519
    """Inner edge of the long rims, |y|."""
    goal_half_width: float = 0.125
    puck_radius: float = 0.03165
    mallet_radius: float = 0.04815
    base_x: float = 1.51
    """|x| of both robot bases."""
    table_height_robot: float = 0.1
    """The table top's height above the bases (bases at world z = -0.1)."""
    ee_height_above_table: float = 0.0645
    """The end-effector's desired height above the table (where the hanging mallet meets
    the puck)."""
    rim_half_thickness: float = 0.045
    rim_half_height: float = 0.02
    option_margin_end: float = 0.074
    """The option box (thesis code: x in [0.61, 1.31], |y| <= 0.45, robot frame) spans from
    this far in front of the player's own end line ..."""
    option_margin_centre: float = 0.2
    """... to this far before the centre line, ..."""
    option_margin_side: float = 0.069
    """... and to this far inside the long rims."""

    # The end-effector box of the constraints (DESIGN.md "Rules"), robot frame.
    @property
    def ee_x_min(self) -> float:
        """The mallet's edge at its own end line (0.58415)."""
        return round_length(self.base_x - self.half_length + self.mallet_radius)

    @property
    def ee_y_abs_max(self) -> float:
        """The mallet's edge at a long rim (0.47085)."""
        return round_length(self.half_width - self.mallet_radius)

    @property
    def ee_z_desired(self) -> float:
        return round_length(self.table_height_robot + self.ee_height_above_table)

    # Lines across the table, robot frame x.
    @property
    def centre_x_robot(self) -> float:
        """The centre line: the puck is in a robot's own half below it."""
        return self.base_x

    @property
    def own_end_x_robot(self) -> float:
        return round_length(self.base_x - self.half_length)

    @property
    def opponent_end_x_robot(self) -> float:
        return round_length(self.base_x + self.half_length)

    def x_robot(self, x_from_centre: float) -> float:
        """A robot-frame x given as the distance from the centre line toward the opponent
        (negative: into the robot's own half)."""
        return round_length(self.base_x + x_from_centre)

    # The option box (robot frame): target points of the hierarchical agent.
    @property
    def option_low(self) -> tuple[float, float]:
        return (round_length(self.own_end_x_robot + self.option_margin_end), round_length(-(self.half_width - self.option_margin_side)))

    @property
    def option_high(self) -> tuple[float, float]:
        return (round_length(self.centre_x_robot - self.option_margin_centre), round_length(self.half_width - self.option_margin_side))

    def base_pos_world(self, robot: str) -> np.ndarray:
        sign = -1.0 if robot == "home" else 1.0
        return np.array([sign * self.base_x, 0.0, -self.table_height_robot])


GEOMETRY = TableGeometry()
"""The table this package plays on. Read it (or the names below) at call time."""

TABLE_HALF_LENGTH = GEOMETRY.half_length
TABLE_HALF_WIDTH = GEOMETRY.half_width
GOAL_HALF_WIDTH = GEOMETRY.goal_half_width
PUCK_RADIUS = GEOMETRY.puck_radius
MALLET_RADIUS = GEOMETRY.mallet_radius

# --- robot ---------------------------------------------------------------------------------
#: Base positions in the world and the sign of the base's x/y axes in the world
#: (the away robot is turned 180 degrees about z, so both of its x/y axes flip).
BASE_POS_WORLD = {robot: GEOMETRY.base_pos_world(robot) for robot in ROBOTS}
BASE_XY_SIGN = {"home": 1.0, "away": -1.0}
BASE_YAW = {"home": 0.0, "away": np.pi}

Q_MAX = np.array([2.96706, 2.0944, 2.96706, 2.0944, 2.96706, 2.0944, 3.05433])
Q_DOT_MAX = np.deg2rad(np.array([85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0]))
#: The end-effector's largest distance from its base (m): the sum of the chain's link offsets
#: (DESIGN.md: 0.1575, 0.2025, 0.2045, 0.2155, 0.1845, 0.2155, 0.081) and the rod (0.585).
ARM_REACH_M = 1.846
#: The reference setup's initial pose: end-effector at (0.65, 0, 0.1645) in the robot frame.
Q_HOME = np.array([0.0, -0.1961, 0.0, -1.8436, 0.0, 0.9704, 0.0])

#: Constraint thresholds (robot frame), DESIGN.md "Rules".
LIMIT_SCALE = 0.95
EE_X_MIN = GEOMETRY.ee_x_min
EE_Y_ABS_MAX = GEOMETRY.ee_y_abs_max
EE_Z_DESIRED = GEOMETRY.ee_z_desired  # 0.0645 m above the table
EE_Z_TOLERANCE = 0.02
ELBOW_Z_MIN = 0.25
WRIST_Z_MIN = 0.25

# --- names -----------------------------------------------------------------------------------
PUCK_BODY = "puck"
PUCK_JOINTS = ("puck_x", "puck_y", "puck_yaw")
PUCK_GEOM = "puck"
RIM_GEOMS = ("rim_left", "rim_right", "rim_home_left", "rim_home_right", "rim_away_left", "rim_away_right")
VIDEO_CAMERAS = ("broadcast", "top")
"""The scene's cameras for videos and snapshots; the first is the default."""


def joint_names(robot: str) -> tuple[str, ...]:
    """The seven arm joints of `robot`, base to wrist."""
    return tuple(f"{robot}/j{i}" for i in range(1, N_JOINTS + 1))


def universal_joint_names(robot: str) -> tuple[str, str]:
    """The passive universal joint of the mallet: about the end-effector's y, then x."""
    return (f"{robot}/universal_y", f"{robot}/universal_x")


def position_actuator_names(robot: str) -> tuple[str, ...]:
    return tuple(f"{robot}/j{i}_pos" for i in range(1, N_JOINTS + 1))


def velocity_actuator_names(robot: str) -> tuple[str, ...]:
    return tuple(f"{robot}/j{i}_vel" for i in range(1, N_JOINTS + 1))


def feedforward_actuator_names(robot: str) -> tuple[str, ...]:
    return tuple(f"{robot}/j{i}_ff" for i in range(1, N_JOINTS + 1))


def universal_actuator_names(robot: str) -> tuple[str, str]:
    return (f"{robot}/universal_y_pos", f"{robot}/universal_x_pos")


def ee_site(robot: str) -> str:
    return f"{robot}/ee"


def elbow_site(robot: str) -> str:
    return f"{robot}/elbow"


def wrist_site(robot: str) -> str:
    return f"{robot}/wrist"


def mallet_geom(robot: str) -> str:
    return f"{robot}/mallet"


def mallet_touch_sensor(robot: str) -> str:
    return f"{robot}/mallet_touch"


def other(robot: str) -> str:
    """The opponent of `robot`."""
    return "away" if robot == "home" else "home"
