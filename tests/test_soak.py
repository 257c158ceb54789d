"""The league soak's 5-minute form (`benchmarks/league_soak.py`, -m slow): match workers
killed every ~40 s and the whole run once, then every finished epoch present once, the pool
and the last checkpoint intact, and no process of the run left behind."""

import json
import subprocess
import sys
from pathlib import Path

import psutil
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_a_five_minute_soak_loses_and_doubles_nothing(tmp_path):
    run = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "league_soak.py"), "--minutes", "5", "--kill-every", "0.7",
         "--sample-every", "10", "--settle", "2", "--run-dir", str(run), "--json", "--",
         "--steps-per-epoch", "400", "--workers", "2", "--warmup", "100", "--hidden", "32,32", "--batch-size", "32",
         "--pretrain-epochs", "1", "--eval-episodes", "1", "--epochs", "1000"],
        capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout)
    kinds = [f["kind"] for f in report["faults"]]
    assert kinds.count("whole run (SIGKILL)") == 1 and kinds.count("match worker (SIGKILL)") >= 3
    check = report["check"]
    assert check["epochs_once_in_order"] and check["lost"] == 0 and check["doubled"] == 0
    assert check["checkpointed_epoch"] >= len(check["epochs_logged"]) >= 3
    assert check["pool_snapshots"][-1] == check["checkpointed_epoch"]
    assert check["replay_rows"] > 0 and check["learner_steps"] >= report["epochs"][-1]["env_steps"]
    assert all(s["driver_rss_mib"] > 0 for s in report["samples"])
    leftovers = [p for p in psutil.process_iter(["cmdline"]) if str(run) in " ".join(p.info["cmdline"] or [])]
    assert leftovers == []
