"""Demonstrations for TSAC: a scripted player's games turned into option transitions.

The demonstrator (the baseline by default) plays the learner's task on the learner's side;
each step becomes a 1-step transition (s, w_prev, w, r, s', done) whose option w is where the
demonstrator's end-effector is `lead_steps` control steps later (one by default; never past
the episode's last step; x, y in the robot frame, clipped to the option box; as an offset
from the puck in `OptionFrame.PUCK`) — one step ahead, the target ATACOM would have had to
be given to move the mallet there; further ahead, where the demonstrator's move is going
(through the puck, during a strike).
The learner keeps them in a demo buffer and draws a fixed share of every minibatch from it
(RLPD's symmetric sampling; Ball et al. 2023), so the critic sees real shots from the start;
optionally the actor is first cloned from them (`DemoConfig.bc_updates`).
"""

from __future__ import annotations

from dataclasses import dataclass

from agents.rl.nstep import rows_to_batch
from agents.rl.replay import Batch
from agents.tsac.option_frame import OptionFrame, option_for_target
from envs.obs_layout import Q_PART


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


def collect_demos(config: DemoConfig, env, frame: OptionFrame, seed: int) -> Batch:
    """`config.steps` transitions of the demonstrator playing `env` (an `AirHockeyTaskEnv`,
    whose opponent is already set), episodes seeded from `seed` on; options in `frame`."""
    from agents.base import observation_for
    from agents.registry import make_agent
    from controllers.kinematics import ArmKinematics

    demonstrator = make_agent(config.demonstrator)
    kinematics = ArmKinematics()
    rows: list[Batch] = []
    episode = 0
    while len(rows) < config.steps:
        obs, _ = env.reset(seed=seed + episode)
        demonstrator.reset(seed=seed + episode)
        steps = []  # (obs, reward, next_obs, terminated) of this episode
        done = False
        while not done and len(rows) + len(steps) < config.steps:
            next_obs, reward, terminated, truncated, _ = env.step(demonstrator.act(observation_for(demonstrator, obs, share_opponent_ee=False)))
            steps.append((obs, reward, next_obs, terminated))
            obs, done = next_obs, terminated or truncated
        # The end-effector at s_{t+1}, ..., s_T: the option of step t is the one lead_steps on.
        ee_xy = [kinematics.ee_pos(next_obs[Q_PART])[:2] for _, _, next_obs, _ in steps]
        option_prev = None
        for t, (obs, reward, next_obs, terminated) in enumerate(steps):
            ahead = ee_xy[min(t + config.lead_steps - 1, len(steps) - 1)]
            option = option_for_target(frame, obs, ahead)
            # a 1-step row (bootstrapped at its own option): valid whatever the learner's n-step setting
            rows.append(Batch(obs, option if option_prev is None else option_prev, option, reward, next_obs,
                              float(terminated), option, 1.0))
            option_prev = option
        episode += 1
    return rows_to_batch(rows)
