"""The league pipeline against its bounds: is it as fast as its slowest part allows?

    python benchmarks/league_throughput.py [--steps 1500] [--workers 2] [--beta learned|fixed:0.5]
                                           [--termination-every 1] [--termination-value monte-carlo|antithetic|network]
                                           [--learner-threads 2] [--json]

In one run, on an embedded Ray (the machine's CPUs), with the league's default learner (the
thesis's UTD 1, batch 256, 3 x 256, the termination learned with its V from the antithetic pair):
  league   one real league epoch of `--steps` env steps after a warm-up epoch;
  learner  the learner's bare update rate: the same config on `--learner-threads` threads,
           minibatches replayed from a filled buffer, nothing else running;
  workers  the match workers' bare rate: the same `--workers` Ray actors playing the
           learner's policy through ATACOM against the baseline, nothing learned.
The league cannot beat min(workers, learner / UTD) env steps/s; prints each bound, the
league's rate and the ratio league / min(bounds) (target >= 0.85). `--beta fixed:0.5` keeps
the termination alive at 0.5 (no V to estimate); `--termination-every K` learns it on every
K-th update only (its V with it), the critic and actor on every one; `--termination-value
monte-carlo|network` takes the learned termination's V from the thesis's 50 fresh options, or
from a learned state value, instead of the antithetic pair.
"""

from __future__ import annotations

import argparse
import json
import os

from agents.tsac import TerminationValue, TsacConfig
from league_epoch import learner_rate, league_epoch, worker_rate


def _beta(text: str) -> float | None:
    if text == "learned":
        return None
    if text.startswith("fixed:"):
        value = float(text.removeprefix("fixed:"))
        if 0.0 <= value <= 1.0:
            return value
    raise argparse.ArgumentTypeError(f"beta must be 'learned' or 'fixed:B' with B in [0, 1], got {text!r}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500, help="env steps of the timed epoch (and of warm-up)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--beta", type=_beta, default=None, help="learned (default, thesis) or fixed:B")
    parser.add_argument("--termination-every", type=int, default=1,
                        help="learn the termination on every k-th update only (default 1, thesis)")
    parser.add_argument("--termination-value", choices=tuple(v.value for v in TerminationValue),
                        default=TsacConfig().termination_value.value,
                        help="the learned termination's V: the antithetic pair (the league's default), the "
                             "thesis's 50 samples (monte-carlo) or a state value")
    parser.add_argument("--learner-threads", type=int, default=2)
    parser.add_argument("--device", default="auto", help="the learner's device: auto (default), cpu, cuda")
    parser.add_argument("--updates", type=int, default=150, help="updates timed for the learner's bare rate")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.steps < 256 or min(args.workers, args.learner_threads, args.updates, args.termination_every) < 1:
        parser.error("--steps must be >= 256; --workers, --learner-threads, --updates and --termination-every >= 1")
    overrides = ({} if args.beta is None else {"fixed_beta": args.beta}) | {
        "termination_every": args.termination_every, "termination_value": TerminationValue(args.termination_value)}
    from agents.rl.runtime import resolve_device

    try:
        device = resolve_device(args.device)
    except ValueError as error:
        parser.error(str(error))

    import ray

    ray.init(num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=False)
    try:
        league = league_epoch(args.steps, args.workers, args.seed, overrides=overrides,
                              league_overrides={"torch_threads": args.learner_threads, "device": args.device})
        workers = worker_rate(args.steps, args.workers, args.seed, overrides=overrides)
    finally:
        ray.shutdown()
    learner = learner_rate(args.updates, args.learner_threads, overrides=overrides, device=device)
    bound = min(workers, learner)  # UTD 1: one update per env step
    result = {
        "beta": "learned" if args.beta is None else args.beta, "termination_every": args.termination_every,
        "termination_value": args.termination_value,
        "learner_threads": args.learner_threads,
        "device": str(device),
        "workers": args.workers, "league_env_steps_per_s": league["env_steps_per_s"],
        "league_updates_per_s": league["updates_per_s"], "league_beta_mean": league["beta_mean"],
        "learner_bound_updates_per_s": learner, "workers_bound_env_steps_per_s": workers,
        "bound": "learner" if learner <= workers else "workers", "ratio_to_bound": league["env_steps_per_s"] / bound,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    beta = "learned" if args.beta is None else f"fixed {args.beta}"
    if args.beta is None and args.termination_every > 1:
        beta += f" once per {args.termination_every} updates"
    if args.beta is None:
        beta += {TerminationValue.MONTE_CARLO.value: ", V over 50 MC options",
                 TerminationValue.ANTITHETIC.value: ", V from an antithetic pair",
                 TerminationValue.NETWORK.value: ", V from a state value"}[args.termination_value]
    print(f"thesis learner (UTD 1, batch 256, 3 x 256), beta {beta}, learner on {args.learner_threads} "
          f"threads, device {device}, {args.workers} workers, {os.cpu_count()} CPUs")
    print(f"league    {league['env_steps_per_s']:7.1f} env steps/s  {league['updates_per_s']:7.1f} updates/s  "
          f"(beta mean {league['beta_mean']:.3g})")
    print(f"learner   {learner:7.1f} updates/s bare")
    print(f"workers   {workers:7.1f} env steps/s bare (policy + ATACOM + env, baseline opponent)")
    print(f"ratio league / min(bounds) = {result['ratio_to_bound']:.2f}  (bound: {result['bound']}; target >= 0.85)")


if __name__ == "__main__":
    main()
