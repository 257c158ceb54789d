"""Table conditions and `league robustness`: each condition sets its env fields (the
observation's on the judged side only), the summary's sums, interval and kept share by hand, an
end-to-end run that writes its files, resumes and refuses other settings, and bad input."""

import csv
import json
import math

import numpy as np
import pytest

from envs import AirHockeyParallelEnv, EnvConfig
from envs import constants as C
from envs.physics import PhysicsProfile
from league.cli import main
from league.conditions import CONDITIONS, JUDGED, condition
from league.match_totals import goal_difference_interval
from league.robustness import RobustnessConfig, summarise, write_report


def test_each_condition_sets_its_fields_and_the_observation_only_on_the_judged_side():
    base = EnvConfig()
    assert condition("nominal").env_config(base, ("home",)) == base
    real = condition("real-table").env_config(base, ("home",))
    assert real.physics is PhysicsProfile.REAL_TABLE and real.observes_true_puck and real.obs_sides == base.obs_sides
    assert condition("randomized").env_config(base, ("home",)).randomize is not None
    noisy = condition("noise").env_config(base, ("home",))
    assert noisy.obs_noise is not None and noisy.obs_sides == ("home",) and noisy.obs_delay_steps == 0
    late = condition("delay-20ms").env_config(base, ("home", "away"))
    assert late.obs_delay_steps == 1 and late.obs_sides == ("home", "away")
    every = condition("all").env_config(base, ("home",))
    assert every.physics is PhysicsProfile.REAL_TABLE and every.randomize and every.obs_noise and every.obs_delay_steps == 1
    assert JUDGED[0] == "nominal" and set(JUDGED) < set(CONDITIONS)
    with pytest.raises(ValueError, match="unknown condition 'windy'; known: nominal, real-table"):
        condition("windy")


def test_the_noise_reaches_the_judged_side_and_not_its_opponent():
    env = AirHockeyParallelEnv(condition("noise").env_config(EnvConfig(), ("home",)))
    true = AirHockeyParallelEnv()
    obs, _ = env.reset(seed=3)
    obs_true, _ = true.reset(seed=3)
    command = np.stack([C.Q_HOME, np.zeros(C.N_JOINTS)])
    for _ in range(5):
        obs, *_ = env.step({"home": command, "away": command})
        obs_true, *_ = true.step({"home": command, "away": command})
    assert not np.allclose(obs["home"][:3], obs_true["home"][:3])  # the judged side sees noise
    np.testing.assert_array_equal(obs["away"], obs_true["away"])  # its opponent the true puck


def _row(condition_name: str, seed: int, goals: int, concedes: int, faults: int = 1) -> dict:
    return {"condition": condition_name, "seed": seed, "goals_home": goals, "goals_away": concedes,
            "faults_home": faults, "violations_home": 0}


def test_the_summary_sums_the_matches_and_keeps_them_against_the_nominal_table():
    rows = [_row("nominal", 0, 10, 2), _row("nominal", 1, 8, 2), _row("noise", 0, 6, 4), _row("noise", 1, 5, 3)]
    nominal, noise = summarise(rows, ("nominal", "noise"))
    assert (nominal.matches, nominal.goals, nominal.concedes, nominal.faults) == (2, 18, 4, 2)
    assert nominal.goal_diff_per_match == 7.0 and nominal.kept == 1.0
    # Skellam: variance = goals + concedes; 90 % normal interval per match.
    half = 1.6449 * math.sqrt(22) / 2
    assert nominal.interval_90 == pytest.approx((7.0 - half, 7.0 + half))
    assert noise.goal_diff_per_match == 2.0 and noise.kept == pytest.approx(2 / 7) and noise.meets_target is False
    assert goal_difference_interval(3, 1, 1) == pytest.approx((2.0, 2.0 - 1.6449 * 2, 2.0 + 1.6449 * 2))
    losing = summarise([_row("nominal", 0, 0, 3), _row("noise", 0, 1, 3)])
    assert losing[0].kept is None and losing[1].kept is None  # nothing to keep of a losing nominal


def test_a_short_robustness_run_writes_its_report_resumes_and_refuses_other_settings(tmp_path, capsys):
    out = tmp_path / "r"
    args = ["robustness", "baseline", "--opponent", "hold", "--conditions", "nominal,delay-20ms", "--steps", "150",
            "--seeds", "0,1", "--local", "--out", str(out)]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "| nominal | 2 |" in printed and "| delay-20ms | 2 |" in printed
    with (out / "games.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["condition"], r["seed"]) for r in rows] == [("nominal", "0"), ("nominal", "1"), ("delay-20ms", "0"),
                                                          ("delay-20ms", "1")]
    assert {r["env_version"].split("+")[-1] for r in rows} == {"air_hockey_v1/challenge", "delay1"}
    for name in ("summary.csv", "table.md", "robustness.png"):
        assert (out / name).stat().st_size > 0, name
    # The nominal match is the plain match: `league play` with the same seed gives its score.
    assert main(["play", "baseline", "hold", "--steps", "150", "--seed", "1", "--json"]) == 0
    played = json.loads(capsys.readouterr().out)
    nominal_1 = next(r for r in rows if r["condition"] == "nominal" and r["seed"] == "1")
    assert (int(nominal_1["goals_home"]), int(nominal_1["faults_home"])) == (
        played["players"]["home"]["goals"], played["players"]["home"]["faults"])
    before = (out / "games.csv").read_text()
    assert main(args) == 0  # resumed: nothing left to play
    assert (out / "games.csv").read_text() == before
    assert main([*args[:-2], "--steps", "200", "--out", str(out)]) == 2
    assert "other settings (steps)" in capsys.readouterr().err


@pytest.mark.parametrize("flags, message", [
    (["--conditions", "noise"], "must include nominal"),
    (["--conditions", "nominal,windy"], "unknown condition 'windy'"),
    (["--seeds", "0,x"], "comma-separated seeds"),
    (["--seeds", "1,1"], "differ"),
    (["--observed", "nobody"], "invalid choice"),
])
def test_bad_robustness_flags_are_one_line_errors(flags, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["robustness", "baseline", "--local", "--out", str(tmp_path / "x"), *flags])
    assert stop.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_an_unknown_agent_or_a_physics_clash_is_refused_before_any_match(tmp_path, capsys):
    assert main(["robustness", "nobody", "--local", "--steps", "10", "--out", str(tmp_path / "x")]) == 2
    assert "nobody" in capsys.readouterr().err and not (tmp_path / "x" / "games.csv").exists()
    assert main(["play", "baseline", "hold", "--steps", "10", "--condition", "noise", "--physics", "real-table"]) == 2
    assert "--condition noise plays the challenge table" in capsys.readouterr().err
    assert main(["play", "baseline", "hold", "--steps", "10", "--condition", "real-table", "--json"]) == 0
    played = json.loads(capsys.readouterr().out)
    assert played["physics"] == "real-table" and played["condition"] == "real-table"
    with pytest.raises(ValueError, match="include 'nominal'"):
        RobustnessConfig(agent="baseline", conditions=("noise",))
    with pytest.raises(ValueError, match="must differ"):
        RobustnessConfig(agent="hold", opponent="hold")


def test_write_report_reads_the_rows_alone(tmp_path):
    config = RobustnessConfig(agent="a", opponent="b", conditions=("nominal", "noise"), out=tmp_path)
    results = write_report(config, [_row("nominal", 0, 4, 0), _row("noise", 0, 3, 0)])
    assert [r.condition for r in results] == ["nominal", "noise"] and results[1].kept == 0.75
    table = (tmp_path / "table.md").read_text()
    assert "| noise | 1 | 3 : 0 | +3.0" in table and "75% (< 80 %)" in table


def test_a_league_trains_under_a_condition_on_the_learners_side(tmp_path, capsys):
    """`league start --condition`: the workers' table under it (the noise and delay on the
    learner's view only), recorded in league.json so a resume keeps it."""
    from agents.tsac import TsacConfig
    from agents.tsac.learner import config_to_json
    from league.workers import MatchWorker

    worker = MatchWorker(0, config_to_json(TsacConfig(hidden=(32, 32))), horizon=100, condition="all")
    env = worker.env.env.config
    assert env.physics is PhysicsProfile.REAL_TABLE and env.randomize is not None
    assert env.obs_noise is not None and env.obs_delay_steps == 1 and env.obs_sides == ("home",)
    run = tmp_path / "run"
    assert main(["start", "--preset", "sl-origin", "--local", "--run-dir", str(run), "--condition", "noise", "--epochs", "1",
                 "--steps-per-epoch", "200", "--workers", "1", "--warmup", "100", "--hidden", "32,32",
                 "--batch-size", "32", "--pretrain-epochs", "1", "--eval-episodes", "1"]) == 0
    assert json.loads((run / "league.json").read_text())["condition"] == "noise"
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["start", "--local", "--run-dir", str(tmp_path / "x"), "--condition", "windy"])
    assert "invalid choice: 'windy'" in capsys.readouterr().err
