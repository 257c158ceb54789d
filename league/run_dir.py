"""A run's folder, shared by `league train` and `league start`: the config file that
`--resume` continues, the CSV logs (rows logged after the checkpoint dropped on resume) and
the checkpoints with `latest` (written atomically: `checkpoints.files.commit_checkpoint`).
Ctrl-C and SIGTERM save through the owner's `save_checkpoint` (`league.cli`)."""

from __future__ import annotations

from pathlib import Path

from checkpoints.files import LATEST, CheckpointError, atomic_write_json, commit_checkpoint, latest_checkpoint
from league.csv_log import CsvLog


class RunDir:
    def __init__(self, path: Path, config_file: str, what: str = "run") -> None:
        self.path = Path(path)
        self.config_path = self.path / config_file
        self.checkpoints = self.path / "checkpoints"
        self.what = what
        """How errors name the run ("run", "league run")."""

    def create(self, config_json: dict) -> None:
        """Start a new run here; a folder that already holds one is a FileExistsError."""
        if self.config_path.exists():
            raise FileExistsError(f"{self.path} already holds a {self.what}; use --resume or another --run-dir")
        self.path.mkdir(parents=True, exist_ok=True)
        atomic_write_json(self.config_path, config_json)

    def latest(self) -> Path:
        """The newest complete checkpoint; none is a CheckpointError."""
        if not self.config_path.is_file():
            raise CheckpointError(f"{self.path} holds no {self.what} (no {self.config_path.name})")
        folder = latest_checkpoint(self.checkpoints)
        if folder is None:
            raise CheckpointError(f"{self.path} has no checkpoint to resume from ({self.checkpoints / LATEST} is missing)")
        return folder

    def log(self, name: str, fields: tuple[str, ...], keep_rows: int | None = None) -> CsvLog:
        """The CSV log `name`; on resume `keep_rows` (the rows the checkpoint counted) drops
        what was logged after it."""
        log = CsvLog(self.path / name, fields)
        if keep_rows is not None:
            log.truncate(keep_rows)
        return log

    def checkpoint(self, name: str, fill) -> Path:
        return commit_checkpoint(self.checkpoints, name, fill)
