"""Append-only CSV logs of runs (episodes.csv, epochs.csv): one fsynced row at a time, a
torn last line (a kill mid-write) ignored on reading, and `truncate(n)` to drop rows logged
after the checkpoint a run resumes from."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from agents.rl.storage import atomic_write_bytes


def fmt(value) -> str:
    """Floats to 6 significant digits, everything else as str."""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


class CsvLog:
    def __init__(self, path: Path, fields: tuple[str, ...]) -> None:
        self.path, self.fields = Path(path), fields
        if not self.path.exists():
            self._write([])

    def append(self, row: dict) -> None:
        with open(self.path, "a", newline="") as f:
            csv.DictWriter(f, self.fields).writerow({k: fmt(row[k]) for k in self.fields})
            f.flush()
            os.fsync(f.fileno())

    def rows(self) -> list[dict]:
        with open(self.path, newline="") as f:
            return [r for r in csv.DictReader(f) if None not in r.values()]  # a torn last line is dropped

    def truncate(self, n: int) -> None:
        self._write(self.rows()[:n])

    def _write(self, rows: list[dict]) -> None:
        """Replace the file atomically with the header and `rows`."""
        text = io.StringIO(newline="")
        writer = csv.DictWriter(text, self.fields, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        atomic_write_bytes(self.path, text.getvalue().encode())
