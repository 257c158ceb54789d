"""The env as RLlib sees it: its own PettingZoo wrapper, nothing in between.

    from ray.rllib.algorithms.sac import SACConfig
    from league.rllib_env import RLLIB_ENV_NAME, policy_mapping, register_rllib_env

    register_rllib_env()
    policies, mapping_fn = policy_mapping("shared")     # or "per-side"
    algo = (SACConfig().environment(RLLIB_ENV_NAME, env_config={"physics": "challenge"})
            .multi_agent(policies=policies, policy_mapping_fn=mapping_fn).build_algo())

The env's spaces are flat boxes (observation 20 or 23 floats, action 14), so RLlib's default
models take them as they are. `env_config` is an `EnvConfig` as JSON (`checkpoints.config_json`):
a key `EnvConfig` lacks is an error naming it.
"""

from __future__ import annotations

from typing import Callable

from checkpoints.config_json import from_json
from envs import AirHockeyParallelEnv, EnvConfig
from envs import constants as C

RLLIB_ENV_NAME = "air_hockey_v1"
POLICY_MAPPINGS = ("per-side", "shared")


def make_rllib_env(env_config: dict | None = None):
    """RLlib's `ParallelPettingZooEnv` around the env built from `env_config`."""
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    return ParallelPettingZooEnv(AirHockeyParallelEnv(from_json(EnvConfig, dict(env_config or {}))))


def register_rllib_env(name: str = RLLIB_ENV_NAME) -> str:
    """Register the env with Ray Tune's registry under `name` (what `.environment(name)` takes)."""
    from ray.tune.registry import register_env

    register_env(name, make_rllib_env)
    return name


def policy_mapping(mapping: str) -> tuple[set[str], Callable[..., str]]:
    """(policy ids, policy_mapping_fn): one policy per side, or one shared by both (self-play)."""
    if mapping == "per-side":
        return set(C.ROBOTS), lambda agent_id, *args, **kwargs: agent_id
    if mapping == "shared":
        return {"shared"}, lambda agent_id, *args, **kwargs: "shared"
    raise ValueError(f"policy mapping must be one of {POLICY_MAPPINGS}, got {mapping!r}")
