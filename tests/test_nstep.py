"""n-step returns: rows computed by hand, n = 1 is the 1-step transition, the learner's
target bootstraps gamma ** steps later at the option held there, and a training run and a
league worker produce n-step rows."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from agents.rl.nstep import NStep, rows_to_batch
from agents.rl.replay import Batch
from agents.tsac import TsacConfig, TsacLearner
from envs.tasks import Task
from league.train import Trainer, TrainConfig


def steps(n: int, done_last: bool):
    """n transitions with obs t, options 10 t, rewards 1, 2, 4, ..."""
    for t in range(n):
        yield (np.array([t], np.float32), np.array([10.0 * (t - 1)]), np.array([10.0 * t]), 2.0**t,
               np.array([t + 1], np.float32), done_last and t == n - 1)


def test_rows_by_hand_at_a_termination_and_at_a_truncation():
    for done_last in (True, False):
        acc = NStep(3, gamma=0.5)
        rows = []
        for step in steps(5, done_last):
            rows += acc.push(*step)
        rows += acc.end_episode()
        assert len(rows) == 5 and acc.end_episode() == []
        by_start = {int(r.obs[0]): r for r in rows}
        # row 0: r0 + g r1 + g^2 r2 = 1 + 0.5 * 2 + 0.25 * 4 = 3, bootstrapped at s3 holding w2
        r = by_start[0]
        assert r.reward == pytest.approx(3.0) and r.next_obs[0] == 3 and r.option_boot[0] == 20.0 and r.steps == 3
        assert r.option[0] == 0.0 and r.option_prev[0] == -10.0 and r.done == 0.0
        # row 3: cut by the episode's end: r3 + g r4 = 8 + 8 = 16, at s5 holding w4
        r = by_start[3]
        assert r.reward == pytest.approx(16.0) and r.next_obs[0] == 5 and r.option_boot[0] == 40.0 and r.steps == 2
        assert r.done == float(done_last)
        r = by_start[4]
        assert r.reward == pytest.approx(16.0) and r.steps == 1 and r.done == float(done_last)


def test_one_step_rows_are_the_transitions_themselves():
    acc = NStep(1, gamma=0.9)
    rows = [row for step in steps(4, True) for row in acc.push(*step)]
    batch = rows_to_batch(rows)
    raw = list(steps(4, True))
    expected = Batch.one_step(*(torch.as_tensor(np.asarray(c, dtype=np.float32)) for c in zip(*raw)))
    for name in Batch._fields:
        assert torch.equal(getattr(batch, name), getattr(expected, name)), name


def test_bad_n_is_an_error():
    with pytest.raises(ValueError, match="n >= 1"):
        NStep(0, 0.99)
    with pytest.raises(ValueError, match="n_step"):
        TsacConfig(n_step=0)


def test_the_target_bootstraps_gamma_to_the_steps_at_the_option_held_there():
    small = TsacConfig(hidden=(16, 16), batch_size=4, buffer_size=64, critic_warmup=0, actor_warmup=0,
                       termination_warmup=0, mc_samples=3, gamma=0.9)
    n_step, one_step = TsacLearner(replace(small, n_step=3), seed=2), TsacLearner(small, seed=2)
    g = torch.Generator().manual_seed(0)
    obs, s2 = torch.randn(4, 20, generator=g), torch.randn(4, 20, generator=g)
    option, held = torch.rand(4, 2, generator=g), torch.rand(4, 2, generator=g)
    ret, done, m = torch.tensor([1.0, -2.0, 0.5, 3.0]), torch.tensor([0.0, 0.0, 1.0, 0.0]), torch.tensor([3.0, 2.0, 3.0, 1.0])
    rows = Batch(obs, option, option, ret, s2, done, held, m)
    # the same rows as 1-step transitions of the held option with no reward: y = gamma U(s', held)
    plain = Batch.one_step(obs, option, held, torch.zeros(4), s2, done)
    noise = torch.randn(4 + 4 * 3, 2, generator=g)
    keep = torch.tensor([True, False, True, False])
    y = n_step.targets(rows, noise=noise, keep=keep)
    u = one_step.targets(plain, noise=noise, keep=keep)
    expected = ret + 0.9**m * (1 - done) * u.y / 0.9
    assert torch.allclose(y.y, expected, atol=1e-5)
    assert torch.allclose(y.advantage, u.advantage) and torch.equal(y.option_judged, u.option_judged)


def test_a_training_run_stores_n_step_rows_for_every_step(tmp_path):
    learner = TsacConfig(hidden=(32, 32), batch_size=32, buffer_size=5_000, critic_warmup=150, actor_warmup=150,
                         termination_warmup=150, mc_samples=4, fixed_beta=0.5, n_step=4)
    trainer = Trainer(TrainConfig(run_dir=tmp_path / "run", task=Task.HIT, opponent="hold", steps=400, epoch_steps=200,
                                  learner=learner, torch_threads=1, seed=1))
    trainer.run(progress=False)
    buffer = trainer.learner.buffer
    assert len(buffer) == trainer.env_steps  # every step starts one row
    stored = {name: buffer._store[name][: len(buffer)] for name in ("steps", "done", "next_obs", "obs")}
    assert set(stored["steps"].unique().tolist()) <= {1.0, 2.0, 3.0, 4.0}
    full = stored["steps"] == 4
    assert full.float().mean() > 0.8  # shorter rows only at an episode's last three steps
    # a full row whose successor is full too ends inside its episode: its s' starts the row 4 on
    idx = torch.nonzero(full[:-4] & full[1:-3]).squeeze(1)
    assert torch.equal(stored["next_obs"][idx], stored["obs"][idx + 4])
    assert trainer.learner.updates > 0


def test_a_league_worker_returns_n_step_rows_cut_at_each_episode_end():
    from agents.tsac.learner import config_to_json
    from envs.rewards import RewardConfig
    from league.workers import MatchWorker, OpponentSpec

    config = TsacConfig(hidden=(16, 16), n_step=3, fixed_beta=0.5)
    worker = MatchWorker(0, config_to_json(config), horizon=100)
    result = worker.play([(OpponentSpec("hold"), 0), (OpponentSpec("hold"), 1)], RewardConfig(), version=0,
                         random_options=True)
    batch = result.batch
    lengths = [s.row["length"] for s in result.episodes]
    assert batch.obs.shape[0] == sum(lengths)
    ends = np.cumsum(lengths)
    expected = np.concatenate([np.minimum(3, np.arange(n, 0, -1)) for n in lengths])
    assert batch.steps.tolist() == expected.tolist()  # 3 everywhere but each episode's last two rows
    # the last row of each episode is its last transition: 1 step, bootstrapped at the option it held
    for end in ends:
        assert torch.equal(batch.option_boot[end - 1], batch.option[end - 1])


def test_a_replay_file_written_before_n_step_rows_loads_as_one_step_rows(tmp_path):
    from agents.rl.replay import ReplayBuffer
    from checkpoints.files import save_tensors

    g = torch.Generator().manual_seed(3)
    old = {"obs": torch.randn(5, 4, generator=g), "option_prev": torch.rand(5, 2, generator=g),
           "option": torch.rand(5, 2, generator=g), "reward": torch.randn(5, generator=g),
           "next_obs": torch.randn(5, 4, generator=g), "done": torch.zeros(5)}
    sha = save_tensors(tmp_path / "replay.safetensors", old)
    buffer = ReplayBuffer(8, 4, 2)
    buffer.load(tmp_path / "replay.safetensors", {"sha256": sha, "size": 5, "pos": 5})
    assert torch.equal(buffer._store["option_boot"][:5], old["option"])
    assert torch.equal(buffer._store["steps"][:5], torch.ones(5))
