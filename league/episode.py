"""One episode's bookkeeping, and the one loop that plays an episode of a task env.

`EpisodeTally` counts, for one side, what the step infos say: reward and its terms, goals,
concedes, faults (own and the opponent's), hits, violations, crossings of the puck into the
opponent's half, the curriculum line, and — for a learned agent — option terminations, beta
and the options held. `play_episode` runs a learned or scripted agent against the task env's
opponent and hands each transition to a callback (the trainer learns from it, a match worker
collects it). `league.match.play_match`, the trainer and the match workers all count with it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from envs import constants as C
from envs.obs_layout import PUCK_X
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


BLOCK_INCOMING_SPEED = 0.5
"""A touch of a puck coming at the player's own end faster than this (m/s) is a block; any
other touch is a strike."""
AFTER_TOUCH_STEPS = 5
"""The puck's speed after a touch is read this many control steps (0.1 s) later, when it has
left the mallet (a contact lasts up to ~20 ms)."""


ATTACK_FIGURES = ("strikes", "strike_speed_median", "strike_speed_p90", "mallet_speed_median", "blocks",
                  "block_return_median", "stuck_after_touch")


class AttackTally:
    """One side's attack figures over a match, from the step infos: strikes and the puck's
    speed 0.1 s after them, the mallet's speed at contact, blocks and the speed they return
    the puck at, and stuck pucks that the side touched last."""

    def __init__(self, side: str) -> None:
        self.side = side
        self._toward_own_end = -C.BASE_XY_SIGN[side]  # world x sign of the side's own end
        self.strike_mallet_speeds: list[float] = []
        self.strike_out_speeds: list[float] = []
        self.block_return_speeds: list[float] = []
        self.stuck_after_touch = 0
        self._pending: list[list] = []  # [steps left, mallet speed of a strike or None for a block]

    def add_step(self, info: dict) -> None:
        events = info["events"]
        for contact in events.contacts:
            if contact.robot == self.side:
                incoming = self._toward_own_end * contact.puck_vel_world[0]
                mallet_speed = None if incoming > BLOCK_INCOMING_SPEED else math.hypot(*contact.mallet_vel_world)
                self._pending.append([AFTER_TOUCH_STEPS + 1, mallet_speed])
        ended = info["outcome"] is not None
        for pending in self._pending:
            pending[0] -= 1
        # Read 0.1 s after the touch, or at the episode's end if that comes first (a goal off it).
        while self._pending and (self._pending[0][0] <= 0 or ended):
            _, mallet_speed = self._pending.pop(0)
            if mallet_speed is None:
                self.block_return_speeds.append(info["puck_speed"])
            else:
                self.strike_mallet_speeds.append(mallet_speed)
                self.strike_out_speeds.append(info["puck_speed"])
        if info["outcome"] == "stuck" and info["last_toucher"] == self.side:
            self.stuck_after_touch += 1

    def figures(self) -> dict[str, float | int | None]:
        """Counts and medians (None where there was nothing to measure)."""
        def stat(values, q=50.0):
            return round(float(np.percentile(values, q)), 4) if values else None

        return {
            "strikes": len(self.strike_out_speeds), "strike_speed_median": stat(self.strike_out_speeds),
            "strike_speed_p90": stat(self.strike_out_speeds, 90.0),
            "mallet_speed_median": stat(self.strike_mallet_speeds),
            "blocks": len(self.block_return_speeds), "block_return_median": stat(self.block_return_speeds),
            "stuck_after_touch": self.stuck_after_touch,
        }


def play_episode(env, agent, seed: int, options: dict | None = None,
                 on_transition: Callable | None = None, before_act: Callable | None = None) -> EpisodeTally:
    """Play one episode of a task env (`envs.tasks.AirHockeyTaskEnv`, the opponent inside it).

    The env is reset with `seed` and `options`, the agent with `seed + 7`. A learned agent
    (one with `act_and_choose`) returns its option choice with each command; it is tallied
    and passed on. `before_act()` runs before every action,
    `on_transition(obs, choice, reward, next_obs, terminated)` after every step."""
    obs, _ = env.reset(seed=seed, options=options)
    agent.reset(seed=seed + 7)
    tally = EpisodeTally(env.config.side, float(obs[PUCK_X]))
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
        tally.add_step(info, reward, choice, float(next_obs[PUCK_X]))
        obs = next_obs
        done = terminated or truncated
    tally.finish(info)
    return tally


EPISODE_FIELDS = (
    "episode", "env_steps", "length", "reward", *(f"reward_{t}" for t in REWARD_TERMS), "success", "outcome",
    "goals", "concedes", "faults", "hits", "crossings", "violations", "terminations", "beta_mean",
    "option_x_mean", "option_y_mean", "option_spread",
)
"""An episode's row (episodes.csv). crossings: the puck entering the opponent's half from the
learner's; option_*: mean of the option held at each step (robot frame, m; first two
dimensions) and `option_spread`, the rms distance of those options from their mean (m)."""
UPDATE_FIELDS = ("critic_loss", "actor_loss", "alpha_loss", "termination_loss", "alpha", "entropy", "q_mean",
                 "advantage_mean", "value_loss", "prior_kl")
"""The learner's update metrics averaged per epoch (`TsacMetrics` fields)."""
_EPISODE_SUMS = ("success", "goals", "concedes", "faults", "hits", "crossings", "violations", "terminations")
_STEP_MEANS = ("option_x_mean", "option_y_mean", "option_spread")


def episode_row(tally: EpisodeTally, episode: int = 0, env_steps: int = 0) -> dict:
    """An `EPISODE_FIELDS` row from an episode's tally (plus `beta_sum`, which the epoch
    totals add up exactly)."""
    x, y, spread = tally.option_stats()
    return {"episode": episode, "env_steps": env_steps, "length": tally.steps, "reward": tally.reward,
            **{f"reward_{t}": tally.reward_terms[t] for t in REWARD_TERMS}, "success": tally.success,
            "outcome": tally.outcome or ("success" if tally.success else ""), "goals": tally.goals,
            "concedes": tally.concedes, "faults": tally.faults, "hits": tally.hits, "crossings": tally.crossings,
            "violations": tally.violations, "terminations": tally.terminations, "beta_mean": tally.beta_mean,
            "beta_sum": tally.beta_sum, "option_x_mean": x, "option_y_mean": y, "option_spread": spread}


class EpochTotals:
    """Running sums of one epoch, of episodes (their rows) and of the learner's updates; a
    plain dict `s` that checkpoints carry, so a resumed epoch's summary is exact. The trainer
    and the league service each write their columns of `summary()`."""

    def __init__(self, state: dict | None = None) -> None:
        fresh = {"episodes": 0, "reward": 0.0, **dict.fromkeys(_EPISODE_SUMS, 0), "beta_sum": 0.0, "beta_n": 0,
                 "updates": 0, "wall_s": 0.0, "env_steps": 0, "lost_calls": 0, "per_opponent": {},
                 **{f"reward_{t}": 0.0 for t in REWARD_TERMS},
                 **{f"sum_{k}": 0.0 for k in (*UPDATE_FIELDS, *_STEP_MEANS)},
                 **{f"n_{k}": 0 for k in UPDATE_FIELDS}}
        # A checkpoint from before a field existed resumes with that field at zero.
        self.s = fresh | dict(state) if state else fresh

    def add_updates(self, drained: tuple[int, dict[str, float], dict[str, int]]) -> None:
        """Learner steps and their metrics: (updates, sums, counts) of `TsacLearner.drain_metrics`."""
        updates, sums, counts = drained
        self.s["updates"] += updates
        for key in UPDATE_FIELDS:
            self.s[f"sum_{key}"] += sums[key]
            self.s[f"n_{key}"] += counts[key]

    def add_episode(self, row: dict, opponent: str | None = None) -> None:
        """An episode's row; with `opponent`, also its episodes, goals, concedes and faults
        against that opponent (who the learner beats, epoch by epoch)."""
        s = self.s
        if opponent is not None:
            counts = s["per_opponent"].setdefault(opponent, [0, 0, 0, 0])
            for i, key in enumerate(("goals", "concedes", "faults"), start=1):
                counts[i] += int(row[key])
            counts[0] += 1
        s["episodes"] += 1
        s["env_steps"] += row["length"]
        s["reward"] += row["reward"]
        for t in REWARD_TERMS:
            s[f"reward_{t}"] += row[f"reward_{t}"]
        for key in _EPISODE_SUMS:
            s[key] += int(row[key])
        s["beta_sum"] += row["beta_sum"]
        s["beta_n"] += max(row["length"] - 1, 0)
        for key in _STEP_MEANS:  # weighted by the episode's length: a mean per step
            if math.isfinite(row[key]):
                s[f"sum_{key}"] += row[key] * row["length"]

    def summary(self) -> dict:
        s = self.s
        n = max(s["episodes"], 1)
        wall = max(s["wall_s"], 1e-9)
        out = {
            "episodes": s["episodes"], "reward_mean": s["reward"] / n,
            **{f"reward_{t}": s[f"reward_{t}"] / n for t in REWARD_TERMS},
            "success_rate": s["success"] / n, "goals": s["goals"], "concedes": s["concedes"], "faults": s["faults"],
            "hits": s["hits"], "crossings": s["crossings"], "violations": s["violations"],
            "terminations_per_episode": s["terminations"] / n,
            **{k: s[f"sum_{k}"] / max(s["env_steps"], 1) for k in _STEP_MEANS},
            "beta_mean": s["beta_sum"] / s["beta_n"] if s["beta_n"] else float("nan"), "updates": s["updates"],
            "steps_per_s": s["env_steps"] / wall, "updates_per_s": s["updates"] / wall, "wall_s": s["wall_s"],
            "lost_calls": s["lost_calls"],
            "per_opponent": ";".join(f"{who} {n} {g}:{c} {f}f" for who, (n, g, c, f) in sorted(s["per_opponent"].items())),
        }
        for key in UPDATE_FIELDS:
            out[key] = s[f"sum_{key}"] / s[f"n_{key}"] if s[f"n_{key}"] else float("nan")
        return out
