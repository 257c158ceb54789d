"""TensorBoard event files of a run, in `RUN_DIR/tensorboard/`: the series of its CSV logs
(`tensorboard --logdir runs` shows every run below `runs/`).

Each logged row's numbers become scalars at the row's `env_steps`, tagged `GROUP/column`
(`epoch/critic_loss`, `episode/reward`); the league's per-opponent cell becomes
`vs/OPPONENT/goals|concedes|faults|episodes`, and with a learned termination each epoch adds
the β(s, w) of its newest replay rows as a histogram and its polarisation (the smaller share
of the two tails, below 0.1 and above 0.9). A resumed run hides what the killed process wrote
after its checkpoint (TensorBoard's `purge_step`), as the CSV logs drop those rows.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

FOLDER = "tensorboard"

BETA_ROWS = 4096
"""The replay rows whose β an epoch's histogram takes (its newest, at most an epoch's)."""
POLAR_LOW, POLAR_HIGH = 0.1, 0.9
"""β below and above these counts as polarised (the thesis's histograms, Fig. 4.4)."""


def row_scalars(row: dict, group: str, skip: tuple[str, ...] = ("env_steps",)) -> dict[str, float]:
    """The finite numbers of a log row as `group/column` tags (strings, blanks and flags left
    out); the league's `per_opponent` cell as `vs/ID/...` tags."""
    from league.plot_league import per_opponent

    out = {}
    for key, value in row.items():
        if key in skip or isinstance(value, bool):
            continue
        if isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(value):
            out[f"{group}/{key}"] = float(value)
    for opponent, counts in per_opponent(row.get("per_opponent", "")).items():
        for key, value in counts.items():
            out[f"vs/{opponent}/{key}"] = float(value)
    return out


def beta_scalars(beta: np.ndarray) -> dict[str, float]:
    """Mean, median, the tails' shares and the polarisation of a set of β values."""
    below, above = float((beta < POLAR_LOW).mean()), float((beta > POLAR_HIGH).mean())
    return {"beta/mean": float(beta.mean()), "beta/median": float(np.median(beta)), "beta/share_below_0.1": below,
            "beta/share_above_0.9": above, "beta/polarised": min(below, above)}


def replay_beta(learner, rows: int) -> np.ndarray | None:
    """β(s, w) of the learner's newest `rows` replay rows (the states and held options its
    play visited last); None where β is fixed or the replay is empty."""
    import torch

    if getattr(learner.config, "fixed_beta", 0.0) is not None or len(learner.buffer) == 0:
        return None
    with torch.no_grad():
        batch = learner.buffer.newest(rows)
        return learner.beta(batch.obs, batch.option_prev).float().cpu().numpy()


class TensorBoardLog:
    """One run's event writer. `purge_step`: on resume, the first env step after the
    checkpoint (what an earlier process logged from there on is hidden)."""

    def __init__(self, run_dir: Path, purge_step: int | None = None) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self.folder = Path(run_dir) / FOLDER
        self._writer = SummaryWriter(str(self.folder), purge_step=purge_step, flush_secs=30)

    def row(self, row: dict, group: str, extra: dict[str, float] | None = None) -> None:
        step = int(row["env_steps"])
        for tag, value in {**row_scalars(row, group), **(extra or {})}.items():
            self._writer.add_scalar(tag, value, step)

    def beta(self, beta: np.ndarray | None, step: int) -> None:
        if beta is None or beta.size == 0:
            return
        self._writer.add_histogram("beta/histogram", beta, step, bins=np.linspace(0.0, 1.0, 21))
        for tag, value in beta_scalars(beta).items():
            self._writer.add_scalar(tag, value, step)

    def epoch(self, row: dict, learner, epoch_steps: int, extra: dict[str, float] | None = None) -> None:
        """An epoch's row, the β of its replay rows (the newest, at most `BETA_ROWS`), flushed."""
        self.row(row, "epoch", extra)
        self.beta(replay_beta(learner, min(BETA_ROWS, epoch_steps)), int(row["env_steps"]))
        self.flush()

    def flush(self) -> None:
        self._writer.flush()

    def close(self) -> None:
        self._writer.close()


def _accumulator(run_dir: Path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(Path(run_dir) / FOLDER), size_guidance={"scalars": 0, "histograms": 0})
    acc.Reload()
    return acc


def read_scalars(run_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """A run's scalars as TensorBoard shows them, {tag: [(env step, value), ...]} (what a
    resume purged left out), read with TensorBoard's own reader."""
    acc = _accumulator(run_dir)
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def read_histogram_steps(run_dir: Path, tag: str) -> list[int]:
    """The env steps at which a run holds histogram `tag`."""
    acc = _accumulator(run_dir)
    return [e.step for e in acc.Histograms(tag)] if tag in acc.Tags()["histograms"] else []
