"""What a low level gives before any training: the motor skills beside ATACOM, driven by
random options and by the scripted baseline's own options.

    python benchmarks/skills_low_level.py [--steps 6000] [--seeds 0 1] [--json]

Players (home), each in matches of --steps control steps per seed:
    skills  + random options     uniform in the skills' box in the intercept frame (offsets
                                 (-0.7..0.3, -0.9..0.9) m, ρ ±π, η 0..1), each held a
                                 geometric number of steps (mean 10: β = 0.1), vs hold
    atacom  + random options     the same (x, y) offsets, vs hold
    skills  + baseline options   a shadow baseline's skill call at every step
                                 (`MotorSkills.last_option`) given to a SkillController,
                                 vs baseline-weak and baseline
    atacom  + baseline points    the same calls' (x, y) (the point it strikes through or moves
                                 to) as ATACOM's target, vs baseline-weak and baseline
    atacom  + baseline path      the shadow baseline's own path one step ahead (what its joint
                                 QP tracks: the best a target-point option can ask for)
    baseline                     the scripted baseline itself (its own motor skills)
  with --noise: skills + baseline options + offsets: the baseline frame's residual
                                 (`residual_target`) drawn uniformly in a fraction of its
                                 box and re-drawn every k steps, vs baseline-weak: what an
                                 actor's exploration costs the play it starts from
and per player: strikes, their puck speed out (median, p90) and the mallet's at contact,
blocks and their return speed, constraint-violation steps, goals : concedes, and the low
level's command time (mean, p99 ms; a new random option re-plans from the commanded state).
"""

from __future__ import annotations

import argparse
import json
import time

import envs  # noqa: F401  (MUJOCO_GL, BLAS threads before numpy)
import numpy as np

from agents import make_agent
from agents.hierarchical import HierarchicalAgent
from agents.hierarchical.low_level import LowLevel
from agents.tsac.option_frame import BaselineAnchor, OptionFrame, option_box, option_target, residual_target
from envs import constants as C
from league.match import MatchConfig, play_match

FIGURES = ("strikes", "strike_speed_median", "strike_speed_p90", "mallet_speed_median", "blocks",
           "block_return_median", "violation_steps", "goals", "faults")


class RandomOptions:
    """Uniform options in a low level's intercept-frame box, each held ~Geometric(β) steps."""

    def __init__(self, low_level: LowLevel, beta: float = 0.1) -> None:
        self.frame = OptionFrame.INTERCEPT
        self.low, self.high = (np.array(b) for b in option_box(self.frame, low_level.extra_box))
        self.beta = beta
        self.reset(0)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self._option = None

    def option(self, obs: np.ndarray) -> np.ndarray:
        if self._option is None or self.rng.random() < self.beta:
            self._option = self.rng.uniform(self.low, self.high)
        return self._option

    def target(self, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
        return option_target(self.frame, obs, option)


class BaselineOptions:
    """A shadow baseline plays each observation; its skill call (or path) is the option."""

    def __init__(self, what: str, noise: tuple[float, int] | None = None) -> None:
        self.anchor = BaselineAnchor()
        self.what = what  # "skill": [x, y, ρ, η]; "point": its (x, y); "path": its path a step on
        self.noise = noise  # (fraction of the baseline frame's box, steps an offset is held)
        low, high = option_box(OptionFrame.BASELINE, LowLevel.SKILLS.extra_box)
        self.half_box = 0.5 * (np.array(high) - np.array(low))

    def reset(self, seed: int | None = None) -> None:
        self.anchor.reset(seed)
        self.rng, self.step, self.offset = np.random.default_rng(seed), 0, np.zeros(4)

    def option(self, obs: np.ndarray) -> np.ndarray:
        call = self.anchor.option(obs)
        if self.what == "path":
            skills = self.anchor.baseline.skills
            return skills.path.at(skills.path_t + C.CONTROL_DT_S)[0]
        if self.what == "point":
            return call[:2]
        if self.noise is not None:
            fraction, every = self.noise
            if self.step % every == 0:
                self.offset = self.rng.uniform(-1.0, 1.0, 4) * fraction * self.half_box
            self.step += 1
            return residual_target(call, self.offset)
        return call


class TimedController:
    """Times each `command` of a low level."""

    def __init__(self, controller) -> None:
        self.controller, self.times = controller, []

    def reset(self, q):
        self.controller.reset(q)

    def command(self, obs, option):
        start = time.perf_counter()
        command = self.controller.command(obs, option)
        self.times.append(time.perf_counter() - start)
        return command


def players(noise: bool) -> list[tuple[str, callable, tuple[str, ...]]]:
    def hierarchical(policy, low_level):
        return lambda: HierarchicalAgent(policy(), TimedController(low_level.controller()), name="x")

    if noise:
        return [(f"skills + baseline options + offsets in {fraction:g} of the box held {every}",
                 hierarchical(lambda f=fraction, e=every: BaselineOptions("skill", (f, e)), LowLevel.SKILLS),
                 ("baseline-weak",))
                for fraction in (0.0, 0.15, 0.5, 1.0) for every in (2, 10)]
    return [
        ("skills + random options", hierarchical(lambda: RandomOptions(LowLevel.SKILLS), LowLevel.SKILLS), ("hold",)),
        ("atacom + random options", hierarchical(lambda: RandomOptions(LowLevel.ATACOM), LowLevel.ATACOM), ("hold",)),
        ("skills + baseline options", hierarchical(lambda: BaselineOptions("skill"), LowLevel.SKILLS),
         ("baseline-weak", "baseline")),
        ("atacom + baseline points", hierarchical(lambda: BaselineOptions("point"), LowLevel.ATACOM),
         ("baseline-weak", "baseline")),
        ("atacom + baseline path", hierarchical(lambda: BaselineOptions("path"), LowLevel.ATACOM),
         ("baseline-weak", "baseline")),
        ("baseline", lambda: make_agent("baseline"), ("hold", "baseline-weak", "baseline")),
    ]


def measure(make, opponent: str, steps: int, seeds: list[int]) -> dict:
    totals: dict[str, list] = {k: [] for k in FIGURES}
    concedes, times = 0, []
    for seed in seeds:
        player = make()
        result = play_match(player, make_agent(opponent), MatchConfig(steps=steps, seed=seed))
        home = result.players["home"]
        for key in FIGURES:
            totals[key].append(getattr(home, key))
        concedes += result.players["away"].goals
        controller = getattr(player, "controller", None)
        times += getattr(controller, "times", [])
    def median(values):
        values = [v for v in values if v is not None]
        return round(float(np.median(values)), 3) if values else None
    row = {k: (sum(v) if k in ("strikes", "blocks", "violation_steps", "goals", "faults") else median(v))
           for k, v in totals.items()}
    row["concedes"] = concedes
    if times:
        ms = np.array(times) * 1e3
        row["command_mean_ms"], row["command_p99_ms"] = round(float(ms.mean()), 3), round(float(np.percentile(ms, 99)), 3)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--noise", action="store_true",
                        help="instead: the baseline's calls with residual offsets of three sizes, re-drawn every 2 or 10 steps")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.steps <= 0:
        parser.error("--steps must be positive")
    rows = []
    for name, make, opponents in players(args.noise):
        for opponent in opponents:
            row = {"player": name, "opponent": opponent, **measure(make, opponent, args.steps, args.seeds)}
            rows.append(row)
            if not args.json:
                timing = (f", command {row['command_mean_ms']} ms mean / {row['command_p99_ms']} p99"
                          if "command_mean_ms" in row else "")
                print(f"{name} vs {opponent}: {row['goals']}:{row['concedes']}, {row['strikes']} strikes out at "
                      f"{row['strike_speed_median']} m/s (p90 {row['strike_speed_p90']}), mallet "
                      f"{row['mallet_speed_median']} m/s at contact, {row['blocks']} blocks returned at "
                      f"{row['block_return_median']} m/s, {row['violation_steps']} violation steps, "
                      f"{row['faults']} faults{timing}", flush=True)
    if args.json:
        print(json.dumps({"steps": args.steps, "seeds": args.seeds, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
