"""Bad files and a full disk, met the way a user meets them (`league start --resume`, the
league's epoch end): a truncated or corrupted checkpoint, a safetensors file of the wrong
shapes, a hand-edited pool index, a config with an unknown key, and a disk that fills while a
checkpoint is written. Each is one line on stderr naming the file, no traceback, and nothing
already finished is lost."""

import errno
import json
import shutil
from pathlib import Path

import pytest
import torch
from safetensors.torch import save_file

import checkpoints.files as files
from checkpoints.files import sha256_file
from league.cli import main

TINY_FLAGS = ["--preset", "sl-origin", "--local", "--epochs", "2", "--steps-per-epoch", "300", "--workers", "1", "--warmup", "100",
              "--hidden", "32,32", "--batch-size", "32", "--pretrain-epochs", "1", "--eval-episodes", "1"]


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory) -> Path:
    """A tiny league run of two finished epochs (checkpoints ckpt-e0001, ckpt-e0002)."""
    run = tmp_path_factory.mktemp("bad") / "run"
    assert main(["start", "--run-dir", str(run), *TINY_FLAGS]) == 0
    return run


def _copy(run: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    return copy


def _tree(path: Path) -> dict:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def _resume_fails(run: Path, capsys, *needles: str) -> str:
    before = _tree(run)
    assert main(["start", "--resume", "--run-dir", str(run), "--epochs", "3"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err
    assert _tree(run) == before  # nothing written, nothing removed
    return err


def test_a_truncated_or_corrupted_checkpoint_is_one_line_naming_the_file(finished_run, tmp_path, capsys):
    run = _copy(finished_run, tmp_path)
    weights = run / "checkpoints" / "ckpt-e0002" / "learner.safetensors"
    good = weights.read_bytes()
    weights.write_bytes(good[: len(good) // 3])
    _resume_fails(run, capsys, str(weights))
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0xFF
    weights.write_bytes(bytes(flipped))
    _resume_fails(run, capsys, str(weights), "corrupted")


def test_a_safetensors_file_of_the_wrong_shapes_names_the_file_and_the_tensor(finished_run, tmp_path, capsys):
    run = _copy(finished_run, tmp_path)
    folder = run / "checkpoints" / "ckpt-e0002"
    weights = folder / "learner.safetensors"
    tensors = files.load_tensors(weights)
    name = next(k for k, v in tensors.items() if v.ndim >= 2)
    tensors[name] = torch.zeros(*tensors[name].shape[:-1], tensors[name].shape[-1] + 1)
    save_file(tensors, str(weights))
    state = json.loads((folder / "learner.json").read_text())
    state["weights"]["sha256"] = sha256_file(weights)  # a valid file, recorded: only its shapes are wrong
    (folder / "learner.json").write_text(json.dumps(state))
    _resume_fails(run, capsys, str(weights), repr(name), "expected")


def test_a_hand_edited_pool_index_is_one_line_naming_it(finished_run, tmp_path, capsys):
    """What reads the index (`league pool list`, pool ids in `league play`) refuses an edited
    one; a resume restores the pool from the checkpoint's record, the source of truth."""
    run = _copy(finished_run, tmp_path)
    manifest = run / "pool" / "manifest.json"
    index = json.loads(manifest.read_text())
    edited = json.loads(json.dumps(index))
    edited["entries"][-1]["sha256"] = "0" * 64  # an entry edited to another file's hash
    manifest.write_text(json.dumps(edited))
    for argv in (["pool", "list", "--run-dir", str(run)],
                 ["play", "snapshot-e0002", "hold", "--steps", "10", "--run-dir", str(run)]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "snapshot-e0002" in err and "sha256" in err, err
    edited["entries"][-1] = {"id": "snapshot-e0002"}  # an entry cut down by hand
    manifest.write_text(json.dumps(edited))
    assert main(["pool", "list", "--run-dir", str(run)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(manifest) in err and "Traceback" not in err, err
    assert main(["start", "--resume", "--run-dir", str(run), "--epochs", "3"]) == 0
    restored = json.loads(manifest.read_text())
    assert restored["entries"][:3] == index["entries"]  # the finished epochs' snapshots, as recorded
    assert main(["pool", "list", "--run-dir", str(run)]) == 0


def test_a_config_with_an_unknown_or_mistyped_key_is_one_line_naming_it(finished_run, tmp_path, capsys):
    run = _copy(finished_run, tmp_path)
    config = json.loads((run / "league.json").read_text())
    config["pool_sise"] = config.pop("pool_size")
    (run / "league.json").write_text(json.dumps(config))
    _resume_fails(run, capsys, "league.json", "pool_sise")
    config["pool_size"] = "four"
    del config["pool_sise"]
    (run / "league.json").write_text(json.dumps(config))
    _resume_fails(run, capsys, "league.json", "pool_size")


def test_a_disk_that_fills_while_a_checkpoint_is_written_keeps_the_previous_one(tmp_path, capsys, monkeypatch):
    run = tmp_path / "run"
    real_write = files.atomic_write_bytes

    def full_in_epoch_two(path, data):
        if ".tmp-ckpt-e0002" in str(path) and Path(path).name == "learner.safetensors":
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real_write(path, data)

    monkeypatch.setattr(files, "atomic_write_bytes", full_in_epoch_two)
    assert main(["start", "--run-dir", str(run), *TINY_FLAGS]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "\n".join(err)
    assert "No space left on device" in err[-1] and "ckpt-e0002" in err[-1] and "ckpt-e0001, is intact" in err[-1]
    checkpoints = run / "checkpoints"
    assert (checkpoints / "latest").read_text().strip() == "ckpt-e0001"
    assert sorted(p.name for p in checkpoints.iterdir()) == ["ckpt-e0001", "latest"]  # no half-written folder
    monkeypatch.setattr(files, "atomic_write_bytes", real_write)  # space again: the run goes on from epoch 1
    assert main(["start", "--resume", "--run-dir", str(run)]) == 0
    epochs = (run / "epochs.csv").read_text().splitlines()[1:]
    assert [line.split(",")[0] for line in epochs] == ["1", "2"]  # each epoch once
    assert (checkpoints / "latest").read_text().strip() == "ckpt-e0002"
