"""Tournaments: a real mini round robin (on Ray), its outputs, resuming, bad input."""

import csv
import re
import subprocess
import sys

import pytest

from league.tournament import COLUMNS, TournamentConfig, read_games, run_tournament, schedule


def test_schedule_plays_every_pair_each_seed_with_sides_swapped():
    specs = schedule(TournamentConfig(agents=("a", "b", "c"), seeds=2))
    assert len(specs) == 3 * 2 * 2
    pairs = {(s.home, s.away, s.seed) for s in specs}
    assert ("a", "b", 1) in pairs and ("b", "a", 1) in pairs and len(pairs) == len(specs)


@pytest.mark.parametrize("kwargs, message", [
    ({"agents": ("baseline",)}, "two different agents"),
    ({"agents": ("baseline", "hold"), "steps": 0}, "positive"),
    ({"agents": ("baseline", "hold"), "executor": "cluster"}, "executor"),
])
def test_config_rejects_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TournamentConfig(**kwargs)


def test_mini_tournament_on_ray_writes_every_output_and_rates_the_baseline_above_hold(tmp_path):
    out = tmp_path / "t"
    result = subprocess.run(
        [sys.executable, "-m", "league.cli", "tournament", "--agents", "baseline,baseline-weak,hold",
         "--steps", "1500", "--seeds", "1", "--workers", "2", "--out", str(out)],
        capture_output=True, text=True, timeout=600,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    for name in ("games.csv", "ratings.csv", "table.md", "goals_vs_baseline.png", "superiority_matrix.png",
                 "fault_rates.png", "ratings.png"):
        assert (out / name).stat().st_size > 0, name
    rows = read_games(out / "games.csv")
    assert len(rows) == 6 and set(rows[0]) == set(COLUMNS)
    with (out / "ratings.csv").open() as f:
        ratings = {r["agent"]: float(r["rating"]) for r in csv.DictReader(f)}
    assert ratings["baseline"] == 1000.0 and ratings["baseline"] > ratings["hold"]
    # table.md agrees with games.csv: goals for:against per ordered pair, over both sides.
    goals = {}
    for r in rows:
        goals[(r["home"], r["away"])] = goals.get((r["home"], r["away"]), 0) + int(r["goals_home"])
        goals[(r["away"], r["home"])] = goals.get((r["away"], r["home"]), 0) + int(r["goals_away"])
    table = (out / "table.md").read_text().splitlines()
    header = [c.strip() for c in table[4].strip("|").split("|")]
    columns = header[1 : 1 + 3]
    for line in table[6:9]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        for col, cell in zip(columns, cells[1:4], strict=True):
            if col == cells[0]:
                continue
            scored, conceded = map(int, re.match(r"(\d+):(\d+)", cell).groups())
            assert scored == goals.get((cells[0], col), 0) and conceded == goals.get((col, cells[0]), 0)


def test_resume_plays_only_the_missing_games(tmp_path):
    config = TournamentConfig(agents=("hold", "random"), steps=100, seeds=2, out=tmp_path, executor="local")
    rows = run_tournament(config)
    assert len(rows) == 4
    path = tmp_path / "games.csv"
    lines = path.read_text().splitlines()
    # Keep two finished games and a line torn by a kill mid-write.
    path.write_text("\n".join(lines[:3]) + "\n" + lines[3][:15])
    kept = {r["game_id"]: r["wall_s"] for r in read_games(path)}
    assert len(kept) == 2
    played = []
    rows = run_tournament(config, progress=lambda n, total: played.append(n) if total is None else None)
    assert len(played) == 2 and len(rows) == 4
    assert {r["game_id"]: r["wall_s"] for r in rows if r["game_id"] in kept} == kept


def test_a_resumed_tournament_refuses_games_of_another_acting_mode_or_table(tmp_path):
    from dataclasses import replace

    from envs import EnvConfig
    from envs.physics import PhysicsProfile

    config = TournamentConfig(agents=("hold", "random"), steps=50, seeds=1, out=tmp_path, executor="local")
    rows = run_tournament(config)
    assert {r["env_version"] for r in rows} == {"air_hockey_v1/challenge"}
    with pytest.raises(ValueError, match="acting"):
        run_tournament(replace(config, acting="sample"))
    with pytest.raises(ValueError, match="real-table"):
        run_tournament(replace(config, env=EnvConfig(physics=PhysicsProfile.REAL_TABLE)))
    assert len(run_tournament(config)) == 2  # the same settings resume


@pytest.mark.parametrize("args, message", [
    (["--agents", "baseline,nobody"], "unknown agent 'nobody'"),
    (["--agents", "baseline,hold", "--steps", "0"], "positive integer"),
    (["--agents", "baseline"], "two different agents"),
])
def test_bad_input_is_one_clear_error_before_any_game(tmp_path, args, message):
    result = subprocess.run([sys.executable, "-m", "league.cli", "tournament", *args, "--out", str(tmp_path / "x")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "x").exists()


def one_epoch_league(run):
    """A league run of one tiny in-process epoch: the pool holds the baseline and snapshot-e0001."""
    from agents.tsac import TsacConfig
    from league.service import League, LeagueConfig

    tiny = TsacConfig(hidden=(16,), batch_size=16, buffer_size=5000, critic_warmup=100, actor_warmup=100,
                      termination_warmup=100, mc_samples=4)
    League(LeagueConfig(run_dir=run, epochs=1, steps_per_epoch=200, workers=1, local=True, eval_episodes=0,
                        learner=tiny, horizon=200), log=lambda *_: None).run()
    return run


def test_all_includes_the_pool_snapshots_of_a_run_and_records_their_hashes(tmp_path, capsys):
    from league.cli import main, run_agents

    run = one_epoch_league(tmp_path / "league")
    snapshots = run_agents(run)
    assert [p.name for p in snapshots] == ["snapshot-e0001"]
    out = tmp_path / "t"
    assert main(["tournament", "--agents", f"baseline,{snapshots[0]}", "--steps", "200", "--seeds", "1",
                 "--local", "--out", str(out)]) == 0
    rows = read_games(out / "games.csv")
    assert len(rows) == 2
    sha = (snapshots[0] / "policy.safetensors").read_bytes()
    import hashlib

    learned = [r for r in rows if r["home"] == str(snapshots[0])][0]
    assert learned["weights_home"] == "sha256:" + hashlib.sha256(sha).hexdigest()
    assert learned["weights_away"] == "builtin:baseline"
    capsys.readouterr()
    # A checkpoint that fails to load is a one-line error before any game.
    (snapshots[0] / "policy.safetensors").write_bytes(b"broken")
    assert main(["tournament", "--agents", f"baseline,{snapshots[0]}", "--steps", "200", "--local",
                 "--out", str(tmp_path / "t2")]) == 2
    err = capsys.readouterr().err
    assert "does not load" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "t2" / "games.csv").exists()
    assert main(["tournament", "--run-dir", str(tmp_path / "nothing"), "--out", str(tmp_path / "t3")]) == 2


def test_play_takes_pool_ids_of_a_run(tmp_path, capsys):
    from league.cli import main

    run = one_epoch_league(tmp_path / "league")
    assert main(["play", "snapshot-e0001", "baseline", "--run-dir", str(run), "--steps", "200"]) == 0
    out = capsys.readouterr().out
    assert "snapshot-e0001" in out and "violations" in out
    assert main(["play", "snapshot-e0009", "baseline", "--run-dir", str(run), "--steps", "200"]) == 2
    assert "no pool entry 'snapshot-e0009'" in capsys.readouterr().err
