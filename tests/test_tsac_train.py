"""Training runs end to end: checkpoints round-trip exactly, a resumed run continues as the
uninterrupted one, bad checkpoints fail clearly, and trained agents play matches."""

from __future__ import annotations

import json
import pickle
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from agents.learned import load_learned_agent
from agents.registry import make_agent
from agents.rl.replay import Batch
from checkpoints.files import CheckpointError
from agents.tsac import ActingMode, TerminationValue, TsacConfig, TsacLearner
from envs.tasks import Task
from league.cli import main
from league.match import MatchConfig, play_match
from league.train import Trainer, TrainConfig, resume_config

SMALL = TsacConfig(hidden=(32, 32), batch_size=32, buffer_size=5_000, critic_warmup=150, actor_warmup=150,
                   termination_warmup=150, mc_samples=8)


def small_run(tmp_path: Path, name: str, steps: int, algo: str = "tsac", **kw) -> TrainConfig:
    return TrainConfig(run_dir=tmp_path / name, task=Task.HIT, opponent="hold", algo=algo, steps=steps,
                       epoch_steps=300, learner=SMALL, torch_threads=1, seed=4, **kw)


def filled_learner(seed: int = 0, **overrides) -> TsacLearner:
    learner = TsacLearner(replace(SMALL, critic_warmup=0, actor_warmup=0, termination_warmup=0, **overrides), seed=seed)
    g = torch.Generator().manual_seed(seed)
    n = 200
    learner.add_batch(Batch.one_step(torch.randn(n, 20, generator=g), torch.rand(n, 2, generator=g),
                                     torch.rand(n, 2, generator=g), torch.randn(n, generator=g),
                                     torch.randn(n, 20, generator=g), torch.zeros(n)))
    for _ in range(3):
        learner.update()
    return learner


def test_checkpoint_round_trip_gives_identical_actions_and_next_update(tmp_path):
    learner = filled_learner()
    learner.save(tmp_path / "ckpt")
    loaded = TsacLearner.load(tmp_path / "ckpt")
    assert loaded.steps_seen == learner.steps_seen and loaded.updates == learner.updates
    assert loaded.alpha == learner.alpha
    obs = np.random.default_rng(0).normal(size=20).astype(np.float32)
    a, b = (load_learned_agent(tmp_path / "ckpt", mode=ActingMode.SAMPLE, seed=5).policy for _ in range(2))
    assert [a.option(obs).tolist() for _ in range(5)] == [b.option(obs).tolist() for _ in range(5)]
    with torch.no_grad():
        assert torch.equal(learner.actor.mode(torch.from_numpy(obs)[None]), loaded.actor.mode(torch.from_numpy(obs)[None]))
    # Same batch, same noise, same optimiser state: equal metrics, bit for bit (NaN where a
    # metric is not computed, e.g. the state value's loss of a Monte Carlo learner).
    np.testing.assert_array_equal(learner.update(), loaded.update())
    np.testing.assert_array_equal(learner.update(), loaded.update())


def test_a_state_value_round_trips_through_a_checkpoint(tmp_path):
    learner = filled_learner(termination_value=TerminationValue.NETWORK)
    learner.save(tmp_path / "ckpt")
    loaded = TsacLearner.load(tmp_path / "ckpt")
    assert loaded.config.termination_value is TerminationValue.NETWORK
    for a, b in zip(learner.value.parameters(), loaded.value.parameters()):
        assert torch.equal(a, b)
    first, again = learner.update(), loaded.update()
    assert np.isfinite(first.value_loss)
    np.testing.assert_array_equal(first, again)  # the value's Adam state came back too
    for a, b in zip(learner.value.parameters(), loaded.value.parameters()):
        assert torch.equal(a, b)


def test_corrupted_or_truncated_checkpoint_names_the_file(tmp_path):
    learner = filled_learner()
    learner.save(tmp_path / "ckpt")
    weights = tmp_path / "ckpt" / "learner.safetensors"
    good = weights.read_bytes()
    weights.write_bytes(good[: len(good) // 2])
    with pytest.raises(CheckpointError, match="learner.safetensors"):
        TsacLearner.load(tmp_path / "ckpt")
    corrupted = bytearray(good)
    corrupted[len(good) // 2] ^= 0xFF
    weights.write_bytes(bytes(corrupted))
    with pytest.raises(CheckpointError, match="learner.safetensors.*corrupted"):
        TsacLearner.load(tmp_path / "ckpt")
    (tmp_path / "ckpt" / "learner.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="learner.json"):
        TsacLearner.load(tmp_path / "ckpt")
    with pytest.raises(CheckpointError, match="learner.json"):
        TsacLearner.load(tmp_path / "nowhere")


class _Tripwire:
    def __reduce__(self):
        return (Path.touch, (Path(_Tripwire.marker),))


def test_loading_never_unpickles(tmp_path):
    learner = filled_learner()
    learner.save(tmp_path / "ckpt")
    _Tripwire.marker = str(tmp_path / "pwned")
    for name in ("policy.safetensors", "learner.safetensors"):
        payload = pickle.dumps({"actor.trunk.0.weight": _Tripwire()})
        (tmp_path / "ckpt" / name).write_bytes(payload)
    state = (tmp_path / "ckpt" / "learner.json").read_text()
    # Even with hashes that match the pickles, the files are refused as non-safetensors.
    import hashlib
    import json

    meta = json.loads(state)
    for key in ("weights", "policy"):
        meta[key]["sha256"] = hashlib.sha256((tmp_path / "ckpt" / meta[key]["file"]).read_bytes()).hexdigest()
    (tmp_path / "ckpt" / "learner.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="not a valid safetensors"):
        TsacLearner.load(tmp_path / "ckpt")
    with pytest.raises(CheckpointError, match="not a valid safetensors"):
        load_learned_agent(tmp_path / "ckpt")
    assert not (tmp_path / "pwned").exists()


def _comparable(path: Path) -> list[str]:
    return path.read_text().splitlines()


def test_resume_continues_exactly_as_the_uninterrupted_run(tmp_path):
    full = Trainer(small_run(tmp_path, "full", 900))
    full.run(progress=False)
    first = Trainer(small_run(tmp_path, "split", 400))
    first.run(progress=False)
    stop = first.env_steps
    resumed = Trainer(resume_config(tmp_path / "split", steps=900), resume=True)
    assert resumed.env_steps == stop
    resumed.run(progress=False)
    assert _comparable(tmp_path / "split" / "episodes.csv") == _comparable(tmp_path / "full" / "episodes.csv")
    drop = ("steps_per_s", "updates_per_s", "wall_s")
    import pandas as pd

    a = pd.read_csv(tmp_path / "full" / "epochs.csv").drop(columns=list(drop))
    b = pd.read_csv(tmp_path / "split" / "epochs.csv").drop(columns=list(drop))
    pd.testing.assert_frame_equal(a, b)
    assert full.learner.updates > 0 and resumed.learner.updates == full.learner.updates
    for p, q in zip(full.learner.actor.parameters(), resumed.learner.actor.parameters()):
        assert torch.equal(p, q)


def test_resume_drops_rows_written_after_the_checkpoint(tmp_path):
    config = small_run(tmp_path, "run", 400)
    Trainer(config).run(progress=False)
    episodes = tmp_path / "run" / "episodes.csv"
    n_rows = len(episodes.read_text().splitlines())
    with open(episodes, "a") as f:  # as if the process died after logging one more episode
        f.write(episodes.read_text().splitlines()[-1] + "\n")
        f.write("17,123,4")  # and a torn line
    Trainer(resume_config(tmp_path / "run"), resume=True)
    assert len(episodes.read_text().splitlines()) == n_rows


def test_trained_agents_play_matches_safely_and_load_by_path(tmp_path):
    for algo in ("tsac", "sac"):
        trainer = Trainer(small_run(tmp_path, algo, 400, algo=algo))
        trainer.run(progress=False)
        agent = make_agent(str(tmp_path / algo))
        assert len(agent.weights_sha256) == 64
        result = play_match(agent, make_agent("baseline"), MatchConfig(steps=300, seed=1))
        assert result.players["home"].violation_steps == 0
        latest = (tmp_path / algo / "checkpoints" / "latest").read_text().strip()
        direct = load_learned_agent(tmp_path / algo / "checkpoints" / latest)
        assert direct.weights_sha256 == agent.weights_sha256
        learner_json = json.loads((tmp_path / algo / "checkpoints" / latest / "learner.json").read_text())
        assert learner_json["kind"] == algo  # the registry's kind, which the loaders go by


def test_training_metrics_are_consistent(tmp_path):
    trainer = Trainer(small_run(tmp_path, "m", 700))
    trainer.run(progress=False)
    import pandas as pd

    episodes = pd.read_csv(tmp_path / "m" / "episodes.csv")
    terms = [c for c in episodes.columns if c.startswith("reward_")]
    np.testing.assert_allclose(episodes[terms].sum(axis=1), episodes["reward"], atol=1e-3)
    assert episodes["length"].sum() == trainer.env_steps == episodes["env_steps"].iloc[-1]
    assert (episodes["violations"] == 0).all()
    assert episodes["beta_mean"].between(0, 1).all()
    epochs = pd.read_csv(tmp_path / "m" / "epochs.csv")
    assert epochs["episodes"].sum() <= len(episodes) and len(epochs) == 2
    assert epochs["updates"].iloc[-1] > 0


def test_cli_train_resume_and_plot(tmp_path, capsys):
    run = tmp_path / "cli"
    args = ["train", "--task", "hit", "--opponent", "hold", "--steps", "300", "--run-dir", str(run), "--warmup", "100",
            "--mc-samples", "4", "--epoch-steps", "200", "--threads", "1", "--no-progress", "--beta", "fixed:0.5",
            "--hidden", "32,32", "--batch-size", "32"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "success_rate=" in out and "wrote" in out
    assert main(args) == 2  # the run exists
    assert "already holds a run" in capsys.readouterr().err
    assert main(["train", "--resume", str(run), "--steps", "500", "--no-progress"]) == 0
    assert "resumed at" in capsys.readouterr().out
    assert main(["plot", str(run)]) == 0
    assert (run / "training.png").stat().st_size > 10_000


@pytest.mark.parametrize("bad, message", [
    (["--beta", "fixed:1.5"], "--beta"),
    (["--beta", "sometimes"], "--beta"),
    (["--steps", "0"], "positive integer"),
    (["--utd", "-1"], "ratio"),
    (["--task", "juggle"], "invalid choice"),
    (["--fault-reward", "10"], "penalty"),
    (["--n-step", "0"], "positive integer"),
    (["--termination-every", "0"], "--termination-every"),
])
def test_cli_train_rejects_bad_flags(bad, message, capsys, tmp_path):
    with pytest.raises(SystemExit) as exit_info:
        main(["train", "--run-dir", str(tmp_path / "x"), *bad])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_fault_reward_reaches_the_training_env_and_survives_resume(tmp_path):
    from league.cli import _reward_config, build_parser

    args = build_parser().parse_args(["train", "--fault-reward", "-66.7"])
    config = TrainConfig(run_dir=tmp_path / "run", task=Task.GAME, opponent="hold", steps=10, reward=_reward_config(args))
    trainer = Trainer(config)
    assert trainer.env.env.config.reward.fault == -66.7
    assert resume_config(tmp_path / "run").reward == config.reward


def test_cli_train_unknown_opponent_and_missing_resume(capsys, tmp_path):
    assert main(["train", "--opponent", "nobody", "--run-dir", str(tmp_path / "x")]) == 2
    assert "unknown agent 'nobody'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    assert main(["train", "--resume", str(tmp_path / "none")]) == 2
    assert "run.json" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "none")]) == 2
    assert main(["train", "--demos", "100", "--demo-fraction", "2", "--run-dir", str(tmp_path / "x")]) == 2
    assert "demo fraction must be in (0, 1)" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_checkpoint_that_fails_to_load_is_a_clear_agent_error(tmp_path):
    trainer = Trainer(small_run(tmp_path, "r", 300))
    trainer.run(progress=False)
    latest = (tmp_path / "r" / "checkpoints" / "latest").read_text().strip()
    policy = tmp_path / "r" / "checkpoints" / latest / "policy.safetensors"
    policy.write_bytes(policy.read_bytes()[:100])
    with pytest.raises(ValueError, match="does not load.*policy.safetensors"):
        make_agent(str(tmp_path / "r"))
    shutil.rmtree(tmp_path / "r" / "checkpoints")
    with pytest.raises(ValueError, match="does not load"):
        make_agent(str(tmp_path / "r"))


def test_sigterm_stops_league_train_after_saving_a_checkpoint(tmp_path):
    """`kill` (or `docker stop`) saves where the run stands and exits 130, like Ctrl-C."""
    import signal
    import subprocess
    import sys
    import time

    run = tmp_path / "term"
    proc = subprocess.Popen([sys.executable, "-m", "league.cli", "train", "--task", "hit", "--opponent", "hold",
                             "--steps", "100000", "--warmup", "100000", "--epoch-steps", "100000", "--threads", "1",
                             "--run-dir", str(run), "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # until an episode has been logged
        episodes = run / "episodes.csv"
        if episodes.exists() and len(episodes.read_text().splitlines()) > 1:
            break
        time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode()[-500:]
    assert (run / "checkpoints" / "latest").is_file()
    assert "league train --resume" in err.decode()


def test_a_cnpb_low_level_run_trains_saves_and_plays_over_cnpb(tmp_path, capsys):
    """`--low-level cnpb`: 4-D options [x, y, rho, eta] in the box, the CNP-B controller in
    training and in the saved agent, the run's config surviving the round trip."""
    from agents.hierarchical.low_level import LowLevel
    from controllers.cnpb.controller import CnpbController

    run = tmp_path / "cnpb"
    assert main(["train", "--task", "hit", "--opponent", "hold", "--steps", "300", "--run-dir", str(run), "--warmup",
                 "100", "--mc-samples", "4", "--epoch-steps", "300", "--threads", "1", "--no-progress", "--hidden",
                 "32,32", "--batch-size", "32", "--low-level", "cnpb"]) == 0
    config = resume_config(run)
    assert config.learner.low_level is LowLevel.CNPB
    assert (config.learner.option_low, config.learner.option_high) == LowLevel.CNPB.option_box
    agent = load_learned_agent(run)
    assert isinstance(agent.controller, CnpbController)
    from envs import constants as C

    obs = np.zeros(20)
    obs[6:13] = C.Q_HOME
    agent.reset(seed=0)
    agent.act(obs)
    low, high = (np.array(b) for b in LowLevel.CNPB.option_box)
    assert agent.last_option.shape == (4,) and np.all(agent.last_option >= low) and np.all(agent.last_option <= high)
    result = play_match(agent, make_agent("hold"), MatchConfig(steps=300, seed=1))
    assert result.players["home"].violation_steps == 0  # the verified controller
    # Demonstrations are ATACOM's (x, y) targets: refused for CNP-B, clearly.
    assert main(["train", "--low-level", "cnpb", "--demos", "100", "--run-dir", str(tmp_path / "d")]) == 2
    assert "CNP-B low level takes none" in capsys.readouterr().err
    with pytest.raises(ValueError, match="cnpb low level takes 4-D options"):
        TsacConfig(low_level=LowLevel.CNPB)


def test_the_literal_form_takes_the_monte_carlo_v_by_itself(capsys, tmp_path):
    """`--form literal` alone was a ValueError (the antithetic default is the code form's);
    the literal equations have one estimate of V, and the flag now asks for it."""
    from agents.tsac import TerminationValue, TsacForm
    from league.cli import _learner_config, build_parser

    literal = _learner_config(build_parser().parse_args(["train", "--form", "literal"]))
    assert literal.form is TsacForm.LITERAL and literal.termination_value is TerminationValue.MONTE_CARLO
    code = _learner_config(build_parser().parse_args(["train"]))
    assert code.form is TsacForm.CODE and code.termination_value is TerminationValue.ANTITHETIC
    # An explicit estimate the literal form cannot take stays one clear error.
    assert main(["train", "--form", "literal", "--termination-value", "antithetic",
                 "--run-dir", str(tmp_path / "x")]) == 2
    assert "termination_value 'antithetic'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
