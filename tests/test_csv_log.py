"""The one CSV appender: torn last lines, older files with fewer columns, foreign files."""

from __future__ import annotations

import pytest

from league.csv_log import CsvLog


def test_a_torn_last_line_is_cut_so_the_next_row_stands_on_its_own(tmp_path):
    path = tmp_path / "log.csv"
    log = CsvLog(path, ("a", "b"))
    log.append({"a": 1, "b": 2.5})
    with open(path, "a") as f:
        f.write("3,")  # a kill mid-write
    log = CsvLog(path, ("a", "b"))
    log.append({"a": 4, "b": 5})
    assert log.rows() == [{"a": "1", "b": "2.5"}, {"a": "4", "b": "5"}]


def test_an_older_file_gains_the_new_columns_and_a_foreign_one_is_refused(tmp_path):
    path = tmp_path / "epochs.csv"
    path.write_text("epoch,goals\n1,3\n2,0\n")
    log = CsvLog(path, ("epoch", "goals", "crossings"))
    assert log.rows() == [{"epoch": "1", "goals": "3", "crossings": ""}, {"epoch": "2", "goals": "0", "crossings": ""}]
    log.append({"epoch": 3, "goals": 1, "crossings": 7})
    assert path.read_text().splitlines()[0] == "epoch,goals,crossings"
    other = tmp_path / "other.csv"
    other.write_text("game_id,score\nx,1\n")
    with pytest.raises(ValueError, match="holds the columns"):
        CsvLog(other, ("epoch", "goals"))
    assert other.read_text() == "game_id,score\nx,1\n"  # left as it was


def test_nothing_measured_is_an_empty_cell(tmp_path):
    from league.csv_log import CsvLog

    log = CsvLog(tmp_path / "x.csv", ["a", "b"])
    log.append({"a": None, "b": 0.5})
    assert log.rows() == [{"a": "", "b": "0.5"}]
