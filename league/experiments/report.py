"""An experiment's report, from its arms' files alone: one CSV and one PNG per figure, the
summary table, the thesis's settings beside ours, its claims checked on our numbers, and
report.md tying them together (every file written atomically).

Curves (`CURVE_METRICS`) come from each arm's epochs.csv, over the env steps the learner had
seen at each epoch's end; the tournament's figures (`GAME_METRICS`) from games.csv. A final
value is the last epoch's for a cumulative curve and the mean of the last third of the
epochs otherwise, averaged over the training seeds.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pandas as pd

from checkpoints.files import atomic_write_bytes, read_json
from league.experiments.budget import THESIS_BUDGET
from league.experiments.catalog import THESIS_TABLE_4_1, Claim, Experiment, Figure
from league.experiments.runner import (BETA_HISTOGRAM_FILE, EXPERIMENT_FILE, ExperimentConfig, ExperimentError,
                                       ExperimentRun, arm_dir, arm_league_config)

CURVE_METRICS: dict[str, str] = {
    "reward": "episode return (mean)",
    "goals_cum": "goals (cumulative)",
    "concedes_cum": "concedes (cumulative)",
    "faults_cum": "faults (cumulative)",
    "violations_cum": "constraint-violation steps (cumulative)",
    "entropy": "policy entropy",
    "beta": "beta (mean over steps)",
    "curriculum_step": "curriculum step",
    "eval_goal_difference": "vs baseline at the epoch's end: goals - concedes",
}
GAME_METRICS: dict[str, str] = {
    "goals_vs_baseline": "goals a match against the baseline",
    "concedes_vs_baseline": "concedes a match against the baseline",
    "goal_matrix": "goals a match of the row agent against the column agent",
    "fault_rate": "faults per episode",
}
THESIS_SETTINGS = (
    # (Table 4.4 / 4.1 entry, thesis value, where ours is read: learner field or league field)
    ("adv bonus", 0.1, "learner.adv_bonus"),
    ("number of MC samples", 50, "learner.mc_samples"),
    ("termination value (ours: antithetic pair, measured 4.5x faster)", "monte-carlo", "learner.termination_value"),
    ("update target network weight", 0.003, "learner.tau"),
    ("target entropy", -2, "learner.target_entropy"),
    ("max replay size", 1_000_000, "learner.buffer_size"),
    ("critic warmup", 20_000, "learner.critic_warmup"),
    ("actor warmup", 20_000, "learner.actor_warmup"),
    ("termination warmup", 20_000, "learner.termination_warmup"),
    ("batch size", 256, "learner.batch_size"),
    ("alpha learning rate", 1e-5, "learner.alpha_lr"),
    ("actor learning rate", 3e-4, "learner.actor_lr"),
    ("critic learning rate", 3e-4, "learner.critic_lr"),
    ("termination learning rate", 1e-5, "learner.termination_lr"),
    ("maximum horizon of one episode", 600, "horizon"),
    ("gamma", 0.995, "learner.gamma"),
    ("hidden layers (critic, actor, termination)", "256 256 256", "learner.hidden"),
    ("curriculum steps", 5, "curriculum.etas"),
    ("size of opponent buffer in SL", 4, "pool_size"),
    ("epochs", THESIS_BUDGET.epochs, "epochs"),
    ("env steps per epoch", THESIS_BUDGET.steps_per_epoch, "steps_per_epoch"),
    ("pre-training epochs", THESIS_BUDGET.pretrain_epochs, "pretrain_epochs"),
)


def markdown_table(frame: pd.DataFrame) -> str:
    """A pipe table; floats to 3 significant digits, missing values as an empty cell."""
    def cell(v) -> str:
        if isinstance(v, float):
            return "" if np.isnan(v) else f"{v:.3g}"
        return str(v).replace("|", "/")

    lines = ["| " + " | ".join(map(str, frame.columns)) + " |", "|" + "---|" * len(frame.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join(lines)


def _write_csv(path: Path, frame: pd.DataFrame) -> None:
    atomic_write_bytes(path, frame.to_csv(index=False, float_format="%.6g").encode())


def _pyplot():
    """matplotlib's pyplot on the file-only Agg backend (no display on a training machine)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    plt = _pyplot()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())


def _curriculum_step(text) -> float:
    """epochs.csv's curriculum cell ("line 2/5 at x=1.96", "eta 0.7 (2/5)") as its step, 1-based."""
    match = re.search(r"(\d+)/\d+", str(text))
    return float(match.group(1)) if match else float("nan")


def curves(config: ExperimentConfig) -> pd.DataFrame:
    """Every arm's and seed's epochs as `CURVE_METRICS` rows (arms not started are absent)."""
    frames = []
    for arm in config.experiment.arms:
        for seed in range(config.seeds):
            path = arm_dir(config, arm, seed) / "epochs.csv"
            if not path.is_file():
                continue
            rows = pd.read_csv(path)
            if rows.empty:
                continue
            frames.append(pd.DataFrame({
                "arm": arm.label, "seed": seed, "epoch": rows["epoch"], "env_steps": rows["env_steps"],
                "reward": rows["reward_mean"], "goals_cum": rows["goals"].cumsum(),
                "concedes_cum": rows["concedes"].cumsum(), "faults_cum": rows["faults"].cumsum(),
                "violations_cum": rows["violations"].cumsum(), "entropy": rows["entropy"], "beta": rows["beta_mean"],
                "curriculum_step": rows["curriculum"].map(_curriculum_step),
                "eval_goal_difference": rows["eval_goals"] - rows["eval_concedes"],
                "episodes": rows["episodes"], "goals": rows["goals"], "concedes": rows["concedes"],
                "wall_s": rows["wall_s"],
            }))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def final_values(table: pd.DataFrame) -> dict[str, dict[str, float]]:
    """arm -> metric -> its final value (module docstring), averaged over seeds."""
    out: dict[str, dict[str, float]] = {}
    for arm, rows in table.groupby("arm", sort=False):
        values: dict[str, list[float]] = {}
        for _, run in rows.groupby("seed"):
            run = run.sort_values("epoch")
            tail = run.iloc[-max(1, len(run) // 3):]
            for metric in CURVE_METRICS:
                column = run[metric].dropna()
                if column.empty:
                    continue
                value = float(column.iloc[-1]) if metric.endswith("_cum") or metric == "curriculum_step" \
                    else float(tail[metric].mean())
                values.setdefault(metric, []).append(value)
        out[arm] = {m: float(np.mean(v)) for m, v in values.items()}
    return out


def _plot_curves(table: pd.DataFrame, figure: Figure, path: Path) -> None:
    plt = _pyplot()

    panels = figure.metrics
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), squeeze=False)
    for ax, metric in zip(axes[0], panels):
        for i, (arm, rows) in enumerate(table.groupby("arm", sort=False)):
            color = f"C{i}"
            for seed, run in rows.groupby("seed"):
                run = run.sort_values("epoch")
                ax.plot(run["env_steps"], run[metric], color=color, marker="o", markersize=3,
                        label=arm if seed == rows["seed"].min() else None, alpha=1.0 if rows["seed"].nunique() == 1 else 0.6)
        ax.set_xlabel("env steps")
        ax.set_title(CURVE_METRICS[metric], fontsize=10)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(figure.title)
    _save(fig, path)


def _beta_histogram(config: ExperimentConfig, folder: Path) -> dict | None:
    """The learned arm's (seed 0) beta histogram: CSV + PNG; None before it is measured
    (`runner.write_beta_histogram`)."""
    plt = _pyplot()

    path = arm_dir(config, config.experiment.learned_beta_arm, 0) / BETA_HISTOGRAM_FILE
    if not path.is_file():
        return None
    histogram = read_json(path)
    if histogram.get("rows") != "last epoch":  # written by an older version: measured again by the next run
        return None
    edges, counts = np.array(histogram["bin_edges"]), np.array(histogram["counts"])
    _write_csv(folder / "fig4_7_histogram.csv", pd.DataFrame({"beta_low": edges[:-1], "beta_high": edges[1:],
                                                              "states": counts, "share": counts / counts.sum()}))
    fig, ax = plt.subplots(figsize=(5, 3.4))
    ax.bar(edges[:-1], counts / counts.sum(), width=np.diff(edges), align="edge", edgecolor="k")
    ax.axvline(histogram["mean"], color="C3", label=f"mean {histogram['mean']:.2f} (thesis: ~0.4)")
    ax.set_xlabel("beta(s, w_prev) on the last epoch's replay rows")
    ax.set_ylabel("share of states")
    ax.set_title(f"Learned beta at the end ({histogram['states']:,} states of the last epoch)", fontsize=10)
    ax.legend(fontsize=8)
    _save(fig, folder / "fig4_7_histogram.png")
    return histogram


# ---------------------------------------------------------------- tournament
def tournament_values(config: ExperimentConfig) -> tuple[dict[str, dict[str, float]], pd.DataFrame] | None:
    """play-games: arm -> {goals/concedes a match vs the baseline, goal difference, fault rate},
    and the head-to-head matrix (goals a match of the row arm against the column arm); None
    before any game is played."""
    from league.pool import BASELINE_ID
    from league.tournament import read_games

    rows = read_games(config.folder / "tournament" / "games.csv")
    if not rows:
        return None
    try:
        names = {path: arm.label for path, (arm, _) in ExperimentRun(config).agents().items()}
    except ExperimentError:
        return None
    names[BASELINE_ID] = BASELINE_ID
    labels = list(dict.fromkeys(names.values()))
    goals = pd.DataFrame(0.0, index=labels, columns=labels)
    matches = pd.DataFrame(0.0, index=labels, columns=labels)
    faults, episodes = dict.fromkeys(labels, 0.0), dict.fromkeys(labels, 0.0)
    for r in rows:
        home, away = names.get(r["home"]), names.get(r["away"])
        if home is None or away is None:  # an agent of an older run of these arms
            continue
        goals.loc[home, away] += int(r["goals_home"])
        goals.loc[away, home] += int(r["goals_away"])
        matches.loc[home, away] += 1
        matches.loc[away, home] += 1
        for who, side in ((home, "home"), (away, "away")):
            faults[who] += int(r[f"faults_{side}"])
            episodes[who] += int(r["episodes"])
    per_match = goals / matches.replace(0, np.nan)
    values = {}
    for arm in labels:
        if arm == BASELINE_ID:
            continue
        scored, conceded = per_match.loc[arm, BASELINE_ID], per_match.loc[BASELINE_ID, arm]
        values[arm] = {"goals_vs_baseline": scored, "concedes_vs_baseline": conceded,
                       "goal_difference_vs_baseline": scored - conceded,
                       "fault_rate": faults[arm] / episodes[arm] if episodes[arm] else float("nan")}
    return values, per_match


def _tournament_figures(config: ExperimentConfig, folder: Path, values: dict, per_match: pd.DataFrame) -> None:
    plt = _pyplot()

    arms = list(values)
    vs = pd.DataFrame({"agent": arms, "goals_vs_baseline": [values[a]["goals_vs_baseline"] for a in arms],
                       "concedes_vs_baseline": [values[a]["concedes_vs_baseline"] for a in arms],
                       "match_steps": config.match_steps, "match_seeds": config.match_seeds})
    _write_csv(folder / "fig4_11.csv", vs)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    x = np.arange(len(arms))
    ax.bar(x - 0.2, vs["goals_vs_baseline"], 0.4, label="goals")
    ax.bar(x + 0.2, vs["concedes_vs_baseline"], 0.4, label="concedes")
    ax.set_xticks(x, arms, rotation=25, ha="right")
    ax.set_ylabel(f"per match of {config.match_steps:,} steps")
    ax.set_title("Goals and concedes against the baseline (Fig. 4.11)")
    ax.legend()
    _save(fig, folder / "fig4_11.png")
    matrix = per_match.loc[arms, arms]
    _write_csv(folder / "fig4_12.csv", matrix.reset_index(names="agent"))
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    image = ax.imshow(matrix.to_numpy(dtype=float), cmap="Blues")
    for i in range(len(arms)):
        for j in range(len(arms)):
            if i != j:
                ax.text(j, i, f"{matrix.iloc[i, j]:.1f}:{matrix.iloc[j, i]:.1f}", ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(arms)), arms, rotation=30, ha="right")
    ax.set_yticks(range(len(arms)), arms)
    ax.set_title("Row agent's goals : column agent's, a match (Fig. 4.12)")
    fig.colorbar(image, ax=ax)
    _save(fig, folder / "fig4_12.png")
    rates = pd.DataFrame({"agent": arms, "fault_rate": [values[a]["fault_rate"] for a in arms]})
    _write_csv(folder / "fig4_13.csv", rates)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.bar(arms, rates["fault_rate"])
    ax.tick_params(axis="x", labelrotation=25)
    ax.set_ylabel("faults / episode")
    ax.set_title("Fault rates in the tournament (Fig. 4.13)")
    _save(fig, folder / "fig4_13.png")


def _tournament_ratings(config: ExperimentConfig) -> None:
    """The tournament's own ratings.csv, table.md and plots (`league.report`), agents by path."""
    from league.ratings import RatingsConfig
    from league.report import write_report as write_tournament_report
    from league.tournament import read_games

    out = config.folder / "tournament"
    write_tournament_report(read_games(out / "games.csv"), out, RatingsConfig())


# ---------------------------------------------------------------- claims
def check_claim(claim: Claim, values: dict[str, dict[str, float]], head_to_head: pd.DataFrame | None = None
                ) -> tuple[str, bool | None]:
    """(our numbers, whether the claim holds on them); None where they are missing."""
    text, holds = _check(claim, values, head_to_head)
    return text, None if holds is None else bool(holds)


def _check(claim: Claim, values: dict[str, dict[str, float]], head_to_head: pd.DataFrame | None):
    def value(arm: str) -> float:
        return values.get(arm, {}).get(claim.metric, float("nan"))

    def fmt(arms) -> str:
        return ", ".join(f"{a} {value(a):.3g}" for a in arms)

    kind = claim.kind
    if kind in ("beats", "group-beats"):
        if head_to_head is None:
            return "no games yet", None
        winners, losers = ((claim.arms[:1], claim.arms[1:]) if kind == "beats"
                           else (claim.arms[:claim.split], claim.arms[claim.split:]))
        pairs = [(w, l, head_to_head.loc[w, l], head_to_head.loc[l, w]) for w in winners for l in losers
                 if w in head_to_head.index and l in head_to_head.index]
        if len(pairs) < len(winners) * len(losers):
            return "not every pairing played", None
        text = "; ".join(f"{w} {g:.1f}:{c:.1f} {l}" for w, l, g, c in pairs)
        return text, all(g > c for _, _, g, c in pairs)
    if kind == "between":
        arms = claim.arms or tuple(values)
        numbers = [value(a) for a in arms]
        if not numbers or any(np.isnan(numbers)):
            return (fmt(arms) or "no runs yet"), None
        return fmt(arms), all(claim.low <= v <= claim.high for v in numbers)
    if kind in ("higher", "lower"):
        a, b = value(claim.arms[0]), value(claim.arms[1])
        if np.isnan(a) or np.isnan(b):
            return fmt(claim.arms[:2]), None
        return fmt(claim.arms[:2]), a > b if kind == "higher" else a < b
    if kind in ("highest", "lowest"):
        present = {arm: v[claim.metric] for arm, v in values.items() if not np.isnan(v.get(claim.metric, np.nan))}
        ranked = sorted(present, key=present.get, reverse=kind == "highest")
        text = ", ".join(f"{arm} {present[arm]:.3g}" for arm in ranked)
        if claim.arms[0] not in present or len(present) < 2:
            return text or "no runs yet", None
        others = [v for arm, v in present.items() if arm != claim.arms[0]]
        mine = present[claim.arms[0]]
        return text, mine > max(others) if kind == "highest" else mine < min(others)
    if kind in ("group-higher", "group-lower"):
        first, second = claim.arms[:claim.split], claim.arms[claim.split:]
        a, b = np.mean([value(x) for x in first]), np.mean([value(x) for x in second])
        if np.isnan(a) or np.isnan(b):
            return "not every arm measured", None
        return (f"mean of {', '.join(first)} {a:.3g}, of {', '.join(second)} {b:.3g}",
                a > b if kind == "group-higher" else a < b)
    if kind == "each-lower":
        first, second = claim.arms[:claim.split], claim.arms[claim.split:]
        numbers = [value(x) for x in claim.arms]
        if any(np.isnan(numbers)):
            return "not every arm measured", None
        return fmt(claim.arms), max(value(x) for x in first) < min(value(x) for x in second)
    raise ValueError(f"unknown claim kind {kind!r}")


def _settings(config: ExperimentConfig) -> pd.DataFrame:
    first = arm_league_config(config, config.experiment.arms[0], 0).to_json()
    rows = []
    for entry, thesis, where in THESIS_SETTINGS:
        value = first
        for part in where.split("."):
            value = value[part]
        if where == "curriculum.etas":
            value = len(value)
        elif isinstance(value, list):
            value = " ".join(str(v) for v in value)
        rows.append({"setting": entry, "thesis": thesis, "ours": value})
    return pd.DataFrame(rows)


def _summary(config: ExperimentConfig, table: pd.DataFrame, values: dict) -> pd.DataFrame:
    rows = []
    for arm in config.experiment.arms:
        runs = table[table["arm"] == arm.label] if not table.empty else table
        done = runs.groupby("seed")["epoch"].max() if not runs.empty else pd.Series(dtype=float)
        v = values.get(arm.label, {})
        rows.append({
            "arm": arm.label, "run": arm.key(config.low_level), "preset": arm.preset, "algo": arm.algo,
            "termination": ("none (SAC: beta 1)" if arm.algo == "sac" else
                            "learned" if arm.beta is None else f"beta {arm.beta:g}"),
            "low_level": "joint space" if arm.algo == "sac" else (arm.low_level or config.low_level),
            "seeds_done": int((done >= config.budget.epochs).sum()),
            "env_steps": int(runs.groupby("seed")["env_steps"].max().mean()) if not runs.empty else 0,
            "wall_min": round(float(runs.groupby("seed")["wall_s"].sum().mean()) / 60, 1) if not runs.empty else 0.0,
            **{k: v.get(k, float("nan")) for k in ("reward", "goals_cum", "concedes_cum", "faults_cum", "violations_cum",
                                                  "entropy", "beta", "curriculum_step", "eval_goal_difference",
                                                  "goals_vs_baseline", "concedes_vs_baseline", "fault_rate")
               if k in v or k in CURVE_METRICS},
        })
    return pd.DataFrame(rows)


def thesis_table(config: ExperimentConfig, summary: pd.DataFrame) -> pd.DataFrame | None:
    """The thesis's table of the experiment (Table 4.1, 4.5), its entries beside ours."""
    ours = summary.set_index("arm")
    if config.experiment.table == "table4_5":
        return pd.DataFrame([{
            "exp": i + 1, "thesis_beta": "updating beta" if arm.beta is None else arm.beta,
            "ours": ours.loc[arm.label, "termination"],
            **{k: ours.loc[arm.label, k] for k in ("reward", "goals_cum", "concedes_cum", "entropy", "beta")},
        } for i, arm in enumerate(config.experiment.arms)])
    if config.experiment.table == "table4_1":
        rows = []
        for arm in config.experiment.arms:
            league = arm_league_config(config, arm, 0)
            thesis = THESIS_TABLE_4_1[arm.preset]
            rows.append({
                "agent": arm.label, **{f"thesis_{k}": v for k, v in thesis.items()},
                "ours_curriculum": league.curriculum_config().kind.value != "none",
                "ours_self_learning": league.self_learning,
                "ours_opponents": ("updating" if league.self_learning else "fixed") + f" ({', '.join(league.fixed)})",
                # Ours pre-trains the SL agents (the pool joins after these epochs); the curriculum
                # runs from the first epoch, where the thesis's CL agents pre-train as origin.
                "ours_epochs": league.epochs,
                "ours_pool_joins_after_epoch": league.pretrain_epochs if league.self_learning else "",
                "ours_curriculum_from_epoch": 1 if league.curriculum_config().kind.value != "none" else "",
                **{k: ours.loc[arm.label].get(k, float("nan"))
                   for k in ("goals_vs_baseline", "concedes_vs_baseline", "fault_rate")},
            })
        return pd.DataFrame(rows)
    return None


def write_report(config: ExperimentConfig) -> Path:
    """Write every figure, table and the claims of `config`'s experiment into its folder."""
    exp: Experiment = config.experiment
    folder = config.folder
    folder.mkdir(parents=True, exist_ok=True)
    table = curves(config)
    values = final_values(table) if not table.empty else {}
    head_to_head = None
    written = []
    for figure in exp.figures:
        if figure.metrics[0] in CURVE_METRICS and not table.empty:
            _write_csv(folder / f"{figure.id}.csv", table[["arm", "seed", "epoch", "env_steps", *figure.metrics]])
            _plot_curves(table, figure, folder / f"{figure.id}.png")
            written.append(figure)
    histogram = _beta_histogram(config, folder) if exp.beta_histogram else None
    if histogram is not None:
        arm = exp.learned_beta_arm.label
        # Polarised: both ends hold states, so the smaller of the two tails is the measure.
        values.setdefault(arm, {}).update({"beta_final_mean": histogram["mean"],
                                           "beta_polarised": min(histogram["share_below_0.1"], histogram["share_above_0.9"])})
    if exp.tournament:
        measured = tournament_values(config)
        if measured is not None:
            games, head_to_head = measured
            for arm, v in games.items():
                values.setdefault(arm, {}).update(v)
            _tournament_figures(config, folder, games, head_to_head)
            _tournament_ratings(config)
            written += [f for f in exp.figures if f.metrics[0] in GAME_METRICS]
    claims = []
    for claim in exp.claims:
        ours, holds = check_claim(claim, values, head_to_head)
        claims.append({"thesis": claim.text, "metric": claim.metric, "ours": ours,
                       "holds": "n/a" if holds is None else ("yes" if holds else "no")})
    claims = pd.DataFrame(claims)
    _write_csv(folder / "claims.csv", claims)
    settings = _settings(config)
    _write_csv(folder / "settings.csv", settings)
    summary = _summary(config, table, values)
    _write_csv(folder / "summary.csv", summary)
    thesis = thesis_table(config, summary)
    if thesis is not None:
        _write_csv(folder / f"{exp.table}.csv", thesis)
    atomic_write_bytes(folder / "report.md",
                       _markdown(config, summary, claims, settings, written, histogram, thesis).encode())
    return folder


def _markdown(config: ExperimentConfig, summary: pd.DataFrame, claims: pd.DataFrame, settings: pd.DataFrame,
              figures: list[Figure], histogram: dict | None, thesis: pd.DataFrame | None) -> str:
    exp = config.experiment
    lines = [f"# {exp.name}: {exp.title}", "",
             f"Thesis: {exp.thesis}. Budget an arm: {config.budget.describe()}; training seeds {config.seeds}; "
             f"low level {config.low_level}."
             + (f" Tournament: {config.match_seeds} seeds x both sides, {config.match_steps:,} steps a game." if exp.tournament else ""),
             "", "## Arms", "", markdown_table(summary), "",
             "## The thesis's claims on our numbers", "", markdown_table(claims), ""]
    if thesis is not None:
        lines += [f"## {exp.table.replace('table', 'Table ').replace('_', '.')}: the thesis's and ours", "",
                  markdown_table(thesis), ""]
    for figure in figures:
        lines += [f"## {figure.id}: {figure.title}", "", f"![{figure.id}]({figure.id}.png)", "",
                  f"Data: [{figure.id}.csv]({figure.id}.csv)", ""]
    if histogram is not None:
        lines += ["## The learned beta at the end", "", "![beta histogram](fig4_7_histogram.png)", "",
                  f"{histogram['states']:,} states: mean {histogram['mean']:.3f}, median {histogram['median']:.3f}, "
                  f"{histogram['share_below_0.1']:.0%} below 0.1, {histogram['share_above_0.9']:.0%} above 0.9 (the "
                  f"last epoch's rows); over the whole replay ({histogram['states_whole_replay']:,} rows, the warm-up's "
                  f"random options among them) the mean is {histogram['mean_whole_replay']:.3f}.", ""]
    lines += ["## Settings: the thesis (Table 4.4, 4.1) and ours", "", markdown_table(settings), ""]
    return "\n".join(lines)


def report_folders(path: Path) -> list[Path]:
    """The experiment folders at `path`: itself, or every one below an `--out` folder."""
    path = Path(path)
    if (path / EXPERIMENT_FILE).is_file():
        return [path]
    found = sorted(p.parent for p in path.glob(f"*/{EXPERIMENT_FILE}"))
    if not found:
        raise ExperimentError(f"{path} holds no experiment ({EXPERIMENT_FILE} in it or in a folder below it)")
    return found


def report(path: Path) -> list[Path]:
    """`league experiment report DIR`: rewrite the report of every experiment at DIR."""
    written = []
    for folder in report_folders(path):
        try:
            config = ExperimentConfig.from_json(read_json(folder / EXPERIMENT_FILE))
        except (ValueError, TypeError) as exc:
            raise ExperimentError(f"{folder / EXPERIMENT_FILE} holds no valid experiment config ({exc})") from None
        from dataclasses import replace

        written.append(write_report(replace(config, out=folder.parent)))
    return written
