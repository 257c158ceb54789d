"""`league select`: a league run keeps every epoch's policy, and the pick on full matches
ships as RUN_DIR/selected (`league.select`)."""

from __future__ import annotations

import json
import shutil

import pytest
from safetensors.torch import load_file

from league.cli import main
from league.select import (POLICIES, SELECTED, Candidate, SelectConfig, keep_policy, kept_policies, pick,
                           summarise)
from league.service import League
from tests.test_league import _write_weights, tiny_league


def _candidate(epoch: int, goals: int, concedes: int) -> Candidate:
    return Candidate(matches=1, goals=goals, concedes=concedes, faults=0, violations=0, epoch=epoch)


def test_the_pick_is_the_highest_goal_difference_then_fewer_concedes_then_the_earlier_epoch():
    assert pick([_candidate(1, 2, 3), _candidate(4, 14, 2), _candidate(8, 5, 3)]).epoch == 4
    assert pick([_candidate(2, 5, 3), _candidate(3, 2, 0)]).epoch == 3  # +2 each: fewer concedes
    assert pick([_candidate(6, 1, 0), _candidate(5, 1, 0)]).epoch == 5  # the same: the earlier
    with pytest.raises(ValueError, match="no candidate"):
        pick([])


def test_summarise_sums_each_epochs_matches_with_a_poisson_interval():
    rows = [{"epoch": "4", "seed": s, "goals_home": g, "goals_away": c, "faults_home": 1, "violations_home": 0}
            for s, g, c in ((0, "4", "1"), (1, "4", "0"), (2, "6", "1"))]
    (four,) = summarise(rows)
    assert (four.epoch, four.matches, four.goals, four.concedes, four.faults) == (4, 3, 14, 2, 3)
    assert four.goal_diff_per_match == pytest.approx(4.0)
    half = 1.6449 * 16 ** 0.5 / 3  # +-1.645 sqrt(G + C) / n
    assert four.interval_90 == pytest.approx((4.0 - half, 4.0 + half), abs=1e-3)


def test_kept_policies_skip_a_folder_cut_short_and_a_kept_epoch_is_replaced_whole(tmp_path):
    source = tmp_path / "snapshot"
    _write_weights(source)
    keep_policy(tmp_path, 1, source)
    keep_policy(tmp_path, 3, source)
    (tmp_path / POLICIES / "epoch-0002").mkdir()  # a kill before policy.json
    (tmp_path / POLICIES / "epoch-0004.new").mkdir()
    assert sorted(kept_policies(tmp_path)) == [1, 3]
    (tmp_path / POLICIES / "epoch-0003" / "stale").write_text("x")
    keep_policy(tmp_path, 3, source)  # the epoch replayed after a resume
    assert not (tmp_path / POLICIES / "epoch-0003" / "stale").exists()
    assert SelectConfig(tmp_path, epochs=(3,)).candidates() == {3: tmp_path / POLICIES / "epoch-0003"}
    with pytest.raises(ValueError, match="no policy of epoch 2"):
        SelectConfig(tmp_path, epochs=(2, 3)).candidates()
    with pytest.raises(ValueError, match="keeps no epoch policies"):
        SelectConfig(tmp_path / "elsewhere").candidates()


@pytest.fixture(scope="module")
def league_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("select") / "run"
    League(tiny_league(run, epochs=2, workers=1, local=True), log=lambda *_: None).run()
    return run


def test_a_league_run_keeps_each_epochs_policy_as_its_pool_snapshot(league_run):
    kept = kept_policies(league_run)
    assert sorted(kept) == [1, 2]
    for epoch, folder in kept.items():
        snapshot = league_run / "pool" / f"snapshot-e{epoch:04d}" / "policy.safetensors"
        assert (folder / "policy.safetensors").read_bytes() == snapshot.read_bytes()


def test_select_plays_every_kept_policy_ships_the_pick_and_resumes(league_run, capsys):
    flags = ["--steps", "200", "--seeds", "0,1", "--local", "--opponent", "hold"]
    assert main(["select", str(league_run), *flags]) == 0
    out = capsys.readouterr().out
    assert "(selected)" in out and "4 matches" in out
    selection = json.loads((league_run / "select" / "selection.json").read_text())
    assert [c["epoch"] for c in selection["candidates"]] == [1, 2]
    assert all(c["matches"] == 2 for c in selection["candidates"])
    chosen = selection["selected_epoch"]
    ranked = sorted(selection["candidates"], key=lambda c: (c["concedes"] - c["goals"], c["concedes"], c["epoch"]))
    assert chosen == ranked[0]["epoch"]
    shipped = league_run / SELECTED
    assert json.loads((shipped / "selected.json").read_text())["epoch"] == chosen
    weights = load_file(shipped / "policy.safetensors")
    for name, tensor in load_file(league_run / POLICIES / f"epoch-{chosen:04d}" / "policy.safetensors").items():
        assert weights[name].equal(tensor)
    assert main(["play", str(shipped), "hold", "--steps", "50"]) == 0  # the pick plays as an agent
    capsys.readouterr()
    # Resumed with the same settings: nothing played again.
    lines = (league_run / "select" / "games.csv").read_text().splitlines()
    assert main(["select", str(league_run), *flags]) == 0
    assert (league_run / "select" / "games.csv").read_text().splitlines() == lines
    capsys.readouterr()
    # Other settings in the same folder: one line, nothing written.
    assert main(["select", str(league_run), *flags[:-1], "baseline-weak"]) == 2
    err = capsys.readouterr().err
    assert "other settings (opponent)" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args, message", [
    (["--epochs", "9"], "no policy of epoch 9"),
    (["--opponent", "nobody", "--local"], "unknown agent 'nobody'"),
])
def test_select_bad_input_is_a_one_line_error(league_run, args, message, capsys, tmp_path):
    assert main(["select", str(league_run), "--out", str(tmp_path / "out"), "--steps", "10", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_select_of_a_folder_without_a_league_run_is_a_one_line_error(tmp_path, capsys):
    assert main(["select", str(tmp_path)]) == 2
    assert "keeps no epoch policies" in capsys.readouterr().err


def test_league_start_with_select_steps_ends_by_shipping_its_pick(tmp_path, capsys):
    from tests.test_bad_files import TINY_FLAGS

    run = tmp_path / "run"
    assert main(["start", "--run-dir", str(run), *TINY_FLAGS, "--select-steps", "150"]) == 0
    out = capsys.readouterr().out
    assert "select: every epoch's policy, 2, in a 150-step match against baseline (seed 100)" in out
    selection = json.loads((run / "select" / "selection.json").read_text())
    assert selection["steps"] == 150 and selection["seeds"] == [100] and len(selection["candidates"]) == 2
    assert json.loads((run / SELECTED / "selected.json").read_text())["epoch"] == selection["selected_epoch"]
    assert json.loads((run / "league.json").read_text())["select_steps"] == 150


def test_select_plays_the_table_the_run_trained_on_unless_told(league_run, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(league_run, run, ignore=shutil.ignore_patterns("select", SELECTED))
    record = json.loads((run / "league.json").read_text())
    (run / "league.json").write_text(json.dumps(record | {"condition": "delay-20ms"}))  # as `--condition` writes it
    flags = ["--steps", "100", "--seeds", "0", "--local", "--opponent", "hold", "--no-ship"]
    assert main(["select", str(run), *flags]) == 0
    assert json.loads((run / "select" / "select.json").read_text())["condition"] == "delay-20ms"
    assert main(["select", str(run), *flags, "--out", str(tmp_path / "nominal"), "--condition", "nominal"]) == 0
    assert "condition" not in json.loads((tmp_path / "nominal" / "select.json").read_text())
    capsys.readouterr()
    # The same folder on another table: refused, naming the setting that differs.
    assert main(["select", str(run), *flags, "--condition", "noise"]) == 2
    assert "other settings (condition)" in capsys.readouterr().err


def test_select_of_a_run_whose_league_json_is_damaged_is_a_one_line_error(league_run, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(league_run, run, ignore=shutil.ignore_patterns("select", SELECTED))
    (run / "league.json").write_text('{"pool_sise": 4')  # cut short: not the table it trained on, silently
    assert main(["select", str(run), "--steps", "10", "--local"]) == 2
    err = capsys.readouterr().err
    assert "league.json" in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
