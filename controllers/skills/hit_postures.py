"""Arm postures for fast hits: for a grid of hitting points and shot directions, the joint
configuration (end-effector at the point, at the table's height, on the home pose's branch)
whose hitting LP along the direction is fastest.

The arm is redundant: the same mallet position is reached by a family of postures, and the
fastest hit along a direction differs across it by ~1.5x (median LP speed 0.77 m/s from the
IK solution nearest the home pose, 1.17 m/s from the best of 30 restarts, over 15 random
points and directions at 0.8 x the joint speed limits). Searching at run time costs ~20 ms, so
the table is built once (`python -m controllers.skills.hit_postures`, ~1 min) and shipped as an
npz next to this file (arrays only, loaded without pickle).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers.hitting import HittingLPError, max_hitting_velocity
from controllers.kinematics import ArmKinematics, IKError
from envs import constants as C

TABLE_PATH = Path(__file__).resolve().parent / "hit_postures.npz"


@dataclass(frozen=True)
class PostureGrid:
    x: tuple[float, float, int] = (0.62, 1.28, 12)
    """Robot-frame x of the hitting points (m): low, high, count (the baseline's workspace)."""
    y: tuple[float, float, int] = (-0.43, 0.43, 11)
    angle_deg: tuple[float, float, int] = (-75.0, 75.0, 11)
    """Shot direction from +x (toward the opponent), degrees."""
    seeds: int = 24
    """IK restarts per cell (the home pose, then random ones around it)."""
    seed_spread_rad: float = 0.25
    """Std of the random restarts around the home pose."""
    max_turn_rad: float = 1.0
    """Postures further than this (joint-space norm) from the IK solution nearest the home pose
    are not taken: the arm turns to a posture through its null space while it lines up, and a
    far one (another elbow branch) it cannot reach in time."""
    speed_fraction: float = 0.8
    """Of the joint speed limits, as the baseline plans its hits."""

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return tuple(np.linspace(lo, hi, n) for lo, hi, n in (self.x, self.y, self.angle_deg))


def _proxy_speed(kinematics: ArmKinematics, q: np.ndarray, direction: np.ndarray, limit: np.ndarray) -> float:
    """A fast lower bound of the hitting LP: the minimum-norm joint velocity's speed."""
    _, jac = kinematics.jacobians(q)
    q_dot = np.linalg.pinv(jac.ee) @ direction
    return float(np.min(limit / np.maximum(np.abs(q_dot), 1e-9)))


def best_posture(kinematics: ArmKinematics, hit_xy: np.ndarray, direction_xy: np.ndarray, grid: PostureGrid,
                 rng: np.random.Generator) -> tuple[np.ndarray | None, float]:
    """The fastest posture found for one hit (and its LP speed), or (None, 0) if unreachable."""
    limit = grid.speed_fraction * C.Q_DOT_MAX
    direction = np.array([direction_xy[0], direction_xy[1], 0.0])
    candidates, nearest = [], None
    for k in range(grid.seeds):
        seed = C.Q_HOME if k == 0 else C.Q_HOME + rng.normal(0.0, grid.seed_spread_rad, C.N_JOINTS)
        try:
            q = kinematics.ik_table_point(hit_xy, q_init=seed)
        except IKError:
            continue
        if nearest is None:
            nearest = q
        # A posture the QP's position box allows, on the home pose's branch.
        if np.all(np.abs(q) <= 0.9 * C.Q_MAX) and np.linalg.norm(q - nearest) <= grid.max_turn_rad:
            candidates.append((_proxy_speed(kinematics, q, direction, limit), q))
    best_q, best_speed = None, 0.0
    for _, q in sorted(candidates, key=lambda c: -c[0])[:3]:  # the LP decides among the best three
        _, jac = kinematics.jacobians(q)
        try:
            speed = max_hitting_velocity(jac.ee, direction, -limit, limit).speed
        except HittingLPError:
            continue
        if speed > best_speed:
            best_q, best_speed = q, speed
    return best_q, best_speed


class HitPostureTable:
    """Nearest-cell lookup of the fastest hitting posture."""

    def __init__(self, grid: PostureGrid, postures: np.ndarray, speeds: np.ndarray) -> None:
        self.grid, self.postures, self.speeds = grid, postures, speeds
        self._axes = grid.axes()

    @classmethod
    def build(cls, kinematics: ArmKinematics, grid: PostureGrid = PostureGrid(), seed: int = 0,
              progress=None) -> "HitPostureTable":
        rng = np.random.default_rng(seed)
        xs, ys, angles = grid.axes()
        postures = np.full((len(xs), len(ys), len(angles), C.N_JOINTS), np.nan)
        speeds = np.zeros((len(xs), len(ys), len(angles)))
        for i, x in enumerate(xs):
            for j, y in enumerate(ys):
                for k, angle in enumerate(np.radians(angles)):
                    q, speed = best_posture(kinematics, np.array([x, y]), np.array([math.cos(angle), math.sin(angle)]),
                                            grid, rng)
                    if q is not None:
                        postures[i, j, k], speeds[i, j, k] = q, speed
            if progress is not None:
                progress(i + 1, len(xs))
        return cls(grid, postures, speeds)

    def save(self, path: Path = TABLE_PATH) -> None:
        g = self.grid
        tmp = path.with_name(path.name + ".partial.npz")
        np.savez_compressed(tmp, postures=self.postures, speeds=self.speeds, x=g.x, y=g.y, angle_deg=g.angle_deg,
                            seeds=g.seeds, seed_spread_rad=g.seed_spread_rad, max_turn_rad=g.max_turn_rad,
                            speed_fraction=g.speed_fraction)
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path = TABLE_PATH) -> "HitPostureTable":
        with np.load(path, allow_pickle=False) as data:
            axis = {name: (float(data[name][0]), float(data[name][1]), int(data[name][2])) for name in ("x", "y", "angle_deg")}
            grid = PostureGrid(**axis, seeds=int(data["seeds"]), seed_spread_rad=float(data["seed_spread_rad"]),
                               max_turn_rad=float(data["max_turn_rad"]), speed_fraction=float(data["speed_fraction"]))
            postures, speeds = data["postures"], data["speeds"]
        if postures.shape != tuple(n for *_, n in (grid.x, grid.y, grid.angle_deg)) + (C.N_JOINTS,):
            raise ValueError(f"{path}: postures of shape {postures.shape} do not match the grid")
        return cls(grid, postures, speeds)

    def posture_for(self, hit_xy: np.ndarray, direction_xy: np.ndarray) -> np.ndarray | None:
        """The nearest cell's posture (None where no posture was found there)."""
        angle = math.degrees(math.atan2(direction_xy[1], direction_xy[0]))
        index = tuple(int(np.abs(axis - value).argmin()) for axis, value in zip(self._axes, (hit_xy[0], hit_xy[1], angle)))
        q = self.postures[index]
        return None if np.isnan(q).any() else q.copy()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Build the baseline's table of fast hitting postures.")
    parser.add_argument("--out", type=Path, default=TABLE_PATH)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    table = HitPostureTable.build(ArmKinematics(), seed=args.seed,
                                  progress=lambda done, total: print(f"row {done}/{total}", flush=True))
    table.save(args.out)
    found = table.speeds[table.speeds > 0]
    print(f"wrote {args.out}: {found.size} of {table.speeds.size} cells, LP speed median {np.median(found):.2f} m/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
