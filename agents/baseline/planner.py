"""Hit planning and end-effector paths for the baseline (pure functions, robot frame).

The paths the mallet follows are the motor skills' (`controllers.skills`). Shots aim at the opponent's
goal straight or off a long rim (the mirror trick), the hitting point is where the mallet
touches the puck along the shot, and the speed comes from the hitting-velocity LP.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from controllers.skills.motor import CONTACT_DISTANCE
from controllers.skills.path import clip_to_workspace, inside_workspace, line_up_point
from controllers.skills.tracker import TrackerConfig, predict_crossing
from envs import constants as C

#: The opponent's goal line and home position (its mallet's usual place) in our frame.
OPPONENT_GOAL_X = C.GEOMETRY.opponent_end_x_robot
OPPONENT_HOME = np.array([2 * C.BASE_POS_WORLD["away"][0] - 0.65, 0.0])
#: Where an opponent like ours intercepts: its defend line (0.8 m in its frame), in ours.
OPPONENT_DEFEND_X = 2 * C.BASE_POS_WORLD["away"][0] - 0.8
#: |y| (m) where bank shots cross the goal line. A bank shot comes down at 30-40 degrees; it
#: scores past a mallet at the opponent's home spot only between ~0.01-0.03 m (nearer the
#: centre it meets the mallet) and ~0.085 m (nearer the rim it meets the goal's corner), so it
#: aims at the middle of that window.
BANK_CORNER_Y = 0.05
WALL_Y = C.TABLE_HALF_WIDTH - C.PUCK_RADIUS
#: Our own corners (robot frame): a puck this close to the workspace's near edge (m) and this
#: close to its side edge is cleared by a hit into the corner, at the first of these angles
#: (from the end line, degrees) whose hitting and line-up points the mallet reaches.
CORNER_DEPTH = 0.06
CORNER_WIDTH = 0.1
CORNER_ANGLES_DEG = (45.0, 35.0, 55.0, 25.0, 65.0)


def shot_directions(
    puck: np.ndarray, bank_shots: bool, puck_speed: float = 1.5, tracker: TrackerConfig | None = None
) -> list[tuple[str, np.ndarray, float]]:
    """Candidate shots (name, unit direction, clearance from the opponent's home spot).

    Bank shots are aimed with the tracker's model (damping, restitution, rim friction) so the
    puck crosses the goal line at +-`BANK_CORNER_Y`, starting from the mirror-image direction.
    The puck is taken to 0.1 mm: a resting puck is aimed once, not at every step.
    """
    key = (round(float(puck[0]), 4), round(float(puck[1]), 4), bool(bank_shots), float(puck_speed))
    shots = _shot_directions(*key, tracker or TrackerConfig())
    return [(name, np.array(direction), clearance) for name, direction, clearance in shots]


@functools.lru_cache(maxsize=512)
def _shot_directions(
    x: float, y: float, bank_shots: bool, puck_speed: float, tracker: TrackerConfig
) -> tuple[tuple[str, tuple[float, float], float], ...]:
    puck = np.array([x, y])
    goal = np.array([OPPONENT_GOAL_X, 0.0])
    targets = [("straight", goal, 0.0)]
    if bank_shots:
        # Off a rim into the goal's corner on the rim's side: the path then comes down
        # across the goal mouth well clear of a mallet waiting in front of its centre.
        corner = BANK_CORNER_Y
        targets += [("bank_left", np.array([OPPONENT_GOAL_X, 2 * WALL_Y - corner]), corner),
                    ("bank_right", np.array([OPPONENT_GOAL_X, -2 * WALL_Y + corner]), -corner)]
    out = []
    for name, target, target_y in targets:
        direction = (target - puck) / np.linalg.norm(target - puck)
        if name != "straight":
            direction = _aim_bank(puck, direction, target_y, puck_speed, tracker)
        out.append((name, (float(direction[0]), float(direction[1])), _clearance(puck, target, OPPONENT_HOME)))
    return tuple(out)


DEFENDER_SPEED = 1.0
"""Speed (m/s) at which a defending mallet is taken to move across its goal."""
COVERED_MARGIN = -10.0
"""Below any uncovered shot's margin (their flights are shorter than 4 s)."""
DEFENDER_COVER_MARGIN = 0.03
"""A shot must pass this far (m) beyond the contact distance of where the defender stands:
the aim's own scatter (~1 degree over ~1.5 m)."""


def defender_margin(puck: np.ndarray, direction: np.ndarray, puck_speed: float, defender: np.ndarray,
                    tracker: TrackerConfig) -> float:
    """How much later (s) than the puck the defender gets to where the shot crosses its line:
    the time it needs to cover the lateral distance to the crossing (less the contact
    distance, at `DEFENDER_SPEED`) minus the puck's time to get there. A shot the defender
    covers where it stands (a held mallet blocks it whatever the flight time) ranks below
    every other, the one passing nearest its edge first; one that never gets there, last."""
    crossing = predict_crossing((puck[0], puck[1]), tuple(puck_speed * direction), float(defender[0]), tracker, 4.0)
    if crossing is None:
        return -math.inf
    reach = abs(crossing.y - float(defender[1])) - CONTACT_DISTANCE - DEFENDER_COVER_MARGIN
    if reach <= 0.0:
        return COVERED_MARGIN + reach
    return reach / DEFENDER_SPEED - crossing.time_s


def _aim_bank(
    puck: np.ndarray, mirror_direction: np.ndarray, target_y: float, speed: float, tracker: TrackerConfig
) -> np.ndarray:
    """Bisect the shot angle so the predicted one-bounce path crosses the goal line at `target_y`."""
    base = math.atan2(mirror_direction[1], mirror_direction[0])
    side = math.copysign(1.0, mirror_direction[1])

    def miss(angle: float) -> float | None:
        v = (speed * math.cos(angle), speed * math.sin(angle))
        crossing = predict_crossing((puck[0], puck[1]), v, OPPONENT_GOAL_X, tracker, horizon_s=4.0)
        if crossing is None or crossing.bounces != 1:
            return None
        return (crossing.y - target_y) * side  # > 0: lands nearer the rim than aimed (too shallow)

    # A bracket [shallower, steeper] whose ends both bounce once and land either side.
    for half_width in (0.2, 0.1, 0.05):
        low, high = base - half_width * side, base + half_width * side
        m_low, m_high = miss(low), miss(high)
        if m_low is not None and m_high is not None and m_low * m_high <= 0:
            break
    else:
        return mirror_direction  # no bracket: fall back to the mirror image
    for _ in range(20):
        mid = 0.5 * (low + high)
        m_mid = miss(mid)
        if m_mid is None:
            break
        if m_mid * m_low > 0:
            low, m_low = mid, m_mid
        else:
            high = mid
    angle = 0.5 * (low + high)
    return np.array([math.cos(angle), math.sin(angle)])


def _clearance(start: np.ndarray, mirrored_target: np.ndarray, point: np.ndarray) -> float:
    """Distance from `point` to the shot's path (mirrored back onto the table for a bank)."""
    # Unfold: reflect the point instead of the path when the shot goes off a rim.
    candidates = [point]
    if abs(mirrored_target[1]) > WALL_Y:
        candidates.append(np.array([point[0], math.copysign(2 * WALL_Y, mirrored_target[1]) - point[1]]))
    seg = mirrored_target - start
    best = math.inf
    for p in candidates:
        t = np.clip((p - start) @ seg / (seg @ seg), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(start + t * seg - p)))
    return best


def hitting_point(puck: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Mallet centre at contact for a hit along `direction`."""
    return puck - direction * CONTACT_DISTANCE


@dataclass(frozen=True)
class Strike:
    kind: str
    """'straight', 'bank_left', 'bank_right' (a smash) or 'prepare' (a nudge to the middle)."""
    direction: np.ndarray
    hit: np.ndarray
    """Mallet centre at contact."""
    pre_hit: np.ndarray
    """Where the mallet lines up behind the puck."""


def plan_strike(
    puck: np.ndarray,
    bank_shots: bool,
    x_range: tuple[float, float],
    y_abs_max: float,
    pre_hit_distance: float,
    clearance_needed: float = 0.12,
    puck_speed: float = 1.5,
    tracker: TrackerConfig | None = None,
    bank_launch_bias_rad: float = 0.0,
    defender: np.ndarray | None = None,
) -> Strike | None:
    """A smash whose hitting and line-up points the mallet can reach, else a prepare nudge.

    `puck_speed` is the expected speed of the puck after the hit (it sets the aim of bank
    shots). Smashes are tried straight first (if it clears the opponent's home spot), then off the
    rims, the one hardest to intercept first; a puck by a rim or near our end usually leaves no reachable smash, and is nudged
    instead in the reachable direction that points most toward our half's middle.
    None if the mallet cannot touch the puck from anywhere. A bank shot leaves the mallet
    `bank_launch_bias_rad` steeper (toward its rim) than the mallet moves, so the mallet aims
    that much shallower. With the `defender`'s mallet position (x, y, our frame) the shots are
    tried in the order of their margin against it (`defender_margin`), largest first.
    """

    def strike(kind: str, direction: np.ndarray) -> Strike | None:
        if kind.startswith("bank") and bank_launch_bias_rad:
            turn = -math.copysign(bank_launch_bias_rad, direction[1])
            c, s_ = math.cos(turn), math.sin(turn)
            direction = np.array([c * direction[0] - s_ * direction[1], s_ * direction[0] + c * direction[1]])
        hit = hitting_point(puck, direction)
        if not inside_workspace(hit, x_range, y_abs_max):
            return None
        pre = line_up_point(hit, direction, x_range, y_abs_max, pre_hit_distance)
        return None if pre is None else Strike(kind, direction, hit, pre)

    if puck[0] < x_range[0] + CORNER_DEPTH and abs(puck[1]) > y_abs_max - CORNER_WIDTH:
        # In our own corner no smash is reachable (the mallet cannot get behind the puck): hit
        # it into the corner, from in front and inside, so it comes back off the end rim and
        # the long rim moving forward and into the table.
        side = math.copysign(1.0, puck[1])
        for angle in np.deg2rad(CORNER_ANGLES_DEG):
            found = strike("corner", np.array([-math.cos(angle), side * math.sin(angle)]))
            if found is not None:
                return found
    shots = shot_directions(puck, bank_shots, puck_speed, tracker)
    model = tracker or TrackerConfig()
    if defender is not None:
        ordered = sorted(shots, key=lambda s: -defender_margin(puck, s[1], puck_speed, defender, model))
    else:
        # Straight if it clears the opponent's home spot; of the bank shots, the one that crosses
        # the opponent's defend line farthest from its centre first: the mallet waiting there
        # has the longest way to go.
        def defend_distance(shot) -> float:
            crossing = predict_crossing((puck[0], puck[1]), tuple(puck_speed * shot[1]), OPPONENT_DEFEND_X, model, 4.0)
            return -1.0 if crossing is None else abs(crossing.y)

        ordered = [shots[0]] if shots[0][2] >= clearance_needed else []
        ordered += sorted(shots[1:], key=lambda s: -defend_distance(s)) + ([] if ordered else [shots[0]])
    for kind, direction, _ in ordered:
        found = strike(kind, direction)
        if found is not None:
            return found
    middle = np.array([min(max(puck[0] + 0.3, 0.9), 1.2), 0.0])
    toward_middle = math.atan2(middle[1] - puck[1], middle[0] - puck[0])
    for offset in np.deg2rad(np.arange(0, 181, 10)):
        for angle in (toward_middle + offset, toward_middle - offset):
            found = strike("prepare", np.array([math.cos(angle), math.sin(angle)]))
            if found is not None:
                return found
    return None
