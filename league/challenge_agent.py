"""Any agent of this project as an agent of the 2023 Robot Air Hockey Challenge's framework.

The framework (AirHockeyChallenge/air_hockey_challenge) loads an agent from a folder's
`agent_builder.py`: `build_agent(env_info, **kwargs)` returns an `AgentBase` whose `reset()`
starts an episode and whose `draw_action(observation)` answers each 20 ms step with a (2, 7)
array [q, q_dot] for the 7 joints (its `interpolation_order` 3: positions and velocities, the
cubic this env interpolates too). Its observation lists the puck's x, y, yaw, their rates, the
joint positions and velocities and, in the two-player `tournament` env, the opponent's
end-effector, at the indices `env_info` names (`puck_pos_ids`, `puck_vel_ids`, `joint_pos_ids`,
`joint_vel_ids`, `opponent_ee_ids`), all in the robot's base frame. That frame is this
project's: the same table, the home base at world (−1.51, 0, −0.1), so the conversion gathers
those indices into this project's layout (`envs.parallel_env`) and the command passes through.

`league export-challenge AGENT DIR` writes DIR/agent_builder.py and DIR/agent_config.yml (and,
for a run or checkpoint folder, a copy of its policy) for the framework to load.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from envs.parallel_env import OBS_SIZE, OBS_SIZE_WITH_OPPONENT_EE

CHALLENGE_IDS = {"puck_pos_ids": [0, 1, 2], "puck_vel_ids": [3, 4, 5], "joint_pos_ids": list(range(6, 13)),
                 "joint_vel_ids": list(range(13, 20)), "opponent_ee_ids": [20, 21, 22]}
"""The framework's indices in its two-player (`tournament`) env; its one-player envs have no
opponent_ee_ids."""
OUR_ORDER = ("puck_pos_ids", "puck_vel_ids", "joint_pos_ids", "joint_vel_ids")
"""This project's observation: these blocks in this order, then the opponent's end-effector."""

try:  # the framework's base class where it is installed; the same interface where it is not
    from air_hockey_challenge.framework.agent_base import AgentBase as _Base
except ImportError:
    class _Base:  # type: ignore[no-redef]
        def __init__(self, env_info: dict, agent_id: int = 1, **kwargs) -> None:
            self.env_info, self.agent_id = env_info, agent_id


def _our_order(env_info: dict) -> list[int]:
    """The framework's indices of this project's observation, in its order."""
    return [i for key in OUR_ORDER for i in env_info[key]] + list(env_info.get("opponent_ee_ids") or [])


def observation_from_challenge(observation: np.ndarray, env_info: dict) -> np.ndarray:
    """The framework's observation as this project's (20 floats, or 23 with the opponent's
    end-effector where the framework gives it)."""
    observation = np.asarray(observation, dtype=np.float64)
    ids = _our_order(env_info)
    if observation.ndim != 1 or len(ids) not in (OBS_SIZE, OBS_SIZE_WITH_OPPONENT_EE) or max(ids) >= observation.size:
        raise ValueError(f"a challenge observation of shape {observation.shape} does not hold the indices of its "
                         f"env_info ({len(ids)} of them)")
    return observation[ids]


def observation_to_challenge(obs: np.ndarray, env_info: dict) -> np.ndarray:
    """This project's observation in the framework's layout (the inverse, for tests and tools)."""
    obs = np.asarray(obs, dtype=np.float64)
    ids = _our_order(env_info)
    out = np.zeros(max(ids) + 1)
    out[ids] = obs[:len(ids)]
    return out


class ChallengeAgent(_Base):
    """A project agent (`agents.registry.make_agent` name: baseline, zoo:NAME, a run or
    checkpoint folder) behind the framework's interface."""

    def __init__(self, env_info: dict, agent: str = "baseline", agent_id: int = 1, seed: int | None = 0,
                 **kwargs) -> None:
        super().__init__(env_info, agent_id=agent_id, **kwargs)
        from agents.registry import make_agent

        self.env_info = env_info
        self.agent = make_agent(agent)
        self.seed = seed
        self.episodes = 0

    def reset(self) -> None:
        """A new episode (seeded `seed`, `seed + 1`, ... so a run of episodes replays)."""
        self.agent.reset(None if self.seed is None else self.seed + self.episodes)
        self.episodes += 1

    def draw_action(self, observation: np.ndarray) -> np.ndarray:
        from agents.base import observation_for

        obs = observation_from_challenge(observation, self.env_info)
        command = np.asarray(self.agent.act(observation_for(self.agent, obs)), dtype=np.float64)
        if command.shape != (2, 7) or not np.isfinite(command).all():
            raise ValueError(f"{self.agent.name} returned a command of shape {command.shape}, not a finite (2, 7)")
        return command


def build_agent(env_info: dict, **kwargs) -> ChallengeAgent:
    """The framework's entry point (`agent_builder.build_agent`): kwargs from agent_config.yml."""
    return ChallengeAgent(env_info, **kwargs)


BUILDER = '''"""An agent of the air hockey league for the 2023 Robot Air Hockey Challenge's framework,
written by `league export-challenge`. It needs the league's package installed beside the
framework (`pip install` the league)."""

from pathlib import Path

from league.challenge_agent import ChallengeAgent


def build_agent(env_info, **kwargs):
    agent = kwargs.pop("agent", {agent!r})
    if agent.startswith("./"):  # a policy copied into this folder
        agent = str(Path(__file__).resolve().parent / agent[2:])
    return ChallengeAgent(env_info, agent=agent, **kwargs)
'''


def export_challenge_agent(agent: str, folder: Path) -> list[Path]:
    """Write the framework's agent folder for `agent` (loaded once first, so a bad name fails
    here); a run or checkpoint folder's policy is copied in. Returns the files written."""
    from agents.registry import _learned_folder, make_agent
    from checkpoints.files import atomic_write_bytes

    make_agent(agent)  # an unknown or broken agent fails before anything is written
    folder = Path(folder)
    if folder.exists() and any(folder.iterdir()):
        raise FileExistsError(f"{folder} is not empty; export into a new folder")
    folder.mkdir(parents=True, exist_ok=True)
    name = agent
    source = _learned_folder(agent) if not agent.startswith("zoo:") else None
    written = []
    if source is not None:  # a run or checkpoint: its policy alone (not its replay), beside the builder
        from agents.learned import resolve_checkpoint
        from agents.tsac.policy import policy_meta

        meta, state = policy_meta(resolve_checkpoint(source))
        (folder / "policy").mkdir()
        for file in (meta, meta.parent / state["policy"]["file"]):
            shutil.copy2(file, folder / "policy" / file.name)
            written.append(folder / "policy" / file.name)
        name = "./policy"
    atomic_write_bytes(folder / "agent_builder.py", BUILDER.replace("{agent!r}", repr(name)).encode())
    config = (f"# The league agent this folder plays (build_agent's kwargs take this file's keys).\n"
              f"agent: {name!r}\n"
              f"# The framework's settings: commands are [q, q_dot] every 20 ms, interpolated as a cubic;\n"
              f"# the two-player env, whose observation carries the opponent's end-effector.\n"
              f"interpolation_order: 3\nenv: [tournament]\nseed: 0\n")
    atomic_write_bytes(folder / "agent_config.yml", config.encode())
    return [folder / "agent_builder.py", folder / "agent_config.yml", *written]
