"""The `league` command line's parser: every subcommand, its flags in groups, their types,
defaults and help, and one example per subcommand.

`league.cli` runs the commands; the documentation's CLI reference is rendered from this
parser (`league.cli_reference`), so the flags are written down once, here.
"""

from __future__ import annotations

import argparse
import math
import textwrap
from pathlib import Path

#: Width of the descriptions as `--help` prints them (argparse would keep them unwrapped).
DESCRIPTION_WIDTH = 88


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the epilog's example lines as written and shows each flag's default where its
    help does not already say it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        shown = default_text(action)
        if shown is not None and "default" not in text:
            text += f" (default: {shown})"
        return text.replace("%", "%%")


def default_text(action: argparse.Action) -> str | None:
    """A flag's default as a person would write it, or None where there is nothing to show:
    no default, a switch that is off, or a default taken from elsewhere (the help says
    from where)."""
    value = action.default
    if value is None or value is argparse.SUPPRESS or value is False or value == [] or not action.option_strings:
        return None
    if isinstance(action, (argparse._StoreTrueAction, argparse._StoreFalseAction, argparse._HelpAction)):
        return None
    if isinstance(value, tuple) and len(value) == 2 and action.metavar == "WxH":
        return f"{value[0]}x{value[1]}"
    return str(value)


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


def _prior_std(text: str) -> float | tuple[float, ...]:
    """One standard deviation for every option entry, or a comma list of one per entry."""
    parse = _float_in(lambda v: v > 0, "standard deviations > 0 like 0.2 or 0.01,0.01,0.04,0.2")
    values = tuple(parse(v) for v in text.split(","))
    return values[0] if len(values) == 1 else values


def _widths(text: str) -> tuple[int, ...]:
    try:
        widths = tuple(int(w) for w in text.split(","))
    except ValueError:
        widths = ()
    if not widths or any(w <= 0 for w in widths):
        raise argparse.ArgumentTypeError(f"expected positive layer widths like 256,256,256, got {text!r}")
    return widths


def _seed_list(text: str) -> tuple[int, ...]:
    try:
        seeds = tuple(int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated seeds like 0,1,2, got {text!r}") from None
    if min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"seeds must be >= 0 and differ, got {text!r}")
    return seeds


def _conditions(text: str) -> tuple[str, ...]:
    from league.conditions import CONDITIONS

    names = tuple(x.strip() for x in text.split(","))
    unknown = [n for n in names if n not in CONDITIONS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown condition {unknown[0]!r}; known: {', '.join(CONDITIONS)}")
    if "nominal" not in names or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"the conditions must include nominal, each once, got {text!r}")
    return names


def _add_reward_flags(group) -> None:
    group.add_argument("--fault-reward", type=_penalty, default=None, metavar="R",
                       help="reward when the learner faults, e.g. -66.7 (a third of a goal, the 2023 "
                            "challenge's rule); default 0, the thesis: a fault only ends the episode (--preset skills and fast: -66.7)")


def _add_learner_flags(group) -> None:
    """The TSAC learner's settings, shared by `league train` and `league start`. Their
    defaults are None: the thesis's (or a preset's), which the help names."""
    from agents.hierarchical.low_level import LowLevel
    from agents.tsac import EntropyBonus, PolicyPrior, TerminalValue, TerminationValue, TsacForm
    from agents.tsac.option_frame import OptionFrame

    group.add_argument("--beta", type=_beta, default=argparse.SUPPRESS, metavar="learned|fixed:B",
                       help="the termination: 'learned' (default, thesis) or fixed at B, e.g. fixed:0.5 (--preset skills: "
                            "fixed:0.05, fast: fixed:0.5)")
    group.add_argument("--form", choices=tuple(f.value for f in TsacForm), default=None,
                       help="TSAC's value estimates: the thesis code's (default) or its literal equations (which take "
                            "the Monte Carlo V, --termination-value monte-carlo, by themselves)")
    group.add_argument("--termination-value", choices=tuple(v.value for v in TerminationValue), default=None,
                       help="how the learned termination's advantage estimates V(s'): antithetic (default: the "
                            "critic target's fresh option and its mirror, ~4.5 x faster), monte-carlo (thesis: the "
                            "mean over --mc-samples fresh options) or network (a learned state value)")
    group.add_argument("--mc-samples", type=_positive_int, default=None, metavar="M",
                       help="Monte Carlo samples of the termination's V with --termination-value monte-carlo, "
                            "and of the literal form's (default 50)")
    group.add_argument("--termination-every", type=_positive_int, default=None, metavar="K",
                       help="update the learned termination (and its Monte Carlo V) on every k-th learner update "
                            "only, the critic and actor on every one (default 1, thesis)")
    group.add_argument("--warmup", type=_non_negative_int, default=None, metavar="N",
                       help="critic, actor and termination warm-up in env steps (default 20000, thesis; --preset skills: "
                            "the critic 2000, the actor and termination 20000)")
    group.add_argument("--utd", type=_ratio, default=None, metavar="R", help="learner updates per env step (default 1)")
    group.add_argument("--n-step", type=_positive_int, default=None, metavar="N",
                       help="rewards per critic target: n-step returns bootstrapped at the option held n steps "
                            "later (default 1, thesis)")
    group.add_argument("--terminal-value", choices=tuple(v.value for v in TerminalValue), default=None,
                       help="what an episode's end is worth beyond its reward: zero (default, thesis) or play-on "
                            "(the minibatch's mean value of playing on: the rules serve again after every end; "
                            "--preset fast's and skills')")
    group.add_argument("--alpha-lr", type=_learning_rate, default=None, metavar="L",
                       help="learning rate of the entropy temperature alpha (default 1e-5, thesis; SAC's is 3e-4, "
                            "--preset skills' too)")
    group.add_argument("--initial-alpha", type=_float_in(lambda v: 0 < v < 1e6, "> 0"), default=None, metavar="A",
                       help="initial temperature of the entropy bonus or of the prior's KL (default 0.4, thesis code; "
                            "--preset skills: 2)")
    group.add_argument("--target-entropy", type=_float_in(math.isfinite, "a finite number"), default=None, metavar="H",
                       help="the entropy SAC's temperature holds (default -2, thesis)")
    group.add_argument("--entropy-bonus", choices=tuple(e.value for e in EntropyBonus), default=None,
                       help="where the soft term enters the critic target: next (default: the next state's value, "
                            "SAC), current (thesis Eq. 3.4 literally) or none (the actor's regulariser only; "
                            "--preset skills')")
    group.add_argument("--prior", choices=tuple(p.value for p in PolicyPrior), default=None,
                       help="the actor's regulariser: none (default, thesis: SAC's entropy bonus) or zero-offset (a KL "
                            "to a Gaussian prior on the baseline's own call, option frame baseline; --preset skills')")
    group.add_argument("--prior-std", type=_prior_std, default=None, metavar="S[,S,...]",
                       help="the zero-offset prior's standard deviation before squashing, one for every option entry "
                            "or one per entry (x, y, rho, eta) (default 0.2)")
    group.add_argument("--prior-kl-target", type=_float_in(lambda v: v > 0, "> 0"), default=None, metavar="NATS",
                       help="KL to the prior per state that the temperature holds (default 0.5)")
    group.add_argument("--option-frame", choices=tuple(f.value for f in OptionFrame), default=None,
                       help="what an option names: the target point (table: thesis, default), an offset from the puck "
                            "(puck), an offset from the puck or, while it comes at the player, from where it will "
                            "cross the defend line (intercept), or, over --low-level skills, an offset from the "
                            "scripted baseline's own skill call (baseline: the zero option plays as the baseline; --preset skills')")
    group.add_argument("--low-level", choices=tuple(k.value for k in LowLevel), default=None,
                       help="what the options drive: atacom (default, thesis; options [x, y]), cnpb (the shipped "
                            "CNP-B planner, options [x, y, rho, eta]; thesis Table 3.1) or skills (the baseline's "
                            "motor skills: move, meet, line up and strike; options [x, y, rho, eta]; --preset skills')")
    group.add_argument("--opponent-ee", action="store_const", const=True, default=None,
                       help="the policy also observes the opponent's end-effector (23 floats, the 2023 challenge's "
                            "observation; default: thesis Table 4.3's 20); the scripted opponents still play on 20")
    group.add_argument("--hidden", type=_widths, default=None, metavar="W,W,...",
                       help="hidden layer widths, e.g. 256,256,256 (default, thesis)")
    group.add_argument("--batch-size", type=_positive_int, default=None, metavar="N",
                       help="learner minibatch (default 256)")


def _add_demo_flags(group) -> None:
    """Demonstrations from the baseline's play, shared by `league train` and `league start`.
    Their defaults are None: none (or a preset's)."""
    group.add_argument("--demos", type=_non_negative_int, default=None, metavar="N",
                       help="transitions of the baseline's play of the task turned into options (over "
                            "--low-level skills: its own skill calls) and mixed into every minibatch (default 0: none; --preset "
                            "skills: 20000)")
    group.add_argument("--demo-fraction", type=float, default=None, metavar="F",
                       help="share of each minibatch drawn from the demonstrations (default 0.5, RLPD)")
    group.add_argument("--demo-lead", type=_positive_int, default=None, metavar="K",
                       help="over atacom, a demonstration's option is the baseline's end-effector this many control steps "
                            "ahead (default 1)")
    group.add_argument("--bc-updates", type=_non_negative_int, default=None, metavar="K",
                       help="behaviour-cloning updates of the actor on the demonstrations before training; the "
                            "cloned actor then acts from the first step (default 0: none; needs --demos; --preset skills: 500)")
    group.add_argument("--bc-weight", type=float, default=None, metavar="W",
                       help="keep a behaviour-cloning term on the demonstrations in the actor's loss, weighted "
                            "as TD3+BC (0.4 is its alpha 2.5; default 0: none; needs --demos)")


def _add_device_flag(group) -> None:
    group.add_argument("--device", default=None, metavar="auto|cpu|cuda[:N]",
                       help="the learner's device: auto (default: CUDA where torch sees a GPU, else the CPU), cpu, "
                            "cuda or cuda:N; on --resume the run's own unless given")


def _add_games_run_group(parser: argparse.ArgumentParser, what: str, out: Path | None) -> None:
    """--workers, --local and --out of the commands that play many games (`league.tournament.play_games`);
    `out` None: the command's own default, which its help names."""
    run = parser.add_argument_group("run")
    run.add_argument("--workers", type=_positive_int, default=2, metavar="W", help=f"{what} in parallel")
    run.add_argument("--local", action="store_true", help="play in-process instead of on Ray")
    run.add_argument("--out", type=Path, default=out, metavar="DIR",
                     help="output folder" + (" (default RUN_DIR/select)" if out is None else ""))


def _command(commands, name: str, summary: str, description: str, example: str) -> argparse.ArgumentParser:
    """A subcommand whose help opens with `description` and closes with `example`."""
    return commands.add_parser(name, help=summary, description=textwrap.fill(description, DESCRIPTION_WIDTH),
                               epilog="example:\n" + "\n".join(f"  {line}" for line in example.splitlines()),
                               formatter_class=HelpFormatter)


def build_parser() -> argparse.ArgumentParser:
    from agents.algorithms import algorithm_names
    from agents.registry import agent_names
    from agents.tsac import ActingMode
    from envs.constants import VIDEO_CAMERAS
    from envs.physics import PhysicsProfile
    from league.pool import Sampling, WinBy
    from league.service import DEFAULT_PRESET, PRESETS, RECIPES

    from league.conditions import CONDITIONS, JUDGED
    from league.select import SELECT_SEEDS

    acting_choices = tuple(m.value for m in ActingMode)
    condition_choices = tuple(CONDITIONS)
    physics_choices = tuple(p.value for p in PhysicsProfile)
    fast, skills = RECIPES["fast"], RECIPES["skills"]

    parser = argparse.ArgumentParser(
        prog="league", formatter_class=HelpFormatter,
        description=textwrap.fill(
            "Self-play league for robotic air hockey: two simulated KUKA iiwa14 arms on a MuJoCo table, a "
            "hierarchical TSAC agent trained against a pool of opponents on Ray, tournaments with ratings.",
            DESCRIPTION_WIDTH),
        epilog="examples:\n"
               "  league start --pool-size 4               train by self-play (the skills recipe, local Ray)\n"
               "  league start --preset sl-origin          the thesis's settings (Table 4.1's SL agent)\n"
               "  league play zoo:tsac-fast-375k baseline  a match of a shipped agent against the baseline\n"
               "  league tournament --agents all           round robin with ratings\n"
               "\n'league COMMAND --help' for a command's flags. Exit codes: 0 success, 2 bad input (one line on\n"
               "stderr), 130 interrupted after saving a checkpoint, 141 when the reader of the output stops early.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    play = _command(
        commands, "play", "play a match between two agents and print the result",
        "Play a match of --steps control steps (50 per second of game time) between two agents and print the "
        "score, faults, hits, violations and attack figures. The same seed gives the same match.",
        "league play baseline zoo:tsac-fast-375k --steps 3000 --video match.mp4")
    play.add_argument("home", help=f"agent on the home side: a name ({', '.join(agent_names())}), zoo:NAME, a "
                                   "checkpoint or run path, or a pool id of --run-dir")
    play.add_argument("away", help="agent on the away side (as home)")
    match = play.add_argument_group("match")
    match.add_argument("--steps", type=_positive_int, default=3000, metavar="N",
                       help="control steps, 50 per s (3000: one minute; 120000: the thesis's 40-minute match)")
    match.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the env and agents")
    match.add_argument("--physics", choices=physics_choices, default=PhysicsProfile.CHALLENGE.value,
                       help="the table's physics profile (default challenge: the 2023 challenge simulator's)")
    match.add_argument("--condition", choices=condition_choices, default=None,
                       help="a named table condition for both sides (league robustness --help lists them; "
                            "'real-table' sets --physics)")
    match.add_argument("--opponent-ee", action="store_true",
                       help="observations carry the opponent's end-effector (23 floats, as the 2023 challenge's): "
                            "the baseline aims past the defender; other agents see the 20 floats as always")
    match.add_argument("--acting", choices=acting_choices, default=None,
                       help="how learned agents act: 'mean' (default: termination sampled from beta, mean option), "
                            "'sample' (as in training) or 'threshold' (beta > 0.5 ends an option)")
    match.add_argument("--run-dir", type=Path, default=None, metavar="DIR",
                       help="league run whose pool ids (snapshot-e0003) name agents")
    record = play.add_argument_group("recording")
    record.add_argument("--video", type=_video_path, default=None, metavar="FILE.mp4|FILE.gif",
                        help="write a video of the match")
    record.add_argument("--video-size", type=_video_size, default=(1280, 720), metavar="WxH",
                        help="frame size of --video and --snapshot")
    record.add_argument("--camera", choices=VIDEO_CAMERAS, default=VIDEO_CAMERAS[0],
                        help="'broadcast' (default: the table and both arms from the side) or 'top' (straight down)")
    record.add_argument("--snapshot", type=_png_path, default=None, metavar="FILE.png",
                        help="write one frame of the match")
    record.add_argument("--snapshot-step", type=_non_negative_int, default=None, metavar="N",
                        help="the step --snapshot shows (default: the match's middle)")
    output = play.add_argument_group("output")
    output.add_argument("--json", action="store_true", help="print the result as JSON")

    tour = _command(
        commands, "tournament", "round robin: every pair, each seed, both sides",
        "Round robin: every pair of agents plays each seed twice with sides swapped (the thesis protocol: 40-minute "
        "games, three seeds). Writes games.csv (resumable), ratings.csv, table.md and four plots.",
        "league tournament --agents baseline,baseline-weak,zoo:tsac-fast-375k --steps 30000 --seeds 1")
    who = tour.add_argument_group("agents")
    who.add_argument("--agents", default="all", metavar="all|A,B,...",
                     help="'all' (baseline, baseline-weak, hold, the shipped zoo:NAME agents, and every pool "
                          "snapshot and checkpoint of the --run-dir folders) or a comma-separated list of names "
                          "and checkpoint paths")
    who.add_argument("--run-dir", type=Path, action="append", default=[], metavar="DIR",
                     help="a league or training run whose agents 'all' includes (repeatable)")
    games = tour.add_argument_group("games")
    games.add_argument("--steps", type=_positive_int, default=120_000, metavar="N", help="control steps per game")
    games.add_argument("--seeds", type=_positive_int, default=3, metavar="K", help="seeds per pair")
    games.add_argument("--physics", choices=physics_choices, default=PhysicsProfile.CHALLENGE.value,
                       help="the table's physics profile")
    games.add_argument("--condition", choices=condition_choices, default=None,
                       help="a named table condition for every game, both sides (see league robustness --help)")
    games.add_argument("--acting", choices=acting_choices, default=None,
                       help="how learned agents act (default mean; see league play --help)")
    _add_games_run_group(tour, "games", Path("tournament"))

    robust = _command(
        commands, "robustness", "an agent's goal difference against one opponent across table conditions",
        "Play the agent (at home) against --opponent for each condition and seed, and report its goal difference "
        "a match with a 90 % interval (goals and concedes as Poisson counts) and the share of the nominal one it "
        "keeps. The observation's noise and delay act on the agent's view only (--observed both: on both). "
        "Writes games.csv (resumable), summary.csv, table.md and robustness.png. Conditions: "
        + "; ".join(f"{c.name}: {c.what}" for c in CONDITIONS.values()) + ".",
        "league robustness zoo:tsac-skills-prior-22k --opponent baseline-weak --steps 30000 --seeds 0,1,2")
    robust.add_argument("agent", help="the judged agent (a name, zoo:NAME, a checkpoint or run path)")
    judged = robust.add_argument_group("matches")
    judged.add_argument("--opponent", default="baseline-weak", metavar="NAME", help="its opponent (default baseline-weak)")
    judged.add_argument("--conditions", type=_conditions, default=JUDGED, metavar="C,C,...",
                        help=f"conditions to play, 'nominal' among them (default {','.join(JUDGED)}; 'all' is "
                             "every departure at once)")
    judged.add_argument("--steps", type=_positive_int, default=120_000, metavar="N",
                        help="control steps a match (default 120000, the thesis's 40 minutes)")
    judged.add_argument("--seeds", type=_seed_list, default=(0, 1, 2), metavar="S,S,...", help="match seeds (default 0,1,2)")
    judged.add_argument("--observed", choices=("agent", "both"), default="agent",
                        help="whose observation the noise and delay act on (default agent)")
    judged.add_argument("--acting", choices=acting_choices, default=None,
                        help="how learned agents act (default mean; see league play --help)")
    _add_games_run_group(robust, "matches", Path("robustness"))

    select = _command(
        commands, "select", "pick a league run's agent on enough play: every epoch's policy in full matches",
        "Play each epoch policy a league run kept (RUN_DIR/policies/epoch-NNNN) against --opponent in full matches "
        "and copy the one with the highest goal difference (then fewer concedes, then the earlier epoch) to "
        "RUN_DIR/selected. The guard's per-epoch evaluation tells a collapse from the start, not a gain of a few "
        "goals in 40 minutes; this does. The default seeds lie apart from the 0, 1, 2 that matches are judged "
        "on, so a pick's report is not flattered by the pick. Writes games.csv (resumable), table.md and "
        "selection.json in --out.",
        "league select runs/league\n"
        "league select runs/league --epochs 2,4,6,8 --seeds 100,101 --out runs/league/select-2")
    select.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a league run (league start --run-dir)")
    picked = select.add_argument_group("matches")
    picked.add_argument("--opponent", default="baseline", metavar="NAME", help="the opponent (default baseline, the teacher)")
    picked.add_argument("--epochs", type=_seed_list, default=None, metavar="E,E,...",
                        help="the candidate epochs (default: every kept one)")
    picked.add_argument("--steps", type=_positive_int, default=120_000, metavar="N",
                        help="control steps a match (default 120000, the thesis's 40 minutes)")
    picked.add_argument("--seeds", type=_seed_list, default=SELECT_SEEDS, metavar="S,S,...",
                        help="match seeds, each candidate plays one match a seed (default 100)")
    picked.add_argument("--acting", choices=acting_choices, default=None,
                        help="how the candidates act (default mean; see league play --help)")
    picked.add_argument("--condition", choices=condition_choices, default=None,
                        help="the table condition of the matches, its noise and delay on the candidate's view "
                             "(default: the one the run trained on, its league.json's; see league robustness --help)")
    picked.add_argument("--no-ship", dest="ship", action="store_false",
                        help="report the pick only; leave RUN_DIR/selected as it is")
    _add_games_run_group(select, "matches", None)

    train = _command(
        commands, "train", "train a learned agent on a task against a fixed opponent",
        "Single-process training: the learned agent plays a task against one fixed opponent; every transition "
        "goes into the replay buffer. Defaults are thesis Table 4.4. Ctrl-C saves a checkpoint; --resume continues "
        "exactly.",
        "league train --task hit --opponent hold --steps 30000 --warmup 10000 --epoch-steps 2000")
    task = train.add_argument_group("task")
    task.add_argument("--task", choices=("hit", "defend", "game"), default="hit",
                      help="hit (the thesis serve, default), defend or game")
    task.add_argument("--opponent", default="baseline", metavar="NAME", help="a registered agent or zoo:NAME")
    task.add_argument("--algo", choices=algorithm_names(), default="tsac",
                      help="tsac: hierarchical TSAC over a low level; sac: flat SAC in joint space")
    task.add_argument("--steps", type=_positive_int, default=None, metavar="N",
                      help="env steps to train (default 100000; with --resume the new total)")
    task.add_argument("--epoch-steps", type=_positive_int, default=20_000, metavar="N", help="env steps per epoch")
    task.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the run")
    _add_learner_flags(train.add_argument_group("learner (TSAC; defaults: thesis Table 4.4)"))
    _add_reward_flags(train.add_argument_group("reward"))
    _add_demo_flags(train.add_argument_group("demonstrations (TSAC)"))
    run = train.add_argument_group("run")
    run.add_argument("--run-dir", type=Path, default=None, metavar="DIR", help="output folder (default runs/ALGO-TASK-seedS)")
    run.add_argument("--resume", type=Path, default=None, metavar="RUN_DIR",
                     help="continue the run in RUN_DIR from its latest checkpoint (--steps: new total)")
    run.add_argument("--threads", type=_positive_int, default=2, metavar="T", help="torch threads")
    _add_device_flag(run)
    run.add_argument("--no-progress", action="store_true", help="no progress bar")

    start = _command(
        commands, "start", "train by self-play against an evolving pool (the league service)",
        "The league service: a central TSAC learner in this process, match workers on Ray (an embedded local Ray "
        "unless --address names a cluster), an opponent pool on disk with the baseline kept forever and a "
        "snapshot of the learner added each epoch. By default it trains --preset skills, the best recipe measured "
        "here: over the baseline's motor skills, starting from its play, held near it by a KL, each epoch judged "
        "against the start (RUN_DIR/best is the run's agent). The thesis's six agents are --preset origin ... "
        "sl-cl-r (sl-origin is the thesis's own settings: ATACOM, the learned termination, Table 4.4); --preset "
        "fast is the best recipe over ATACOM. A preset sets what the flags below leave out. "
        "Ctrl-C saves a checkpoint; --resume continues.",
        "league start --pool-size 4\n"
        "league start --preset sl-origin --run-dir runs/thesis\n"
        "league start --resume --run-dir runs/fast --epochs 45")
    recipe = start.add_argument_group("recipe")
    recipe.add_argument("--preset", choices=tuple(PRESETS), default=DEFAULT_PRESET,
                        help=f"skills (the default: over the baseline's motor skills, options as offsets from its "
                             f"calls, from its play, held near it by a KL to the zero offset, progress guarded: the "
                             f"best evaluated policy ships as RUN_DIR/best; {skills['epochs']} epochs x "
                             f"{skills['steps_per_epoch']} env steps), thesis Table 4.1's agents (origin, sl-origin, "
                             f"cl-line, sl-cl-line, cl-r, sl-cl-r; SL = self-learning, CL = curriculum line / reward; "
                             f"sl-origin is the thesis's own settings) or fast (the best recipe over ATACOM measured "
                             f"here); flags given still win")
    recipe.add_argument("--epochs", type=_positive_int, default=None, metavar="N",
                        help=f"epochs to train (default: --preset skills {skills['epochs']}, the thesis's 10, "
                             f"--preset fast {fast['epochs']}; "
                             "with --resume: the run's own total unless given)")
    recipe.add_argument("--steps-per-epoch", type=_positive_int, default=None, metavar="N",
                        help=f"env steps per epoch (default: --preset skills and fast {skills['steps_per_epoch']}, "
                             "the thesis's 20000)")
    recipe.add_argument("--pretrain-epochs", type=_non_negative_int, default=None, metavar="N",
                        help="SL presets: epochs against the baseline only before the pool joins (default: the "
                             f"thesis's 100, or half of --epochs when that is less; --preset skills: "
                             f"{skills['pretrain_epochs']}, fast: {fast['pretrain_epochs']})")
    recipe.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the run")
    recipe.add_argument("--condition", choices=condition_choices, default="nominal",
                        help="the table the workers play, evaluation included: training for it (see league "
                             "robustness --help; the observation's noise and delay on the learner's side)")
    opponents = start.add_argument_group("opponents and pool")
    opponents.add_argument("--pool-size", type=_positive_int, default=4, metavar="N",
                           help="learner snapshots kept in the pool (the thesis's opponent buffer)")
    opponents.add_argument("--fixed", default=None, metavar="A,B,...",
                           help="permanent opponents, comma-separated agent names with the baseline among them; a "
                                "path (another run's policy, e.g. an exploiter's RUN_DIR/selected) is copied into the "
                                f"pool (default: --preset skills and fast {','.join(skills['fixed'])}, a ladder for "
                                "--sampling pfsp-hard; the thesis's: baseline)")
    opponents.add_argument("--sampling", choices=tuple(s.value for s in Sampling), default=None,
                           help=f"opponent sampling (default: --preset skills and fast {skills['sampling']}, the "
                                "thesis's uniform)")
    opponents.add_argument("--permanent-share", type=_float_in(lambda v: 0.0 <= v <= 1.0, "a share in [0, 1]"),
                           default=None, metavar="P",
                           help="each permanent opponent's (baseline, --fixed) least share of the draw, the rest "
                                "following --sampling (default 0: PFSP alone, which stops drawing the opponents "
                                "the learner beats)")
    opponents.add_argument("--win-by", choices=tuple(w.value for w in WinBy), default=None,
                           help="what beats an opponent in the win rates PFSP samples by: result (default: a goal "
                                "or its fault, a draw half) or goals (only more goals than conceded)")
    opponents.add_argument("--win-rate-prior", type=_pseudo_games, default=2.0, metavar="N",
                           help="pseudo-games at P = 0.5 added to each opponent's win rate before PFSP weighs it "
                                "(default 2; 0: the raw rate, where one won episode gives PFSP-hard weight 0)")
    _add_learner_flags(start.add_argument_group("learner (TSAC; defaults: the preset's, else thesis Table 4.4; "
                                                "--preset skills' are marked)"))
    _add_reward_flags(start.add_argument_group("reward"))
    _add_demo_flags(start.add_argument_group("demonstrations (TSAC; default none, or the preset's)"))
    evaluation = start.add_argument_group("evaluation (end of each epoch, against the baseline)")
    evaluation.add_argument("--eval-episodes", type=_non_negative_int, default=None, metavar="N",
                            help="evaluation episodes per epoch, the same seeds every epoch (default: --preset "
                                 f"skills {skills['eval_episodes']}, else 4)")
    evaluation.add_argument("--guard", action=argparse.BooleanOptionalAction, default=None,
                            help="guarded progress: evaluate the start too, keep the best evaluated policy (the run's "
                                 "agent: RUN_DIR/best) and roll back to it when an epoch is worse with --guard-confidence "
                                 "(default: --preset skills on, else off, thesis)")
    evaluation.add_argument("--guard-confidence", type=_float_in(lambda v: 0 < v < 1, "in (0, 1)"), default=None,
                            metavar="P", help="two-sided confidence of the guard's paired intervals (default 0.9)")
    evaluation.add_argument("--rollback", action=argparse.BooleanOptionalAction, default=None,
                            help="with --guard: go back to the best policy after a regression (default on)")
    evaluation.add_argument("--select-steps", type=_non_negative_int, default=None, metavar="N",
                            help="after the last epoch, play every epoch's kept policy a match of N steps against "
                                 "the baseline and ship the best as RUN_DIR/selected (league select --help; default: "
                                 "--preset skills 120000, a 40-minute match; else 0: none)")
    evaluation.add_argument("--eval-mode", choices=acting_choices, default=None,
                            help="how the learner acts in the evaluation (default mean; see league play --help)")
    compute = start.add_argument_group("compute and run folder")
    compute.add_argument("--workers", type=_positive_int, default=2, metavar="N", help="match workers (Ray actors)")
    compute.add_argument("--learner-threads", type=_positive_int, default=2, metavar="T",
                         help="torch threads of the learner in the driver (default 2: at the thesis settings the "
                              "learner bounds the rate and the match workers need little CPU)")
    _add_device_flag(compute)
    compute.add_argument("--address", default=None, metavar="HOST:PORT",
                         help="Ray cluster to join (default: RAY_ADDRESS, else an embedded local Ray)")
    compute.add_argument("--dashboard-host", default="127.0.0.1", metavar="HOST",
                         help="interface of the embedded Ray's dashboard (0.0.0.0 exposes it)")
    compute.add_argument("--local", action="store_true", help="workers in this process, no Ray (debugging)")
    compute.add_argument("--run-dir", type=Path, default=Path("runs/league"), metavar="DIR", help="run folder")
    compute.add_argument("--resume", action="store_true", help="continue the run in --run-dir from its latest checkpoint")

    status = _command(commands, "status", "summarise a league run",
                      "The epochs done (goals, concedes, evaluation, rates) and the opponent pool of a league run.",
                      "league status --run-dir runs/league")
    status.add_argument("--run-dir", type=Path, default=Path("runs/league"), metavar="DIR", help="the league run")

    pool = _command(commands, "pool", "the opponent pool of a league run",
                    "The opponent pool of a league run.", "league pool list --run-dir runs/league")
    pool_commands = pool.add_subparsers(dest="pool_command", required=True, metavar="COMMAND")
    pool_list = _command(pool_commands, "list", "print the pool",
                         "Each pool entry: id, kind, epoch, the learner's decayed P(win) against it, games, sha256.",
                         "league pool list --run-dir runs/league")
    pool_list.add_argument("--run-dir", type=Path, default=Path("runs/league"), metavar="DIR", help="the league run")

    zoo = _command(commands, "zoo", "the trained agents shipped with the package (zoo:NAME)",
                   "The trained agents shipped with the package, usable as zoo:NAME wherever an agent is named.",
                   "league zoo list")
    zoo_commands = zoo.add_subparsers(dest="zoo_command", required=True, metavar="COMMAND")
    _command(zoo_commands, "list", "print the shipped agents with their 40-minute results",
             "Each shipped agent: its name, the sha256 of its weights, its 40-minute results and training budget.",
             "league zoo list")

    export = _command(commands, "export-challenge", "write an agent as an agent of the 2023 challenge's framework",
                      "Write a folder that the 2023 Robot Air Hockey Challenge's framework loads as an agent "
                      "(agent_builder.py with build_agent, agent_config.yml; a run's policy copied in): it plays "
                      "AGENT, its observations converted to this project's layout and its commands passed through.",
                      "league export-challenge zoo:tsac-skills-prior-22k my_agent")
    export.add_argument("agent", help="the agent: a name, zoo:NAME, a run or checkpoint folder")
    export.add_argument("folder", type=Path, help="a new (or empty) folder to write")

    cnpb = _command(commands, "cnpb", "the CNP-B planner (B-spline low level): train, evaluate, export",
                    "The CNP-B planner, the thesis's second low level: train it on the constraint losses, evaluate "
                    "a planner on fresh problems.", "league cnpb eval controllers/cnpb/planner")
    cnpb_commands = cnpb.add_subparsers(dest="cnpb_command", required=True, metavar="COMMAND")
    cnpb_train = _command(
        cnpb_commands, "train", "train the planner on the constraint losses",
        "Train the planner on the constraint losses (thesis Table 3.2), with safetensors checkpoints every 500 "
        "steps; --resume continues exactly, --export writes the network as a planner folder.",
        "league cnpb train --steps 30000 --strategy failures --run-dir runs/cnpb --export runs/cnpb-planner")
    cnpb_train.add_argument("--steps", type=_positive_int, default=None, metavar="N",
                            help="gradient steps (default 3000; with --resume the new total)")
    cnpb_train.add_argument("--strategy", choices=("fixed", "paired", "pretrained", "failures"), default="pretrained",
                            help="thesis Table 3.3: fixed start/goal pairs (1), bank points paired afresh (2), half "
                                 "the starts mid-motion on the planner's own plans (3, default), 3 with failed "
                                 "problems fed back (4)")
    cnpb_train.add_argument("--points", type=_positive_int, default=2000, metavar="N", help="table points in the bank")
    cnpb_train.add_argument("--batch-size", type=_positive_int, default=128, metavar="N", help="problems per step")
    cnpb_train.add_argument("--hidden", type=_widths, default=None, metavar="W,W,...",
                            help="hidden layers (default 256,256,256)")
    cnpb_train.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the run")
    cnpb_train.add_argument("--run-dir", type=Path, default=Path("runs/cnpb"), metavar="DIR", help="run folder")
    cnpb_train.add_argument("--resume", action="store_true", help="continue the run in --run-dir (--steps: new total)")
    cnpb_train.add_argument("--export", type=Path, default=None, metavar="DIR",
                            help="also write the trained planner to this folder")
    cnpb_train.add_argument("--threads", type=_positive_int, default=2, metavar="T", help="torch threads")
    cnpb_train.add_argument("--no-progress", action="store_true", help="no progress bar")
    cnpb_eval = _command(
        cnpb_commands, "eval", "violation rate, losses and duration of a planner's plans",
        "Plan fresh start/goal problems from rest and print the violation rate, the share of plans over the "
        "acceleration bound, every loss term and the durations.", "league cnpb eval shipped --json")
    cnpb_eval.add_argument("planner", type=Path, help="a planner folder (planner.json), a CNP-B run folder, or "
                                                       "'shipped': the planner that comes with the package")
    cnpb_eval.add_argument("--problems", type=_positive_int, default=512, metavar="N", help="fresh start/goal pairs")
    cnpb_eval.add_argument("--seed", type=int, default=123, metavar="S", help="seed of the problems")
    cnpb_eval.add_argument("--json", action="store_true", help="print the result as JSON")

    from agents.hierarchical.low_level import LowLevel
    from league.experiments.budget import PRESET_BUDGETS
    from league.experiments.catalog import EXPERIMENTS

    exp = _command(commands, "experiment", "the thesis's experiments, one command each: list, run, report",
                   "The thesis's studies (Figs. 4.3-4.13, Tables 4.1, 4.5) as one command each: train every arm, "
                   "measure, and write one CSV and one PNG per figure with the thesis's claims checked on ours.",
                   "league experiment run beta --budget 100000")
    exp_commands = exp.add_subparsers(dest="experiment_command", required=True, metavar="COMMAND")
    _command(exp_commands, "list", "print the experiments with their arms and figures",
             "Each experiment: its name, the thesis's figures and tables it reproduces, its arms.",
             "league experiment list")
    exp_run = _command(
        exp_commands, "run", "train an experiment's arms, measure them, write its figures",
        "Train every arm of the experiment one after another (each a league start run in OUT/arms, shared with the "
        "other experiments run into OUT, its workers on the Ray cluster given), then what it measures besides the "
        "curves (the learned beta's histogram, the play-games tournament), then its report in OUT/NAME. A killed "
        "run continues with --resume: finished arms and games are not redone.",
        "league experiment run hrl-vs-flat --budget 100000 --out runs/experiments\n"
        "league experiment run play-games --preset-budget thesis --seeds 3")
    exp_run.add_argument("name", choices=tuple(EXPERIMENTS), metavar="NAME",
                         help=f"the experiment: {', '.join(EXPERIMENTS)}")
    budget = exp_run.add_mutually_exclusive_group()
    budget.add_argument("--budget", type=_positive_int, default=None, metavar="ENV_STEPS",
                        help="env steps an arm, as ten epochs (or 20,000-step epochs) with half of them "
                             "pre-training and warm-ups of min(20,000, a fifth) (default 100000)")
    budget.add_argument("--preset-budget", choices=tuple(PRESET_BUDGETS), default=None,
                        help="thesis: 200 epochs x 20,000 env steps, pre-training 100, warm-ups 20,000")
    exp_run.add_argument("--seeds", type=_positive_int, default=None, metavar="N",
                         help="training seeds an arm (default 1)")
    exp_run.add_argument("--low-level", choices=tuple(m.value for m in LowLevel), default=None,
                         help="the low level of the TSAC arms (default atacom, thesis; low-levels compares them all)")
    exp_run.add_argument("--match-steps", type=_positive_int, default=None, metavar="N",
                         help="play-games: control steps a game (default 120000, a 40-minute match)")
    exp_run.add_argument("--match-seeds", type=_positive_int, default=None, metavar="N",
                         help="play-games: seeds a pairing, each played from both sides (default 3)")
    exp_run.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                         help="match workers an arm, and tournament workers (default 2)")
    exp_run.add_argument("--eval-episodes", type=_int_at_least(0, "--eval-episodes"), default=None, metavar="N",
                         help="episodes against the baseline at each epoch's end (default 4)")
    exp_run.add_argument("--horizon", type=_positive_int, default=None, metavar="STEPS",
                         help="steps an episode (default 600, thesis)")
    exp_run.add_argument("--hidden", type=_widths, default=None, metavar="W,W,...",
                         help="hidden layers of every network (default 256,256,256, thesis)")
    exp_run.add_argument("--out", type=Path, default=Path("runs/experiments"), metavar="DIR",
                         help="output folder: arms/ shared by the experiments, one folder per experiment")
    exp_run.add_argument("--resume", action="store_true",
                         help="continue OUT/NAME with its recorded settings (only --local, --address and "
                              "--parallel-arms may change)")
    exp_run.add_argument("--parallel-arms", type=_positive_int, default=1, metavar="N",
                         help="arms trained at once, each a Ray task with its workers (for a cluster; the --out "
                              "folder on storage every node sees; may change on --resume)")
    exp_run.add_argument("--local", action="store_true", help="in-process workers and games instead of Ray")
    exp_run.add_argument("--address", default=None, metavar="HOST:PORT",
                         help="a Ray cluster to join (default: RAY_ADDRESS, else an embedded local Ray)")
    exp_report = _command(exp_commands, "report", "rewrite an experiment's figures and tables from its files",
                          "Rewrite the CSVs, PNGs, claims and report.md of the experiment at DIR (an OUT/NAME "
                          "folder), or of every experiment below an OUT folder, from the arms' and games' files.",
                          "league experiment report runs/experiments/beta")
    exp_report.add_argument("dir", type=Path, metavar="DIR", help="an experiment folder or an --out folder")

    plot = _command(commands, "plot", "draw a training or league run's curves as PNG",
                    "Draw a run's curves into one PNG: a training run's (league train) or a league run's "
                    "(league start; a folder with league.json).", "league plot runs/league")
    plot.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a training or league run folder")
    plot.add_argument("--out", type=Path, default=None, metavar="FILE.png",
                      help="PNG path (default RUN_DIR/training.png)")
    return parser
