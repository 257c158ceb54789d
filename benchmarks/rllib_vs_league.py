"""RLlib's multi-agent SAC beside this league's TSAC learner: env steps/s and updates/s.

    python benchmarks/rllib_vs_league.py [--steps 1000] [--workers 2] [--learners ID,...] [--json]

One embedded Ray (2 CPUs here), in one run:
  league  one league epoch of `--steps` env steps after an epoch of warm-up (`League`, Ray
          match workers, 3 x 256, batch 256, one update per env step, bfloat16), read from
          its epochs.csv, for each of four learners: TSAC at the thesis settings (learned
          termination, its V over 50 MC options) on one torch thread and on two (the default
          of `league start --learner-threads`: the workers need little CPU at that rate),
          TSAC with beta fixed at 0.5 (no V), and the league's flat SAC (RLlib's algorithm,
          through the same update); `--learners` picks some of them by id
          (tsac-mc50, tsac-mc50-2t, tsac-beta0.5, sac);
  rllib   RLlib's SAC on the new API stack through its `ParallelPettingZooEnv`: one learning
          policy ("learner", home side) against a policy that is not trained (away), the same
          network sizes and batch, `--workers` env runners (the league's match workers), the
          replay ratio set by `training_intensity` so that it makes one update per env step;
          timed over iterations after `--steps` steps of warm-up sampling.
Prints the rates, each league learner's ratio to RLlib in env steps/s (target >= 3) and where
RLlib's time goes (its own timers, each a per-call mean, times the calls per iteration, as
shares of their sum).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from league_epoch import league_epoch

BATCH = 256
HIDDEN = [256, 256, 256]


#: The league's learners timed: id -> (name, algorithm, overrides of the thesis learner
#: settings, of the league's `LeagueConfig`).
LEAGUE_LEARNERS = {
    "tsac-mc50": ("tsac (thesis: learned beta, V over 50 MC options)", "tsac", {}, {"torch_threads": 1}),
    "tsac-mc50-2t": ("tsac (thesis), learner on 2 threads", "tsac", {}, {"torch_threads": 2}),
    "tsac-beta0.5": ("tsac, beta fixed 0.5", "tsac", {"fixed_beta": 0.5}, {"torch_threads": 1}),
    "sac": ("sac (this league's flat SAC)", "sac", {}, {"torch_threads": 1}),
}


def _learner_ids(text: str) -> list[str]:
    ids = [i.strip() for i in text.split(",") if i.strip()]
    unknown = sorted(set(ids) - set(LEAGUE_LEARNERS))
    if not ids or unknown:
        raise argparse.ArgumentTypeError(f"unknown league learner(s) {unknown or text!r}; "
                                         f"choose from {', '.join(LEAGUE_LEARNERS)}")
    return ids


def rllib_sac(steps: int, workers: int, seed: int, fragment: int = 50) -> dict:
    """RLlib multi-agent SAC at one update per env step, timed after `steps` of warm-up."""
    from ray.rllib.algorithms.dqn.dqn import calculate_rr_weights
    from ray.rllib.algorithms.sac import SACConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    from league.rllib_env import RLLIB_ENV_NAME, register_rllib_env

    register_rllib_env()
    # Per iteration the runners sample fragment x workers env steps and RLlib runs
    # training_intensity / native_ratio updates, its native ratio counting one runner more
    # than sample: this intensity makes the updates equal the env steps.
    intensity = BATCH * workers / (workers + 1)
    config = (
        SACConfig()
        .environment(RLLIB_ENV_NAME)
        .env_runners(num_env_runners=workers, rollout_fragment_length=fragment, num_cpus_per_env_runner=1)
        .learners(num_learners=0)
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=HIDDEN))
        .training(train_batch_size_per_learner=BATCH, training_intensity=intensity,
                  num_steps_sampled_before_learning_starts=steps,
                  replay_buffer_config={"type": "MultiAgentEpisodeReplayBuffer", "capacity": 100_000})
        .multi_agent(policies={"learner", "opponent"}, policies_to_train=["learner"],
                     policy_mapping_fn=lambda agent_id, *args, **kwargs: "learner" if agent_id == "home" else "opponent")
        .reporting(min_sample_timesteps_per_iteration=0, min_time_s_per_iteration=0)
        .debugging(seed=seed)
    )
    algo = config.build_algo()
    samples_per_iter, updates_per_iter = calculate_rr_weights(algo.config)
    try:
        sampled = 0
        while sampled < steps:  # warm-up: sampling only
            sampled = _env_steps(algo.train())
        trained_before = _updates(algo)
        start, start_steps, seconds = time.perf_counter(), sampled, dict.fromkeys(RLLIB_TIMERS.values(), 0.0)
        while sampled - start_steps < steps:
            result = algo.train()
            sampled = _env_steps(result)
            # RLlib's timers hold each call's mean time: times the calls of one iteration.
            for name, calls in (("env_runner_sampling_timer", samples_per_iter),
                                ("replay_buffer_add_data_timer", samples_per_iter),
                                ("replay_buffer_sampling_timer", updates_per_iter),
                                ("learner_update_timer", updates_per_iter), ("synch_weights", 1)):
                seconds[RLLIB_TIMERS[name]] += calls * float(result["timers"].get(name, 0.0))
        wall = time.perf_counter() - start
        updates = _updates(algo) - trained_before
    finally:
        algo.stop()
    total = sum(seconds.values()) or 1.0
    return {"env_steps_per_s": (sampled - start_steps) / wall, "updates_per_s": updates / wall,
            "updates_per_step": updates / (sampled - start_steps),
            "time_share": {k: v / total for k, v in sorted(seconds.items(), key=lambda kv: -kv[1])}}


RLLIB_TIMERS = {"env_runner_sampling_timer": "sampling (env runners)", "replay_buffer_add_data_timer": "replay add",
                "replay_buffer_sampling_timer": "replay sampling", "learner_update_timer": "learner update",
                "synch_weights": "weight sync"}


def _env_steps(result: dict) -> int:
    return int(result["env_runners"]["num_env_steps_sampled_lifetime"])


def _updates(algo) -> int:
    """The learner module's updates so far (its trained module steps / batch)."""
    learners = algo.metrics.peek("learners", default={})
    trained = learners.get("learner", {}).get("num_module_steps_trained_lifetime", 0)
    return int(round(float(trained) / BATCH))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="env steps timed for each (and of warm-up)")
    parser.add_argument("--workers", type=int, default=2, help="league match workers = RLlib env runners")
    parser.add_argument("--learners", type=_learner_ids, default=list(LEAGUE_LEARNERS), metavar="ID,...",
                        help=f"the league learners to time (default all: {','.join(LEAGUE_LEARNERS)})")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.steps < BATCH or args.workers < 1:
        parser.error(f"--steps must be >= {BATCH} and --workers >= 1")

    import ray

    ray.init(num_cpus=args.workers, include_dashboard=False, log_to_driver=False)
    try:
        league = {}
        for learner_id in args.learners:
            name, algo, overrides, league_overrides = LEAGUE_LEARNERS[learner_id]
            league[name] = league_epoch(args.steps, args.workers, args.seed, algo, overrides, league_overrides)
            print(f"{name}: {league[name]}", file=sys.stderr)
        rllib = rllib_sac(args.steps, args.workers, args.seed)
    finally:
        ray.shutdown()
    ratios = {name: r["env_steps_per_s"] / rllib["env_steps_per_s"] for name, r in league.items()}
    if args.json:
        print(json.dumps({"league": league, "rllib": rllib, "ratio_env_steps": ratios}, indent=2))
        return
    print(f"{args.workers} workers / env runners, batch {BATCH}, {' x '.join(map(str, HIDDEN))}, "
          f"one update per env step, {args.steps} timed steps each")
    for name, r in (*league.items(), ("RLlib SAC (multi-agent, new API stack)", rllib)):
        ratio = f"  {ratios[name]:5.2f} x RLlib" if name in ratios else ""
        print(f"{name:50s} {r['env_steps_per_s']:7.1f} env steps/s  {r['updates_per_s']:7.1f} updates/s  "
              f"({r['updates_per_step']:.2f} per step){ratio}")
    print("RLlib's time: " + ", ".join(f"{k} {v:.0%}" for k, v in rllib["time_share"].items()))


if __name__ == "__main__":
    main()
