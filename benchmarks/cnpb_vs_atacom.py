"""CNP-B against ATACOM as the low level, at 0, 1 and 5 option terminations per second
(thesis §4.2.1, made measurable).

    python benchmarks/cnpb_vs_atacom.py [--steps 3000] [--planner PATH] [--seed 0] [--json]

Each low level plays the game against `hold` on the home side, driven by random options that
end with probability rate × dt each control step (0: one option per episode; thesis Table 3.1:
CNP-B gets [x, y, ρ, η], ATACOM [x, y], both drawn uniformly in the option box, ρ within ±60°,
η in [0, 1]). Prints, per low level and rate, the share of control steps with an env
constraint violation, the share of commands the env had to clip, and the controller's time
per call: per plan for CNP-B (goal IK, hitting LP, network, spline), per step for ATACOM.
The serve-task comparison (TSAC trained over each) is not part of this script.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

RATES = (0.0, 1.0, 5.0)


def run(controller_name: str, rate: float, steps: int, seed: int, planner_path: str | None) -> dict:
    from controllers.atacom import AtacomController
    from envs import constants as C
    from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
    from agents import HoldAgent

    if controller_name == "cnpb":
        from controllers.cnpb.controller import CnpbController
        from controllers.cnpb.shipped import load_shipped_planner
        from league.cnpb import load_planner

        controller = CnpbController(load_planner(planner_path) if planner_path else load_shipped_planner())
    else:
        controller = AtacomController()
    rng = np.random.default_rng(seed)
    low, high = np.array(C.GEOMETRY.option_low), np.array(C.GEOMETRY.option_high)

    def draw() -> np.ndarray:
        xy = rng.uniform(low, high)
        return np.array([*xy, rng.uniform(-np.pi / 3, np.pi / 3), rng.uniform(0, 1)]) if controller_name == "cnpb" else xy

    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    violations = clipped = done_steps = 0
    call_s: list[float] = []
    episode = 0
    while done_steps < steps:
        obs, _ = env.reset(seed=seed + episode)
        controller.reset(obs[6:13].astype(float))
        option = draw()
        done = False
        while not done and done_steps < steps:
            if rate > 0 and rng.random() < rate * C.CONTROL_DT_S:
                option = draw()
            start = time.perf_counter()
            action = controller.command(obs, option)
            call_s.append(time.perf_counter() - start)
            obs, _, terminated, truncated, info = env.step(action)
            violations += bool(info["violation"])
            clipped += bool(info["command_clipped"])
            done_steps += 1
            done = terminated or truncated
        episode += 1
    if controller_name == "cnpb":
        call_s = controller.planning_s  # per plan: what a call costs when it plans
    ms = sorted(1e3 * t for t in call_s)
    return {"controller": controller_name, "terminations_per_s": rate, "steps": done_steps,
            "violation_rate": violations / done_steps, "clipped_rate": clipped / done_steps,
            "calls_timed": len(ms), "time_mean_ms": statistics.fmean(ms),
            "time_p99_ms": ms[min(len(ms) - 1, int(0.99 * len(ms)))]}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="control steps per low level and rate")
    parser.add_argument("--planner", default=None, help="a CNP-B planner or run folder (default: the shipped one)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error("--steps must be >= 1")
    import torch

    torch.set_num_threads(1)
    rows = [run(name, rate, args.steps, args.seed, args.planner) for rate in RATES for name in ("atacom", "cnpb")]
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print(f"{args.steps} control steps each, game vs hold, random options (seed {args.seed}), 1 torch thread")
    print(f"{'low level':10s} {'term/s':>6s} {'violation':>10s} {'clipped':>8s} {'time/call ms':>13s} {'p99 ms':>7s}  per")
    for r in rows:
        per = "plan" if r["controller"] == "cnpb" else "step"
        print(f"{r['controller']:10s} {r['terminations_per_s']:6.0f} {r['violation_rate']:10.4f} {r['clipped_rate']:8.4f} "
              f"{r['time_mean_ms']:13.3f} {r['time_p99_ms']:7.3f}  {per} ({r['calls_timed']} timed)")


if __name__ == "__main__":
    main()
