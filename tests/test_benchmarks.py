"""Every script in benchmarks/ runs, at a tiny size, and prints its figures.

A benchmark is run by hand and rarely: without this, one broke unseen (`learner_update.py`
stopped with a ValueError before timing anything). Speed is not asserted here — the figures
are the benchmarks' to print — only that each finishes and says what it measures, with
figures in its --json output. A new script without an entry in
`TINY` fails `test_every_benchmark_has_a_tiny_run`. The three that start Ray run with `-m slow`.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from envs.rendering import rendering_available

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = ROOT / "benchmarks"
HELPERS = {"league_epoch.py"}
"""Imported by other benchmarks, not run on its own."""

TINY: dict[str, list[str]] = {
    "baseline_act.py": ["--steps", "60", "--json"],
    "cnpb_vs_atacom.py": ["--steps", "60", "--json"],
    "controller_step.py": ["--steps", "100", "--json"],
    "env_throughput.py": ["--steps", "100", "--repeats", "1", "--json"],
    "league_throughput.py": ["--steps", "256", "--workers", "1", "--updates", "4", "--learner-threads", "1",
                             "--json"],
    "league_soak.py": ["--minutes", "1.5", "--kill-every", "0.4", "--whole-kill-at", "0.6", "--sample-every", "10",
                       "--json", "--", "--steps-per-epoch", "300", "--workers", "1", "--warmup", "100", "--hidden",
                       "32,32", "--batch-size", "32", "--pretrain-epochs", "1", "--eval-episodes", "1", "--epochs",
                       "1000"],
    "learner_roofline.py": ["--updates", "1", "--rounds", "1", "--warmup", "1", "--threads", "1", "--json"],
    "learner_update.py": ["--updates", "1", "--rounds", "1", "--warmup", "1", "--threads", "1", "--json"],
    "physics_fidelity.py": ["--profile", "challenge", "--json"],
    "rllib_vs_league.py": ["--steps", "256", "--workers", "1", "--learners", "sac", "--json"],
    "skills_low_level.py": ["--steps", "60", "--seeds", "0", "--json"],
    "termination_value.py": ["{run}", "--states", "16", "--reference", "50", "--json"],
    "video_recording.py": ["--steps", "30", "--size", "160x120", "--json"],
}
"""The arguments of each script's tiny run ({run}: a trained run's folder)."""

SLOW = {"league_throughput.py": 80, "rllib_vs_league.py": 210, "league_soak.py": 120}
"""Scripts whose tiny run still starts Ray and plays league epochs (seconds on 2 cores): behind
`-m slow` (league_soak.py's 5-minute form is tests/test_soak.py)."""


def _scripts() -> list[str]:
    return sorted(p.name for p in BENCHMARKS.glob("*.py") if p.name not in HELPERS)


def test_every_benchmark_has_a_tiny_run():
    assert _scripts() == sorted(TINY), "give each benchmark script a tiny run in TINY"


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory) -> Path:
    """A tiny TSAC run with a checkpoint, a replay buffer and a learned termination."""
    from league.cli import main

    run = tmp_path_factory.mktemp("bench") / "run"
    assert main(["train", "--task", "game", "--opponent", "hold", "--steps", "400", "--epoch-steps", "400",
                 "--warmup", "300", "--hidden", "32,32", "--batch-size", "32", "--run-dir", str(run),
                 "--no-progress"]) == 0
    return run


def _numbers(value) -> list[float]:
    if isinstance(value, dict):
        return [x for v in value.values() for x in _numbers(v)]
    if isinstance(value, list):
        return [x for v in value for x in _numbers(v)]
    return [float(value)] if isinstance(value, (int, float)) and not isinstance(value, bool) else []


@pytest.mark.parametrize("script", [pytest.param(s, marks=pytest.mark.slow) if s in SLOW else s for s in sorted(TINY)])
def test_benchmark_runs_at_a_tiny_size(script, request):
    if script == "video_recording.py" and not rendering_available():
        pytest.skip("no OpenGL context for MuJoCo's renderer here")
    args = TINY[script]
    if "{run}" in args:
        args = [str(request.getfixturevalue("trained_run")) if a == "{run}" else a for a in args]
    done = subprocess.run([sys.executable, str(BENCHMARKS / script), *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, f"{script} failed:\n{done.stderr[-3000:]}"
    result = json.loads(done.stdout[done.stdout.index("{"):])
    assert _numbers(result), f"{script} printed no figures: {done.stdout[:500]}"
