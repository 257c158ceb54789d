"""Demonstrations for TSAC: a scripted player's games turned into option transitions.

The demonstrator (the baseline by default) plays the learner's task on the learner's side;
each step becomes a 1-step transition (s, w_prev, w, r, s', done) whose option w is where the
demonstrator's end-effector is `lead_steps` control steps later (one by default; never past
the episode's last step; x, y in the robot frame, clipped to the option box; as an offset
from the puck in `OptionFrame.PUCK`) — one step ahead, the target ATACOM would have had to
be given to move the mallet there; further ahead, where the demonstrator's move is going
(through the puck, during a strike).
Over the motor skills (`LowLevel.SKILLS`) the demonstrator must act through them itself
(the scripted baseline does): the option of step t is the skill call it made at t
(`MotorSkills.last_option`, its (x, y) in the learner's frame), exactly what the learner's
low level would have been given to do the same.
The learner keeps them in a demo buffer and draws a fixed share of every minibatch from it
(RLPD's symmetric sampling; Ball et al. 2023), so the critic sees real shots from the start;
optionally the actor is first cloned from them (`DemoConfig.bc_updates`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents.hierarchical.low_level import LowLevel
from agents.rl.nstep import rows_to_batch
from agents.rl.replay import Batch
from agents.tsac.option_frame import OptionFrame, option_for_target, wrap_angle
from envs.obs_layout import Q_PART


DEMO_SEED_OFFSET = 1_000_000
"""Demonstration episodes are seeded from the run's seed plus this (apart from training's)."""


@dataclass(frozen=True)
class DemoConfig:
    steps: int = 0
    """Demonstration transitions to collect (0: no demonstrations)."""
    fraction: float = 0.5
    """Share of each minibatch drawn from them (RLPD: 0.5)."""
    demonstrator: str = "baseline"
    """The agent whose play is turned into options (an `agents.registry` name)."""
    lead_steps: int = 1
    """How many control steps ahead of s the end-effector position that becomes the option is."""
    bc_updates: int = 0
    """Behaviour-cloning updates of the actor on the demonstrations before training starts
    (`TsacLearner.behaviour_clone`; 0: none). A cloned start acts with its policy from the
    first step instead of with random options."""

    def __post_init__(self) -> None:
        if self.steps < 0:
            raise ValueError(f"demo steps must be >= 0, got {self.steps}")
        if not 0.0 < self.fraction < 1.0:
            raise ValueError(f"demo fraction must be in (0, 1), got {self.fraction}")
        if self.lead_steps < 1:
            raise ValueError(f"demo lead steps must be >= 1, got {self.lead_steps}")
        if self.bc_updates < 0:
            raise ValueError(f"behaviour-cloning updates must be >= 0, got {self.bc_updates}")
        if self.bc_updates and not self.steps:
            raise ValueError("behaviour cloning needs demonstrations (demo steps > 0)")


def check_demos(config: DemoConfig, algo: str, learner) -> None:
    """The demonstration settings a run (`league train`, `league start`) may take with its
    algorithm and learner config (a `TsacConfig`): a ValueError naming what is wrong."""
    if config.steps and algo != "tsac":
        raise ValueError(f"demonstrations are options for TSAC; algo {algo!r} takes none")
    if learner.bc_weight and not config.steps:
        raise ValueError("a behaviour-cloning term (bc_weight) needs demonstrations (demo steps > 0)")
    if config.steps and learner.low_level is LowLevel.CNPB:
        raise ValueError("demonstrations are options for the atacom or skills low level; the CNP-B low level takes none")


def random_option_steps(config: DemoConfig, learner_steps: int) -> int:
    """Steps acted with random options: the learner's `learner_steps`, none after a cloned
    start (random options would throw the cloned actor away)."""
    return 0 if config.bc_updates else learner_steps


def skill_demo_option(frame: OptionFrame, obs: np.ndarray, skill_option: np.ndarray) -> np.ndarray:
    """A skill call's option [x, y, ρ, η] (robot frame) as the learner's option in `frame`:
    (x, y) through the frame, ρ wrapped into [-π, π), η into [0, 1]; in the baseline frame
    zero (the demonstrator's call is the anchor itself)."""
    if frame is OptionFrame.BASELINE:
        return np.zeros(4)
    xy = option_for_target(frame, obs, skill_option[:2])
    return np.array([*xy, wrap_angle(float(skill_option[2])), min(max(float(skill_option[3]), 0.0), 1.0)])


def collect_demos(config: DemoConfig, env, frame: OptionFrame, seed: int,
                  low_level: LowLevel = LowLevel.ATACOM) -> Batch:
    """`config.steps` transitions of the demonstrator playing `env` (an `AirHockeyTaskEnv`,
    whose opponent is already set), episodes seeded from `seed` on; options in `frame` for
    `low_level` (ATACOM: the end-effector `lead_steps` ahead; SKILLS: its own skill calls)."""
    from agents.base import observation_for
    from agents.registry import make_agent
    from controllers.kinematics import ArmKinematics

    demonstrator = make_agent(config.demonstrator)
    skills = low_level is LowLevel.SKILLS
    if skills and not hasattr(demonstrator, "skills"):
        raise ValueError(f"demonstrations for the skills low level come from a player over the motor skills (the "
                         f"baseline); {config.demonstrator!r} is not one")
    if low_level not in (LowLevel.ATACOM, LowLevel.SKILLS):
        raise ValueError(f"demonstrations are options for the atacom or skills low level, not {low_level.value}")
    kinematics = ArmKinematics()
    rows: list[Batch] = []
    episode = 0
    while len(rows) < config.steps:
        obs, _ = env.reset(seed=seed + episode)
        demonstrator.reset(seed=seed + episode)
        steps = []  # (obs, reward, next_obs, terminated) of this episode
        skill_options = []  # the skill call of each step (SKILLS)
        done = False
        while not done and len(rows) + len(steps) < config.steps:
            command = demonstrator.act(observation_for(demonstrator, obs, share_opponent_ee=False))
            if skills:
                skill_options.append(skill_demo_option(frame, obs, demonstrator.skills.last_option))
            next_obs, reward, terminated, truncated, _ = env.step(command)
            steps.append((obs, reward, next_obs, terminated))
            obs, done = next_obs, terminated or truncated
        # The end-effector at s_{t+1}, ..., s_T: the option of step t is the one lead_steps on.
        ee_xy = [] if skills else [kinematics.ee_pos(next_obs[Q_PART])[:2] for _, _, next_obs, _ in steps]
        option_prev = None
        for t, (obs, reward, next_obs, terminated) in enumerate(steps):
            if skills:
                option = skill_options[t]
            else:
                option = option_for_target(frame, obs, ee_xy[min(t + config.lead_steps - 1, len(steps) - 1)])
            # a 1-step row (bootstrapped at its own option): valid whatever the learner's n-step setting
            rows.append(Batch(obs, option if option_prev is None else option_prev, option, reward, next_obs,
                              float(terminated), option, 1.0))
            option_prev = option
        episode += 1
    return rows_to_batch(rows)


def start_from_demos(learner, config: DemoConfig, env, seed: int, clone: bool) -> tuple[float, float] | None:
    """Collect `config`'s demonstrations on `env` into the learner's demo buffer (options in
    its frame, for its low level) and, with `clone` (a new run, not a resumed one) and
    `config.bc_updates`, behaviour-clone its actor on them: the (first, last) loss, else None."""
    demos = collect_demos(config, env, learner.config.option_frame, seed=seed, low_level=learner.config.low_level)
    learner.add_demos(demos, config.fraction)
    return learner.behaviour_clone(config.bc_updates) if clone and config.bc_updates else None

