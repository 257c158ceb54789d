"""Where each quantity sits in a player's observation (its own base frame; thesis Table 4.3).

The one definition of the layout: the env writes it, and agents, controllers, tasks and the
league read it through these names instead of bare indices.

    [0:3]   puck x, y (m), yaw (rad, [-pi, pi)) PUCK_PART = [0:6], PUCK_XY = [0:2]
    [3:6]   puck x_dot, y_dot (m/s), yaw rate  PUCK_VEL_XY = [3:5]
    [6:13]  joint positions q1..q7 (rad)       Q_PART
    [13:20] joint velocities (rad/s)           Q_DOT_PART
    [20:23] opponent end-effector x, y, z (m)  OPPONENT_EE_PART (only with
            `EnvConfig.opponent_ee_in_obs`)
"""

from __future__ import annotations

from envs.constants import N_JOINTS

PUCK_X = 0
"""The observed puck's x (m): along the table, from the player's base toward the opponent."""
PUCK_XY = slice(0, 2)
PUCK_VEL_XY = slice(3, 5)
PUCK_PART = slice(0, 6)
"""The whole puck part: x, y, yaw, x_dot, y_dot, yaw rate."""
Q_PART = slice(6, 6 + N_JOINTS)
Q_DOT_PART = slice(6 + N_JOINTS, 6 + 2 * N_JOINTS)

OBS_SIZE = 6 + 2 * N_JOINTS
OPPONENT_EE_SIZE = 3
OBS_SIZE_WITH_OPPONENT_EE = OBS_SIZE + OPPONENT_EE_SIZE
"""The observation with the opponent's end-effector appended (`EnvConfig.opponent_ee_in_obs`)."""
OPPONENT_EE_PART = slice(OBS_SIZE, OBS_SIZE_WITH_OPPONENT_EE)
OPPONENT_EE_XY = slice(OBS_SIZE, OBS_SIZE + 2)
