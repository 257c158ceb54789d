"""The learner's device: 'auto' picks CUDA where torch sees one, a missing GPU is a clear
error, and the update, checkpoints and published weights work wherever the learner lives
(the CUDA cases run only where CUDA exists)."""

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


def _filled(device) -> TsacLearner:
    learner = TsacLearner(TINY, seed=3, device=device)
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
