"""Play a match between two agents on the two-player env and summarise it.

A match is a number of control steps (50 Hz) over as many episodes as fit; an episode that
is still running when the steps run out is counted as played but not finished.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from agents.base import Agent, needs_opponent_ee, observation_for
from envs import constants as C
from envs.parallel_env import AirHockeyParallelEnv, EnvConfig
from league.episode import AttackTally, EpisodeTally
from league.video import VIDEO_SUFFIXES, Scoreboard, VideoRecorder, draw_scoreboard, save_snapshot


@dataclass(frozen=True)
class MatchConfig:
    steps: int = 3000
    """Control steps to play (50 per second of game time)."""
    seed: int = 0
    """Seeds the env and both agents; the same seed gives the same match."""
    video_path: Path | None = None
    """Write an MP4 or GIF of the match here (offscreen rendering, scoreboard drawn on)."""
    video_fps: int = 25
    """Frames per second of the video; the env runs at 50 steps per second."""
    snapshot_path: Path | None = None
    """Write a PNG of one frame (with the scoreboard) here."""
    snapshot_step: int | None = None
    """The step the snapshot shows (default: the match's middle)."""
    env: EnvConfig = field(default_factory=EnvConfig)
    """The env; its `render_width`, `render_height` and `render_camera` frame the video."""

    def __post_init__(self) -> None:
        if self.steps <= 0:
            raise ValueError(f"steps must be > 0, got {self.steps}")
        if not 1 <= self.video_fps <= 50:
            raise ValueError(f"video_fps must be in [1, 50], got {self.video_fps}")
        if self.video_path is not None and Path(self.video_path).suffix.lower() not in VIDEO_SUFFIXES:
            raise ValueError(f"video must end in .mp4 or .gif, got {self.video_path}")
        if self.snapshot_path is not None and Path(self.snapshot_path).suffix.lower() != ".png":
            raise ValueError(f"snapshot must end in .png, got {self.snapshot_path}")
        if self.snapshot_step is not None and not 0 <= self.snapshot_step < self.steps:
            raise ValueError(f"snapshot step must be in [0, {self.steps}), got {self.snapshot_step}")

    @property
    def renders(self) -> bool:
        return self.video_path is not None or self.snapshot_path is not None


@dataclass(frozen=True)
class PlayerStats:
    goals: int
    faults: int
    hits: int
    violation_steps: int
    strikes: int = 0
    """Touches of a puck not coming at the player's end (`league.episode.AttackTally`) ..."""
    strike_speed_median: float | None = None
    """... the puck's speed (m/s) 0.1 s after them, median and 90th percentile ..."""
    strike_speed_p90: float | None = None
    mallet_speed_median: float | None = None
    """... and the mallet's at contact."""
    blocks: int = 0
    """Touches of a puck coming at the player's end faster than 0.5 m/s ..."""
    block_return_median: float | None = None
    """... and the puck's speed 0.1 s after them."""
    stuck_after_touch: int = 0
    """Stuck-puck resets that followed this player's touch."""


@dataclass(frozen=True)
class MatchResult:
    names: dict[str, str]
    """Agent name per side."""
    steps: int
    episodes: int
    """Episodes started (the last one may have been cut short by the step budget)."""
    outcomes: dict[str, int]
    """How the finished episodes ended (`envs.rules.Outcome` values, plus 'horizon')."""
    players: dict[str, PlayerStats]
    wall_s: float

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.wall_s if self.wall_s > 0 else float("nan")

    def summary(self) -> str:
        h, a = self.players["home"], self.players["away"]
        outcome_text = ", ".join(f"{k} {v}" for k, v in sorted(self.outcomes.items())) or "none"
        return "\n".join(
            [
                f"match  home={self.names['home']}  away={self.names['away']}  "
                f"steps={self.steps} ({self.steps * C.CONTROL_DT_S:.0f} s game time)  episodes={self.episodes}",
                f"score  {h.goals}:{a.goals}",
                f"{'':8s}{'goals':>8s}{'faults':>8s}{'hits':>8s}{'violations':>12s}",
                *(
                    f"{side:8s}{p.goals:8d}{p.faults:8d}{p.hits:8d}{p.violation_steps:12d}"
                    for side, p in self.players.items()
                ),
                f"{'attack':8s}{'strikes':>8s}{'out m/s':>9s}{'p90':>6s}{'mallet':>8s}{'blocks':>8s}{'return':>8s}"
                f"{'stuck':>7s}",
                *(
                    f"{side:8s}{p.strikes:8d}{_speed(p.strike_speed_median, 9)}{_speed(p.strike_speed_p90, 6)}"
                    f"{_speed(p.mallet_speed_median, 8)}{p.blocks:8d}{_speed(p.block_return_median, 8)}"
                    f"{p.stuck_after_touch:7d}"
                    for side, p in self.players.items()
                ),
                f"ended  {outcome_text}",
                f"speed  {self.steps_per_s:.0f} steps/s ({self.wall_s:.1f} s wall)",
            ]
        )


def _speed(value: float | None, width: int) -> str:
    return f"{'-':>{width}s}" if value is None else f"{value:{width}.2f}"


class TimedAgent:
    """Wraps an agent and records how long each of its `act` calls takes (seconds)."""

    def __init__(self, agent: Agent) -> None:
        self.agent, self.name, self.times = agent, agent.name, []
        self.observes_opponent_ee = getattr(agent, "observes_opponent_ee", False)
        self.needs_opponent_ee = needs_opponent_ee(agent)

    def reset(self, seed: int | None = None) -> None:
        self.agent.reset(seed)

    def act(self, obs: np.ndarray) -> np.ndarray:
        start = time.perf_counter()
        action = self.agent.act(obs)
        self.times.append(time.perf_counter() - start)
        return action


def play_match(home: Agent, away: Agent, config: MatchConfig) -> MatchResult:
    agents = {"home": home, "away": away}
    # The env appends the opponent's end-effector where the match shares it (`--opponent-ee`)
    # or a policy trained on it plays; only the former lets the baseline aim with it.
    share = config.env.opponent_ee_in_obs
    env_config = replace(config.env, opponent_ee_in_obs=share or any(map(needs_opponent_ee, agents.values())))
    env = AirHockeyParallelEnv(env_config, render_mode="rgb_array" if config.renders else None)
    recorder = VideoRecorder(Path(config.video_path), config.video_fps) if config.video_path else None
    frame_every = round((1.0 / C.CONTROL_DT_S) / config.video_fps)
    snapshot_step = config.steps // 2 if config.snapshot_step is None else config.snapshot_step
    names = (home.name, away.name)
    tallies = {side: EpisodeTally(side) for side in C.ROBOTS}  # the whole match's counts per side
    attacks = {side: AttackTally(side) for side in C.ROBOTS}
    outcomes: Counter = Counter()
    episodes = 0
    start = time.perf_counter()
    try:
        observations, _ = env.reset(seed=config.seed)
        for i, side in enumerate(C.ROBOTS):
            agents[side].reset(seed=config.seed + 1 + i)
        episodes = 1
        for step in range(config.steps):
            video_frame = recorder is not None and step % frame_every == 0
            snapshot_frame = config.snapshot_path is not None and step == snapshot_step
            if video_frame or snapshot_frame:
                board = Scoreboard(names, (tallies["home"].goals, tallies["away"].goals), step * C.CONTROL_DT_S)
                picture = draw_scoreboard(env.render(), board)
                if video_frame:
                    recorder.add(picture)
                if snapshot_frame:
                    save_snapshot(Path(config.snapshot_path), picture)
            actions = {side: agents[side].act(observation_for(agents[side], observations[side], share)) for side in C.ROBOTS}
            observations, _, terminations, truncations, infos = env.step(actions)
            for side in C.ROBOTS:
                tallies[side].add_step(infos[side])
                attacks[side].add_step(infos[side])
            if terminations["home"] or truncations["home"]:
                outcomes[infos["home"]["outcome"]] += 1
                if step + 1 < config.steps:
                    observations, _ = env.reset()
                    for side in C.ROBOTS:
                        agents[side].reset()
                    episodes += 1
        wall_s = time.perf_counter() - start
        if recorder is not None:
            recorder.close()
            recorder = None
    finally:
        env.close()
        if recorder is not None:  # the match failed: no partial video left behind
            recorder.abort()
    return MatchResult(
        names={"home": home.name, "away": away.name},
        steps=config.steps,
        episodes=episodes,
        outcomes=dict(outcomes),
        players={
            side: PlayerStats(t.goals, t.faults, t.hits, t.violations, **attacks[side].figures())
            for side, t in tallies.items()
        },
        wall_s=wall_s,
    )
