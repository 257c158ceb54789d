"""`league`: the command line of the air hockey league.

    league play A B [--steps N] [--seed S] [--video out.mp4] [--video-size WxH] [--camera broadcast|top]
                    [--snapshot out.png] [--json]
    league tournament [--agents all|A,B,...] [--steps N] [--seeds K] [--workers W] [--out DIR] [--local]
    league train --task hit|defend|game [--opponent NAME] [--algo tsac|sac] [--steps N] [--run-dir DIR]
                 [--beta learned|fixed:B] [--seed S] [--warmup N] [--utd R] [--demos N] [--resume DIR]
    league plot RUN_DIR [--out PNG]
    league start [--pool-size 4] [--preset P] [--epochs N] [--steps-per-epoch N] [--workers N]
                 [--fixed A,B,...] [--learner-threads T] [--address ADDR] [--run-dir DIR] [--resume] [--local]
    league status [--run-dir DIR]
    league pool list [--run-dir DIR]
    league zoo list

The CLI is the only place that parses flags; every command builds a frozen config and calls
library code.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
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


def _path_ending(suffixes: tuple[str, ...], what: str):
    """An argparse type: a path whose suffix is one of `suffixes`."""
    def parse(text: str) -> Path:
        path = Path(text)
        if path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(f"{what} must end in {' or '.join(suffixes)}, got {text!r}")
        return path

    return parse


_video_path = _path_ending((".mp4", ".gif"), "video")
_png_path = _path_ending((".png",), "snapshot")


#: The largest frame the scene's offscreen buffer holds (envs/assets/scene.xml).
MAX_VIDEO_SIZE = (1920, 1080)


def _video_size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"video size must be WIDTHxHEIGHT, e.g. 1280x720, got {text!r}") from None
    if not (16 <= width <= MAX_VIDEO_SIZE[0] and 16 <= height <= MAX_VIDEO_SIZE[1]):
        raise argparse.ArgumentTypeError(
            f"video size must be within 16x16 .. {MAX_VIDEO_SIZE[0]}x{MAX_VIDEO_SIZE[1]}, got {text!r}")
    return width, height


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


def _float_in(inside, expected: str):
    """An argparse type: a float for which `inside(value)` holds (NaN never does)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not inside(value):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    return parse


_ratio = _float_in(lambda v: 0.0 < v <= 64.0, "a ratio in (0, 64]")
_learning_rate = _float_in(lambda v: 0.0 < v <= 1.0, "a learning rate in (0, 1]")
_penalty = _float_in(lambda v: -1e4 <= v <= 0.0, "a penalty in [-10000, 0]")
_pseudo_games = _float_in(lambda v: 0.0 <= v <= 1e6, "a number of pseudo-games in [0, 1e6]")


def _add_reward_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fault-reward", type=_penalty, default=None,
                        help="reward when the learner faults, e.g. -66.7 (a third of a goal, the 2023 "
                             "challenge's rule); default 0, the thesis: a fault only ends the episode")


def _reward_config(args: argparse.Namespace, base: dict | None = None):
    """The `RewardConfig` of a new run: `base` (a recipe's reward fields), else the thesis
    reward, with the reward flags on top."""
    from agents.config_json import from_json
    from envs.rewards import RewardConfig

    reward = from_json(RewardConfig, base or {})
    return reward if args.fault_reward is None else replace(reward, fault=args.fault_reward)


def _widths(text: str) -> tuple[int, ...]:
    try:
        widths = tuple(int(w) for w in text.split(","))
    except ValueError:
        widths = ()
    if not widths or any(w <= 0 for w in widths):
        raise argparse.ArgumentTypeError(f"expected positive layer widths like 256,256,256, got {text!r}")
    return widths


def _add_learner_flags(parser: argparse.ArgumentParser) -> None:
    """The TSAC learner's settings, shared by `league train` and `league start`."""
    from agents.hierarchical.low_level import LowLevel
    from agents.tsac import TerminalValue, TsacForm
    from agents.tsac.option_frame import OptionFrame

    parser.add_argument("--beta", type=_beta, default=argparse.SUPPRESS,
                        help="'learned' (default) or 'fixed:B', e.g. fixed:0.5")
    parser.add_argument("--warmup", type=_non_negative_int, default=None,
                        help="critic, actor and termination warm-up in env steps (default 20000, thesis)")
    parser.add_argument("--utd", type=_ratio, default=None, help="learner updates per env step (default 1)")
    parser.add_argument("--mc-samples", type=_positive_int, default=None,
                        help="Monte Carlo samples of the termination's V (default 50)")
    parser.add_argument("--termination-every", type=_positive_int, default=None,
                        help="update the learned termination (and its Monte Carlo V) on every k-th learner update "
                             "only, the critic and actor on every one (default 1, thesis)")
    parser.add_argument("--n-step", type=_positive_int, default=None,
                        help="rewards per critic target: n-step returns bootstrapped at the option held n steps "
                             "later (default 1, thesis)")
    parser.add_argument("--terminal-value", choices=tuple(v.value for v in TerminalValue), default=None,
                        help="what an episode's end is worth beyond its reward: zero (default, thesis) or play-on "
                             "(the minibatch's mean value of playing on: the rules serve again after every end; "
                             "--preset fast's)")
    parser.add_argument("--alpha-lr", type=_learning_rate, default=None,
                        help="learning rate of the entropy temperature alpha (default 1e-5, thesis; SAC's is 3e-4)")
    parser.add_argument("--form", choices=tuple(f.value for f in TsacForm), default=None,
                        help="TSAC's value estimates: the thesis code's (default) or its literal equations")
    parser.add_argument("--option-frame", choices=tuple(f.value for f in OptionFrame), default=None,
                        help="what an option names: the target point (table: thesis, default), an offset from the puck "
                             "(puck), or an offset from the puck or, while it comes at the player, from where it will "
                             "cross the defend line (intercept)")
    parser.add_argument("--low-level", choices=tuple(k.value for k in LowLevel), default=None,
                        help="what the options drive: atacom (default, options [x, y]) or cnpb (the shipped CNP-B "
                             "planner, options [x, y, rho, eta]; thesis Table 3.1)")
    parser.add_argument("--opponent-ee", action="store_const", const=True, default=None,
                        help="the policy also observes the opponent's end-effector (23 floats, the 2023 challenge's "
                             "observation; default: thesis Table 4.3's 20); the scripted opponents still play on 20")
    parser.add_argument("--hidden", type=_widths, default=None, help="hidden layer widths, e.g. 256,256,256 (default, thesis)")
    parser.add_argument("--batch-size", type=_positive_int, default=None, help="learner minibatch (default 256)")
    parser.add_argument("--device", default=None,
                        help="the learner's device: auto (default: CUDA where torch sees a GPU, else the CPU), cpu, "
                             "cuda or cuda:N; on --resume the run's own unless given")


def _learner_config(args: argparse.Namespace, base: dict | None = None):
    """The `TsacConfig` the learner flags ask for: `base` (a recipe's settings, JSON values),
    else the thesis defaults, where a flag is absent."""
    from agents.config_json import from_json
    from agents.hierarchical.low_level import LowLevel
    from agents.tsac import TerminalValue, TsacConfig, TsacForm
    from agents.tsac.option_frame import OptionFrame, option_box
    from envs.obs_layout import OBS_SIZE_WITH_OPPONENT_EE

    overrides: dict = {"fixed_beta": args.beta} if hasattr(args, "beta") else {}
    if args.warmup is not None:
        overrides |= {"critic_warmup": args.warmup, "actor_warmup": args.warmup, "termination_warmup": args.warmup}
    if args.utd is not None:
        overrides["updates_per_step"] = args.utd
    if args.mc_samples is not None:
        overrides["mc_samples"] = args.mc_samples
    if args.termination_every is not None:
        overrides["termination_every"] = args.termination_every
    if args.n_step is not None:
        overrides["n_step"] = args.n_step
    if args.terminal_value is not None:
        overrides["terminal_value"] = TerminalValue(args.terminal_value)
    if args.alpha_lr is not None:
        overrides["alpha_lr"] = args.alpha_lr
    if args.form is not None:
        overrides["form"] = TsacForm(args.form)
    if args.option_frame is not None or getattr(args, "low_level", None) is not None:
        # The box follows both: the frame's (x, y), then the low level's own entries (CNP-B's ρ, η).
        recipe = base or {}
        frame = OptionFrame(args.option_frame or recipe.get("option_frame", OptionFrame.TABLE.value))
        low_level = LowLevel(getattr(args, "low_level", None) or recipe.get("low_level", LowLevel.ATACOM.value))
        low, high = option_box(frame, low_level.extra_box)
        overrides |= {"option_frame": frame, "low_level": low_level, "option_low": low, "option_high": high}
    if getattr(args, "opponent_ee", None):
        overrides["obs_dim"] = OBS_SIZE_WITH_OPPONENT_EE
    if getattr(args, "bc_weight", 0.0):
        overrides["bc_weight"] = args.bc_weight
    if args.hidden is not None:
        overrides["hidden"] = args.hidden
    if args.batch_size is not None:
        overrides["batch_size"] = args.batch_size
    return replace(from_json(TsacConfig, base or {}), **overrides)


def build_parser() -> argparse.ArgumentParser:
    from agents.algorithms import algorithm_names
    from agents.registry import agent_names
    from agents.tsac import ActingMode
    from envs.constants import VIDEO_CAMERAS
    from envs.physics import PhysicsProfile
    from league.pool import Sampling, WinBy

    acting_choices = tuple(m.value for m in ActingMode)
    physics_choices = tuple(p.value for p in PhysicsProfile)

    parser = argparse.ArgumentParser(prog="league", description="Self-play league for robotic air hockey.")
    commands = parser.add_subparsers(dest="command", required=True)

    play = commands.add_parser("play", help="play a match between two agents and print the result")
    play.add_argument("home", help=f"agent on the home side: a name ({', '.join(agent_names())}), a checkpoint "
                                   "or run path, or a pool id of --run-dir")
    play.add_argument("away", help="agent on the away side")
    play.add_argument("--run-dir", type=Path, default=None, help="league run whose pool ids (snapshot-e0003) name agents")
    play.add_argument("--steps", type=_positive_int, default=3000, help="control steps, 50 per s (default 3000)")
    play.add_argument("--seed", type=int, default=0, help="seed of the env and agents (default 0)")
    play.add_argument("--video", type=_video_path, default=None, help="write an .mp4 or .gif of the match")
    play.add_argument("--video-size", type=_video_size, default=(1280, 720), metavar="WxH",
                      help="frame size of --video and --snapshot (default 1280x720)")
    play.add_argument("--camera", choices=VIDEO_CAMERAS, default=VIDEO_CAMERAS[0],
                      help="'broadcast' (default: the table and both arms from the side) or 'top' (straight down)")
    play.add_argument("--snapshot", type=_png_path, default=None, help="write a .png of one frame of the match")
    play.add_argument("--snapshot-step", type=_non_negative_int, default=None,
                      help="the step --snapshot shows (default: the match's middle)")
    play.add_argument("--json", action="store_true", help="print the result as JSON")
    play.add_argument("--opponent-ee", action="store_true",
                      help="observations carry the opponent's end-effector (23 floats, as the 2023 challenge's): "
                           "the baseline aims past the defender; other agents see the 20 floats as always")
    play.add_argument("--physics", choices=physics_choices, default=PhysicsProfile.CHALLENGE.value,
                      help="the table's physics profile (default challenge: the 2023 challenge simulator's)")
    play.add_argument("--acting", choices=acting_choices, default=None,
                      help="how learned agents act: 'mean' (default: termination sampled from beta, mean option), "
                           "'sample' (as in training) or 'threshold' (beta > 0.5 ends an option)")

    tour = commands.add_parser("tournament", help="round robin: every pair, each seed, both sides")
    tour.add_argument("--agents", default="all",
                      help="'all' (baseline, baseline-weak, hold, the shipped zoo:NAME agents, and every pool "
                           "snapshot and checkpoint of the --run-dir folders) or a comma-separated list of names "
                           "and checkpoint paths")
    tour.add_argument("--run-dir", type=Path, action="append", default=[],
                      help="a league or training run whose agents 'all' includes (repeatable)")
    tour.add_argument("--steps", type=_positive_int, default=120_000, help="control steps per game (default 120000)")
    tour.add_argument("--seeds", type=_positive_int, default=3, help="seeds per pair (default 3)")
    tour.add_argument("--workers", type=_positive_int, default=2, help="games in parallel (default 2)")
    tour.add_argument("--out", type=Path, default=Path("tournament"), help="output folder (default ./tournament)")
    tour.add_argument("--local", action="store_true", help="play in-process instead of on Ray")
    tour.add_argument("--physics", choices=physics_choices, default=PhysicsProfile.CHALLENGE.value,
                      help="the table's physics profile (default challenge)")
    tour.add_argument("--acting", choices=acting_choices, default=None,
                      help="how learned agents act (default mean; see league play --help)")

    train = commands.add_parser("train", help="train a learned agent on a task against a fixed opponent")
    train.add_argument("--task", choices=("hit", "defend", "game"), default="hit", help="task (default hit, the serve)")
    train.add_argument("--opponent", default="baseline", help="a registered agent (default baseline)")
    train.add_argument("--algo", choices=algorithm_names(), default="tsac",
                       help="tsac: hierarchical TSAC over ATACOM; sac: flat SAC in joint space (default tsac)")
    train.add_argument("--steps", type=_positive_int, default=None, help="env steps to train (default 100000)")
    train.add_argument("--run-dir", type=Path, default=None, help="output folder (default runs/ALGO-TASK-seedS)")
    train.add_argument("--seed", type=int, default=0, help="seed of the run (default 0)")
    train.add_argument("--epoch-steps", type=_positive_int, default=20_000, help="env steps per epoch (default 20000)")
    _add_learner_flags(train)
    _add_reward_flags(train)
    train.add_argument("--threads", type=_positive_int, default=2, help="torch threads (default 2)")
    train.add_argument("--demos", type=_non_negative_int, default=0,
                       help="TSAC: transitions of the baseline's play of the task turned into options and mixed "
                            "into every minibatch (default 0: none)")
    train.add_argument("--demo-fraction", type=float, default=0.5,
                       help="share of each minibatch drawn from the demonstrations (default 0.5)")
    train.add_argument("--demo-lead", type=_positive_int, default=1,
                       help="a demonstration's option is the baseline's end-effector this many control steps "
                            "ahead (default 1)")
    train.add_argument("--bc-weight", type=float, default=0.0,
                       help="keep a behaviour-cloning term on the demonstrations in the actor's loss, weighted "
                            "as TD3+BC (0.4 is its alpha 2.5; default 0: none; needs --demos)")
    train.add_argument("--bc-updates", type=_non_negative_int, default=0,
                       help="behaviour-cloning updates of the actor on the demonstrations before training; the "
                            "cloned actor then acts from the first step (default 0: none; needs --demos)")
    train.add_argument("--resume", type=Path, default=None, metavar="RUN_DIR",
                       help="continue the run in RUN_DIR from its latest checkpoint (--steps: new total)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")

    from league.service import PRESETS

    start = commands.add_parser("start", help="train by self-play against an evolving pool (the league service)")
    start.add_argument("--pool-size", type=_positive_int, default=4, help="snapshots kept in the pool (default 4)")
    start.add_argument("--preset", choices=tuple(PRESETS), default="sl-origin",
                       help="thesis recipe: SL = self-learning, CL = curriculum line / reward (default sl-origin); "
                            "fast: the best recipe measured here (README), flags given still win")
    start.add_argument("--epochs", type=_positive_int, default=None,
                       help="epochs to train (default 10, --preset fast 25; with --resume: the run's own total unless given)")
    start.add_argument("--steps-per-epoch", type=_positive_int, default=None,
                       help="env steps per epoch (default 20000, thesis; --preset fast: 10000)")
    start.add_argument("--workers", type=_positive_int, default=2, help="match workers (default 2)")
    start.add_argument("--address", default=None, help="Ray cluster to join, host:port (default: RAY_ADDRESS, else a local Ray)")
    start.add_argument("--run-dir", type=Path, default=Path("runs/league"), help="run folder (default runs/league)")
    start.add_argument("--resume", action="store_true", help="continue the run in --run-dir from its latest checkpoint")
    start.add_argument("--local", action="store_true", help="workers in this process, no Ray (debugging)")
    start.add_argument("--dashboard-host", default="127.0.0.1",
                       help="interface of the embedded Ray's dashboard (default 127.0.0.1; 0.0.0.0 exposes it)")
    start.add_argument("--pretrain-epochs", type=_non_negative_int, default=None,
                       help="SL presets: epochs against the baseline only before the pool joins "
                            "(default: the thesis's 100, or half of --epochs when that is less; --preset fast: 7)")
    start.add_argument("--fixed", default=None,
                       help="permanent opponents, comma-separated agent names with the baseline among them "
                            "(default baseline; a ladder: baseline,baseline-weak,hold, best with --sampling pfsp-hard; "
                            "--preset fast: that ladder)")
    start.add_argument("--sampling", choices=tuple(s.value for s in Sampling), default=None,
                       help="opponent sampling (default uniform, thesis; --preset fast: pfsp-hard)")
    start.add_argument("--win-by", choices=tuple(w.value for w in WinBy), default=None,
                       help="what beats an opponent in the win rates PFSP samples by: result (default: a goal or "
                            "its fault, a draw half) or goals (only more goals than conceded)")
    start.add_argument("--win-rate-prior", type=_pseudo_games, default=2.0, metavar="N",
                       help="pseudo-games at P = 0.5 added to each opponent's win rate before PFSP weighs it "
                            "(default 2; 0: the raw rate, where one won episode gives PFSP-hard weight 0)")
    _add_learner_flags(start)
    _add_reward_flags(start)
    start.add_argument("--eval-episodes", type=_non_negative_int, default=4, help="evaluation episodes per epoch (default 4)")
    start.add_argument("--learner-threads", type=_positive_int, default=2,
                       help="torch threads of the learner in the driver (default 2: at the thesis settings the "
                            "learner bounds the rate and the match workers need little CPU)")
    start.add_argument("--eval-mode", choices=acting_choices, default=None,
                       help="how the learner acts in the evaluation (default mean; see league play --help)")
    start.add_argument("--seed", type=int, default=0)

    status = commands.add_parser("status", help="summarise a league run")
    status.add_argument("--run-dir", type=Path, default=Path("runs/league"))

    pool = commands.add_parser("pool", help="the opponent pool of a league run")
    pool_commands = pool.add_subparsers(dest="pool_command", required=True)
    pool_list = pool_commands.add_parser("list", help="print the pool")
    pool_list.add_argument("--run-dir", type=Path, default=Path("runs/league"))

    zoo = commands.add_parser("zoo", help="the trained agents shipped with the package (zoo:NAME)")
    zoo_commands = zoo.add_subparsers(dest="zoo_command", required=True)
    zoo_commands.add_parser("list", help="print the shipped agents with their 40-minute results")

    cnpb = commands.add_parser("cnpb", help="the CNP-B planner (B-spline low level): train, evaluate, export")
    cnpb_commands = cnpb.add_subparsers(dest="cnpb_command", required=True)
    cnpb_train = cnpb_commands.add_parser("train", help="train the planner on the constraint losses")
    cnpb_train.add_argument("--steps", type=_positive_int, default=None, help="gradient steps (default 3000)")
    cnpb_train.add_argument("--strategy", choices=("fixed", "paired", "pretrained", "failures"), default="pretrained",
                            help="thesis Table 3.3: fixed start/goal pairs (1), bank points paired afresh (2), half "
                                 "the starts mid-motion on the planner's own plans (3, default), 3 with failed problems fed back (4)")
    cnpb_train.add_argument("--points", type=_positive_int, default=2000, help="table points in the bank (default 2000)")
    cnpb_train.add_argument("--batch-size", type=_positive_int, default=128, help="problems per step (default 128)")
    cnpb_train.add_argument("--hidden", type=_widths, default=None, help="hidden layers (default 256,256,256)")
    cnpb_train.add_argument("--seed", type=int, default=0)
    cnpb_train.add_argument("--run-dir", type=Path, default=Path("runs/cnpb"), help="run folder (default runs/cnpb)")
    cnpb_train.add_argument("--resume", action="store_true", help="continue the run in --run-dir (--steps: new total)")
    cnpb_train.add_argument("--export", type=Path, default=None, help="also write the trained planner to this folder")
    cnpb_train.add_argument("--threads", type=_positive_int, default=2, help="torch threads (default 2)")
    cnpb_train.add_argument("--no-progress", action="store_true")
    cnpb_eval = cnpb_commands.add_parser("eval", help="violation rate, losses and duration of a planner's plans")
    cnpb_eval.add_argument("planner", type=Path, help="a planner folder (planner.json) or a CNP-B run folder")
    cnpb_eval.add_argument("--problems", type=_positive_int, default=512, help="fresh start/goal pairs (default 512)")
    cnpb_eval.add_argument("--seed", type=int, default=123)
    cnpb_eval.add_argument("--json", action="store_true")

    plot = commands.add_parser("plot", help="draw a training or league run's curves as PNG")
    plot.add_argument("run_dir", type=Path)
    plot.add_argument("--out", type=Path, default=None, help="PNG path (default RUN_DIR/training.png)")
    return parser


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
        extra = {"steps_per_s": result.steps_per_s, "physics": args.physics, "opponent_ee": args.opponent_ee,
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
    from agents.storage import latest_checkpoint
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
                                  env=EnvConfig(physics=PhysicsProfile(args.physics)),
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


def _train(args: argparse.Namespace) -> int:
    from agents.storage import CheckpointError
    from envs.tasks import Task
    from agents.tsac.demos import DemoConfig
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
                                 demos=DemoConfig(args.demos, args.demo_fraction, lead_steps=args.demo_lead,
                                                  bc_updates=args.bc_updates),
                                 reward=_reward_config(args))
        trainer = Trainer(config, resume=args.resume is not None)
    except (ValueError, FileExistsError, CheckpointError) as error:
        print(f"league train: error: {error}", file=sys.stderr)
        return 2
    print(f"run {config.run_dir}: {config.algo} on {config.task.value} vs {config.opponent}, "
          f"{config.steps} steps, seed {config.seed}" + (f", resumed at {trainer.env_steps}" if args.resume else ""))
    if trainer.bc_loss is not None:
        print(f"behaviour cloning: {config.demos.bc_updates} updates, option error {trainer.bc_loss[0]:.3f} -> "
              f"{trainer.bc_loss[1]:.3f}")
    _stop_cleanly_on_sigterm()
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
                          workers=args.workers, local=args.local,
                          address=args.address, sampling=Sampling(args.sampling or recipe.get("sampling", "uniform")),
                          win_by=WinBy(args.win_by or recipe.get("win_by", "result")),
                          win_rate_prior_games=args.win_rate_prior,
                          learner=learner, fixed=tuple(n.strip() for n in fixed if n.strip()),
                          eval_episodes=args.eval_episodes, seed=args.seed, pretrain_epochs=pretrain,
                          dashboard_host=args.dashboard_host, torch_threads=args.learner_threads,
                          device=args.device or "auto",
                          curriculum=CurriculumConfig(base_reward=_reward_config(args, recipe.get("reward"))),
                          **({"eval_mode": ActingMode(args.eval_mode)} if args.eval_mode else {}))
    return config


def _start(args: argparse.Namespace) -> int:
    from league.pool import PoolError
    from league.service import League, LeagueError, resume_league_config, start_ray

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
        if dashboard:
            print(f"dashboard {dashboard}  (token authentication: the browser asks for the token in ~/.ray/auth_token)")
        from tqdm import tqdm

        # The bar counts the learner's env steps, which only grow, and advances by update() so
        # that tqdm's smoothed rate, not the warm-up's speed, sets the remaining time. Its total
        # grows by each epoch's overshoot (an epoch's last episodes run past its budget).
        def total(lg) -> int:
            return expected_total_steps(lg.learner.steps_seen, lg.epoch_steps, lg.epoch, config.epochs,
                                        config.steps_per_epoch)

        bar = tqdm(total=total(league), initial=league.learner.steps_seen, unit="step", mininterval=1.0,
                   smoothing=0.05, dynamic_ncols=True, desc="league")

        def progress(lg) -> None:
            bar.total = total(lg)
            if lg.learner.steps_seen > bar.n:
                bar.update(lg.learner.steps_seen - bar.n)
            t = lg.totals.s
            bar.set_postfix(epoch=lg.epoch + 1, upd=lg.learner.updates, goals=f"{t['goals']}:{t['concedes']}",
                            pool=len(lg.pool.entries), refresh=False)
            bar.refresh()

        try:
            league.run(progress)
        except KeyboardInterrupt:
            bar.close()
            print(f"\nstopped: checkpoint saved at epoch {league.epoch} + {league.epoch_steps} steps; "
                  f"continue with league start --resume --run-dir {config.run_dir}", file=sys.stderr)
            return 130
        bar.close()
        print(f"done: {league.epoch} epochs; see league status --run-dir {config.run_dir}")
        return 0
    finally:
        if not config.local:
            import ray

            ray.shutdown()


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
    print(f"{'name':24s} {'sha256':12s}  40-minute matches, goals:concedes  (training budget)")
    for card in cards:
        print(card.summary())
    return 0


def _cnpb(args: argparse.Namespace) -> int:
    from dataclasses import replace as dc_replace

    from agents.rl.runtime import configure_torch
    from agents.storage import CheckpointError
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


def main(argv: list[str] | None = None) -> int:
    import envs  # noqa: F401  (sets the offscreen GL backend before mujoco loads)

    args = build_parser().parse_args(argv)
    commands = {"play": _play, "tournament": _tournament, "train": _train, "plot": _plot, "start": _start,
                "status": _status, "pool": _pool, "zoo": _zoo, "cnpb": _cnpb}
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
