"""CNP-B against ATACOM as the low level, at 0, 1 and 5 option terminations per second
(thesis §4.2.1, made measurable).

    python benchmarks/cnpb_vs_atacom.py [--steps 3000] [--planner PATH] [--seed 0] [--json]
                                        [--serve-steps N --serve-dir DIR] [--plot PNG]

Each low level plays the game against `hold` on the home side, driven by random options that
end with probability rate × dt each control step (0: one option per episode; thesis Table 3.1:
CNP-B gets [x, y, ρ, η], ATACOM [x, y], both drawn uniformly in the option box, ρ within ±60°,
η in [0, 1]). CNP-B runs twice: as the network plans (`verify=False`, the thesis's CNP-B) and
verified (the default controller: plans adopted only when they keep the rules). Prints, per
low level and rate, the share of control steps with an env constraint violation, the share of
commands the env had to clip, the share of options CNP-B refused, and the controller's time
per call: per new option for CNP-B (goal IK, hitting LP, network, spline, checks), per step
for ATACOM.

`--serve-steps N` adds the thesis's serve-task comparison (§4.2.1): TSAC trained N env steps
on the serve task (`hit` vs `hold`, seeded, warm-ups N / 3, one thread each, the two runs in
parallel) over ATACOM and over CNP-B, in DIR/atacom and DIR/cnpb; reported: the random-option
phase's success, the last 40 training episodes', the trained policy's on 30 seeded serves,
the mean β and the learner's wall time. N = 30,000 takes ~15 minutes on 2 cores.

`--plot PNG` draws the violation share against the termination rate per low level and, where
DIR holds the serve runs, their 40-episode success rates against env steps.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

RATES = (0.0, 1.0, 5.0)


LOW_LEVELS = ("atacom", "cnpb-raw", "cnpb")


def run(controller_name: str, rate: float, steps: int, seed: int, planner_path: str | None) -> dict:
    from agents.hierarchical.low_level import LowLevel
    from controllers.atacom import AtacomController
    from envs import constants as C
    from envs.obs_layout import OBS_SIZE, Q_PART
    from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
    from agents import HoldAgent

    cnpb = controller_name.startswith("cnpb")
    if cnpb:
        from controllers.cnpb.controller import CnpbController, CnpbControllerConfig
        from controllers.cnpb.shipped import load_shipped_planner
        from league.cnpb import load_planner

        controller = CnpbController(load_planner(planner_path) if planner_path else load_shipped_planner(),
                                    CnpbControllerConfig(verify=controller_name == "cnpb"))
    else:
        controller = AtacomController()
    rng = np.random.default_rng(seed)
    low, high = (np.array(b) for b in (LowLevel.CNPB if cnpb else LowLevel.ATACOM).option_box)

    def draw(generator: np.random.Generator = rng) -> np.ndarray:
        return generator.uniform(low, high)

    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    if cnpb:  # torch's first calls allocate and pick kernels: warm up before timing
        controller.reset(C.Q_HOME)
        obs = np.zeros(OBS_SIZE)
        obs[Q_PART] = C.Q_HOME
        warm = np.random.default_rng(seed + 1)  # apart from the measured option sequence
        for _ in range(10):
            controller.command(obs, draw(warm))
        controller.planning_s.clear()
        controller.refusals = 0
    violations = clipped = done_steps = 0
    call_s: list[float] = []
    episode = 0
    while done_steps < steps:
        obs, _ = env.reset(seed=seed + episode)
        controller.reset(obs[Q_PART].astype(float))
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
    refused = None
    if cnpb:
        call_s = controller.planning_s  # per new option: what a call costs when it plans
        refused = controller.refusals / max(len(call_s), 1)
    ms = sorted(1e3 * t for t in call_s)
    return {"controller": controller_name, "terminations_per_s": rate, "steps": done_steps,
            "violation_rate": violations / done_steps, "clipped_rate": clipped / done_steps,
            "refused_rate": refused, "calls_timed": len(ms), "time_mean_ms": statistics.fmean(ms),
            "time_p99_ms": ms[min(len(ms) - 1, int(0.99 * len(ms)))]}


def train_serve(low_level: str, steps: int, seed: int, run_dir: str) -> dict:
    """TSAC on the serve task over one low level; its training and evaluation figures."""
    from pathlib import Path

    import pandas as pd

    from agents.hierarchical.low_level import LowLevel
    from agents.learned import load_learned_agent
    from agents.tsac import ActingMode, TerminationValue, TsacConfig
    from envs.tasks import Task
    from league.train import TrainConfig, Trainer
    from league.train.serve_eval import serve_success_rate

    kind, warmup = LowLevel(low_level), steps // 3
    learner = TsacConfig(termination_value=TerminationValue.MONTE_CARLO,  # the thesis's V, as measured
                         critic_warmup=warmup, actor_warmup=warmup, termination_warmup=warmup, buffer_size=100_000,
                         low_level=kind, option_low=kind.option_box[0], option_high=kind.option_box[1])
    config = TrainConfig(run_dir=Path(run_dir), task=Task.HIT, opponent="hold", steps=steps, epoch_steps=2_000,
                         learner=learner, seed=seed, torch_threads=1)
    start = time.perf_counter()
    Trainer(config).run(progress=False)
    wall_s = time.perf_counter() - start
    episodes = pd.read_csv(Path(run_dir) / "episodes.csv")
    return {"low_level": low_level, "env_steps": steps, "episodes": len(episodes),
            "random_options_success": float(episodes["success"][episodes["env_steps"] <= warmup].mean()),
            "last_40_success": float(episodes["success"].tail(40).mean()),
            "policy_success_30_serves": serve_success_rate(load_learned_agent(Path(run_dir), mode=ActingMode.SAMPLE,
                                                                              seed=0)),
            "beta_mean_after_warmup": float(episodes["beta_mean"][episodes["env_steps"] > warmup].mean()),
            "fault_share": float((episodes["outcome"] == "fault").mean()),
            "violating_step_share": float(episodes["violations"].sum() / episodes["length"].sum()),
            "wall_s": wall_s}


def plot(rows: list[dict], serve_dir: str | None, path: str) -> None:
    """Violations against terminations per second; the serve runs' success curves if any."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    runs = {kind: Path(serve_dir) / kind / "episodes.csv" for kind in ("atacom", "cnpb")} if serve_dir else {}
    runs = {kind: p for kind, p in runs.items() if p.is_file()}
    fig, axes = plt.subplots(1, 2 if runs else 1, figsize=(11 if runs else 5.5, 4), squeeze=False)
    ax = axes[0, 0]
    labels = {"atacom": "ATACOM", "cnpb-raw": "CNP-B as planned", "cnpb": "CNP-B verified"}
    for name in LOW_LEVELS:
        mine = [r for r in rows if r["controller"] == name]
        ax.plot([r["terminations_per_s"] for r in mine], [100 * r["violation_rate"] for r in mine], "o-",
                label=labels[name])
    ax.set(xlabel="option terminations per second", ylabel="control steps violating a constraint (%)",
           title="constraint violations, game vs hold")
    ax.legend()
    if runs:
        ax = axes[0, 1]
        for kind, p in runs.items():
            episodes = pd.read_csv(p)
            ax.plot(episodes["env_steps"], episodes["success"].astype(float).rolling(40, min_periods=10).mean(),
                    label=f"TSAC over {'ATACOM' if kind == 'atacom' else 'CNP-B'}")
        ax.set(xlabel="env steps", ylabel="serve success (40-episode mean)", ylim=(0, 1), title="serve task, seed 0")
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="control steps per low level and rate")
    parser.add_argument("--planner", default=None, help="a CNP-B planner or run folder (default: the shipped one)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--serve-steps", type=int, default=0, help="also train TSAC on the serve task over each low "
                        "level for this many env steps (0: skip; 30000: ~15 minutes)")
    parser.add_argument("--serve-dir", default=None, help="where the serve runs go (required with --serve-steps)")
    parser.add_argument("--plot", default=None, help="write the comparison's figure to this PNG")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error("--steps must be >= 1")
    if args.serve_steps < 0 or (args.serve_steps and args.serve_steps < 3000):
        parser.error("--serve-steps must be 0 or >= 3000 (a third of it is random-option warm-up)")
    if args.serve_steps and not args.serve_dir:
        parser.error("--serve-steps needs --serve-dir (the two training runs are kept there)")
    import torch

    torch.set_num_threads(1)
    serve = []
    if args.serve_steps:
        from concurrent.futures import ProcessPoolExecutor
        from pathlib import Path

        with ProcessPoolExecutor(max_workers=2) as pool:
            futures = [pool.submit(train_serve, kind, args.serve_steps, args.seed, str(Path(args.serve_dir) / kind))
                       for kind in ("atacom", "cnpb")]
            serve = [f.result() for f in futures]
    rows = [run(name, rate, args.steps, args.seed, args.planner) for rate in RATES for name in LOW_LEVELS]
    if args.plot:
        plot(rows, args.serve_dir, args.plot)
    if args.json:
        print(json.dumps({"control": rows, "serve": serve}, indent=2))
        return
    print(f"{args.steps} control steps each, game vs hold, random options (seed {args.seed}), 1 torch thread")
    print(f"{'low level':10s} {'term/s':>6s} {'violation':>10s} {'clipped':>8s} {'refused':>8s} {'time/call ms':>13s} "
          f"{'p99 ms':>7s}  per")
    for r in rows:
        per = "option" if r["controller"].startswith("cnpb") else "step"
        refused = "" if r["refused_rate"] is None else f"{r['refused_rate']:.3f}"
        print(f"{r['controller']:10s} {r['terminations_per_s']:6.0f} {r['violation_rate']:10.4f} {r['clipped_rate']:8.4f} "
              f"{refused:>8s} {r['time_mean_ms']:13.3f} {r['time_p99_ms']:7.3f}  {per} ({r['calls_timed']} timed)")
    for r in serve:
        print(f"serve task, TSAC over {r['low_level']}: {r['env_steps']} env steps, {r['episodes']} episodes; success: "
              f"random options {r['random_options_success']:.2f}, last 40 episodes {r['last_40_success']:.2f}, "
              f"policy on 30 serves {r['policy_success_30_serves']:.2f}; beta {r['beta_mean_after_warmup']:.3f}; "
              f"faults {r['fault_share']:.2f} of episodes, violating steps {r['violating_step_share']:.4f}; "
              f"{r['wall_s'] / 60:.1f} min")


if __name__ == "__main__":
    main()
