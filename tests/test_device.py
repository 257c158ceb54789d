"""The learner's device: 'auto' picks CUDA where torch sees one, a missing GPU is a clear
error, and the update, checkpoints and published weights work wherever the learner lives
(the CUDA cases run only where CUDA exists)."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from agents.rl.runtime import resolve_device
from agents.tsac import TsacConfig, TsacLearner
from league.cli import main

CUDA = pytest.mark.skipif(not torch.cuda.is_available(), reason="torch sees no CUDA GPU on this machine")
TINY = TsacConfig(hidden=(32, 32), batch_size=32, buffer_size=1000, critic_warmup=0, actor_warmup=0,
                  termination_warmup=0, mc_samples=4)


def test_auto_is_cuda_where_present_else_cpu_and_bad_devices_are_errors():
    assert resolve_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    assert resolve_device("cpu") == torch.device("cpu")
    for bad in ("tpu", "gpu0", "mps"):
        with pytest.raises(ValueError, match="unknown device"):
            resolve_device(bad)
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="no CUDA GPU"):
            resolve_device("cuda")


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the error where there is no GPU")
def test_train_with_cuda_and_no_gpu_is_one_line_before_anything_is_written(tmp_path, capsys):
    assert main(["train", "--steps", "10", "--device", "cuda", "--run-dir", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "no CUDA GPU" in err and len(err.strip().splitlines()) == 1 and not (tmp_path / "r").exists()


def _filled(device, config: TsacConfig = TINY) -> TsacLearner:
    learner = TsacLearner(config, seed=3, device=device)
    rng = np.random.default_rng(0)
    for _ in range(64):
        learner.add(rng.normal(size=20), rng.uniform(0.7, 1.2, 2), rng.uniform(0.7, 1.2, 2), float(rng.normal()),
                    rng.normal(size=20), bool(rng.random() < 0.1))
    return learner


def _roundtrip(device, tmp_path):
    learner = _filled(device)
    for _ in range(3):
        metrics = learner.update()
    assert np.isfinite(metrics.critic_loss) and learner.updates == 3
    published = learner.policy_tensors()
    assert all(t.device.type == "cpu" for t in published.values())
    learner.save(tmp_path / "ckpt")
    again = TsacLearner.load(tmp_path / "ckpt", device=device)
    assert again.device == learner.device and len(again.buffer) == 64
    for (k, a), b in zip(learner.actor.state_dict().items(), again.actor.state_dict().values()):
        torch.testing.assert_close(a, b, msg=k)
    return learner


def test_the_learner_updates_saves_and_publishes_on_the_cpu(tmp_path):
    learner = _roundtrip(torch.device("cpu"), tmp_path)
    assert learner.buffer.device.type == "cpu"


@CUDA
def test_the_learner_updates_saves_and_publishes_on_cuda(tmp_path):
    learner = _roundtrip(torch.device("cuda"), tmp_path)
    assert next(learner.critic.parameters()).is_cuda and learner.buffer.device.type == "cuda"
    # A CUDA checkpoint resumes on the CPU too (the weights are the same numbers).
    cpu = TsacLearner.load(tmp_path / "ckpt", device="cpu")
    torch.testing.assert_close(cpu.policy_tensors()["actor.net.weights.0"], learner.policy_tensors()["actor.net.weights.0"])


@CUDA
def test_single_process_training_runs_with_a_cuda_learner(tmp_path):
    assert main(["train", "--task", "hit", "--opponent", "hold", "--steps", "400", "--warmup", "100", "--epoch-steps",
                 "200", "--hidden", "32,32", "--batch-size", "32", "--mc-samples", "4", "--device", "cuda",
                 "--run-dir", str(tmp_path / "r"), "--no-progress"]) == 0


def _stepped(learner: TsacLearner, updates: int, asynchronous: bool):
    metrics = [learner.update_async() if asynchronous else learner.update() for _ in range(updates)]
    return metrics, learner.drain_metrics()


def test_async_updates_are_the_same_steps_and_their_metrics_sum_on_the_device():
    a, b = _filled("cpu"), _filled("cpu")
    per_update, _ = _stepped(a, 5, asynchronous=False)
    _, (updates, sums, counts) = _stepped(b, 5, asynchronous=True)
    assert updates == 5
    for (k, x), y in zip(a.critic.state_dict().items(), b.critic.state_dict().values()):
        assert torch.equal(x, y), k
    for field in per_update[0]._fields:
        values = [getattr(m, field) for m in per_update if np.isfinite(getattr(m, field))]
        assert counts[field] == len(values) and sums[field] == pytest.approx(sum(values), rel=1e-6), field
    assert b.drain_metrics()[0] == 0 and b.drain_metrics()[2]["critic_loss"] == 0  # drained


def test_graphable_draws_cover_the_filled_rows_as_the_buffer_grows():
    from agents.rl.replay import ReplayBuffer

    buffer, g = ReplayBuffer(100, 1, 1), torch.Generator().manual_seed(0)
    for i in range(10):
        buffer.add([i], [0], [0], 0.0, [i], False)
    first = buffer.sample(2000, g, graphable=True).obs.squeeze(1)
    assert set(first.tolist()) == set(range(10))
    for i in range(10, 40):
        buffer.add([i], [0], [0], 0.0, [i], False)
    later = buffer.sample(4000, g, graphable=True).obs.squeeze(1)
    assert set(later.tolist()) == set(range(40))


@CUDA
def test_on_cuda_the_update_is_captured_once_and_replayed(tmp_path):
    learner = _filled("cuda")
    assert learner.cuda_graph
    for _ in range(learner._GRAPH_WARMUPS + 20):
        learner.update_async()
    assert learner._graphs and learner.updates == learner._GRAPH_WARMUPS + 20
    updates, sums, counts = learner.drain_metrics()
    assert updates == counts["critic_loss"] == learner.updates and np.isfinite(sums["critic_loss"])
    losses = [learner.update().critic_loss for _ in range(5)]
    assert len(set(losses)) == 5  # each replay draws a fresh minibatch
    learner.save(tmp_path / "ckpt")
    again = TsacLearner.load(tmp_path / "ckpt", device="cuda")
    torch.testing.assert_close(again.policy_tensors()["actor.net.weights.0"],
                               learner.policy_tensors()["actor.net.weights.0"])
    assert np.isfinite(again.update().critic_loss)


@CUDA
def test_on_cuda_a_delayed_termination_captures_one_graph_per_kind_of_step():
    learner = _filled("cuda", replace(TINY, termination_every=2))
    for _ in range(2 * (learner._GRAPH_WARMUPS + 1)):
        learner.update_async()
    assert set(learner._graphs) == {True, False}
    stepped = []
    for _ in range(4):  # replays only from here on
        before = [p.clone() for p in learner.termination.parameters()]
        learner.update_async()
        stepped.append(not all(torch.equal(a, b) for a, b in zip(before, learner.termination.parameters())))
    assert stepped == [True, False, True, False]
