"""`league`: the command line of the air hockey league.

    league start [--pool-size 4] [--preset P] ...     train by self-play (the league service)
    league train --task hit|defend|game ...           train on one task against a fixed opponent
    league play A B [--steps N] [--video out.mp4]     a match between two agents
    league tournament [--agents all|A,B,...]          round robin with ratings
    league robustness AGENT [--opponent O]            its goal difference across table conditions
    league select RUN_DIR                             a league run's agent picked on full matches
    league experiment list | run NAME [--budget N] | report DIR   the thesis's studies
    league status | pool list | zoo list | plot RUN_DIR | cnpb train|eval

The flags live in `league.cli_parser` (and the documentation's CLI reference is rendered
from it); this module runs the commands. The CLI is the only place that parses flags; every
command builds a frozen config and calls library code.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from dataclasses import asdict, replace
from pathlib import Path

from league.cli_parser import MAX_VIDEO_SIZE, build_parser  # noqa: F401  (MAX_VIDEO_SIZE: re-exported)


def _reward_config(args: argparse.Namespace, base: dict | None = None):
    """The `RewardConfig` of a new run: `base` (a recipe's reward fields), else the thesis
    reward, with the reward flags on top."""
    from checkpoints.config_json import from_json
    from envs.rewards import RewardConfig

    reward = from_json(RewardConfig, base or {})
    return reward if args.fault_reward is None else replace(reward, fault=args.fault_reward)


def _learner_config(args: argparse.Namespace, base: dict | None = None):
    """The `TsacConfig` the learner flags ask for: `base` (a recipe's settings, JSON values),
    else the thesis defaults, where a flag is absent."""
    from checkpoints.config_json import from_json
    from agents.hierarchical.low_level import LowLevel
    from agents.tsac import EntropyBonus, PolicyPrior, TerminalValue, TerminationValue, TsacConfig, TsacForm
    from agents.tsac.option_frame import OptionFrame, option_box
    from envs.obs_layout import OBS_SIZE_WITH_OPPONENT_EE

    overrides: dict = {"fixed_beta": args.beta} if hasattr(args, "beta") else {}
    if args.warmup is not None:
        overrides |= {"critic_warmup": args.warmup, "actor_warmup": args.warmup, "termination_warmup": args.warmup}
    # Flags that set one field each (dest: field, or dest: (field, the field's enum)).
    fields = {"utd": "updates_per_step", "mc_samples": "mc_samples", "termination_every": "termination_every",
              "n_step": "n_step", "alpha_lr": "alpha_lr", "initial_alpha": "initial_alpha",
              "target_entropy": "target_entropy", "prior_std": "prior_std", "prior_kl_target": "prior_kl_target",
              "termination_value": ("termination_value", TerminationValue), "terminal_value": ("terminal_value", TerminalValue),
              "form": ("form", TsacForm), "entropy_bonus": ("entropy_bonus", EntropyBonus), "prior": ("prior", PolicyPrior)}
    for dest, field in fields.items():
        value = getattr(args, dest)
        if value is not None:
            name, kind = field if isinstance(field, tuple) else (field, None)
            overrides[name] = value if kind is None else kind(value)
    if args.option_frame is not None or getattr(args, "low_level", None) is not None:
        # The box follows both: the frame's (x, y), then the low level's own entries (CNP-B's ρ, η).
        recipe = base or {}
        frame = OptionFrame(args.option_frame or recipe.get("option_frame", OptionFrame.TABLE.value))
        low_level = LowLevel(getattr(args, "low_level", None) or recipe.get("low_level", LowLevel.ATACOM.value))
        low, high = option_box(frame, low_level.extra_box)
        overrides |= {"option_frame": frame, "low_level": low_level, "option_low": low, "option_high": high}
    if getattr(args, "opponent_ee", None):
        overrides["obs_dim"] = OBS_SIZE_WITH_OPPONENT_EE
    if getattr(args, "bc_weight", None) is not None:
        overrides["bc_weight"] = args.bc_weight
    if args.hidden is not None:
        overrides["hidden"] = args.hidden
    if args.batch_size is not None:
        overrides["batch_size"] = args.batch_size
    base = dict(base or {})
    form = overrides.get("form", TsacForm(base.get("form", TsacForm.CODE.value)))
    if form is TsacForm.LITERAL and "termination_value" not in overrides:
        # The literal equations take V as a Monte Carlo mean, the only estimate they have:
        # `--form literal` alone asks for it (an explicit other --termination-value is an error).
        base["termination_value"] = TerminationValue.MONTE_CARLO.value
    return replace(from_json(TsacConfig, base), **overrides)


def _play(args: argparse.Namespace) -> int:
    from agents.registry import make_agent
    from agents.tsac import EVAL_MODE, ActingMode
    from envs import EnvConfig
    from envs.constants import CONTROL_DT_S
    from envs.physics import PhysicsProfile
    from league.match import MatchConfig, play_match

    from agents.rl.runtime import configure_torch

    # One torch thread: a learned agent's per-step inference on tiny networks only loses by
    # more, and two matches side by side on a 2-core machine thrashed (~6 x slower).
    configure_torch(1)
    acting = ActingMode(args.acting) if args.acting else EVAL_MODE
    try:
        home, away = (make_agent(pool_agent_path(args.run_dir, name), acting=acting) for name in (args.home, args.away))
    except ValueError as error:
        print(f"league play: error: {error}", file=sys.stderr)
        return 2
    width, height = args.video_size
    env = EnvConfig(physics=PhysicsProfile(args.physics), render_width=width, render_height=height,
                    render_camera=args.camera, opponent_ee_in_obs=args.opponent_ee)
    try:
        env = _with_condition(env, args)
    except ValueError as error:
        print(f"league play: error: {error}", file=sys.stderr)
        return 2
    try:
        config = MatchConfig(steps=args.steps, seed=args.seed, video_path=args.video, snapshot_path=args.snapshot,
                             snapshot_step=args.snapshot_step, env=env)
    except ValueError as error:
        print(f"league play: error: {error}", file=sys.stderr)
        return 2
    result = play_match(home, away, config)
    # Learned agents: the acting mode and how often their termination switched options.
    switches = {side: agent.policy.switches for side, agent in (("home", home), ("away", away))
                if hasattr(getattr(agent, "policy", None), "switches")}
    if args.json:
        extra = {"seed": args.seed, "steps_per_s": result.steps_per_s, "physics": env.physics.value,
                 "condition": args.condition or "nominal", "opponent_ee": args.opponent_ee,
                 "acting": acting.value if switches else None,
                 "option_switches": switches}
        print(json.dumps(asdict(result) | extra, indent=2))
    else:
        print(result.summary())
        if switches:
            game_s = result.steps * CONTROL_DT_S
            print(f"acting {acting.value} (learned agents); option switches "
                  + ", ".join(f"{side} {n} ({n / game_s:.2f}/s)" for side, n in switches.items()))
        if args.video:
            print(f"video  {args.video} ({width}x{height}, {args.camera} camera)")
        if args.snapshot:
            print(f"still  {args.snapshot}")
    return 0


#: The built-in agents `--agents all` includes (not `random` unless asked for).
DEFAULT_TOURNAMENT_AGENTS = ("baseline", "baseline-weak", "hold")


def pool_agent_path(run_dir: Path | None, name: str) -> str:
    """`name` itself, or the snapshot folder of pool entry `name` of the league run `run_dir`."""
    from agents.registry import agent_names
    from league.pool import OpponentPool, PoolError

    if run_dir is None or name in agent_names() or Path(name).exists():
        return name
    try:
        pool = OpponentPool.load(run_dir / "pool")
        entry = pool.entry(name)
    except (PoolError, KeyError) as error:
        raise ValueError(f"agent {name!r}: {error}") from None
    path = pool.agent_path(entry)
    return entry.id if path is None else str(path)


def run_agents(run_dir: Path) -> list[Path]:
    """The learned agents of a run directory: a league run's pool snapshots, a training
    run's latest checkpoint. A folder that is neither is a ValueError."""
    from checkpoints.files import latest_checkpoint
    from league.pool import OpponentPool, PoolError

    if (run_dir / "pool" / "manifest.json").is_file():
        try:
            pool = OpponentPool.load(run_dir / "pool")
        except PoolError as error:
            raise ValueError(str(error)) from None
        return [pool.agent_path(e) for e in pool.snapshots()]
    if latest_checkpoint(run_dir / "checkpoints") is not None:
        return [run_dir]
    raise ValueError(f"{run_dir} is neither a league run (pool/manifest.json) nor a training run (checkpoints/latest)")


def _tournament(args: argparse.Namespace) -> int:
    from league.ratings import RatingsConfig
    from league.report import write_report
    from envs import EnvConfig
    from envs.physics import PhysicsProfile
    from league.tournament import TournamentConfig, check_agents, run_tournament, schedule

    try:
        if args.agents == "all":
            from agents.zoo import zoo_names

            names = (DEFAULT_TOURNAMENT_AGENTS + zoo_names()
                     + tuple(str(p) for d in args.run_dir for p in run_agents(d)))
        else:
            names = tuple(a.strip() for a in args.agents.split(",") if a.strip())
        check_agents(names)
        config = TournamentConfig(agents=names, steps=args.steps, seeds=args.seeds, workers=args.workers,
                                  out=args.out, executor="local" if args.local else "ray",
                                  env=_with_condition(EnvConfig(physics=PhysicsProfile(args.physics)), args),
                                  **({"acting": args.acting} if args.acting else {}))
    except ValueError as error:
        print(f"league tournament: error: {error}", file=sys.stderr)
        return 2
    from tqdm import tqdm

    bar = tqdm(total=len(schedule(config)), unit="game", desc="tournament")

    def progress(done, total):
        bar.update(done)

    try:
        rows = run_tournament(config, progress)
    except ValueError as error:  # e.g. resuming games of another acting mode
        bar.close()
        print(f"league tournament: error: {error}", file=sys.stderr)
        return 2
    bar.close()
    anchor = "baseline" if "baseline" in names else names[0]
    table = write_report(rows, config.out, RatingsConfig(anchor=anchor), acting=config.acting)
    print((config.out / "table.md").read_text())
    print(f"wrote {config.out}/games.csv, ratings.csv, table.md and 4 plots ({len(rows)} games)")
    return 0 if len(table) else 1


def _with_condition(env, args: argparse.Namespace):
    """`env` under --condition (both sides observe it), which must agree with --physics."""
    if args.condition is None:
        return env
    from envs.physics import PhysicsProfile
    from league.conditions import condition

    named = condition(args.condition)
    if args.physics != PhysicsProfile.CHALLENGE.value and named.physics.value != args.physics:
        raise ValueError(f"--condition {args.condition} plays the {named.physics.value} table; drop --physics {args.physics}")
    return named.env_config(env, ("home", "away"))


def _play_selection(select, candidates: dict):
    """Play a selection's missing matches (`candidates` checked by `check_selection`) under a
    progress bar, write its report and print its table; returns (rows, pick)."""
    from tqdm import tqdm

    from league.select import run_selection, table_markdown, write_report

    with tqdm(total=len(candidates) * len(select.seeds), unit="match", desc="select") as bar:
        rows = run_selection(select, lambda done, _: bar.update(done), candidates)
    results, chosen = write_report(select, rows)
    print(table_markdown(results, chosen, select.opponent))
    return rows, chosen


def _select_after_training(config) -> int:
    """`league start`'s last step with `LeagueConfig.select_steps`: the run's agent picked on full
    matches (`league.select`), on the league's own Ray (its workers are gone by now)."""
    from league.select import SELECTED, SelectConfig, check_selection

    select = SelectConfig(run_dir=config.run_dir, steps=config.select_steps, workers=config.workers,
                          executor="local" if config.local else "ray", condition=config.condition)
    try:
        candidates = check_selection(select)
    except ValueError as error:  # a run from before policies were kept
        print(f"select skipped: {error}")
        return 0
    print(f"select: every epoch's policy, {len(candidates)}, in a {select.steps:,}-step match against "
          f"{select.opponent} (seed {', '.join(map(str, select.seeds))})")
    try:
        _, chosen = _play_selection(select, candidates)
    except KeyboardInterrupt:
        print(f"\nstopped: the finished matches are kept; continue with league select {config.run_dir}", file=sys.stderr)
        return 130
    print(f"the run's agent: epoch {chosen.epoch}'s policy, {config.run_dir / SELECTED} "
          f"(league play {config.run_dir / SELECTED} baseline)")
    return 0


def _trained_condition(run_dir: Path) -> str:
    """The table condition a league run trained on (its league.json's, read as a resume reads
    it); nominal where there is no league.json (check_selection then names what is missing)."""
    from league.service import resume_league_config

    if not (Path(run_dir) / "league.json").is_file():
        return "nominal"
    return resume_league_config(run_dir).condition


def _select(args: argparse.Namespace) -> int:
    from league.select import SELECTED, SelectConfig, check_selection
    from league.service import LeagueError

    try:
        config = SelectConfig(run_dir=args.run_dir, opponent=args.opponent, steps=args.steps, seeds=args.seeds,
                              epochs=args.epochs, workers=args.workers, out=args.out, ship=args.ship,
                              executor="local" if args.local else "ray",
                              condition=args.condition or _trained_condition(args.run_dir),
                              **({"acting": args.acting} if args.acting else {}))
        candidates = check_selection(config)
    except (ValueError, LeagueError) as error:  # no kept policies, unknown opponent, other settings, bad league.json
        print(f"league select: error: {error}", file=sys.stderr)
        return 2
    rows, chosen = _play_selection(config, candidates)
    shipped = f"; epoch {chosen.epoch}'s policy is {config.run_dir / SELECTED}" if config.ship else ""
    print(f"wrote {config.out_dir}/games.csv, table.md and selection.json ({len(rows)} matches){shipped}")
    return 0


def _robustness(args: argparse.Namespace) -> int:
    from league.robustness import RobustnessConfig, run_robustness, table_markdown, write_report

    try:
        config = RobustnessConfig(agent=args.agent, opponent=args.opponent, conditions=args.conditions,
                                  steps=args.steps, seeds=args.seeds, workers=args.workers, out=args.out,
                                  executor="local" if args.local else "ray", observed=args.observed,
                                  **({"acting": args.acting} if args.acting else {}))
    except ValueError as error:
        print(f"league robustness: error: {error}", file=sys.stderr)
        return 2
    from tqdm import tqdm

    bar = tqdm(total=len(config.conditions) * len(config.seeds), unit="match", desc="robustness")
    try:
        rows = run_robustness(config, lambda done, total: bar.update(done))
    except ValueError as error:  # an unknown agent, or a folder of other settings
        bar.close()
        print(f"league robustness: error: {error}", file=sys.stderr)
        return 2
    bar.close()
    results = write_report(config, rows)
    print(table_markdown(results, config.agent, config.opponent))
    print(f"wrote {config.out}/games.csv, summary.csv, table.md and robustness.png ({len(rows)} matches)")
    return 0


def _demo_config(args: argparse.Namespace, base: dict | None = None):
    """The `DemoConfig` the demonstration flags ask for over `base` (a recipe's, JSON values)."""
    from agents.tsac.demos import DemoConfig
    from checkpoints.config_json import from_json

    flags = {"steps": args.demos, "fraction": args.demo_fraction, "lead_steps": args.demo_lead,
             "bc_updates": args.bc_updates}
    return replace(from_json(DemoConfig, base or {}), **{k: v for k, v in flags.items() if v is not None})


def _print_bc_loss(demos, loss: tuple[float, float] | None) -> None:
    """The behaviour-cloning line of a new run that cloned its actor (`start_from_demos`)."""
    if loss is not None:
        print(f"behaviour cloning: {demos.bc_updates} updates, loss {loss[0]:.3f} -> {loss[1]:.3f}")


def _train(args: argparse.Namespace) -> int:
    from checkpoints.files import CheckpointError
    from envs.tasks import Task
    from league.train import Trainer, TrainConfig, resume_config, summary_line

    try:
        if args.resume is not None:
            config = resume_config(args.resume, args.steps)
            if args.device is not None:
                config = replace(config, device=args.device)
        else:
            learner = _learner_config(args)
            run_dir = args.run_dir or Path("runs") / f"{args.algo}-{args.task}-seed{args.seed}"
            config = TrainConfig(run_dir=run_dir, task=Task(args.task), opponent=args.opponent, algo=args.algo,
                                 steps=args.steps or 100_000, seed=args.seed, epoch_steps=args.epoch_steps,
                                 learner=learner, torch_threads=args.threads, device=args.device or "auto",
                                 demos=_demo_config(args),
                                 reward=_reward_config(args))
        trainer = Trainer(config, resume=args.resume is not None)
    except (ValueError, FileExistsError, CheckpointError) as error:
        print(f"league train: error: {error}", file=sys.stderr)
        return 2
    print(f"run {config.run_dir}: {config.algo} on {config.task.value} vs {config.opponent}, "
          f"{config.steps} steps, seed {config.seed}" + (f", resumed at {trainer.env_steps}" if args.resume else ""))
    _print_bc_loss(config.demos, trainer.bc_loss)
    _stop_cleanly_on_sigterm()
    try:
        row = trainer.run(progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"\ninterrupted at {trainer.env_steps} steps; checkpoint saved, continue with "
              f"league train --resume {config.run_dir}", file=sys.stderr)
        return 130
    except (OSError, CheckpointError) as error:
        print(f"\nleague train: error: {_io_error_text(error)}; continue from the last checkpoint with "
              f"league train --resume {config.run_dir}", file=sys.stderr)
        return 1
    print(summary_line(row))
    print(f"wrote {config.run_dir}/episodes.csv, epochs.csv, checkpoints/ ({trainer.episodes} episodes)")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from league.plot_league import plot_league
    from league.train import plot_run

    try:  # a league run (league.json) or a single-process training run
        out = (plot_league if (args.run_dir / "league.json").is_file() else plot_run)(args.run_dir, args.out)
    except (FileNotFoundError, ValueError) as error:
        print(f"league plot: error: {error}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


def expected_total_steps(steps_seen: int, epoch_steps: int, epochs_done: int, epochs: int, steps_per_epoch: int) -> int:
    """The env steps a league run will have seen at its end, as far as known now: the
    finished epochs' actual steps (each overshoots its budget) plus a budget per epoch left,
    and never less than the steps already seen."""
    finished = steps_seen - epoch_steps
    return max(finished + max(epochs - epochs_done, 0) * steps_per_epoch, steps_seen)


def _league_config(args: argparse.Namespace):
    """The `LeagueConfig` of a new run: the preset's recipe (`league.service.RECIPES`) where
    a flag is absent, the thesis defaults where the recipe is silent too."""
    from agents.tsac import ActingMode
    from league.curriculum import CurriculumConfig
    from league.pool import Sampling, WinBy
    from league.service import RECIPES, LeagueConfig

    recipe = RECIPES.get(args.preset, {})
    learner = _learner_config(args, recipe.get("learner"))
    epochs = args.epochs or recipe.get("epochs", 10)
    pretrain = (recipe.get("pretrain_epochs", min(100, epochs // 2)) if args.pretrain_epochs is None
                else args.pretrain_epochs)
    fixed = args.fixed.split(",") if args.fixed is not None else recipe.get("fixed", ["baseline"])
    config = LeagueConfig(run_dir=args.run_dir, pool_size=args.pool_size, preset=args.preset, epochs=epochs,
                          steps_per_epoch=args.steps_per_epoch or recipe.get("steps_per_epoch", 20_000),
                          workers=args.workers, local=args.local, condition=args.condition,
                          address=args.address, sampling=Sampling(args.sampling or recipe.get("sampling", "uniform")),
                          win_by=WinBy(args.win_by or recipe.get("win_by", "result")),
                          win_rate_prior_games=args.win_rate_prior,
                          permanent_share=(args.permanent_share if args.permanent_share is not None
                                           else recipe.get("permanent_share", 0.0)),
                          learner=learner, fixed=tuple(n.strip() for n in fixed if n.strip()),
                          eval_episodes=(args.eval_episodes if args.eval_episodes is not None
                                         else recipe.get("eval_episodes", 4)),
                          guard=_guard_config(args, recipe.get("guard")), seed=args.seed, pretrain_epochs=pretrain,
                          select_steps=(args.select_steps if args.select_steps is not None
                                        else recipe.get("select_steps", 0)),
                          dashboard_host=args.dashboard_host, torch_threads=args.learner_threads,
                          device=args.device or "auto",
                          curriculum=CurriculumConfig(base_reward=_reward_config(args, recipe.get("reward"))),
                          demos=_demo_config(args, recipe.get("demos")),
                          **({"eval_mode": ActingMode(args.eval_mode)} if args.eval_mode else {}))
    return config


def _guard_config(args: argparse.Namespace, base: dict | None = None):
    """The `GuardConfig` of a new run: `base` (a recipe's), else off, with the flags on top."""
    from checkpoints.config_json import from_json
    from league.guard import GuardConfig

    guard = from_json(GuardConfig, base or {})
    overrides = {name: value for name, value in (("enabled", args.guard), ("confidence", args.guard_confidence),
                                                 ("rollback", args.rollback)) if value is not None}
    return replace(guard, **overrides)


def _start(args: argparse.Namespace) -> int:
    from checkpoints.files import CheckpointError
    from league.pool import PoolError
    from league.service import League, LeagueError, resume_league_config, start_ray
    from league.workers import WorkerError

    try:
        if args.resume:
            config = resume_league_config(args.run_dir, epochs=args.epochs, address=args.address, local=args.local or None)
            if args.device is not None:
                config = replace(config, device=args.device)
        else:
            config = _league_config(args)
            if (config.run_dir / "league.json").exists():
                raise LeagueError(f"{config.run_dir} already holds a league run; add --resume or choose another --run-dir")
        dashboard = start_ray(config)
    except (ValueError, LeagueError, PoolError) as error:
        print(f"league start: error: {error}", file=sys.stderr)
        return 2
    _stop_cleanly_on_sigterm()
    try:
        try:
            league = League(config, resume=args.resume, log=lambda line: print(f"\n{line}"))
        except (ValueError, LeagueError, PoolError, FileExistsError) as error:
            print(f"league start: error: {error}", file=sys.stderr)
            return 2
        where = "in-process workers" if config.local else ("Ray at " + (config.address or "the local embedded Ray"))
        print(f"league {config.run_dir}: preset {config.preset}, {config.workers} workers ({where}), "
              f"pool size {config.pool_size}, epochs {league.epoch}/{config.epochs}")
        _print_bc_loss(config.demos, league.bc_loss)
        if dashboard:
            print(f"dashboard {dashboard}  (token authentication: the browser asks for the token in ~/.ray/auth_token)")
        import time

        from tqdm import tqdm

        from league.progress import SteadyRate, learner_warmup_steps

        # The bar counts the learner's env steps, which only grow; its total grows by each
        # epoch's overshoot (an epoch's last episodes run past its budget). The rate and the
        # time left are the learner-bound rate since the warm-up ended (league.progress), not
        # tqdm's, which would average in the warm-up's fast steps.
        def total(lg) -> int:
            return expected_total_steps(lg.learner.steps_seen, lg.epoch_steps, lg.epoch, config.epochs,
                                        config.steps_per_epoch)

        bar = tqdm(total=total(league), initial=league.learner.steps_seen, unit="step", mininterval=1.0,
                   dynamic_ncols=True, desc="league",
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]")
        steady = SteadyRate(learner_warmup_steps(config.learner))

        def progress(lg) -> None:
            bar.total = total(lg)
            if lg.learner.steps_seen > bar.n:
                bar.update(lg.learner.steps_seen - bar.n)
            t = lg.totals.s
            estimate = steady.estimate(lg.learner.steps_seen, bar.total, time.monotonic())
            bar.set_postfix_str(f"{estimate.text()}, epoch={lg.epoch + 1}, upd={lg.learner.updates}, "
                                f"goals={t['goals']}:{t['concedes']}, pool={len(lg.pool.entries)}", refresh=False)
            bar.refresh()

        try:
            league.run(progress)
        except KeyboardInterrupt:
            bar.close()
            print(f"\nstopped: checkpoint saved at epoch {league.epoch} + {league.epoch_steps} steps; "
                  f"continue with league start --resume --run-dir {config.run_dir}", file=sys.stderr)
            return 130
        except (OSError, CheckpointError, PoolError, WorkerError) as error:  # a full disk, a worker that cannot play
            bar.close()
            print(f"\nleague start: error: {_io_error_text(error)}; continue from the last checkpoint with "
                  f"league start --resume --run-dir {config.run_dir}", file=sys.stderr)
            return 1
        bar.close()
        print(f"done: {league.epoch} epochs; see league status --run-dir {config.run_dir}")
        if config.select_steps:
            return _select_after_training(config)
        print(f"pick its agent on full matches against the teacher: league select {config.run_dir}")
        return 0
    finally:
        if not config.local:
            import ray

            ray.shutdown()


def _io_error_text(error: Exception) -> str:
    """One line for a failed write: what failed and on which file."""
    if isinstance(error, OSError) and not isinstance(error, FileExistsError):
        return f"{error.strerror or error}: {error.filename}" if error.filename else str(error.strerror or error)
    return str(error)


def _stop_cleanly_on_sigterm() -> None:
    """`docker stop` and `kill` send SIGTERM: stop like Ctrl-C, after saving a checkpoint
    (`league start` and `league train`; installed after ray.init, which sets a SIGTERM
    handler of its own in the driver)."""
    import signal

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:  # started in the background by a shell
        signal.signal(signal.SIGINT, signal.default_int_handler)


def _status(args: argparse.Namespace) -> int:
    import pandas as pd

    from league.pool import OpponentPool, PoolError

    run = args.run_dir
    if not (run / "league.json").is_file():
        print(f"league status: error: {run} holds no league run (no league.json)", file=sys.stderr)
        return 2
    try:
        pool = OpponentPool.load(run / "pool")
    except PoolError as error:
        print(f"league status: error: {error}", file=sys.stderr)
        return 2
    epochs = pd.read_csv(run / "epochs.csv") if (run / "epochs.csv").is_file() else pd.DataFrame()
    latest = run / "checkpoints" / "latest"
    print(f"run {run}: {len(epochs)} epochs done, latest checkpoint "
          f"{latest.read_text().strip() if latest.is_file() else 'none'}")
    if len(epochs):
        cols = ["epoch", "env_steps", "episodes", "goals", "concedes", "eval_goals", "eval_concedes", "steps_per_s",
                "updates_per_s", "lost_calls", "curriculum"]
        print(epochs[cols].to_string(index=False))
    print(pool.table())
    return 0


def _pool(args: argparse.Namespace) -> int:
    from league.pool import OpponentPool, PoolError

    try:
        pool = OpponentPool.load(args.run_dir / "pool")
    except PoolError as error:
        print(f"league pool: error: {error}", file=sys.stderr)
        return 2
    print(pool.table())
    return 0


def _zoo(args: argparse.Namespace) -> int:
    from agents.zoo import ZooError, zoo_cards

    try:
        cards = zoo_cards()
    except ZooError as error:
        print(f"league zoo: error: {error}", file=sys.stderr)
        return 2
    from agents.zoo.tables import zoo_list

    print(zoo_list(cards))
    return 0


def _export_challenge(args: argparse.Namespace) -> int:
    from league.challenge_agent import export_challenge_agent

    try:
        written = export_challenge_agent(args.agent, args.folder)
    except (ValueError, FileExistsError) as error:
        print(f"league export-challenge: error: {error}", file=sys.stderr)
        return 2
    print(f"wrote {', '.join(str(p) for p in written)}")
    print(f"play it in the challenge's framework: put {args.folder} where it loads agents (its air_hockey_agent/), "
          f"with this package installed beside it")
    return 0


def _cnpb(args: argparse.Namespace) -> int:
    from dataclasses import replace as dc_replace

    from agents.rl.runtime import configure_torch
    from checkpoints.files import CheckpointError
    from controllers.cnpb.dataset import DatasetConfig, Strategy
    from controllers.cnpb.network import PlannerConfig
    from controllers.cnpb.training import CnpbTrainConfig
    from league.cnpb import CnpbRun, evaluate_planner, export_planner, load_planner

    if args.cnpb_command == "eval":
        try:
            result = evaluate_planner(load_planner(args.planner), args.problems, args.seed)
        except CheckpointError as error:
            print(f"league cnpb eval: error: {error}", file=sys.stderr)
            return 2
        if args.json:
            print(json.dumps(result, indent=2))
        else:
            print(f"planner {args.planner}: {args.problems} fresh problems (seed {args.seed})")
            print("  ".join(f"{k}={v:.4g}" for k, v in result.items()))
        return 0
    configure_torch(args.threads)
    try:
        planner = PlannerConfig() if args.hidden is None else PlannerConfig(hidden=args.hidden)
        config = CnpbTrainConfig(planner=planner, dataset=DatasetConfig(points=args.points, seed=args.seed),
                                 strategy=Strategy(args.strategy), batch_size=args.batch_size, seed=args.seed,
                                 **({"steps": args.steps} if args.steps else {}))
        run = CnpbRun(config, args.run_dir, resume=args.resume)
        if args.resume and args.steps:
            run.config = dc_replace(run.config, steps=args.steps)
    except (ValueError, FileExistsError, CheckpointError) as error:
        print(f"league cnpb train: error: {error}", file=sys.stderr)
        return 2
    print(f"cnpb run {args.run_dir}: {run.config.steps} steps, strategy {run.config.strategy.value}, "
          f"{run.config.dataset.points} table points" + (f", resumed at {run.learner.steps}" if args.resume else ""))
    _stop_cleanly_on_sigterm()
    try:
        row = run.run(progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"\ninterrupted at step {run.learner.steps}; checkpoint saved, continue with "
              f"league cnpb train --resume --run-dir {args.run_dir}", file=sys.stderr)
        return 130
    print("  ".join(f"{k}={v}" if isinstance(v, int) else f"{k}={v:.4g}" for k, v in row.items()
                    if not k.startswith("alpha_")))
    if args.export is not None:
        sha = export_planner(args.run_dir, args.export)
        print(f"wrote planner {args.export} (sha256 {sha[:12]})")
    return 0


def _experiment(args: argparse.Namespace) -> int:
    from league.experiments import EXPERIMENTS, ExperimentConfig, ExperimentError, ExperimentRun
    from league.experiments.budget import PRESET_BUDGETS, scaled
    from league.experiments.report import report

    if args.experiment_command == "list":
        for exp in EXPERIMENTS.values():
            print(f"{exp.name:14s} {exp.thesis:27s} {exp.title}")
            print(f"{'':14s} arms: {', '.join(a.label for a in exp.arms)}; figures: "
                  f"{', '.join(f.id for f in exp.figures)}")
        return 0
    try:
        if args.experiment_command == "report":
            for folder in report(args.dir):
                print(f"wrote {folder}/report.md, claims.csv, summary.csv, settings.csv and the figures")
            return 0
        given = {"seeds": args.seeds, "low_level": args.low_level, "match_steps": args.match_steps,
                 "match_seeds": args.match_seeds, "workers": args.workers, "eval_episodes": args.eval_episodes,
                 "horizon": args.horizon, "hidden": args.hidden}
        config = None
        if args.resume:
            named = sorted(k for k, v in given.items() if v is not None)
            named += ["budget"] * (args.budget is not None) + ["preset_budget"] * (args.preset_budget is not None)
            if named:
                raise ExperimentError("--resume continues with the recorded settings; drop "
                                      + ", ".join(f"--{k.replace('_', '-')}" for k in named))
        else:
            budget = PRESET_BUDGETS[args.preset_budget] if args.preset_budget else scaled(args.budget or 100_000)
            config = ExperimentConfig(args.name, out=args.out, budget=budget, local=args.local, address=args.address,
                                      parallel_arms=args.parallel_arms,
                                      **{k: v for k, v in given.items() if v is not None})
        run = ExperimentRun.open(args.name, args.out, args.resume, config, local=args.local, address=args.address,
                                 parallel_arms=args.parallel_arms, log=lambda line: print(line, flush=True))
    except (ValueError, ExperimentError) as error:
        print(f"league experiment: error: {error}", file=sys.stderr)
        return 2
    print(f"experiment {args.name} in {run.config.folder}: {run.config.budget.describe()} an arm, "
          f"{run.config.seeds} seed(s)")
    _stop_cleanly_on_sigterm()
    try:
        folder = run.run()
    except KeyboardInterrupt:
        print(f"\nstopped: finished arms and games are kept; continue with league experiment run {args.name} "
              f"--out {args.out} --resume", file=sys.stderr)
        return 130
    except ExperimentError as error:
        print(f"league experiment: error: {error}", file=sys.stderr)
        return 2
    print(f"wrote {folder}/report.md with its figures (CSV + PNG), claims.csv, summary.csv, settings.csv")
    return 0


def main(argv: list[str] | None = None) -> int:
    import envs  # noqa: F401  (sets the offscreen GL backend before mujoco loads)

    args = build_parser().parse_args(argv)
    commands = {"play": _play, "tournament": _tournament, "train": _train, "plot": _plot, "start": _start,
                "status": _status, "pool": _pool, "zoo": _zoo, "cnpb": _cnpb, "export-challenge": _export_challenge,
                "robustness": _robustness,
                "select": _select,
                "experiment": _experiment}
    try:
        code = commands[args.command](args)
        sys.stdout.flush()  # inside the try: a reader gone by now breaks the pipe here
    except BrokenPipeError:
        # The reader stopped early (`league play ... | head`): end quietly, as Unix tools do,
        # and keep the interpreter's own flush at exit from failing again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    return code


if __name__ == "__main__":
    sys.exit(main())
