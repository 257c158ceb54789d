"""Tournament outputs from games.csv: ratings.csv, table.md and PNG plots (thesis Figs. 4.11-4.13)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from league.ratings import (
    GameRecord,
    RatingsConfig,
    bootstrap_intervals,
    bradley_terry,
    fault_rates,
    goal_matrix,
    likelihood_of_superiority,
    sequential_elo,
)


def records(rows: list[dict]) -> list[GameRecord]:
    return [
        GameRecord(r["home"], r["away"], int(r["goals_home"]), int(r["goals_away"]), int(r["episodes"]),
                   int(r["faults_home"]), int(r["faults_away"]))
        for r in rows
    ]


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    tmp.replace(path)


def ratings_table(games: list[GameRecord], config: RatingsConfig) -> pd.DataFrame:
    fit = bradley_terry(games, config)
    low, high = bootstrap_intervals(games, config)
    elo = sequential_elo(games, config)
    faults = fault_rates(games, fit.agents)
    table = pd.DataFrame({
        "agent": fit.agents,
        "rating": np.round(fit.ratings, 1),
        "ci_low": np.round(low, 1),
        "ci_high": np.round(high, 1),
        "elo_sequential": [round(elo[a], 1) for a in fit.agents],
        "fault_rate": [round(faults[a], 4) for a in fit.agents],
    })
    return table.sort_values("rating", ascending=False).reset_index(drop=True)


def label(name: str) -> str:
    """A short display name: RUN/snapshot-eNNNN for a pool snapshot path, the folder name for
    another checkpoint path, the name itself for a built-in agent (files keep full names)."""
    if "/" not in name:
        return name
    path = Path(name)
    return f"{path.parent.parent.name}/{path.name}" if path.parent.name == "pool" else path.name


def write_report(rows: list[dict], out: Path, config: RatingsConfig, acting: str = "mean") -> pd.DataFrame:
    """`acting`: the `ActingMode` the learned agents played in (stated in table.md)."""
    games = records(rows)
    table = ratings_table(games, config)
    _atomic_write(out / "ratings.csv", table.to_csv(index=False))
    agents = list(table["agent"])
    wins = goal_matrix(games, agents)
    _atomic_write(out / "table.md", _markdown(table, wins, agents, config, acting))
    _plots(table, wins, agents, out, config)
    return table


def _markdown(table: pd.DataFrame, wins: np.ndarray, agents: list[str], config: RatingsConfig, acting: str) -> str:
    lines = ["# Round-robin table", "",
             "Goals for:against of the row agent against the column agent, all games and sides.", "",
             "| agent | " + " | ".join(label(a) for a in agents) + " | rating (95% CI) | fault rate |",
             "|---|" + "---|" * (len(agents) + 2)]
    for i, a in enumerate(agents):
        row = table.iloc[i]
        cells = ["—" if i == j else f"{int(wins[i, j])}:{int(wins[j, i])}" for j in range(len(agents))]
        lines.append(f"| {label(a)} | " + " | ".join(cells) +
                     f" | {row.rating:.0f} ({row.ci_low:.0f}–{row.ci_high:.0f}) | {row.fault_rate:.3f} |")
    lines += ["", f"Ratings: Bradley–Terry on goals, Elo scale, {config.anchor} = {config.anchor_rating:.0f}; "
              f"intervals from {config.bootstrap_samples} bootstrap resamples of the games. "
              f"Learned agents acted in mode {acting!r} (league tournament --acting)."]
    return "\n".join(lines) + "\n"


def _plots(table: pd.DataFrame, wins: np.ndarray, agents: list[str], out: Path, config: RatingsConfig) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def save(fig, name):
        tmp = out / f".{name}.tmp.png"
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
        plt.close(fig)
        tmp.replace(out / name)

    anchor = agents.index(config.anchor) if config.anchor in agents else None
    if anchor is not None:
        others = [i for i in range(len(agents)) if i != anchor]
        fig, ax = plt.subplots(figsize=(6, 3.5))
        x = np.arange(len(others))
        ax.bar(x - 0.2, [wins[i, anchor] for i in others], 0.4, label="goals")
        ax.bar(x + 0.2, [wins[anchor, i] for i in others], 0.4, label="losses (conceded)")
        ax.set_xticks(x, [label(agents[i]) for i in others], rotation=25, ha="right")
        ax.set_title(f"Goals and losses against {config.anchor}")
        ax.legend()
        save(fig, "goals_vs_baseline.png")
    fig, ax = plt.subplots(figsize=(5, 4))
    los = likelihood_of_superiority(wins)
    image = ax.imshow(los, vmin=0, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(len(agents)), [label(a) for a in agents], rotation=30, ha="right")
    ax.set_yticks(range(len(agents)), [label(a) for a in agents])
    ax.set_title("Likelihood of superiority (row over column)")
    fig.colorbar(image, ax=ax)
    save(fig, "superiority_matrix.png")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.bar([label(a) for a in table["agent"]], table["fault_rate"])
    ax.tick_params(axis="x", labelrotation=25)
    ax.set_ylabel("faults / episode")
    ax.set_title("Fault rates")
    save(fig, "fault_rates.png")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    yerr = np.vstack([table["rating"] - table["ci_low"], table["ci_high"] - table["rating"]]).clip(min=0)
    ax.errorbar([label(a) for a in table["agent"]], table["rating"], yerr=yerr, fmt="o", capsize=4)
    ax.tick_params(axis="x", labelrotation=25)
    ax.set_ylabel("rating (Elo scale)")
    ax.set_title("Bradley–Terry ratings with 95% intervals")
    save(fig, "ratings.png")
