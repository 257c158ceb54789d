"""One episode's bookkeeping, and the one loop that plays an episode of a task env.

`EpisodeTally` counts, for one side, what the step infos say: reward and its terms, goals,
concedes, faults (own and the opponent's), hits, violations, crossings of the puck into the
opponent's half, the curriculum line, and — for a learned agent — option terminations, beta
and the options held. `play_episode` runs a learned or scripted agent against the task env's
opponent and hands each transition to a callback (the trainer learns from it, a match worker
collects it). `league.match.play_match`, the trainer and the match workers all count with it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from envs import constants as C
from envs.rewards import REWARD_TERMS


class EpisodeTally:
    def __init__(self, side: str = "home", puck_x_robot: float | None = None) -> None:
        self.side = side
        self.steps = 0
        self.reward = 0.0
        self.reward_terms = dict.fromkeys(REWARD_TERMS, 0.0)
        self.goals = self.concedes = self.faults = self.opponent_faults = 0
        self.hits = self.opponent_hits = self.violations = self.crossings = 0
        self.line_crossed = False
        """The curriculum's success signal: the puck crossed the curriculum line."""
        self.terminations = 0
        """Options ended by the termination (an episode's first option not counted)."""
        self.beta_sum = 0.0
        self._options: list[np.ndarray] = []
        self._in_own_half = None if puck_x_robot is None else puck_x_robot < C.GEOMETRY.centre_x_robot
        self.outcome = ""
        self.success = False

    def add_step(self, info: dict, reward: float = 0.0, choice=None, puck_x_robot: float | None = None) -> None:
        """One step: this side's `info` from the env, its reward, the option choice of a
        learned agent (`agents.tsac.OptionChoice`, None for a scripted one) and the puck's
        x in this side's frame after the step."""
        self.steps += 1
        self.reward += reward
        for term, value in info.get("reward_terms", {}).items():
            self.reward_terms[term] += value
        self.line_crossed |= info.get("reward_terms", {}).get("line_crossing", 0.0) > 0
        events = info["events"]
        me = self.side
        self.hits += me in events.hits
        self.opponent_hits += len(events.hits) - (me in events.hits)
        self.violations += int(info["violation"])
        if events.scorer is not None:
            if events.scorer == me:
                self.goals += 1
            else:
                self.concedes += 1
        if events.faulter is not None:
            if events.faulter == me:
                self.faults += 1
            else:
                self.opponent_faults += 1
        if choice is not None:
            if self.steps > 1:
                self.terminations += int(choice.terminated)
                self.beta_sum += choice.beta
            self._options.append(choice.option[:2])
        if puck_x_robot is not None:
            own_half = puck_x_robot < C.GEOMETRY.centre_x_robot
            self.crossings += int(bool(self._in_own_half) and not own_half)
            self._in_own_half = own_half

    def finish(self, info: dict) -> None:
        """The episode's last info: its outcome and the task's success."""
        self.success = bool(info.get("success", False))
        self.outcome = info.get("outcome") or ""

    @property
    def beta_mean(self) -> float:
        return self.beta_sum / max(self.steps - 1, 1)

    def option_stats(self) -> tuple[float, float, float]:
        """Mean x, mean y of the options held at each step and their spread (the rms distance
        from that mean); NaN without options."""
        if not self._options:
            return float("nan"), float("nan"), float("nan")
        held = np.asarray(self._options)
        centre = held.mean(axis=0)
        return float(centre[0]), float(centre[1]), float(np.sqrt(((held - centre) ** 2).sum(axis=1).mean()))


def play_episode(env, agent, seed: int, options: dict | None = None,
                 on_transition: Callable | None = None, before_act: Callable | None = None) -> EpisodeTally:
    """Play one episode of a task env (`envs.tasks.AirHockeyTaskEnv`, the opponent inside it).

    The env is reset with `seed` and `options`, the agent with `seed + 7`. A learned agent
    (one with `act_and_choose`) returns its option choice with each command; it is tallied
    and passed on. `before_act()` runs before every action,
    `on_transition(obs, choice, reward, next_obs, terminated)` after every step."""
    obs, _ = env.reset(seed=seed, options=options)
    agent.reset(seed=seed + 7)
    tally = EpisodeTally(env.config.side, float(obs[0]))
    done, info = False, {}
    while not done:
        if before_act is not None:
            before_act()
        if hasattr(agent, "act_and_choose"):
            action, choice = agent.act_and_choose(obs)
        else:
            action, choice = agent.act(obs), None
        next_obs, reward, terminated, truncated, info = env.step(action)
        if on_transition is not None:
            on_transition(obs, choice, reward, next_obs, terminated)
        tally.add_step(info, reward, choice, float(next_obs[0]))
        obs = next_obs
        done = terminated or truncated
    tally.finish(info)
    return tally
