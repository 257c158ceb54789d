"""Training curves of a run directory as one PNG (`league plot runs/X`)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd


def plot_run(run_dir: Path, out: Path | None = None, window: int = 20) -> Path:
    """Draw reward, success, goals/concedes/faults, hits and crossings, the options held,
    reward per term, entropy and alpha, beta and terminations, and the critic's loss and Q
    scale from `episodes.csv` and `epochs.csv`; returns the PNG's path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    episodes_path, epochs_path = run_dir / "episodes.csv", run_dir / "epochs.csv"
    if not episodes_path.is_file():
        raise FileNotFoundError(f"{run_dir} holds no episodes.csv: not a training run directory")
    episodes = pd.read_csv(episodes_path)
    epochs = pd.read_csv(epochs_path) if epochs_path.is_file() else pd.DataFrame()
    if episodes.empty:
        raise ValueError(f"{episodes_path} has no episodes yet")
    x = episodes["env_steps"]
    roll = lambda col: episodes[col].astype(float).rolling(window, min_periods=1).mean()  # noqa: E731
    fig, axes = plt.subplots(3, 3, figsize=(14, 11), constrained_layout=True)
    ax = axes[0, 0]
    ax.plot(x, episodes["reward"], ".", alpha=0.25, ms=3, label="episode")
    ax.plot(x, roll("reward"), label=f"mean of {window}")
    ax.set_title("reward per episode")
    ax.legend()
    ax = axes[0, 1]
    ax.plot(x, roll("success"), label=f"success (mean of {window})")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("task success rate")
    ax = axes[0, 2]
    ax.plot(x, episodes["goals"].cumsum(), label="goals")
    ax.plot(x, episodes["concedes"].cumsum(), label="concedes")
    ax.plot(x, episodes["faults"].cumsum(), label="faults")
    ax.set_title("cumulative goals, concedes, faults")
    ax.legend()
    ax = axes[1, 0]
    if not epochs.empty:
        ax.plot(epochs["env_steps"], epochs["entropy"], "o-", label="entropy")
        ax.plot(epochs["env_steps"], epochs["alpha"], "s-", label="alpha")
        ax.legend()
    ax.set_title("policy entropy and temperature (per epoch)")
    ax = axes[1, 1]
    ax.plot(x, roll("beta_mean"), label=f"mean beta (mean of {window})")
    ax.set_ylabel("beta")
    twin = ax.twinx()
    twin.plot(x, roll("terminations"), color="tab:orange", label="terminations / episode")
    twin.set_ylabel("terminations per episode")
    ax.set_title("termination")
    ax = axes[1, 2]
    if not epochs.empty:
        ax.plot(epochs["env_steps"], epochs["critic_loss"], "o-")
        ax.set_yscale("log")
        twin = ax.twinx()
        twin.plot(epochs["env_steps"], epochs["q_mean"], "s-", color="tab:orange")
        twin.set_ylabel("mean Q", color="tab:orange")
    ax.set_title("critic loss (log) and Q scale (per epoch)")
    ax = axes[2, 0]
    for col in ("hits", "crossings"):
        if col in episodes:
            ax.plot(x, roll(col), label=f"{col} / episode")
    ax.set_title(f"hits, crossings to the other half (mean of {window})")
    ax.legend()
    ax = axes[2, 1]
    if "option_x_mean" in episodes:
        for col, name in (("option_x_mean", "x"), ("option_y_mean", "y")):
            ax.plot(x, roll(col), label=f"mean option {name}")
        ax.plot(x, roll("option_spread"), label="spread (rms, m)")
        ax.legend()
    ax.set_title("options held (robot frame, m)")
    ax = axes[2, 2]
    if not epochs.empty:
        for col in [c for c in epochs.columns if c.startswith("reward_") and c != "reward_mean"]:
            if epochs[col].abs().sum() > 0:
                ax.plot(epochs["env_steps"], epochs[col], "o-", label=col.removeprefix("reward_"))
        ax.legend(fontsize=8)
    ax.set_title("reward per term, per episode (per epoch)")
    for a in axes.flat:
        a.set_xlabel("env steps")
    fig.suptitle(f"training run {run_dir.name}")
    out = Path(out) if out is not None else run_dir / "training.png"
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
