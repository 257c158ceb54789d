"""Named reward terms of one player (thesis reward, DESIGN.md "Algorithms").

Every term is reported on its own and the reward is their sum, in the order of
`REWARD_TERMS`. Positions and velocities are in the player's own base frame, where the
opponent's goal is at +x.

=================  =========================================================================
term               value
=================  =========================================================================
hit                `hit` once, at the player's first hit of the episode
hit_velocity       once, at that hit: `hit_velocity_x` * v_x + `hit_velocity_y` * |v_y| of the
                   puck at the end of the step (robot frame, toward the opponent is +x)
own_zone           `own_zone` each time the puck enters the zone in front of the player's goal
                   (robot-frame x < `own_zone_x_robot`; thesis: world x < -0.8 for home)
goal               `goal` when the player scores
concede            `concede` when the player concedes
line_crossing      `line_crossing` each time the puck, last touched by the player, crosses
                   the line x = `line_x_robot` moving toward the opponent (curriculum line)
fault              `fault` when the player faults (the puck stayed in its half for the rules'
                   fault time); 0 in the thesis, where a fault only ends the episode
=================  =========================================================================

The thesis variants are weight settings: "origin" is the default; the curriculum line sets
`line_crossing` > 0 and moves `line_x_robot`; the curriculum reward scales the base terms
(hit, hit_velocity) by eta and `line_crossing` by (1 - eta) (`RewardConfig.curriculum`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import NamedTuple

from envs import constants as C

REWARD_TERMS: tuple[str, ...] = ("hit", "hit_velocity", "own_zone", "goal", "concede", "line_crossing", "fault")


@dataclass(frozen=True)
class RewardConfig:
    hit: float = 10.0
    """Bonus at the player's first hit of the episode."""
    hit_velocity_x: float = 30.0
    """Weight of the puck's x velocity (m/s, toward the opponent) after the first hit."""
    hit_velocity_y: float = 5.0
    """Weight of the puck's |y velocity| (m/s) after the first hit."""
    own_zone: float = -20.0
    """Added when the puck enters the zone in front of the player's own goal."""
    own_zone_x_robot: float = field(default_factory=lambda: C.GEOMETRY.x_robot(-0.8))
    """That zone's edge, robot-frame x (m): 0.8 m into the player's own half (0.71)."""
    goal: float = 200.0
    concede: float = -200.0
    line_crossing: float = 0.0
    """Bonus for a crossing of the curriculum line; 0 disables the term."""
    line_x_robot: float = field(default_factory=lambda: C.GEOMETRY.x_robot(0.3))
    """The curriculum line, robot-frame x (m): 0.3 m into the opponent's half (1.81)."""
    fault: float = 0.0
    """Added when the player faults. The thesis has no such term: a fault only ends the
    episode, at a value of 0, which a learner whose values run negative finds better than
    playing on. The 2023 challenge counts three faults as a goal against (-goal / 3)."""

    def curriculum(self, eta: float, line_bonus: float) -> RewardConfig:
        """Thesis curriculum reward: eta * base reward + (1 - eta) * line bonus."""
        if not 0.0 <= eta <= 1.0:
            raise ValueError(f"eta must be in [0, 1], got {eta}")
        return replace(
            self,
            hit=eta * self.hit,
            hit_velocity_x=eta * self.hit_velocity_x,
            hit_velocity_y=eta * self.hit_velocity_y,
            line_crossing=(1.0 - eta) * line_bonus,
        )


class RewardEvents(NamedTuple):
    """What one step meant for one player (computed by the env from the sim's events)."""

    first_hit: bool = False
    puck_vel_robot: tuple[float, float] = (0.0, 0.0)
    entered_own_zone: bool = False
    scored: bool = False
    conceded: bool = False
    crossed_line: bool = False
    faulted: bool = False


def reward_terms(config: RewardConfig, events: RewardEvents) -> dict[str, float]:
    """The value of every term in `REWARD_TERMS` for one step (0.0 where inactive)."""
    vx, vy = events.puck_vel_robot
    return {
        "hit": config.hit if events.first_hit else 0.0,
        "hit_velocity": (config.hit_velocity_x * vx + config.hit_velocity_y * abs(vy))
        if events.first_hit
        else 0.0,
        "own_zone": config.own_zone if events.entered_own_zone else 0.0,
        "goal": config.goal if events.scored else 0.0,
        "concede": config.concede if events.conceded else 0.0,
        "line_crossing": config.line_crossing if events.crossed_line else 0.0,
        "fault": config.fault if events.faulted else 0.0,
    }


def total_reward(terms: dict[str, float]) -> float:
    """The reward: the terms summed in `REWARD_TERMS` order."""
    total = 0.0
    for name in REWARD_TERMS:
        total += terms[name]
    return total
