"""`league`: the command line of the air hockey league.

    league play A B [--steps N] [--seed S] [--video out.mp4] [--json]
    league tournament [--agents all|A,B,...] [--steps N] [--seeds K] [--workers W] [--out DIR] [--local]
    league train --task hit|defend|game [--opponent NAME] [--algo tsac|sac] [--steps N] [--run-dir DIR]
                 [--beta learned|fixed:B] [--seed S] [--warmup N] [--utd R] [--resume DIR]
    league plot RUN_DIR [--out PNG]

The CLI is the only place that parses flags; every command builds a frozen config and calls
library code.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, replace
from pathlib import Path


def _int_at_least(minimum: int, what: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {value}")
        return value

    return parse


_positive_int = _int_at_least(1, "positive")
_non_negative_int = _int_at_least(0, "non-negative")


def _video_path(text: str) -> Path:
    path = Path(text)
    if path.suffix.lower() not in (".mp4", ".gif"):
        raise argparse.ArgumentTypeError(f"video must end in .mp4 or .gif, got {text!r}")
    return path


def _beta(text: str) -> float | None:
    """'learned' -> None; 'fixed:B' with B in [0, 1] -> B."""
    if text == "learned":
        return None
    head, _, value = text.partition(":")
    try:
        beta = float(value)
    except ValueError:
        beta = float("nan")
    if head != "fixed" or not 0.0 <= beta <= 1.0:
        raise argparse.ArgumentTypeError(f"--beta must be 'learned' or 'fixed:B' with B in [0, 1], got {text!r}")
    return beta


def _ratio(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 < value <= 64.0:
        raise argparse.ArgumentTypeError(f"expected a ratio in (0, 64], got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    from agents.registry import agent_names

    parser = argparse.ArgumentParser(prog="league", description="Self-play league for robotic air hockey.")
    commands = parser.add_subparsers(dest="command", required=True)

    play = commands.add_parser("play", help="play a match between two agents and print the result")
    play.add_argument("home", help=f"agent on the home side ({', '.join(agent_names())})")
    play.add_argument("away", help="agent on the away side")
    play.add_argument("--steps", type=_positive_int, default=3000, help="control steps, 50 per s (default 3000)")
    play.add_argument("--seed", type=int, default=0, help="seed of the env and agents (default 0)")
    play.add_argument("--video", type=_video_path, default=None, help="write an .mp4 or .gif of the match")
    play.add_argument("--json", action="store_true", help="print the result as JSON")

    tour = commands.add_parser("tournament", help="round robin: every pair, each seed, both sides")
    tour.add_argument("--agents", default="all",
                      help="'all' (the built-in agents that make sense: baseline, baseline-weak, hold) "
                           "or a comma-separated list of names")
    tour.add_argument("--steps", type=_positive_int, default=120_000, help="control steps per game (default 120000)")
    tour.add_argument("--seeds", type=_positive_int, default=3, help="seeds per pair (default 3)")
    tour.add_argument("--workers", type=_positive_int, default=2, help="games in parallel (default 2)")
    tour.add_argument("--out", type=Path, default=Path("tournament"), help="output folder (default ./tournament)")
    tour.add_argument("--local", action="store_true", help="play in-process instead of on Ray")

    train = commands.add_parser("train", help="train a learned agent on a task against a fixed opponent")
    train.add_argument("--task", choices=("hit", "defend", "game"), default="hit", help="task (default hit, the serve)")
    train.add_argument("--opponent", default="baseline", help="a registered agent (default baseline)")
    train.add_argument("--algo", choices=("tsac", "sac"), default="tsac",
                       help="tsac: hierarchical TSAC over ATACOM; sac: flat SAC in joint space (default tsac)")
    train.add_argument("--steps", type=_positive_int, default=None, help="env steps to train (default 100000)")
    train.add_argument("--run-dir", type=Path, default=None, help="output folder (default runs/ALGO-TASK-seedS)")
    train.add_argument("--beta", type=_beta, default=None, help="'learned' (default) or 'fixed:B', e.g. fixed:0.5")
    train.add_argument("--seed", type=int, default=0, help="seed of the run (default 0)")
    train.add_argument("--epoch-steps", type=_positive_int, default=20_000, help="env steps per epoch (default 20000)")
    train.add_argument("--warmup", type=_non_negative_int, default=None,
                       help="critic, actor and termination warm-up in env steps (default 20000, thesis)")
    train.add_argument("--utd", type=_ratio, default=None, help="updates per env step (default 1)")
    train.add_argument("--mc-samples", type=_positive_int, default=None, help="Monte Carlo samples of V (default 50)")
    train.add_argument("--threads", type=_positive_int, default=2, help="torch threads (default 2)")
    train.add_argument("--resume", type=Path, default=None, metavar="RUN_DIR",
                       help="continue the run in RUN_DIR from its latest checkpoint (--steps: new total)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")

    plot = commands.add_parser("plot", help="draw a training run's curves as PNG")
    plot.add_argument("run_dir", type=Path)
    plot.add_argument("--out", type=Path, default=None, help="PNG path (default RUN_DIR/training.png)")
    return parser


def _play(args: argparse.Namespace) -> int:
    from agents.registry import make_agent
    from league.match import MatchConfig, play_match

    try:
        home, away = make_agent(args.home), make_agent(args.away)
    except ValueError as error:
        print(f"league play: error: {error}", file=sys.stderr)
        return 2
    result = play_match(home, away, MatchConfig(steps=args.steps, seed=args.seed, video_path=args.video))
    if args.json:
        print(json.dumps(asdict(result) | {"steps_per_s": result.steps_per_s}, indent=2))
    else:
        print(result.summary())
        if args.video:
            print(f"video  {args.video}")
    return 0


#: What `--agents all` means until the league adds pool snapshots and checkpoints.
DEFAULT_TOURNAMENT_AGENTS = ("baseline", "baseline-weak", "hold")


def _tournament(args: argparse.Namespace) -> int:
    from league.ratings import RatingsConfig
    from league.report import write_report
    from league.tournament import TournamentConfig, check_agents, run_tournament, schedule

    names = DEFAULT_TOURNAMENT_AGENTS if args.agents == "all" else tuple(a.strip() for a in args.agents.split(",") if a.strip())
    try:
        check_agents(names)
        config = TournamentConfig(agents=names, steps=args.steps, seeds=args.seeds, workers=args.workers,
                                  out=args.out, executor="local" if args.local else "ray")
    except ValueError as error:
        print(f"league tournament: error: {error}", file=sys.stderr)
        return 2
    from tqdm import tqdm

    bar = tqdm(total=len(schedule(config)), unit="game", desc="tournament")

    def progress(done, total):
        bar.update(done)

    rows = run_tournament(config, progress)
    bar.close()
    anchor = "baseline" if "baseline" in names else names[0]
    table = write_report(rows, config.out, RatingsConfig(anchor=anchor))
    print((config.out / "table.md").read_text())
    print(f"wrote {config.out}/games.csv, ratings.csv, table.md and 4 plots ({len(rows)} games)")
    return 0 if len(table) else 1


def _train(args: argparse.Namespace) -> int:
    from agents.rl.storage import CheckpointError
    from agents.tsac import TsacConfig
    from envs.tasks import Task
    from league.train import Algo, Trainer, TrainConfig, resume_config, summary_line

    try:
        if args.resume is not None:
            config = resume_config(args.resume, args.steps)
        else:
            learner = TsacConfig()
            overrides = {"fixed_beta": args.beta}
            if args.warmup is not None:
                overrides |= {"critic_warmup": args.warmup, "actor_warmup": args.warmup, "termination_warmup": args.warmup}
            if args.utd is not None:
                overrides["updates_per_step"] = args.utd
            if args.mc_samples is not None:
                overrides["mc_samples"] = args.mc_samples
            learner = replace(learner, **overrides)
            run_dir = args.run_dir or Path("runs") / f"{args.algo}-{args.task}-seed{args.seed}"
            config = TrainConfig(run_dir=run_dir, task=Task(args.task), opponent=args.opponent, algo=Algo(args.algo),
                                 steps=args.steps or 100_000, seed=args.seed, epoch_steps=args.epoch_steps,
                                 learner=learner, torch_threads=args.threads)
        trainer = Trainer(config, resume=args.resume is not None)
    except (ValueError, FileExistsError, CheckpointError) as error:
        print(f"league train: error: {error}", file=sys.stderr)
        return 2
    print(f"run {config.run_dir}: {config.algo.value} on {config.task.value} vs {config.opponent}, "
          f"{config.steps} steps, seed {config.seed}" + (f", resumed at {trainer.env_steps}" if args.resume else ""))
    try:
        row = trainer.run(progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"\ninterrupted at {trainer.env_steps} steps; checkpoint saved, continue with "
              f"league train --resume {config.run_dir}", file=sys.stderr)
        return 130
    print(summary_line(row))
    print(f"wrote {config.run_dir}/episodes.csv, epochs.csv, checkpoints/ ({trainer.episodes} episodes)")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from league.train_plot import plot_run

    try:
        out = plot_run(args.run_dir, args.out)
    except (FileNotFoundError, ValueError) as error:
        print(f"league plot: error: {error}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    import envs  # noqa: F401  (sets the offscreen GL backend before mujoco loads)

    args = build_parser().parse_args(argv)
    if args.command == "play":
        return _play(args)
    if args.command == "tournament":
        return _tournament(args)
    if args.command == "train":
        return _train(args)
    if args.command == "plot":
        return _plot(args)
    raise AssertionError(args.command)


if __name__ == "__main__":
    sys.exit(main())
