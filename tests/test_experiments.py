"""`league experiment`: the budget's arithmetic, the arms' recipes, the claims' checks, and every
experiment run short (a few hundred env steps an arm) end to end with the files it must write,
its arms shared, a kill resumed and bad input refused."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import sizes
from league.cli import main
from league.experiments import EXPERIMENTS, THESIS_BUDGET, Budget, ExperimentConfig, ExperimentError, ExperimentRun, scaled
from league.experiments.catalog import Arm, Claim
from league.experiments.report import check_claim, final_values
from league.experiments.runner import arm_dir, arm_league_config, arm_state

# Short arms: 2 epochs of 150 env steps, 100-step episodes, small networks, games of 100 steps.
SHORT = dict(budget=scaled(300), workers=1, eval_episodes=1, horizon=100, hidden=(32, 32), match_steps=100,
             match_seeds=1, local=True)
SHORT_FLAGS = ["--budget", "300", "--workers", "1", "--eval-episodes", "1", "--horizon", "100", "--hidden", "32,32",
               "--match-steps", "100", "--match-seeds", "1", "--local"]


# ---------------------------------------------------------------- budget
def test_the_budget_keeps_the_thesis_shape_when_scaled():
    assert scaled(12_000) == Budget(epochs=6, steps_per_epoch=2_000, pretrain_epochs=3, warmup=2_400)
    assert scaled(100_000) == Budget(10, 10_000, 5, 20_000)
    assert scaled(1_000_000) == Budget(50, 20_000, 25, 20_000)
    assert scaled(4_000_000) == THESIS_BUDGET == Budget(200, 20_000, 100, 20_000)
    assert scaled(300) == Budget(2, 150, 1, 60)  # below 4,000: two epochs of half the budget
    assert scaled(12_000).env_steps == 12_000


@pytest.mark.parametrize("bad", [0, -5])
def test_a_budget_must_be_positive(bad):
    with pytest.raises(ValueError, match="budget must be > 0"):
        scaled(bad)


def test_a_budget_checks_its_parts():
    with pytest.raises(ValueError, match="pretrain"):
        Budget(epochs=4, steps_per_epoch=100, pretrain_epochs=5, warmup=0)
    with pytest.raises(ValueError, match="epochs"):
        Budget(epochs=0, steps_per_epoch=100, pretrain_epochs=0, warmup=0)


# ---------------------------------------------------------------- arms
def test_arms_with_one_recipe_are_one_run_across_experiments():
    hrl = EXPERIMENTS["hrl-vs-flat"].arm("TSAC (OCAD)")
    learned = EXPERIMENTS["beta"].arm("learned beta")
    atacom = EXPERIMENTS["low-levels"].arm("ATACOM")
    sl = EXPERIMENTS["self-learning"].arm("sl-origin")
    assert {a.key("atacom") for a in (hrl, learned, atacom, sl)} == {"tsac-sl-origin-atacom-learned"}
    assert hrl.key("skills") == "tsac-sl-origin-skills-learned" != atacom.key("skills")  # low-levels fixes its own
    assert EXPERIMENTS["hrl-vs-flat"].arm("flat SAC").key("skills") == "sac-sl-origin"
    assert EXPERIMENTS["beta"].arm("beta 0.1").key("atacom") == "tsac-sl-origin-atacom-beta0.1"
    assert set(EXPERIMENTS["play-games"].arms) == set(EXPERIMENTS["self-learning"].arms)


def test_an_arm_trains_the_thesis_learner_at_the_budget(tmp_path):
    from agents.hierarchical.low_level import LowLevel
    from agents.tsac import TsacConfig

    config = ExperimentConfig("beta", out=tmp_path, budget=scaled(12_000))
    league = arm_league_config(config, EXPERIMENTS["beta"].arm("beta 0.9"), seed=2)
    assert (league.epochs, league.steps_per_epoch, league.pretrain_epochs) == (6, 2_000, 3)
    assert league.seed == 2 and league.preset == "sl-origin" and league.algo == "tsac"
    assert league.run_dir == tmp_path / "arms" / "tsac-sl-origin-atacom-beta0.9-s2"
    thesis = TsacConfig()
    assert league.learner.fixed_beta == 0.9
    assert league.learner.critic_warmup == league.learner.actor_warmup == league.learner.termination_warmup == 2_400
    for name in ("adv_bonus", "tau", "target_entropy", "batch_size", "alpha_lr", "actor_lr", "critic_lr", "gamma",
                 "termination_lr", "hidden", "buffer_size"):
        assert getattr(league.learner, name) == getattr(thesis, name), name
    cnpb = arm_league_config(config, EXPERIMENTS["low-levels"].arm("CNP-B"), seed=0).learner
    assert cnpb.low_level is LowLevel.CNPB and len(cnpb.option_low) == 4 and cnpb.fixed_beta is None
    flat = arm_league_config(config, EXPERIMENTS["hrl-vs-flat"].arm("flat SAC"), seed=0)
    assert flat.algo == "sac"


def test_an_experiment_config_refuses_bad_values(tmp_path):
    with pytest.raises(ValueError, match="unknown experiment 'betas'"):
        ExperimentConfig("betas", out=tmp_path)
    with pytest.raises(ValueError, match="match-steps"):
        ExperimentConfig("play-games", out=tmp_path, match_steps=0)
    with pytest.raises(ValueError, match="'warp'"):
        ExperimentConfig("beta", out=tmp_path, low_level="warp")


# ---------------------------------------------------------------- report math
def test_final_values_take_the_last_cumulative_and_the_last_third_of_a_rate():
    epochs = np.arange(1, 7)
    table = pd.DataFrame({"arm": "a", "seed": 0, "epoch": epochs, "env_steps": epochs * 100,
                          "reward": [1, 2, 3, 4, 5, 9.0], "goals_cum": [0, 1, 1, 2, 4, 7]})
    two_seeds = pd.concat([table, table.assign(seed=1, reward=table["reward"] + 2, goals_cum=table["goals_cum"] * 3)])
    for metric in ("faults_cum", "violations_cum", "concedes_cum", "entropy", "beta", "curriculum_step",
                   "eval_goal_difference"):
        two_seeds[metric] = np.nan
    values = final_values(two_seeds)["a"]
    assert values["goals_cum"] == pytest.approx((7 + 21) / 2)  # last epoch, mean of the seeds
    assert values["reward"] == pytest.approx(((5 + 9) / 2 + (7 + 11) / 2) / 2)  # last 2 of 6 epochs
    assert "entropy" not in values  # nothing measured


VALUES = {"a": {"m": 3.0, "x": 1.0}, "b": {"m": 1.0, "x": 5.0}, "c": {"m": 2.0}}


@pytest.mark.parametrize("claim, holds", [
    (Claim("", "m", "higher", ("a", "b")), True),
    (Claim("", "m", "higher", ("b", "a")), False),
    (Claim("", "m", "lower", ("b", "c")), True),
    (Claim("", "m", "highest", ("a",)), True),
    (Claim("", "m", "highest", ("c",)), False),
    (Claim("", "m", "lowest", ("b",)), True),
    (Claim("", "m", "group-higher", ("a", "c", "b"), split=2), True),  # 2.5 > 1
    (Claim("", "m", "group-lower", ("a", "b", "c"), split=1), False),  # 3 > 1.5
    (Claim("", "m", "each-lower", ("b", "c", "a"), split=2), True),  # 1, 2 < 3
    (Claim("", "m", "each-lower", ("b", "a", "c"), split=2), False),  # 3 > 2
    (Claim("", "m", "between", low=1.0, high=3.0), True),
    (Claim("", "m", "between", ("a",), low=1.0, high=2.5), False),
    (Claim("", "x", "higher", ("a", "c")), None),  # c has no x: not measured
])
def test_claims_are_checked_on_the_numbers(claim, holds):
    assert check_claim(claim, VALUES)[1] is holds


def test_head_to_head_claims_need_every_pairing():
    matrix = pd.DataFrame([[0, 3, 2], [1, 0, 4], [2, 1, 0]], index=list("abc"), columns=list("abc"), dtype=float)
    assert check_claim(Claim("", "g", "beats", ("a", "b")), {}, matrix)[1] is True  # 3 : 1
    assert check_claim(Claim("", "g", "beats", ("a", "b", "c")), {}, matrix)[1] is False  # 2 : 2 with c
    assert check_claim(Claim("", "g", "group-beats", ("b", "a", "c"), split=1), {}, matrix)[1] is False  # b 1 : 3 a
    assert check_claim(Claim("", "g", "beats", ("a", "d")), {}, matrix)[1] is None
    assert check_claim(Claim("", "g", "beats", ("a", "b")), {}, None)[1] is None


def test_every_claim_of_the_catalog_names_its_arms():
    for exp in EXPERIMENTS.values():
        labels = {a.label for a in exp.arms}
        for claim in exp.claims:
            assert set(claim.arms) <= labels, (exp.name, claim.text)
            check_claim(claim, {})  # every kind is known


# ---------------------------------------------------------------- end to end
SHARING = ("hrl-vs-flat", "beta", "low-levels")
"""The default run's experiments: every kind of arm (TSAC, flat SAC, fixed betas, CNP-B, the
skills) and arms shared between them; all six, with the self-learning arms and the tournament
of play-games, run with -m slow."""


@pytest.fixture(scope="module", params=sizes(SHARING, tuple(EXPERIMENTS)))
def every_experiment(tmp_path_factory, request):
    """The experiments, short, into one output folder; the log of each."""
    out = tmp_path_factory.mktemp("experiments")
    logs = {}
    for name in request.param:
        lines = []
        run = ExperimentRun.open(name, out, resume=False, config=ExperimentConfig(name, out=out, **SHORT),
                                 log=lines.append)
        run.run()
        logs[name] = lines
    return out, logs


def test_every_experiment_writes_its_figures_tables_and_claims(every_experiment):
    out, logs = every_experiment
    for name in logs:
        exp = EXPERIMENTS[name]
        folder = out / name
        for figure in exp.figures:
            assert (folder / f"{figure.id}.png").stat().st_size > 1000, (name, figure.id)
            table = pd.read_csv(folder / f"{figure.id}.csv")
            if figure.id in ("fig4_11", "fig4_13"):
                assert sorted(table["agent"]) == sorted(a.label for a in exp.arms)
            elif figure.id == "fig4_12":
                assert table.shape == (6, 7)
            else:
                assert set(figure.metrics) <= set(table.columns)
                assert sorted(table["arm"].unique()) == sorted(a.label for a in exp.arms)
                assert (table.groupby("arm")["epoch"].max() == 2).all()  # every epoch of every arm
        if exp.table:  # the thesis's table with ours beside it
            assert len(pd.read_csv(folder / f"{exp.table}.csv")) == len(exp.arms)
        claims = pd.read_csv(folder / "claims.csv")
        assert list(claims["thesis"]) == [c.text for c in exp.claims]
        assert set(claims["holds"]) <= {"yes", "no", "n/a"}
        summary = pd.read_csv(folder / "summary.csv")
        assert list(summary["arm"]) == [a.label for a in exp.arms] and (summary["seeds_done"] == 1).all()
        settings = pd.read_csv(folder / "settings.csv")
        assert settings.set_index("setting").loc["critic warmup", "ours"] == "60"  # the scaled warm-up
        report = (folder / "report.md").read_text()
        assert exp.title in report and all(f"{f.id}.png" in report for f in exp.figures)


def test_experiments_share_arms_and_do_not_redo_them(every_experiment):
    out, logs = every_experiment
    # six presets, three fixed betas, flat SAC, CNP-B, skills; of them the default run's:
    # TSAC (OCAD) = learned beta = ATACOM, flat SAC, three fixed betas, CNP-B, skills.
    assert len(list((out / "arms").iterdir())) == (12 if "play-games" in logs else 7)
    assert any("TSAC (OCAD)" in line and "started" in line for line in logs["hrl-vs-flat"])
    assert any("learned beta" in line and "done before, not redone" in line for line in logs["beta"])
    assert any("ATACOM" in line and "done before" in line for line in logs["low-levels"])
    if "play-games" in logs:
        assert all("started" not in line for line in logs["play-games"] if line.startswith("["))


def test_the_learned_beta_is_measured_on_the_replay(every_experiment):
    out, _ = every_experiment
    histogram = pd.read_csv(out / "beta" / "fig4_7_histogram.csv")
    assert len(histogram) == 20 and histogram["share"].sum() == pytest.approx(1.0)
    run = out / "arms" / "tsac-sl-origin-atacom-learned-s0"
    seen = pd.read_csv(run / "epochs.csv")["env_steps"]
    assert histogram["states"].sum() == seen.iloc[-1] - seen.iloc[-2]  # the last epoch's rows
    whole = json.loads((run / "beta_histogram.json").read_text())
    assert whole["states_whole_replay"] == seen.iloc[-1] and 0.0 <= whole["mean_whole_replay"] <= 1.0


def test_the_tournament_plays_every_pairing_both_sides(every_experiment):
    from league.tournament import read_games

    out, logs = every_experiment
    if "play-games" not in logs:
        pytest.skip("play-games runs with -m slow (its six self-learning arms)")
    games = read_games(out / "play-games" / "tournament" / "games.csv")
    assert len(games) == 21 * 2  # seven agents (six and the baseline), one seed, both sides
    assert {int(g["steps"]) for g in games} == {100}
    assert (out / "play-games" / "tournament" / "ratings.csv").is_file()


def test_a_report_is_rewritten_from_the_files_alone(every_experiment, capsys):
    out, logs = every_experiment
    claims = out / "beta" / "claims.csv"
    before = claims.read_text()
    claims.unlink()
    assert main(["experiment", "report", str(out / "beta")]) == 0
    assert claims.read_text() == before
    capsys.readouterr()
    assert main(["experiment", "report", str(out)]) == 0
    assert capsys.readouterr().out.count("wrote") == len(logs)


def ctrl_c_at_first_epoch():
    """A log that raises KeyboardInterrupt (Ctrl-C) at the end of the first arm's first epoch."""
    def log(line: str) -> None:
        if line.startswith("epoch 1:"):
            raise KeyboardInterrupt
    return log


def test_a_killed_experiment_resumes_where_it_stopped(tmp_path):
    """A kill (Ctrl-C) at the first arm's first epoch's end, then --resume: every epoch once."""
    config = ExperimentConfig("hrl-vs-flat", out=tmp_path, **SHORT)
    with pytest.raises(KeyboardInterrupt):
        ExperimentRun.open("hrl-vs-flat", tmp_path, resume=False, config=config, log=ctrl_c_at_first_epoch()).run()
    first = arm_league_config(config, EXPERIMENTS["hrl-vs-flat"].arms[0], 0)
    assert arm_state(first) == "partial"
    lines = []
    ExperimentRun.open("hrl-vs-flat", tmp_path, resume=True, config=None, log=lines.append, local=True).run()
    assert any("resumed" in line for line in lines)
    for arm in EXPERIMENTS["hrl-vs-flat"].arms:
        epochs = pd.read_csv(arm_dir(config, arm, 0) / "epochs.csv")
        assert list(epochs["epoch"]) == [1, 2]
    assert (tmp_path / "hrl-vs-flat" / "fig4_6.png").is_file()


def test_a_damaged_arm_checkpoint_is_a_clear_error(tmp_path):
    config = ExperimentConfig("hrl-vs-flat", out=tmp_path, **SHORT)
    with pytest.raises(KeyboardInterrupt):
        ExperimentRun.open("hrl-vs-flat", tmp_path, resume=False, config=config, log=ctrl_c_at_first_epoch()).run()
    run = arm_dir(config, EXPERIMENTS["hrl-vs-flat"].arms[0], 0)
    (run / "checkpoints" / "latest").write_text("ckpt-e9999\n")
    with pytest.raises(ExperimentError, match="arm TSAC \\(OCAD\\) \\(seed 0\\)"):
        ExperimentRun.open("hrl-vs-flat", tmp_path, resume=True, config=None, log=lambda line: None, local=True).run()


def test_an_arm_of_another_budget_is_refused(tmp_path):
    config = ExperimentConfig("hrl-vs-flat", out=tmp_path, **SHORT)
    ExperimentRun.open("hrl-vs-flat", tmp_path, resume=False, config=config, log=lambda line: None).run()
    other = replace(config, name="beta", budget=scaled(600))
    with pytest.raises(ExperimentError, match="other settings .*steps_per_epoch"):
        ExperimentRun.open("beta", tmp_path, resume=False, config=other, log=lambda line: None).run()


def test_the_cli_refuses_bad_runs(tmp_path, capsys):
    out = str(tmp_path)
    assert main(["experiment", "run", "beta", "--resume", "--out", out]) == 2
    assert "no beta experiment to resume" in capsys.readouterr().err
    assert main(["experiment", "report", out]) == 2
    assert "holds no experiment" in capsys.readouterr().err
    (tmp_path / "beta").mkdir()
    (tmp_path / "beta" / "experiment.json").write_text("{not json")
    assert main(["experiment", "run", "beta", "--resume", "--out", out]) == 2
    assert "beta" in capsys.readouterr().err
    assert main(["experiment", "run", "beta", "--out", out, *SHORT_FLAGS]) == 2
    assert "already holds a beta experiment" in capsys.readouterr().err
    assert main(["experiment", "run", "beta", "--resume", "--budget", "500", "--seeds", "2", "--out", out]) == 2
    assert "recorded settings; drop --seeds, --budget" in capsys.readouterr().err
    for argv in (["experiment", "run", "betas"], ["experiment", "run", "beta", "--budget", "0"],
                 ["experiment", "run", "beta", "--budget", "100", "--preset-budget", "thesis"]):
        with pytest.raises(SystemExit) as stop:
            main(argv)
        assert stop.value.code == 2


def test_the_cli_lists_and_runs_an_experiment(tmp_path, capsys):
    assert main(["experiment", "list"]) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in EXPERIMENTS) and "Figs. 4.11-4.13" in listed
    assert main(["experiment", "run", "curriculum", "--out", str(tmp_path), *SHORT_FLAGS]) == 0
    out = capsys.readouterr().out
    assert "2 epochs x 150 env steps" in out and "wrote" in out
    assert pd.read_csv(Path(tmp_path) / "curriculum" / "fig4_9.csv")["arm"].nunique() == 3


@pytest.mark.slow  # 70-100 s on 2 cores: a Ray of 4 CPUs, two arm tasks and their workers
def test_arms_train_side_by_side_as_ray_tasks(tmp_path):
    """--parallel-arms: both arms of hrl-vs-flat at once, each a Ray task with its worker actor."""
    import ray

    from league.ray_runtime import init_ray

    config = ExperimentConfig("hrl-vs-flat", out=tmp_path, parallel_arms=2, **(SHORT | {"local": False}))
    init_ray(num_cpus=4, dashboard=False)  # two arm tasks and their two workers
    try:
        lines = []
        ExperimentRun.open("hrl-vs-flat", tmp_path, resume=False, config=config, log=lines.append).run()
    finally:
        ray.shutdown()
    assert sum("training as a Ray task (2 at once)" in line for line in lines) == 1
    for arm in EXPERIMENTS["hrl-vs-flat"].arms:
        assert list(pd.read_csv(arm_dir(config, arm, 0) / "epochs.csv")["epoch"]) == [1, 2]
    assert (tmp_path / "hrl-vs-flat" / "fig4_6.png").is_file()
    with pytest.raises(ValueError, match="parallel-arms"):
        replace(config, local=True)


def test_parallel_arms_need_ray(tmp_path):
    """The default run's part of --parallel-arms (its Ray tasks run with -m slow, above)."""
    with pytest.raises(ValueError, match="parallel-arms"):
        ExperimentConfig("hrl-vs-flat", out=tmp_path, parallel_arms=2, **SHORT)
    assert ExperimentConfig("hrl-vs-flat", out=tmp_path, parallel_arms=2, **(SHORT | {"local": False})).parallel_arms == 2
