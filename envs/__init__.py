"""The air hockey environment: MJCF scene, simulation core, PettingZoo and Gymnasium APIs."""

import os

# Headless machines have no display: render offscreen through EGL unless told otherwise.
# Must happen before mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
# The env and the controllers do many tiny matrix products; OpenBLAS's worker threads only
# spin on the other core for them (measured: ATACOM 121 -> 108 us per command). Takes effect
# if numpy is not imported yet; set OPENBLAS_NUM_THREADS yourself to override.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from envs.observation import PuckNoise  # noqa: E402
from envs.parallel_env import AirHockeyParallelEnv, EnvConfig  # noqa: E402
from envs.physics import PhysicsProfile, RandomizeConfig  # noqa: E402
from envs.rewards import REWARD_TERMS, RewardConfig  # noqa: E402
from envs.rules import Outcome, RulesConfig  # noqa: E402
from envs.serve import Serve, ServeConfig, ServeMode  # noqa: E402
from envs.rules import StepEvents  # noqa: E402
from envs.sim import AirHockeySim, SimConfig  # noqa: E402

__all__ = [
    "AirHockeyParallelEnv",
    "AirHockeySim",
    "EnvConfig",
    "Outcome",
    "PhysicsProfile",
    "PuckNoise",
    "REWARD_TERMS",
    "RandomizeConfig",
    "RewardConfig",
    "RulesConfig",
    "Serve",
    "ServeConfig",
    "ServeMode",
    "SimConfig",
    "StepEvents",
]
