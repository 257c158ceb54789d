"""Append-only CSV logs (episodes.csv, epochs.csv, a tournament's games.csv): one fsynced
row at a time; a torn last line (a kill mid-write) is cut off on opening, so the next row
starts on a line of its own; `truncate(n)` drops rows logged after the checkpoint a run
resumes from. A file written with fewer columns (an older version's) is rewritten with the
new ones, left empty in its rows; one whose header names columns this log does not have is
an error, never appended to."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from checkpoints.files import atomic_write_bytes


def fmt(value) -> str:
    """Floats to 6 significant digits, None (nothing measured) as an empty cell, everything
    else as str."""
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


class CsvLog:
    def __init__(self, path: Path, fields: tuple[str, ...] | list[str]) -> None:
        self.path, self.fields = Path(path), tuple(fields)
        if not self.path.exists() or self.path.stat().st_size == 0:
            self._write([])
            return
        data = self.path.read_bytes()
        header = next(csv.reader(io.StringIO(data.decode(errors="replace"))), [])
        if tuple(header) != self.fields:
            if not set(header) <= set(self.fields):
                raise ValueError(f"{self.path} holds the columns {header}, not {list(self.fields)}; "
                                 f"it was written by another version: move it aside")
            with open(self.path, newline="") as f:
                old = [r for r in csv.DictReader(f) if None not in r.values() and None not in r]
            self._write([{k: r.get(k, "") for k in self.fields} for r in old])
            return
        if not data.endswith(b"\n"):  # torn by a kill mid-write: that row is lost, not merged
            with open(self.path, "r+b") as f:
                f.truncate(data.rfind(b"\n") + 1)
                f.flush()
                os.fsync(f.fileno())

    def append(self, row: dict) -> None:
        with open(self.path, "a", newline="") as f:
            csv.DictWriter(f, self.fields).writerow({k: fmt(row[k]) for k in self.fields})
            f.flush()
            os.fsync(f.fileno())

    def rows(self) -> list[dict]:
        with open(self.path, newline="") as f:
            return [r for r in csv.DictReader(f) if None not in r.values() and None not in r]  # torn lines

    def truncate(self, n: int) -> None:
        self._write(self.rows()[:n])

    def _write(self, rows: list[dict]) -> None:
        """Replace the file atomically with the header and `rows`."""
        text = io.StringIO(newline="")
        writer = csv.DictWriter(text, self.fields, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        atomic_write_bytes(self.path, text.getvalue().encode())
