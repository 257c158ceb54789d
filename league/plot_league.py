"""Training curves of a league run as one PNG (`league plot RUN_DIR` on a league run).

From `epochs.csv` (`league.service.EPOCH_FIELDS`): goals and concedes per 10,000 env steps
against each opponent (the `per_opponent` column), the end-of-epoch evaluation (with the
guard: the goal difference against the baseline and the start, with intervals), faults and
hits, the termination and the options, and the learner's critic loss and Q scale.
"""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

_ENTRY = re.compile(r"^(?P<who>\S+) (?P<episodes>\d+) (?P<goals>\d+):(?P<concedes>\d+) (?P<faults>\d+)f$")


def per_opponent(cell) -> dict[str, dict[str, int]]:
    """`id episodes goals:concedes faultsf;...` -> {id: {episodes, goals, concedes, faults}}."""
    out: dict[str, dict[str, int]] = {}
    if not isinstance(cell, str) or not cell.strip():
        return out
    for part in cell.split(";"):
        match = _ENTRY.match(part.strip())
        if match is None:
            raise ValueError(f"epochs.csv: per_opponent entry {part!r} is not 'id episodes goals:concedes faultsf'")
        out[match["who"]] = {k: int(v) for k, v in match.groupdict().items() if k != "who"}
    return out


def _evaluation_panel(ax, epochs: pd.DataFrame, steps: pd.Series) -> None:
    """The end-of-epoch evaluation: goals and concedes, or, with the guard (`league.guard`),
    the goal difference per episode against the baseline and against the start, each with its
    interval, the rollbacks marked."""
    episodes = int(epochs["eval_episodes"].iloc[-1])
    guarded = "eval_diff" in epochs and epochs["eval_diff"].notna().any()
    if not guarded:
        ax.plot(steps, epochs["eval_goals"], "o-", label="goals")
        ax.plot(steps, epochs["eval_concedes"], "s-", label="concedes")
        ax.set_title(f"evaluation vs baseline ({episodes} episodes per epoch)")
        ax.legend()
        return
    for key, label, marker in (("eval_diff", "vs the baseline", "o"), ("vs_start", "vs the start (paired)", "s")):
        mean = epochs[key].astype(float)
        err = [mean - epochs[f"{key}_low"].astype(float), epochs[f"{key}_high"].astype(float) - mean]
        ax.errorbar(steps, mean, yerr=err, fmt=f"{marker}-", ms=4, capsize=3, label=label)
    rollback = epochs["guard"] == "rollback"
    if rollback.any():
        ax.plot(steps[rollback], epochs["eval_diff"][rollback].astype(float), "x", color="red", ms=10, mew=2,
                label="rolled back")
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_title(f"evaluation: goal difference per episode ({episodes}, same seeds)")
    ax.legend(fontsize=8)


def plot_league(run_dir: Path, out: Path | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    path = run_dir / "epochs.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} holds no epochs.csv: no epoch of this league has finished")
    epochs = pd.read_csv(path)
    if epochs.empty:
        raise ValueError(f"{path} has no epochs yet")
    steps = epochs["env_steps"].astype(float)
    epoch_steps = steps.diff().fillna(steps).clip(lower=1.0)
    rows = [per_opponent(c) for c in epochs["per_opponent"]]
    opponents = sorted({who for r in rows for who in r}, key=lambda w: (w.startswith("snapshot"), w))
    fixed = [w for w in opponents if not w.startswith("snapshot")]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5), constrained_layout=True)
    for ax, key, title in ((axes[0, 0], "goals", "goals per 10,000 env steps, by opponent"),
                           (axes[0, 1], "concedes", "concedes per 10,000 env steps, by opponent")):
        for who in fixed:
            per_10k = [1e4 * r.get(who, {}).get(key, 0) / n for r, n in zip(rows, epoch_steps)]
            ax.plot(steps, per_10k, "o-", ms=3, label=who)
        snap = [1e4 * sum(v[key] for w, v in r.items() if w.startswith("snapshot")) / n for r, n in zip(rows, epoch_steps)]
        if any(snap):
            ax.plot(steps, snap, "o--", ms=3, label="pool snapshots")
        ax.set_title(title)
        ax.set_xlabel("env steps")
        ax.legend(fontsize=8)
    _evaluation_panel(axes[0, 2], epochs, steps)
    ax = axes[1, 0]
    ax.plot(steps, 1e4 * epochs["faults"] / epoch_steps, "o-", label="faults")
    ax.plot(steps, 1e4 * epochs["hits"] / epoch_steps, "s-", label="hits")
    ax.plot(steps, 1e4 * epochs["crossings"] / epoch_steps, "^-", label="crossings")
    ax.set_title("per 10,000 env steps")
    ax.legend()
    ax = axes[1, 1]
    ax.plot(steps, epochs["beta_mean"], "o-", label="mean beta")
    ax.plot(steps, epochs["option_spread"], "s-", label="option spread (m)")
    ax.set_title("termination and options")
    ax.legend()
    ax = axes[1, 2]
    ax.plot(steps, epochs["critic_loss"], "o-", label="critic loss")
    ax.set_ylabel("critic loss")
    twin = ax.twinx()
    twin.plot(steps, epochs["q_mean"], "s-", color="tab:orange", label="mean Q")
    twin.set_ylabel("mean Q")
    ax.set_title("critic")
    for a in axes.flat:
        a.grid(alpha=0.3)
    out = Path(out) if out is not None else run_dir / "training.png"
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
