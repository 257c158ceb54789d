"""Curricula of the thesis (§3.4, Tables 4.1-4.2) as small state machines over episode results.

Both watch one success signal per episode: did the puck, last touched by the learner, cross
the current line toward the opponent (the env's `line_crossing` reward term)? Over a window
of `window` episodes, once the rate exceeds `threshold` (thesis 0.7) the curriculum steps:
    line    the line moves one step toward the opponent's end (5 lines, thesis);
    reward  eta steps 0.9 -> 0.7 -> 0.5 -> 0.3 -> 0.1 in r = eta r_hit + (1 - eta) r_cross,
            the crossing line fixed.
The window restarts after each step. `reward_config()` is what the env's learner side uses.
`NoCurriculum` keeps the thesis's origin reward.
"""

from __future__ import annotations

import enum
from collections import deque
from dataclasses import dataclass, field, replace

from envs import constants as C
from envs.rewards import RewardConfig


class CurriculumKind(enum.Enum):
    NONE = "none"
    LINE = "line"
    REWARD = "reward"


@dataclass(frozen=True)
class CurriculumConfig:
    kind: CurriculumKind = CurriculumKind.NONE
    lines_x_robot: tuple[float, ...] = field(
        default_factory=lambda: tuple(C.GEOMETRY.x_robot(d) for d in (0.3, 0.45, 0.6, 0.75, 0.9)))
    """Curriculum-line positions, robot frame (m): from 0.3 m into the opponent's half to
    0.9 m, 7 cm before its end line (1.81 ... 2.41; the end line at 2.484)."""
    etas: tuple[float, ...] = (0.9, 0.7, 0.5, 0.3, 0.1)
    fixed_line_x_robot: float = field(default_factory=lambda: C.GEOMETRY.x_robot(0.6))
    """The crossing line of the curriculum reward."""
    line_bonus: float = 30.0
    """Reward for a crossing of the line (the curriculum line's bonus; the curriculum
    reward's r_cross)."""
    threshold: float = 0.7
    window: int = 20
    """Episodes over which the crossing success rate is measured."""
    base_reward: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        if not 0.0 < self.threshold < 1.0:
            raise ValueError(f"curriculum threshold must be in (0, 1), got {self.threshold}")
        if self.window <= 0:
            raise ValueError(f"curriculum window must be > 0, got {self.window}")
        if not self.lines_x_robot or not self.etas:
            raise ValueError("curriculum needs at least one line and one eta")


class Curriculum:
    def __init__(self, config: CurriculumConfig, state: dict | None = None) -> None:
        self.config = config
        self.step = 0
        self.recent: deque[bool] = deque(maxlen=config.window)
        if state:
            self.step = int(state["step"])
            self.recent.extend(bool(x) for x in state["recent"])

    @property
    def last_step(self) -> int:
        n = len(self.config.lines_x_robot) if self.config.kind is CurriculumKind.LINE else len(self.config.etas)
        return n - 1

    def reward_config(self) -> RewardConfig:
        cfg = self.config
        if cfg.kind is CurriculumKind.LINE:
            return replace(cfg.base_reward, line_crossing=cfg.line_bonus, line_x_robot=cfg.lines_x_robot[self.step])
        if cfg.kind is CurriculumKind.REWARD:
            base = replace(cfg.base_reward, line_x_robot=cfg.fixed_line_x_robot)
            return base.curriculum(cfg.etas[self.step], cfg.line_bonus)
        return cfg.base_reward

    def success_rate(self) -> float:
        return sum(self.recent) / len(self.recent) if self.recent else 0.0

    def record(self, crossed: bool) -> bool:
        """One episode's result; True when the curriculum stepped."""
        if self.config.kind is CurriculumKind.NONE:
            return False
        self.recent.append(bool(crossed))
        full = len(self.recent) == self.config.window
        if full and self.success_rate() > self.config.threshold and self.step < self.last_step:
            self.step += 1
            self.recent.clear()
            return True
        return False

    def state(self) -> dict:
        return {"step": self.step, "recent": list(self.recent)}

    def describe(self) -> str:
        cfg = self.config
        if cfg.kind is CurriculumKind.LINE:
            return f"line {self.step + 1}/{len(cfg.lines_x_robot)} at x={cfg.lines_x_robot[self.step]:.2f}"
        if cfg.kind is CurriculumKind.REWARD:
            return f"eta {cfg.etas[self.step]:.1f} ({self.step + 1}/{len(cfg.etas)})"
        return "none"
