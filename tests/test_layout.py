"""The packages' floors: imports point down only (envs, checkpoints < controllers < agents < league)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: What each package may import of the project's own.
ALLOWED = {
    "envs": set(),
    "checkpoints": set(),
    "controllers": {"envs", "checkpoints"},
    "agents": {"envs", "checkpoints", "controllers"},
    "league": {"envs", "checkpoints", "controllers", "agents"},
}


def imported_packages(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names & set(ALLOWED)


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_packages_import_down_only(package):
    offending = {str(path.relative_to(ROOT)): sorted(imported_packages(path) - ALLOWED[package] - {package})
                 for path in (ROOT / package).rglob("*.py")}
    assert not {path: names for path, names in offending.items() if names}


def test_the_check_sees_an_upward_import(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("from agents.baseline import BaselineAgent\nimport league.cli\n")
    assert imported_packages(module) == {"agents", "league"}
