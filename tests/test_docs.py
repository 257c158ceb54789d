"""The documentation names only commands and flags that exist: every `league ...` command
in README.md and the docs pages is checked against the parser, the generated CLI reference
covers every subcommand and flag, each subcommand's example parses, and the README's links
point at files that exist. (`mkdocs build --strict` in .ci/run checks the site's own links,
pages and images.)"""

from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path

import pytest

from league.cli_parser import build_parser
from league.cli_reference import flags, render_markdown, subcommands

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]

#: Where a command line stops: a pipe, a chain, a redirection, a comment.
_COMMAND_END = re.compile(r"\s(?:\||&&|;|>|2>|#)\s|\s#\s*$")
_FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")
_WORD = re.compile(r"^[a-z][a-z-]*(?:\|[a-z][a-z-]*)*$")


@pytest.fixture(scope="module")
def parser() -> argparse.ArgumentParser:
    return build_parser()


@pytest.fixture(scope="module")
def commands(parser) -> dict[tuple[str, ...], argparse.ArgumentParser]:
    return {path: sub for path, sub, _ in subcommands(parser)}


def command_lines(markdown: str) -> list[str]:
    """The `league ...` command lines of a Markdown page: inline code spans and code-block
    lines (a prompt's `$ ` and a venv's `.venv/bin/` taken off; comments, chained commands
    and a diagram's columns read apart), each cut where a pipe or redirection begins."""
    candidates: list[str] = []
    fence = False
    for line in markdown.splitlines():
        if line.lstrip().startswith("```"):
            fence = not fence
            continue
        if fence:
            candidates += re.split(r"\s&&\s|\s#\s|\s{3,}", line.strip())
        else:
            candidates += re.findall(r"`([^`]+)`", line)
    found = []
    for text in candidates:
        text = text.strip().lstrip("#").strip().removeprefix("$ ").replace(".venv/bin/league", "league").strip()
        if text.startswith("league "):
            found.append(_COMMAND_END.split(text + " ", maxsplit=1)[0].strip())
    return found


def test_command_lines_are_found_in_spans_blocks_and_chains():
    page = ("Run `league start --preset fast` or `league train|start --fault-reward R`.\n"
            "```bash\n$ league play a b --steps 3 | head\npython3 -m venv .venv && .venv/bin/league start --pool-size 4\n"
            "docker compose run --rm league   # league start --workers 2\nleague: 100%|###| 5/5\n"
            "    league zoo list          league status --run-dir r\n```\n")
    assert command_lines(page) == ["league start --preset fast", "league train|start --fault-reward R",
                                   "league play a b --steps 3", "league start --pool-size 4",
                                   "league start --workers 2", "league zoo list", "league status --run-dir r"]


def _resolve(words: list[str], commands) -> list[tuple[tuple[str, ...], list[str]]] | None:
    """The subcommands a command line names (`train|start` names two) and the rest of its
    words; None where its first word is a placeholder (`league COMMAND`) or not a word."""
    if not words or not _WORD.match(words[0]):
        return None
    resolved = []
    for head in words[0].split("|"):
        path, rest = (head,), words[1:]
        if rest and _WORD.match(rest[0]) and (head, rest[0]) in commands:
            path, rest = (head, rest[0]), rest[1:]
        resolved.append((path, rest))
    return resolved


def test_every_league_command_and_flag_in_the_docs_exists(commands):
    problems = []
    seen = 0
    for page in PAGES:
        for line in command_lines(page.read_text()):
            resolved = _resolve(line.split()[1:], commands)
            if resolved is None:
                continue
            for path, rest in resolved:
                seen += 1
                where = f"{page.relative_to(ROOT)}: {line!r}"
                if path not in commands:
                    problems.append(f"{where}: no subcommand 'league {' '.join(path)}'")
                    continue
                unknown = sorted(set(_FLAG.findall(" ".join(rest))) - flags(commands[path]))
                if unknown:
                    problems.append(f"{where}: 'league {' '.join(path)}' has no {', '.join(unknown)}")
    assert seen > 100, f"only {seen} league commands found in the docs: the extraction is broken"
    assert not problems, "\n".join(problems)


def test_a_removed_flag_or_subcommand_would_be_caught(commands):
    """The check above can fail: a flag the parser lacks and an unknown subcommand are found."""
    (path, rest), = _resolve("start --preset fast --no-such-flag".split(), commands)
    assert path == ("start",) and set(_FLAG.findall(" ".join(rest))) - flags(commands[path]) == {"--no-such-flag"}
    (path, _), = _resolve("juggle --steps 3".split(), commands)
    assert path not in commands


def test_the_cli_reference_covers_every_subcommand_and_flag(commands):
    reference = render_markdown()
    for path, sub in commands.items():
        section = reference.split(f"## league {' '.join(path)}\n", 1)
        assert len(section) == 2, f"no section for league {' '.join(path)}"
        body = section[1].split("\n## league ", 1)[0]
        for action in sub._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"<code>{option}" in body, f"league {' '.join(path)}: {option} missing from the reference"


def test_the_reference_shows_defaults_and_groups():
    reference = render_markdown()
    start = reference.split("## league start\n", 1)[1].split("\n## league ", 1)[0]
    assert "| <code>--pool-size N</code> | <code>4</code> |" in start
    assert "| <code>--win-rate-prior N</code> | <code>2.0</code> |" in start
    for group in ("**Recipe**", "**Opponents and pool**", "**Learner (TSAC", "**Reward**", "**Compute and run folder**"):
        assert group in start
    play = reference.split("## league play\n", 1)[1].split("\n## league ", 1)[0]
    assert "| <code>--video-size WxH</code> | <code>1280x720</code> |" in play
    assert "<code>--video FILE.mp4&#124;FILE.gif</code>" in play  # a pipe would end the cell


def test_every_subcommand_has_an_example_that_parses(parser, commands):
    for path, sub in commands.items():
        assert sub.epilog and sub.epilog.startswith("example"), f"league {' '.join(path)} has no example"
        for line in sub.epilog.splitlines()[1:]:
            if line.strip():
                words = shlex.split(line)
                assert words[0] == "league" and tuple(words[1:1 + len(path)]) == path, line
                parser.parse_args(words[1:])  # exits (SystemExit) on a flag the parser lacks


def test_help_shows_groups_defaults_and_the_example(capsys):
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args(["play", "--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    flat = " ".join(text.split())
    assert "recording:" in text and "(default: 3000)" in flat and "(default: 1280x720)" in flat
    assert "example:\n  league play baseline zoo:tsac-fast-375k" in text


def test_the_readme_links_to_files_that_exist():
    readme = (ROOT / "README.md").read_text()
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", readme)
    local = [t for t in targets if "://" not in t]
    assert local, "the README links to nothing in the repository"
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, f"README.md links to missing files: {missing}"


def test_every_docs_page_is_in_the_site_nav():
    yaml = pytest.importorskip("yaml")
    nav = yaml.safe_load((ROOT / "mkdocs.yml").read_text().replace("!!python", "#"))["nav"]

    def pages(entries):
        for entry in entries:
            values = entry.values() if isinstance(entry, dict) else [entry]
            for value in values:
                if isinstance(value, list):
                    yield from pages(value)
                else:
                    yield value

    listed = set(pages(nav))
    on_disk = {str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs").rglob("*.md")}
    assert on_disk - listed == set(), "pages missing from mkdocs.yml's nav"
    assert listed - on_disk == set(), "nav entries without a page"
