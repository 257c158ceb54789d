"""Two-player air hockey as a PettingZoo `ParallelEnv` (agents `home` and `away`).

Observation (per agent, float32, its own base frame; thesis Table 4.3): the layout in
`envs.obs_layout` — the puck (x, y, yaw wrapped to [-pi, pi), and their rates), q1..q7,
q_dot1..q_dot7, and the opponent's end-effector with `EnvConfig.opponent_ee_in_obs`.
The away robot is turned 180 degrees, so a state and its mirror give identical observations
and one policy plays either side unchanged.

Action (per agent): a (2, 7) array [q_desired, q_dot_desired] for the end of the 20 ms step,
interpolated cubically by the sim. It must be numeric, finite and of that shape, else
`ValueError` names the agent. Values outside the hard joint position/velocity limits are
clipped to them and the step counts as a constraint violation for that agent.

Reward: the named terms of `envs.rewards`, each in `infos[agent]["reward_terms"]`, summing
exactly to the reward.

Episode end: termination on a goal, a fault, a stuck puck, the puck off the table or a
numerical blow-up (`infos[agent]["outcome"]` says which); truncation at `horizon` steps.
The next `reset()` serves per `envs.rules` (who conceded, who did not fault, ...);
`reset(seed=...)` restarts the match, and `options={"server": "away"}` forces a side.

Rendering: `render_mode="rgb_array"` uses MuJoCo's offscreen renderer (`envs.rendering`).

Version history: v0 — first release; v1 — the table calibrated to the 2023 challenge
simulator (`envs.physics` profiles), joint targets limited to one step's reach.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from envs import constants as C
from envs.obs_layout import OBS_SIZE, OBS_SIZE_WITH_OPPONENT_EE, PUCK_PART
from envs.observation import PuckNoise, PuckObserver
from envs.physics import PROFILES, PhysicsProfile, RandomizeConfig, randomized
from envs.rewards import REWARD_TERMS, RewardConfig, RewardEvents, reward_terms, total_reward
from envs.rules import Outcome, next_server
from envs.serve import ServeConfig, sample_serve
from envs.rules import StepEvents
from envs.sim import AirHockeySim, SimConfig

_ZERO_TERMS = dict.fromkeys(REWARD_TERMS, 0.0)


def needs_opponent_ee(player) -> bool:
    """Whether `player` acts only on the 23-float observation (a policy trained on it)."""
    return bool(getattr(player, "needs_opponent_ee", False))


def observation_for(player, obs: np.ndarray, share_opponent_ee: bool = True) -> np.ndarray:
    """`obs` as `player` takes it: the opponent's end-effector (floats 20-22) for a player that
    needs it, and for one that can use it (`observes_opponent_ee`) where `share_opponent_ee`;
    the first 20 otherwise."""
    if needs_opponent_ee(player):
        if len(obs) < OBS_SIZE_WITH_OPPONENT_EE:
            name = getattr(player, "name", type(player).__name__)
            raise ValueError(f"{name} acts on the opponent's end-effector ({OBS_SIZE_WITH_OPPONENT_EE} floats); this env gives "
                             f"{len(obs)} (EnvConfig.opponent_ee_in_obs)")
        return obs
    if share_opponent_ee and getattr(player, "observes_opponent_ee", False):
        return obs
    return obs[:OBS_SIZE]


@dataclass(frozen=True)
class EnvConfig:
    sim: SimConfig = field(default_factory=SimConfig)
    """Physics and rules."""
    serve: ServeConfig = field(default_factory=ServeConfig)
    """How the puck is put into play at each reset."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """Reward weights of both players (see `AirHockeyParallelEnv.set_reward_config`)."""
    horizon: int = 600
    """Control steps (50 Hz) before an episode is truncated; thesis: 600 (12 s)."""
    opponent_ee_in_obs: bool = False
    """Append the opponent's end-effector position (3 floats) to each observation."""
    physics: PhysicsProfile = PhysicsProfile.CHALLENGE
    """Contacts, friction and damping (`envs.physics`): the 2023 challenge simulator's or the
    identified real table's."""
    randomize: RandomizeConfig | None = None
    """Per-episode domain randomisation around the profile (seeded by the episode seed,
    reported in `infos[agent]["physics"]` at reset); None for none."""
    obs_noise: PuckNoise | None = None
    """Motion-capture noise on the observed puck pose, velocities then finite differences of
    the noisy poses (`envs.observation`); None for the true state."""
    obs_delay_steps: int = 0
    """The puck part of the observation arrives this many control steps late."""
    obs_sides: tuple[str, ...] = C.ROBOTS
    """The sides whose observation `obs_noise` and `obs_delay_steps` apply to."""
    render_width: int = 1280
    render_height: int = 720
    render_camera: str = C.VIDEO_CAMERAS[0]
    """`render()`'s camera: 'broadcast' (the table and both arms from the side) or 'top'."""

    def __post_init__(self) -> None:
        if self.horizon <= 0:
            raise ValueError(f"EnvConfig.horizon must be > 0, got {self.horizon}")
        if not isinstance(self.physics, PhysicsProfile):
            raise ValueError(f"EnvConfig.physics must be a PhysicsProfile, got {self.physics!r}")
        if self.obs_delay_steps < 0:
            raise ValueError(f"EnvConfig.obs_delay_steps must be >= 0, got {self.obs_delay_steps}")
        if self.render_camera not in C.VIDEO_CAMERAS:
            raise ValueError(f"EnvConfig.render_camera must be one of {C.VIDEO_CAMERAS}, got {self.render_camera!r}")
        unknown = [s for s in self.obs_sides if s not in C.ROBOTS]
        if unknown:
            raise ValueError(f"EnvConfig.obs_sides must be among {C.ROBOTS}, got {unknown}")

    @property
    def observes_true_puck(self) -> bool:
        return self.obs_noise is None and self.obs_delay_steps == 0


def _observation_space(config: EnvConfig) -> spaces.Box:
    # A physical envelope: the blow-up rule bounds every velocity, so in one step the puck
    # cannot leave this box; joint angles stay within a hair of their limits.
    vel, spin = config.sim.rules.blowup_velocity, config.sim.rules.blowup_spin
    reach = C.TABLE_HALF_LENGTH + vel * C.CONTROL_DT_S
    base_x = C.BASE_POS_WORLD["away"][0]
    low = [base_x - reach, -reach, -np.pi, -vel, -vel, -spin]
    high = [base_x + reach, reach, np.pi, vel, vel, spin]
    low += list(-(C.Q_MAX + 0.1)) + [-vel] * C.N_JOINTS
    high += list(C.Q_MAX + 0.1) + [vel] * C.N_JOINTS
    if config.opponent_ee_in_obs:
        # The opponent's end-effector (our frame) stays within its arm's reach of its base,
        # wherever in-range commands take it.
        far, reach = 2 * C.GEOMETRY.base_x, C.ARM_REACH_M
        low += [far - reach, -reach, -reach]
        high += [far + reach, reach, reach]
    return spaces.Box(np.array(low, dtype=np.float32), np.array(high, dtype=np.float32), dtype=np.float32)


ACTION_SIZE = 2 * C.N_JOINTS
"""A flat action: [q_desired(7), q_dot_desired(7)] for the end of the control interval."""


def action_space() -> spaces.Box:
    """Box(14,): [q_desired(7), q_dot_desired(7)] within the hard joint limits.

    Flat, as RLlib, Stable-Baselines3 and CleanRL expect. The project's own agents return
    the same numbers as a (2, 7) array [q_desired; q_dot_desired]; `validate_action` takes
    either and is the one place where the two meet.
    """
    high = np.concatenate([C.Q_MAX, C.Q_DOT_MAX]).astype(np.float32)
    return spaces.Box(-high, high, dtype=np.float32)


def validate_action(agent: str, action: object, check_finite: bool = True) -> np.ndarray:
    """The action as a numeric (2, 7) array [q_desired; q_dot_desired], or a `ValueError`
    that names the agent. Takes the flat (14,) form of the action space or the agent API's (2, 7)."""
    array = np.asarray(action)
    if array.dtype.kind not in "fiu":
        raise ValueError(f"action of agent {agent!r} must be numeric, got dtype {array.dtype}")
    if array.shape == (ACTION_SIZE,):
        array = array.reshape(2, C.N_JOINTS)
    elif array.shape != (2, C.N_JOINTS):
        raise ValueError(
            f"action of agent {agent!r} must have shape ({ACTION_SIZE},) [q_desired(7), q_dot_desired(7)] "
            f"or (2, {C.N_JOINTS}) [q_desired; q_dot_desired], got {array.shape}"
        )
    if check_finite and not np.isfinite(array).all():
        raise ValueError(f"action of agent {agent!r} contains NaN or inf: {array.tolist()}")
    return array


class AirHockeyParallelEnv(ParallelEnv):
    metadata = {
        "name": "air_hockey_v1",
        "render_modes": ["rgb_array"],
        "render_fps": round(1.0 / C.CONTROL_DT_S),
        "is_parallelizable": True,
    }

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = config or EnvConfig()
        self.render_mode = render_mode
        self.possible_agents = list(C.ROBOTS)
        self.agents: list[str] = []
        self.sim = AirHockeySim(self.config.sim, physics=PROFILES[self.config.physics])
        self._obs_space = _observation_space(self.config)
        self._act_space = action_space()
        self._reward_config = {agent: self.config.reward for agent in C.ROBOTS}
        self._sign = {agent: C.BASE_XY_SIGN[agent] for agent in C.ROBOTS}
        self._base_x = {agent: C.BASE_POS_WORLD[agent][0] for agent in C.ROBOTS}
        self._commands = np.zeros((2, 2, C.N_JOINTS))
        self._renderer = None
        self.np_random = np.random.default_rng()
        self._physics_rng = np.random.default_rng()
        self._observers = self._make_observers(np.random.SeedSequence())
        self._next_server = self.config.sim.rules.first_server
        self._steps = 0
        self._has_hit = {agent: False for agent in C.ROBOTS}
        self._last_toucher: str | None = None
        self._puck_x_robot = [0.0, 0.0]  # puck x in each robot's frame, ROBOTS order

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_space

    @property
    def next_server(self) -> str:
        """Who serves at the next `reset()` without a seed or a forced server (the rules)."""
        return self._next_server

    def set_reward_config(self, agent: str, config: RewardConfig) -> None:
        """Change one player's reward weights (curricula); applies from the next step."""
        if agent not in C.ROBOTS:
            raise ValueError(f"unknown agent {agent!r}; agents are {C.ROBOTS}")
        self._reward_config[agent] = config

    def reward_config(self, agent: str) -> RewardConfig:
        return self._reward_config[agent]

    # ------------------------------------------------------------------ reset / step
    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
            self.sim.seed(int(self.np_random.integers(2**63)))
            self._next_server = self.config.sim.rules.first_server
            # Streams of their own, so switching randomisation or noise on leaves the serves as they were.
            physics_seed, obs_seed = np.random.SeedSequence(seed, spawn_key=(1,)).spawn(2)
            self._physics_rng = np.random.default_rng(physics_seed)
            self._observers = self._make_observers(obs_seed)
        server = (options or {}).get("server", self._next_server)
        if server not in C.ROBOTS:
            raise ValueError(f"options['server'] must be one of {C.ROBOTS}, got {server!r}")
        if self.config.randomize is not None:
            self.sim.set_physics(randomized(PROFILES[self.config.physics], self.config.randomize, self._physics_rng))
        self.sim.reset(sample_serve(self.config.serve, server, self.np_random))
        self.agents = list(self.possible_agents)
        self._steps = 0
        self._has_hit = {agent: False for agent in C.ROBOTS}
        self._last_toucher = None
        self._update_puck_x_robot()
        observations = self._observations(reset=True)
        infos = {agent: {"server": server} for agent in self.agents}
        if self.config.randomize is not None:
            for agent in self.agents:
                infos[agent]["physics"] = self.sim.physics.to_info()
        return observations, infos

    def step(self, actions: dict):
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        missing = [a for a in self.agents if a not in actions]
        if missing or len(actions) != len(self.agents):
            raise ValueError(
                f"step() needs one action per agent {self.agents}; missing {missing}, "
                f"unknown {[a for a in actions if a not in self.agents]}"
            )
        for i, agent in enumerate(C.ROBOTS):
            self._commands[i] = validate_action(agent, actions[agent], check_finite=False)
        if not np.isfinite(self._commands).all():  # one check for both; then find the culprit
            for agent in C.ROBOTS:
                validate_action(agent, actions[agent])

        result = self.sim.step(self._commands)
        events = result.events
        self._steps += 1
        outcome = events.outcome
        truncated = outcome is None and self._steps >= self.config.horizon
        outcome_name = outcome.value if outcome else ("horizon" if truncated else None)
        if events.hits:
            # Two mallets on the puck in one step: credit neither with the last touch.
            self._last_toucher = events.hits[0] if len(events.hits) == 1 else None

        x_world = float(self.sim.data.qpos[0])
        vx_world, vy_world = self.sim.data.qvel[0:2].tolist()
        puck_speed = (vx_world * vx_world + vy_world * vy_world) ** 0.5
        constraint_max = result.constraint_max.tolist()
        violated = result.violated.tolist()
        clipped = result.command_clipped.tolist()
        episode_violations = self.sim.violation_steps.tolist()
        rewards, infos = {}, {}
        for i, agent in enumerate(C.ROBOTS):
            sign = self._sign[agent]
            x_now = (x_world - self._base_x[agent]) * sign
            reward_events = self._reward_events(
                agent, events, self._puck_x_robot[i], x_now, (sign * vx_world, sign * vy_world)
            )
            self._puck_x_robot[i] = x_now
            if reward_events is None:  # nothing rewarded happened: the common, cheap case
                terms, rewards[agent] = dict(_ZERO_TERMS), 0.0
            else:
                terms = reward_terms(self._reward_config[agent], reward_events)
                rewards[agent] = total_reward(terms)
            if agent in events.hits:
                self._has_hit[agent] = True
            infos[agent] = {
                "reward_terms": terms,
                "events": events,
                "outcome": outcome_name,
                "constraint_max": constraint_max[i],
                "violation": violated[i],
                "command_clipped": clipped[i],
                "episode_violations": episode_violations[i],
                "puck_speed": puck_speed,
                "last_toucher": self._last_toucher,
            }
        observations = self._observations()
        terminations = {agent: outcome is not None for agent in self.agents}
        truncations = {agent: truncated for agent in self.agents}
        if outcome is not None or truncated:
            self._next_server = next_server(
                outcome or Outcome.HORIZON, events.scorer, events.faulter, self.sim.half_owner
            )
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self):
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from envs.rendering import SceneRenderer

            self._renderer = SceneRenderer(self.sim.model, width=self.config.render_width,
                                           height=self.config.render_height, camera=self.config.render_camera)
        return self._renderer.render(self.sim.data)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ internals
    def _make_observers(self, seed: np.random.SeedSequence) -> dict[str, PuckObserver]:
        if self.config.observes_true_puck:
            return {}
        return {side: PuckObserver(self.config.obs_noise, self.config.obs_delay_steps, np.random.default_rng(s))
                for side, s in zip(C.ROBOTS, seed.spawn(2)) if side in self.config.obs_sides}

    def _observations(self, reset: bool = False) -> dict[str, np.ndarray]:
        obs = self.sim.observations()
        for side, observer in self._observers.items():
            row = obs[C.ROBOTS.index(side)]
            row[PUCK_PART] = observer.reset(row[PUCK_PART]) if reset else observer.step(row[PUCK_PART])
        if self.config.opponent_ee_in_obs:
            obs = np.concatenate([obs, self.sim.opponent_ee_pos().astype(np.float32)], axis=1)
        return {"home": obs[0], "away": obs[1]}

    def _update_puck_x_robot(self) -> None:
        x_world = float(self.sim.data.qpos[0])
        self._puck_x_robot = [(x_world - self._base_x[a]) * self._sign[a] for a in C.ROBOTS]

    def _reward_events(
        self,
        agent: str,
        events: StepEvents,
        x_prev: float,
        x_now: float,
        puck_vel_robot: tuple[float, float],
    ) -> RewardEvents | None:
        """What this step meant for `agent`'s reward; None when no term is active."""
        config = self._reward_config[agent]
        first_hit = agent in events.hits and not self._has_hit[agent]
        entered_own_zone = x_prev >= config.own_zone_x_robot > x_now
        crossed_line = (
            config.line_crossing != 0.0
            and x_prev < config.line_x_robot <= x_now
            and puck_vel_robot[0] > 0.0
            and self._last_toucher == agent
        )
        faulted = events.faulter == agent and config.fault != 0.0
        if not (first_hit or entered_own_zone or crossed_line or faulted or events.scorer is not None):
            return None
        return RewardEvents(
            first_hit=first_hit,
            puck_vel_robot=puck_vel_robot,
            entered_own_zone=entered_own_zone,
            scored=events.scorer == agent,
            conceded=events.scorer is not None and events.scorer != agent,
            crossed_line=crossed_line,
            faulted=faulted,
        )
