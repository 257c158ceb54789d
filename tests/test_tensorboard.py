"""TensorBoard event files of a run (`league.tensorboard_log`): the numbers of each logged row,
read back with TensorBoard's own reader, equal to the CSV logs; a resumed run shows each step
once."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from league.tensorboard_log import beta_scalars, read_histogram_steps, read_scalars, row_scalars


def _csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_rows_numbers_become_tagged_scalars_and_the_rest_is_left_out():
    row = {"epoch": 3, "env_steps": 600, "critic_loss": 1.5, "alpha": np.float32(0.25), "eval_mode": "mode",
           "guard": "", "best_epoch": None, "q_mean": float("nan"), "flag": True,
           "per_opponent": "baseline 3 2:1 0f;snapshot-e0001 1 0:4 2f"}
    assert row_scalars(row, "epoch") == {
        "epoch/epoch": 3.0, "epoch/critic_loss": 1.5, "epoch/alpha": 0.25,
        "vs/baseline/episodes": 3.0, "vs/baseline/goals": 2.0, "vs/baseline/concedes": 1.0, "vs/baseline/faults": 0.0,
        "vs/snapshot-e0001/episodes": 1.0, "vs/snapshot-e0001/goals": 0.0, "vs/snapshot-e0001/concedes": 4.0,
        "vs/snapshot-e0001/faults": 2.0,
    }


def test_beta_polarisation_is_the_smaller_tail():
    values = beta_scalars(np.array([0.05, 0.5, 0.95, 0.99]))
    assert values["beta/mean"] == pytest.approx(0.6225)
    assert values["beta/median"] == pytest.approx(0.725)
    assert values["beta/share_below_0.1"] == 0.25 and values["beta/share_above_0.9"] == 0.5
    assert values["beta/polarised"] == 0.25


def test_league_train_writes_the_csv_series_and_a_resume_shows_each_step_once(tmp_path):
    from league.cli import main
    from league.tensorboard_log import TensorBoardLog

    run = tmp_path / "run"
    assert main(["train", "--task", "game", "--opponent", "hold", "--epoch-steps", "100", "--warmup", "200",
                 "--steps", "100", "--hidden", "32,32", "--batch-size", "32", "--run-dir", str(run),
                 "--no-progress"]) == 0  # one episode, one epoch
    checkpoint_steps = int(_csv(run / "epochs.csv")[-1]["env_steps"])
    # What a process killed after that checkpoint had logged: hidden once the run resumes.
    killed = TensorBoardLog(run)
    killed.row({"env_steps": checkpoint_steps + 50, "episodes": 99}, "epoch")
    killed.close()
    assert main(["train", "--resume", str(run), "--steps", str(checkpoint_steps + 1), "--no-progress"]) == 0
    scalars = read_scalars(run)
    epochs, episodes = _csv(run / "epochs.csv"), _csv(run / "episodes.csv")
    assert len(epochs) == 2
    for column in ("episodes", "goals", "updates", "critic_loss", "steps_per_s"):
        shown = scalars[f"epoch/{column}"]
        assert [step for step, _ in shown] == [int(r["env_steps"]) for r in epochs if r[column]]
        assert [v for _, v in shown] == pytest.approx([float(r[column]) for r in epochs if r[column]], rel=1e-5)
    assert [step for step, _ in scalars["episode/reward"]] == [int(r["env_steps"]) for r in episodes]
    assert read_histogram_steps(run, "beta/histogram") == [int(r["env_steps"]) for r in epochs]  # the learned termination's beta
    assert 0.0 <= min(v for _, v in scalars["beta/polarised"]) <= 0.5
