"""The league service: pool, curricula, workers on a real (two-node) Ray, crash safety, CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from checkpoints.files import sha256_file
from agents.tsac import TerminalValue, TsacConfig, TsacLearner
from envs.rewards import RewardConfig
from league.cli import main
from league.curriculum import Curriculum, CurriculumConfig, CurriculumKind
from league.pool import OpponentPool, PoolError, Sampling, WinBy, episode_score, pfsp_weight, sampling_probabilities
from league.service import League, LeagueConfig
from league.tensorboard_log import read_scalars

TINY = TsacConfig(hidden=(32, 32), batch_size=32, buffer_size=20_000, critic_warmup=200, actor_warmup=200,
                  termination_warmup=200, mc_samples=8)


def tiny_league(run_dir: Path, **kw) -> LeagueConfig:
    settings = dict(run_dir=run_dir, pool_size=4, preset="sl-origin", epochs=2, steps_per_epoch=500, workers=2,
                    pretrain_epochs=1, eval_episodes=1, learner=TINY, horizon=300, publish_every=100)
    settings.update(kw)
    return LeagueConfig(**settings)


# ---------------------------------------------------------------------- pool
def _write_weights(folder: Path) -> str:
    from agents.tsac.policy import save_policy

    learner = TsacLearner(TINY)
    return save_policy(folder, TINY, learner.policy_tensors())


def test_pool_eviction_keeps_the_baseline_and_the_newest_snapshots(tmp_path):
    pool = OpponentPool.create(tmp_path / "pool", pool_size=2)
    for epoch in range(1, 5):
        state, evicted = pool.with_snapshot(epoch, _write_weights)
        pool.commit(state)
        assert [e.id for e in evicted] == ([] if epoch <= 2 else [f"snapshot-e{epoch - 2:04d}"])
    ids = [e.id for e in pool.entries]
    assert ids == ["baseline", "snapshot-e0003", "snapshot-e0004"]
    assert sorted(p.name for p in (tmp_path / "pool").glob("snapshot-e*")) == ["snapshot-e0003", "snapshot-e0004"]
    assert pool.entry("snapshot-e0004").parent == "snapshot-e0003"
    reloaded = OpponentPool.load(tmp_path / "pool")
    assert reloaded.entries == pool.entries
    for e in reloaded.snapshots():
        assert sha256_file(tmp_path / "pool" / e.path / "policy.safetensors") == e.sha256


def test_pfsp_weights_equal_hand_computed_values(tmp_path):
    assert pfsp_weight(0.25, Sampling.PFSP_HARD) == pytest.approx(0.5625)
    assert pfsp_weight(0.25, Sampling.PFSP_VAR) == pytest.approx(0.1875)
    rates = [0.2, 0.5, 0.9]
    hard = np.array([0.64, 0.25, 0.01])
    np.testing.assert_allclose(sampling_probabilities(rates, Sampling.PFSP_HARD), hard / hard.sum())
    var = np.array([0.16, 0.25, 0.09])
    np.testing.assert_allclose(sampling_probabilities(rates, Sampling.PFSP_VAR), var / var.sum())
    np.testing.assert_allclose(sampling_probabilities(rates, Sampling.UNIFORM), [1 / 3] * 3)
    # The decayed win-rate table feeds them: 2 wins then a loss with decay 0.5.
    pool = OpponentPool.create(tmp_path / "pool", pool_size=4)
    for score in (1.0, 1.0, 0.0):
        pool.record("baseline", score, decay=0.5)
    wr = pool.state.win_rates["baseline"]
    # wins 1 -> 0.5 * 1 + 1 = 1.5 -> 0.5 * 1.5 + 0 = 0.75; games 1 -> 1.5 -> 1.75
    assert (wr.wins, wr.games) == (0.75, 1.75)
    assert pool.win_rate("baseline") == pytest.approx(0.75 / 1.75)


def test_permanent_opponents_keep_their_floor_of_the_draw(tmp_path):
    # floors (0.1, 0.1, 0): 0.8 of the draw left to PFSP-hard's (0.64, 0.25, 0.01) / 0.9
    hard = np.array([0.64, 0.25, 0.01]) / 0.9
    np.testing.assert_allclose(sampling_probabilities([0.2, 0.5, 0.9], Sampling.PFSP_HARD, [0.1, 0.1, 0.0]),
                               np.array([0.1, 0.1, 0.0]) + 0.8 * hard)
    with pytest.raises(ValueError, match="at most 1"):
        sampling_probabilities([0.2, 0.5], Sampling.PFSP_HARD, [0.6, 0.6])
    # In a pool: hold, always beaten, has PFSP-hard weight 0; with the floor it is still drawn
    # 0.1 of the time, and a snapshot has no floor.
    pool = OpponentPool.create(tmp_path / "pool", pool_size=4, fixed=("baseline", "hold"))
    pool.commit(pool.with_snapshot(1, _write_weights)[0])
    for _ in range(50):
        pool.record("hold", 1.0, decay=0.99)
    plain = pool.probabilities(Sampling.PFSP_HARD)
    floored = pool.probabilities(Sampling.PFSP_HARD, permanent_share=0.1)
    assert plain[1] == 0.0 and floored[1] == pytest.approx(0.1)
    np.testing.assert_allclose(floored, [0.1, 0.1, 0.0] + 0.8 * plain)
    rng = np.random.default_rng(0)
    drawn = [pool.sample(rng, Sampling.PFSP_HARD, permanent_share=0.1).id for _ in range(2000)]
    assert drawn.count("hold") / 2000 == pytest.approx(0.1, abs=0.025)
    assert _parsed_league_config().permanent_share == 0.0
    assert _parsed_league_config("--permanent-share", "0.1").permanent_share == 0.1
    legacy = _parsed_league_config().to_json()
    del legacy["permanent_share"]
    assert LeagueConfig.from_json(legacy).permanent_share == 0.0  # a run from before the floor


def test_episode_scores_by_result_and_by_goals():
    """(goals, concedes, faults, opponent's faults) -> score under each `WinBy`."""
    cases = {  # result, goals
        (1, 0, 0, 0): (1.0, 1.0),
        (0, 1, 0, 0): (0.0, 0.0),
        (0, 0, 0, 0): (0.5, 0.0),  # a 0:0 draw: half a win, or not beaten
        (0, 0, 0, 1): (1.0, 0.0),  # hold faulted: a win, or not beaten
        (0, 0, 1, 0): (0.0, 0.0),
        (1, 1, 0, 0): (0.5, 0.0),
    }
    for (goals, concedes, faults, opponent_faults), expected in cases.items():
        got = tuple(episode_score(goals, concedes, faults, opponent_faults, w) for w in (WinBy.RESULT, WinBy.GOALS))
        assert got == expected, (goals, concedes, faults, opponent_faults)
    assert _parsed_league_config().win_by is WinBy.RESULT
    assert _parsed_league_config("--win-by", "goals").win_by is WinBy.GOALS
    assert LeagueConfig.from_json(_parsed_league_config("--win-by", "goals").to_json()).win_by is WinBy.GOALS


def test_pseudo_games_keep_one_lucky_episode_from_fading_an_opponent(tmp_path):
    pool = OpponentPool.create(tmp_path / "pool", pool_size=4, fixed=("baseline", "baseline-weak"))
    pool.record("baseline-weak", 1.0, decay=0.99)  # a 0:0 it lost on its own fault
    for _ in range(20):
        pool.record("baseline", 0.0, decay=0.99)
    # Raw: P = 1, PFSP-hard weight 0, never drawn again.
    assert pool.win_rate("baseline-weak") == 1.0
    assert pool.probabilities(Sampling.PFSP_HARD)[1] == 0.0
    # Two pseudo-games at 0.5: P = (1 + 1) / (1 + 2), weight (1/3)^2; against the baseline,
    # games = sum of 0.99^k, k < 20, wins 0: P = 1 / (games + 2).
    games = sum(0.99**k for k in range(20))
    assert pool.win_rate("baseline-weak", prior_games=2.0) == pytest.approx(2 / 3)
    assert pool.win_rate("baseline", prior_games=2.0) == pytest.approx(1 / (games + 2))
    weights = np.array([(1 - 1 / (games + 2)) ** 2, 1 / 9])
    np.testing.assert_allclose(pool.probabilities(Sampling.PFSP_HARD, prior_games=2.0), weights / weights.sum())
    assert pool.win_rate("hold", prior_games=2.0) == 0.5  # not met yet
    # The default is 2; a run from before the setting resumes with the raw rate.
    assert _parsed_league_config().win_rate_prior_games == 2.0
    assert _parsed_league_config("--win-rate-prior", "0").win_rate_prior_games == 0.0
    legacy = _parsed_league_config().to_json()
    del legacy["win_rate_prior_games"]
    assert LeagueConfig.from_json(legacy).win_rate_prior_games == 0.0


def test_the_progress_bars_total_grows_by_each_epochs_overshoot():
    from league.cli import expected_total_steps

    # 3 epochs of 10,000: at the start; 2,000 into epoch 1; epoch 1 ended at 10,307;
    # 500 steps into the last epoch's overshoot.
    assert expected_total_steps(0, 0, 0, 3, 10_000) == 30_000
    assert expected_total_steps(2_000, 2_000, 0, 3, 10_000) == 30_000
    assert expected_total_steps(10_307, 0, 1, 3, 10_000) == 30_307
    assert expected_total_steps(30_807, 10_500, 2, 3, 10_000) == 30_807
    # A finished run (epochs done = epochs) is its steps.
    assert expected_total_steps(31_000, 0, 3, 3, 10_000) == 31_000


def test_pool_sampling_is_reproducible_under_a_seed(tmp_path):
    pool = OpponentPool.create(tmp_path / "pool", pool_size=4)
    for epoch in (1, 2, 3):
        pool.commit(pool.with_snapshot(epoch, _write_weights)[0])
    pool.record("snapshot-e0002", 1.0, 0.9)
    draws = [[pool.sample(np.random.default_rng(7), Sampling.PFSP_HARD).id for _ in range(1)] for _ in range(3)]
    assert draws[0] == draws[1] == draws[2]
    a = [pool.sample(rng, Sampling.UNIFORM).id for rng in [np.random.default_rng(3)] for _ in range(50)]
    b = [pool.sample(rng, Sampling.UNIFORM).id for rng in [np.random.default_rng(3)] for _ in range(50)]
    assert a == b and len(set(a)) == 4


def test_corrupted_or_missing_manifest_is_a_pool_error(tmp_path):
    with pytest.raises(PoolError, match="no pool manifest"):
        OpponentPool.load(tmp_path / "nowhere")
    pool = OpponentPool.create(tmp_path / "pool", pool_size=2)
    pool.commit(pool.with_snapshot(1, _write_weights)[0])
    weights = tmp_path / "pool" / "snapshot-e0001" / "policy.safetensors"
    weights.write_bytes(weights.read_bytes()[:-10])
    with pytest.raises(PoolError, match="sha256"):
        OpponentPool.load(tmp_path / "pool")
    (tmp_path / "pool" / "manifest.json").write_text('{"entries": [')
    with pytest.raises(PoolError, match="manifest.json"):
        OpponentPool.load(tmp_path / "pool")


# ---------------------------------------------------------------------- curricula
@pytest.mark.parametrize("kind", [CurriculumKind.LINE, CurriculumKind.REWARD])
def test_curriculum_advances_exactly_when_the_threshold_is_crossed(kind):
    cur = Curriculum(CurriculumConfig(kind=kind, window=10, threshold=0.7))
    first = cur.reward_config()
    # 7 of 10 is not above 0.7: no step.
    for crossed in [False] * 3 + [True] * 7:
        assert not cur.record(crossed)
    assert cur.step == 0
    # The window slides: the 11th result (a crossing) drops the first miss: 8 of 10 > 0.7.
    assert cur.record(True)
    assert cur.step == 1 and cur.success_rate() == 0.0
    second = cur.reward_config()
    if kind is CurriculumKind.LINE:
        assert (first.line_x_robot, second.line_x_robot) == (1.81, 1.96)
        assert first.line_crossing == second.line_crossing == 30.0
    else:
        assert first.hit == pytest.approx(9.0) and second.hit == pytest.approx(7.0)
        assert first.line_crossing == pytest.approx(3.0) and second.line_crossing == pytest.approx(9.0)
    for _ in range(100):  # it stops at the last step
        cur.record(True)
    assert cur.step == cur.last_step == 4
    restored = Curriculum(cur.config, cur.state())
    assert restored.step == 4 and restored.reward_config() == cur.reward_config()


# ---------------------------------------------------------------------- the league on Ray
def test_two_epoch_league_on_ray_fills_the_pool_and_learns(ray_cluster, tmp_path):
    config = tiny_league(tmp_path / "run")
    league = League(config)
    before = {k: v.clone() for k, v in league.learner.policy_tensors().items()}
    rows = league.run()
    assert [int(r["epoch"]) for r in rows] == [1, 2]
    pool = OpponentPool.load(tmp_path / "run" / "pool")  # verifies every sha256
    assert [e.id for e in pool.entries] == ["baseline", "snapshot-e0001", "snapshot-e0002"]
    manifest = json.loads((tmp_path / "run" / "pool" / "manifest.json").read_text())
    for e in manifest["entries"][1:]:
        assert sha256_file(tmp_path / "run" / "pool" / e["path"] / "policy.safetensors") == e["sha256"]
    after = league.learner.policy_tensors()
    assert any(not torch.equal(before[k], after[k]) for k in before)
    assert int(rows[-1]["updates"]) > 0 and all(int(r["violations"]) == 0 for r in rows)
    for r in rows:  # the per-opponent counts add up to the epoch's
        parts = [p.split() for p in r["per_opponent"].split(";")]
        assert sum(int(n) for _, n, _, _ in parts) == int(r["episodes"])
        assert sum(int(gc.split(":")[0]) for _, _, gc, _ in parts) == int(r["goals"])
        assert sum(int(gc.split(":")[1]) for _, _, gc, _ in parts) == int(r["concedes"])
        assert sum(int(f.rstrip("f")) for _, _, _, f in parts) == int(r["faults"])


def test_workers_are_placed_on_both_nodes(ray_cluster):
    import ray

    from agents.tsac.learner import config_to_json
    from league.workers import RayExecutor

    executor = RayExecutor(2, config_to_json(TINY), 300, run_name="placement", cpus=1)
    try:
        nodes = {ray.get(actor.node_id.remote()) for actor in executor.actors}
        assert len(nodes) == 2
    finally:
        executor.shutdown()


def test_a_killed_worker_is_restarted_and_the_epoch_completes(ray_cluster, tmp_path):
    import ray

    config = tiny_league(tmp_path / "run", epochs=1, steps_per_epoch=900)
    league = League(config)
    killed = []

    def progress(lg) -> None:
        # The worker that just returned has its next call in flight (sent before the learner
        # consumed the result): kill it mid-call; Ray restarts it.
        # (Again, up to max_restarts times, in the rare case the call had already finished.)
        if lg.totals.s["lost_calls"] == 0 and len(killed) < 3 and lg.last_worker in lg.executor.in_flight():
            killed.append(lg.last_worker)
            ray.kill(lg.executor.actors[lg.last_worker], no_restart=False)

    rows = league.run(progress)
    assert killed and len(rows) == 1
    # Each kill lands in a call (lost) or, when the worker had just finished it, between calls
    # (nothing lost); either way Ray restarts the worker and the epoch completes.
    assert 0 <= int(rows[0]["lost_calls"]) <= len(killed)
    assert int(rows[0]["env_steps"]) >= 900
    OpponentPool.load(tmp_path / "run" / "pool")


@pytest.mark.slow  # four restarts of a worker: ~2.5 minutes
def test_a_worker_killed_more_often_than_any_restart_bound_plays_on(ray_cluster, tmp_path):
    import ray

    # Four kills of one worker: with Ray's restarts bounded at 3 (the old default) the fourth left
    # it dead for good and the driver resubmitting to it in a busy loop (found by the 2-hour soak).
    config = tiny_league(tmp_path / "run", epochs=1, steps_per_epoch=1500, workers=1)
    league = League(config)
    kills = []

    def progress(lg) -> None:
        if len(kills) < 4 and lg.executor.in_flight():
            kills.append(int(lg.totals.s["lost_calls"]))
            ray.kill(lg.executor.actors[0], no_restart=False)

    rows = league.run(progress)
    assert len(kills) == 4 and len(rows) == 1 and int(rows[0]["env_steps"]) >= 1500


def test_a_lost_call_waits_for_its_worker_and_one_gone_for_good_is_a_clear_error(ray_cluster):
    import ray

    from agents.tsac.learner import config_to_json
    from league.workers import OpponentSpec, RayExecutor, WorkerError

    executor = RayExecutor(1, config_to_json(TINY), 300, run_name="dead", cpus=1)
    call = dict(plan=[(OpponentSpec("hold"), 0)] * 3, reward=RewardConfig(), version=0)  # ~1 s of play
    try:
        executor.submit(0, **call)
        time.sleep(0.3)
        ray.kill(executor.actors[0], no_restart=False)  # mid-call; Ray restarts it
        assert executor.wait_one() == (0, None)  # lost, and returned once the worker answers again
        executor.submit(0, **call)
        assert executor.wait_one()[1] is not None  # the restarted worker plays the next call
        ray.kill(executor.actors[0], no_restart=True)  # gone for good: one clear error, no busy loop
        executor.submit(0, **call)
        with pytest.raises(WorkerError, match="match worker 0 is gone"):
            executor.wait_one()
        assert executor.failures == 2
    finally:
        executor.shutdown()


# ---------------------------------------------------------------------- crash safety (driver SIGKILL)
def _start_cmd(run: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "league.cli", "start", "--preset", "sl-origin", "--local", "--run-dir", str(run), "--epochs", "2",
            "--steps-per-epoch", "600", "--workers", "1", "--warmup", "200", "--hidden", "32,32", "--batch-size", "32",
            "--pretrain-epochs", "1", "--eval-episodes", "1", *extra]


def test_sigkill_in_epoch_two_then_resume_loses_and_duplicates_nothing(tmp_path):
    run = tmp_path / "run"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(_start_cmd(run), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)
    deadline = time.time() + 300
    while not (run / "checkpoints" / "ckpt-e0001").is_dir():
        assert proc.poll() is None, proc.stdout.read().decode()
        assert time.time() < deadline
        time.sleep(0.2)
    time.sleep(1.5)  # into epoch 2 (its first calls are running)
    assert proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (run / "checkpoints" / "latest").read_text().strip() == "ckpt-e0001"
    result = subprocess.run(_start_cmd(run, "--resume"), capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    lines = (run / "epochs.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in lines[1:]] == ["1", "2"]
    # TensorBoard shows each epoch once, at the env steps its row logged (whatever the killed
    # process wrote after its checkpoint is hidden by the resumed one).
    steps = [int(line.split(",")[1]) for line in lines[1:]]
    scalars = read_scalars(run)
    assert [step for step, _ in scalars["epoch/episodes"]] == steps
    assert [step for step, _ in scalars["vs/baseline/win_probability"]] == steps
    pool = OpponentPool.load(run / "pool")
    assert [e.id for e in pool.entries] == ["baseline", "snapshot-e0001", "snapshot-e0002"]
    assert (run / "checkpoints" / "latest").read_text().strip() == "ckpt-e0002"


# ---------------------------------------------------------------------- CLI bad input
def _tree(path: Path) -> list:
    return sorted((str(p.relative_to(path)), p.stat().st_mtime_ns) for p in path.rglob("*")) if path.exists() else []


@pytest.mark.parametrize("args, message", [
    (["--preset", "champion"], "invalid choice"),
    (["--pool-size", "0"], "positive integer"),
    (["--workers", "-2"], "positive integer"),
    (["--fault-reward", "5"], "penalty"),
    (["--fault-reward", "nan"], "penalty"),
    (["--alpha-lr", "0"], "learning rate"),
    (["--n-step", "-1"], "positive integer"),
    (["--terminal-value", "serve"], "invalid choice"),
    (["--win-rate-prior", "-1"], "pseudo-games"),
    (["--win-rate-prior", "nan"], "pseudo-games"),
    (["--permanent-share", "1.5"], "a share in [0, 1]"),
])
def test_start_rejects_bad_flags(args, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["start", "--run-dir", str(tmp_path / "x"), *args])
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_start_bad_fixed_opponents_are_one_line_errors(tmp_path, capsys):
    assert main(["start", "--local", "--run-dir", str(tmp_path / "x"), "--fixed", "baseline,nobody"]) == 2
    err = capsys.readouterr().err
    assert "unknown agent 'nobody'" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_start_bad_resume_and_address_are_one_line_errors(tmp_path, capsys):
    assert main(["start", "--resume", "--run-dir", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert "no league.json" in err and len(err.strip().splitlines()) == 1
    start = time.time()
    assert main(["start", "--address", "127.0.0.1:1", "--run-dir", str(tmp_path / "y")]) == 2
    assert "no Ray cluster answers" in capsys.readouterr().err and time.time() - start < 10
    assert not (tmp_path / "y").exists()


def test_resume_with_missing_or_corrupted_manifest_changes_nothing(tmp_path, capsys):
    run = tmp_path / "run"
    config = tiny_league(run, epochs=1, workers=1, local=True)
    League(config, log=lambda *_: None).run()
    checkpoint = run / "checkpoints" / "ckpt-e0001" / "league.json"
    state = json.loads(checkpoint.read_text())
    # A corrupted snapshot named by the checkpoint's pool: resume refuses, nothing is touched.
    weights = run / "pool" / "snapshot-e0001" / "policy.safetensors"
    weights.write_bytes(b"garbage")
    before = _tree(run)
    assert main(["start", "--resume", "--local", "--run-dir", str(run)]) == 2
    assert "sha256" in capsys.readouterr().err
    assert _tree(run) == before
    # A missing manifest: status and pool list say so.
    (run / "pool" / "manifest.json").unlink()
    assert main(["pool", "list", "--run-dir", str(run)]) == 2
    assert "no pool manifest" in capsys.readouterr().err
    assert main(["status", "--run-dir", str(run)]) == 2
    assert "no pool manifest" in capsys.readouterr().err
    # A corrupted checkpoint state: one line, nothing changed.
    checkpoint.write_text(json.dumps({**state, "pool": {"entries": "bad"}}))
    before = _tree(run)
    assert main(["start", "--resume", "--local", "--run-dir", str(run)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert _tree(run) == before


def test_status_and_pool_list_print_the_run(tmp_path, capsys):
    run = tmp_path / "run"
    League(tiny_league(run, epochs=1, workers=1, local=True, preset="cl-line"), log=lambda *_: None).run()
    assert main(["pool", "list", "--run-dir", str(run)]) == 0
    out = capsys.readouterr().out
    assert "baseline" in out and "snapshot-e0001" in out
    assert main(["status", "--run-dir", str(run)]) == 0
    out = capsys.readouterr().out
    assert "1 epochs done" in out and "line 1/5" in out


def test_ctrl_c_saves_a_mid_epoch_checkpoint_and_resume_finishes_the_epoch(tmp_path):
    run = tmp_path / "run"
    config = tiny_league(run, epochs=1, workers=1, local=True, steps_per_epoch=700)
    league = League(config, log=lambda *_: None)
    calls = []

    def interrupt(lg) -> None:
        calls.append(lg.epoch_steps)
        if len(calls) == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        league.run(interrupt)
    latest = (run / "checkpoints" / "latest").read_text().strip()
    assert latest.startswith("ckpt-e0000-s") and int(latest.split("-s")[1]) == calls[0] > 0
    assert len((run / "epochs.csv").read_text().splitlines()) == 1  # header only: no epoch finished
    resumed = League(replace(config), resume=True, log=lambda *_: None)
    assert resumed.epoch_steps == calls[0] and resumed.learner.steps_seen == calls[0]
    rows = resumed.run()
    assert [r["epoch"] for r in rows] == ["1"] and int(rows[0]["env_steps"]) >= 700


# ---------------------------------------------------------------------- metrics
def _scrape(port: int) -> dict[tuple[str, tuple], float]:
    """The Prometheus samples a node's metrics agent serves: {(name, sorted labels): value}.
    With token authentication on (Ray's default) the endpoint asks for the token as well."""
    import urllib.request

    from prometheus_client.parser import text_string_to_metric_families
    from ray._private.authentication.http_token_authentication import get_auth_headers_if_auth_enabled

    request = urllib.request.Request(f"http://127.0.0.1:{port}/metrics", headers=get_auth_headers_if_auth_enabled({}))
    text = urllib.request.urlopen(request, timeout=5).read().decode()
    return {(s.name, tuple(sorted(s.labels.items()))): s.value
            for family in text_string_to_metric_families(text) for s in family.samples}


def _league_series(samples: dict, name: str) -> dict[tuple, float]:
    """A league series' values by label set, without Ray's own labels (node, session, ...)."""
    return {tuple(kv for kv in labels if kv[0] == "opponent"): v
            for (n, labels), v in samples.items() if n == name}


def test_the_league_exports_its_metrics_to_the_nodes_prometheus_endpoint(ray_cluster, tmp_path):
    import ray

    # The driver's own node (both test nodes share one IP address) serves the driver's metrics.
    driver_node = ray.get_runtime_context().get_node_id()
    port = next(n["MetricsExportPort"] for n in ray.nodes() if n["NodeID"] == driver_node)
    league = League(tiny_league(tmp_path / "run", epochs=1, steps_per_epoch=600))
    seen_during_run = []

    def progress(lg) -> None:
        if not seen_during_run and lg.learner.updates > 0:
            seen_during_run.append(_scrape(port))

    league.run(progress)
    assert seen_during_run  # the endpoint answered while the league was playing
    deadline, samples = time.monotonic() + 60, {}
    while time.monotonic() < deadline:  # the agent reports every second (the fixture's setting)
        samples = _scrape(port)  # until the epoch's end (the last gauges set) has been reported
        if _league_series(samples, "ray_league_epoch").get(()) == 1:
            break
        time.sleep(1.0)
    assert _league_series(samples, "ray_league_env_steps")[()] == league.learner.steps_seen >= 600
    assert _league_series(samples, "ray_league_updates")[()] == league.learner.updates > 0
    assert _league_series(samples, "ray_league_epoch")[()] == 1
    assert _league_series(samples, "ray_league_pool_size")[()] == len(league.pool.entries) == 2
    assert _league_series(samples, "ray_league_replay_size")[()] == league.learner.steps_seen
    assert 0 < _league_series(samples, "ray_league_env_steps_per_s")[()] < 10_000
    assert _league_series(samples, "ray_league_critic_loss")[()] >= 0
    assert 0 < _league_series(samples, "ray_league_alpha")[()] < 10
    assert 0 <= _league_series(samples, "ray_league_beta_mean")[()] <= 1
    p_win = _league_series(samples, "ray_league_win_probability")
    assert set(p_win) == {(("opponent", e.id),) for e in league.pool.entries}
    assert all(0 <= v <= 1 for v in p_win.values())
    # Counters are the driver process's (earlier tests' leagues add to them): at least this run's.
    episodes = _league_series(samples, "ray_league_episodes_total")
    row = league.epoch_log.rows()[-1]
    assert episodes[(("opponent", "baseline"),)] >= int(row["episodes"]) > 0


# ---------------------------------------------------------------------- opponent ladder
def test_a_ladder_of_fixed_opponents_stays_in_the_pool_and_each_is_played(tmp_path):
    config = tiny_league(tmp_path / "run", epochs=2, steps_per_epoch=1500, local=True, workers=1, horizon=150,
                         pool_size=1, fixed=("baseline", "baseline-weak", "hold"), eval_episodes=0)
    rows = League(config).run()
    pool = OpponentPool.load(tmp_path / "run" / "pool")
    assert [(e.id, e.kind) for e in pool.entries] == [
        ("baseline", "baseline"), ("baseline-weak", "fixed"), ("hold", "fixed"), ("snapshot-e0002", "snapshot")]
    played = {part.split()[0] for r in rows for part in r["per_opponent"].split(";")}
    assert {"baseline", "baseline-weak", "hold"} <= played


def test_a_fixed_opponent_given_by_path_is_copied_into_the_pool_and_played(tmp_path):
    """An exploiter's policy joins another run's pool as an `external` entry: a copy whose
    weights the pool checks, played like the ladder, unchanged when the source moves on."""
    from agents.tsac.policy import save_policy
    from checkpoints.files import sha256_file

    source = tmp_path / "exploiter" / "selected"
    sha = _write_weights(source)
    config = tiny_league(tmp_path / "run", epochs=1, steps_per_epoch=1500, local=True, workers=1, horizon=150,
                         pool_size=1, fixed=("baseline", str(source)), eval_episodes=0)
    league = League(config)  # the pool is made, and the policy copied, here
    tensors = {k: v + 1.0 for k, v in TsacLearner(TINY).policy_tensors().items()}
    moved_on = save_policy(source, TINY, tensors)  # the source's run goes on: other weights under its path
    assert moved_on != sha
    rows = league.run()
    pool = OpponentPool.load(tmp_path / "run" / "pool")  # verifies the copy's sha256
    external = pool.entry(str(source))
    assert (external.kind, external.path, external.sha256) == ("external", "external-01", sha)
    assert sha256_file(tmp_path / "run" / "pool" / "external-01" / "policy.safetensors") == sha
    assert [e.id for e in pool.entries] == ["baseline", str(source), "snapshot-e0001"]
    played = {part.split()[0] for r in rows for part in r["per_opponent"].split(";")}
    assert str(source) in played


def test_a_fixed_path_that_holds_no_policy_is_an_error_before_anything_is_written(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    with pytest.raises(PoolError, match="is not a policy this pool can copy"):
        OpponentPool.create(tmp_path / "pool", pool_size=1, fixed=("baseline", str(tmp_path / "empty")))
    broken = tmp_path / "broken"
    _write_weights(broken)
    (broken / "policy.safetensors").write_bytes(b"not the recorded weights")
    assert main(["start", "--local", "--run-dir", str(tmp_path / "x"), "--fixed", f"baseline,{broken}"]) == 2
    err = capsys.readouterr().err
    assert "is corrupted: its sha256 does not match" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("fixed, message", [(("hold",), "must include 'baseline'"),
                                            (("baseline", "nobody"), "unknown agent 'nobody'")])
def test_fixed_opponents_must_name_known_agents_with_the_baseline(fixed, message, tmp_path):
    with pytest.raises(ValueError, match=message):
        tiny_league(tmp_path / "run", fixed=fixed)


# ---------------------------------------------------------------------- presets
def _parsed_league_config(*argv: str) -> LeagueConfig:
    from league.cli import _league_config, build_parser

    return _league_config(build_parser().parse_args(["start", *argv]))


def test_the_fast_preset_sets_its_recipe_and_given_flags_win():
    from agents.tsac.option_frame import OptionFrame
    from league.service import RECIPES

    fast = _parsed_league_config("--preset", "fast")
    assert fast.fixed == ("baseline", "baseline-weak", "hold") and fast.sampling is Sampling.PFSP_HARD
    assert fast.epochs == RECIPES["fast"]["epochs"] and fast.steps_per_epoch == RECIPES["fast"]["steps_per_epoch"]
    assert fast.self_learning
    assert fast.learner.fixed_beta == 0.5 and fast.learner.critic_warmup == 10_000
    assert fast.learner.option_frame is OptionFrame.PUCK
    assert (fast.learner.option_low, fast.learner.option_high) == OptionFrame.PUCK.option_box
    assert fast.curriculum_config().base_reward == RewardConfig(fault=-66.7)
    assert fast.pretrain_epochs == RECIPES["fast"]["pretrain_epochs"] == 7
    mine = _parsed_league_config("--preset", "fast", "--beta", "learned", "--sampling", "uniform", "--fixed", "baseline",
                                 "--option-frame", "table", "--epochs", "3", "--warmup", "500")
    assert mine.learner.fixed_beta is None and mine.sampling is Sampling.UNIFORM and mine.fixed == ("baseline",)
    assert mine.learner.option_frame is OptionFrame.TABLE and mine.learner.option_low == TsacConfig().option_low
    assert mine.epochs == 3 and mine.learner.actor_warmup == 500
    # A thesis preset keeps the thesis's defaults.
    thesis = _parsed_league_config("--preset", "sl-origin")
    assert thesis.learner == TsacConfig() and thesis.fixed == ("baseline",) and thesis.sampling is Sampling.UNIFORM
    assert thesis.epochs == 10 and thesis.steps_per_epoch == 20_000
    # The reward: the thesis's, unless the fault is weighted; the workers play with that reward.
    assert thesis.curriculum_config().base_reward == RewardConfig()
    faulty = _parsed_league_config("--preset", "sl-origin", "--fault-reward", "-50")
    assert faulty.curriculum_config().base_reward == RewardConfig(fault=-50.0)
    assert Curriculum(faulty.curriculum_config()).reward_config().fault == -50.0
    assert _parsed_league_config("--preset", "fast", "--fault-reward", "0").curriculum_config().base_reward == RewardConfig()
    assert _parsed_league_config("--preset", "fast", "--alpha-lr", "3e-4").learner.alpha_lr == 3e-4
    assert _parsed_league_config("--preset", "fast", "--n-step", "3").learner.n_step == 3
    assert fast.learner.n_step == 1  # the recipe keeps 1-step returns (not adopted, "Levers")
    assert fast.learner.terminal_value is TerminalValue.PLAY_ON  # robust over the three seeds (README, "A recipe")
    assert _parsed_league_config("--preset", "fast", "--terminal-value", "zero").learner.terminal_value is TerminalValue.ZERO
    # CNP-B under the recipe keeps its puck frame: the offset box, then CNP-B's (rho, eta).
    from agents.hierarchical.low_level import HIT_ANGLE_MAX_RAD, LowLevel

    cnpb = _parsed_league_config("--preset", "fast", "--low-level", "cnpb").learner
    assert cnpb.low_level is LowLevel.CNPB and cnpb.option_frame is OptionFrame.PUCK
    assert cnpb.option_low == (-0.7, -0.9, -HIT_ANGLE_MAX_RAD, 0.0) and cnpb.option_high == (0.3, 0.9, HIT_ANGLE_MAX_RAD, 1.0)
    table = _parsed_league_config("--preset", "fast", "--low-level", "cnpb", "--option-frame", "table").learner
    assert table.option_frame is OptionFrame.TABLE and (table.option_low, table.option_high) == LowLevel.CNPB.option_box
    intercept = _parsed_league_config("--preset", "fast", "--option-frame", "intercept").learner
    assert intercept.option_frame is OptionFrame.INTERCEPT and (intercept.option_low, intercept.option_high) == OptionFrame.PUCK.option_box


def test_a_puck_frame_league_runs_and_its_snapshots_act_in_that_frame(tmp_path):
    from agents.registry import make_agent
    from agents.tsac.option_frame import OptionFrame

    low, high = OptionFrame.PUCK.option_box
    config = tiny_league(tmp_path / "run", epochs=1, workers=1, local=True,
                         learner=replace(TINY, option_frame=OptionFrame.PUCK,
                                         option_low=low, option_high=high))
    League(config, log=lambda *_: None).run()
    snapshot = make_agent(str(tmp_path / "run" / "pool" / "snapshot-e0001"))
    assert snapshot.policy.config.option_frame is OptionFrame.PUCK
    # league plot draws a league run's curves (per-opponent goals and concedes).
    assert main(["plot", str(tmp_path / "run")]) == 0
    png = tmp_path / "run" / "training.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_per_opponent_cells_parse_to_counts():
    from league.plot_league import per_opponent

    assert per_opponent("baseline 3 1:2 4f;snapshot-e0002 1 0:0 0f") == {
        "baseline": {"episodes": 3, "goals": 1, "concedes": 2, "faults": 4},
        "snapshot-e0002": {"episodes": 1, "goals": 0, "concedes": 0, "faults": 0}}
    assert per_opponent(float("nan")) == {}
    with pytest.raises(ValueError, match="per_opponent entry"):
        per_opponent("baseline three 1:2 4f")


def test_a_league_over_cnpb_plays_its_epoch_on_ray(ray_cluster, tmp_path):
    """`--low-level cnpb` in the league: the workers build the CNP-B controller on the shipped
    planner from the published config, play safely, and the snapshot keeps its low level."""
    from agents.hierarchical.low_level import LowLevel
    from agents.learned import load_learned_agent
    from controllers.cnpb.controller import CnpbController

    learner = replace(TINY, low_level=LowLevel.CNPB, option_low=LowLevel.CNPB.option_box[0],
                      option_high=LowLevel.CNPB.option_box[1])
    rows = League(tiny_league(tmp_path / "run", learner=learner, epochs=1)).run()
    assert len(rows) == 1 and int(rows[0]["env_steps"]) >= 500 and int(rows[0]["violations"]) == 0
    snapshot = OpponentPool.load(tmp_path / "run" / "pool").entry("snapshot-e0001")
    agent = load_learned_agent(tmp_path / "run" / "pool" / snapshot.path)
    assert isinstance(agent.controller, CnpbController)
