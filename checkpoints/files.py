"""Atomic, verifiable files for weights and state: safetensors for tensors, JSON for the rest.

Every write goes to a temporary file in the same folder, is fsynced and renamed over the
target, so a kill at any moment leaves either the old file or the new one. Loading never
unpickles: tensors come from safetensors, everything else from JSON, and a file that fails
to parse or whose sha256 differs from the one recorded raises `CheckpointError` naming it.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load as load_tensors_bytes
from safetensors.torch import save as save_tensors_bytes


class CheckpointError(RuntimeError):
    """A checkpoint file is missing, truncated, corrupted or does not match its config."""


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


def fsync_dir(folder: Path) -> None:
    """Make a rename in `folder` durable."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_json(path: Path, obj: object) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=1, sort_keys=True) + "\n").encode())


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def save_tensors(path: Path, tensors: dict[str, torch.Tensor]) -> str:
    """Write tensors atomically as safetensors; returns the file's sha256."""
    data = save_tensors_bytes({k: v.detach().cpu().contiguous() for k, v in tensors.items()})
    atomic_write_bytes(path, data)
    return sha256_bytes(data)


def read_checked_bytes(path: Path, sha256: str | None = None) -> bytes:
    """A checkpoint file's bytes, checked against `sha256` when given (a `CheckpointError`
    when unreadable or corrupted)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CheckpointError(f"cannot read checkpoint file {path}: {exc.strerror or exc}") from None
    if sha256 is not None and sha256_bytes(data) != sha256:
        raise CheckpointError(f"checkpoint file {path} is corrupted: its sha256 does not match the one recorded")
    return data


def load_tensors(path: Path, sha256: str | None = None) -> dict[str, torch.Tensor]:
    """Tensors of a safetensors file, checked against `sha256` when given."""
    path = Path(path)
    data = read_checked_bytes(path, sha256)
    try:
        return load_tensors_bytes(data)
    except (SafetensorError, ValueError, RuntimeError) as exc:
        raise CheckpointError(f"checkpoint file {path} is not a valid safetensors file ({exc})") from None


def read_json(path: Path) -> dict:
    path = Path(path)
    try:
        obj = json.loads(path.read_text())
    except OSError as exc:
        raise CheckpointError(f"cannot read {path}: {exc.strerror or exc}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{path} is not valid JSON ({exc})") from None
    if not isinstance(obj, dict):
        raise CheckpointError(f"{path} must hold a JSON object")
    return obj


def expect_tensors(path: Path, tensors: dict[str, torch.Tensor], shapes: dict[str, tuple[int, ...]]) -> None:
    """A clear error when a loaded file lacks a tensor or holds one of the wrong shape."""
    for name, shape in shapes.items():
        if name not in tensors:
            raise CheckpointError(f"checkpoint file {path} lacks tensor {name!r}")
        if tuple(tensors[name].shape) != tuple(shape):
            raise CheckpointError(
                f"checkpoint file {path}: tensor {name!r} has shape {tuple(tensors[name].shape)}, expected {tuple(shape)}"
            )


LATEST = "latest"


def commit_checkpoint(checkpoints: Path, name: str, fill, keep: int = 2) -> Path:
    """Write checkpoint folder `checkpoints/name` atomically: `fill(folder)` writes its files
    into a temporary folder, which is renamed into place; then `checkpoints/latest` is
    replaced with the name, and all but the `keep` newest `ckpt-*` folders are removed."""
    checkpoints = Path(checkpoints)
    final, tmp = checkpoints / name, checkpoints / f".tmp-{name}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        tmp.mkdir(parents=True)
        fill(tmp)
    except OSError as exc:  # a full disk, a quota: the files already there stay as they were
        shutil.rmtree(tmp, ignore_errors=True)
        previous = latest_checkpoint(checkpoints)
        kept = f"the previous one, {previous.name}, is intact" if previous else "no checkpoint was there before"
        raise CheckpointError(f"could not write checkpoint {final} ({exc.strerror or exc}: {exc.filename or tmp}); "
                              f"{kept}") from None
    shutil.rmtree(final, ignore_errors=True)
    os.replace(tmp, final)
    fsync_dir(checkpoints)
    atomic_write_bytes(checkpoints / LATEST, (name + "\n").encode())
    older = sorted(p for p in checkpoints.glob("ckpt-*") if p.name != name)
    for old in older[: max(len(older) - (keep - 1), 0)]:
        shutil.rmtree(old, ignore_errors=True)
    return final


def latest_checkpoint(checkpoints: Path) -> Path | None:
    """The folder `checkpoints/latest` names, or None when there is no `latest`."""
    latest = Path(checkpoints) / LATEST
    if not latest.is_file():
        return None
    return Path(checkpoints) / latest.read_text().strip()
