"""The `league` CLI reference as Markdown, rendered from the argparse parser itself
(`league.cli_parser.build_parser`), so the documentation's flag lists cannot drift from the
code. The documentation build calls `render_markdown()` (docs/hooks/build.py).

    python -m league.cli_reference > reference.md
"""

from __future__ import annotations

import argparse
import html
from collections.abc import Iterator

from league.cli_parser import HelpFormatter, build_parser, default_text

#: Width of the usage lines in the reference (the site's code blocks show ~80 columns).
USAGE_WIDTH = 80


def subcommands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()) -> Iterator[
        tuple[tuple[str, ...], argparse.ArgumentParser, str]]:
    """(path, parser, one-line help) of every subcommand below `parser`, depth first, in
    the order the parser lists them."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            summaries = {a.dest: a.help or "" for a in action._choices_actions}
            for name, sub in action.choices.items():
                yield path + (name,), sub, summaries.get(name, "")
                yield from subcommands(sub, path + (name,))


def flags(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string a (sub)command's parser accepts."""
    return {option for action in parser._actions for option in action.option_strings}


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _code_cell(text: str) -> str:
    """Code in a table cell: HTML, since a pipe inside a Markdown code span would end the
    cell (and its backslash escape shows in Python-Markdown)."""
    return f"<code>{html.escape(text).replace('|', '&#124;')}</code>"


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = HelpFormatter(prog=parser.prog, width=USAGE_WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return formatter.format_help().strip()


def _argument(action: argparse.Action) -> str:
    if not action.option_strings:
        return _code_cell(action.metavar or action.dest)
    names = ", ".join(action.option_strings)
    if action.nargs == 0:  # a switch, or an on/off pair (--guard, --no-guard): each name its own code
        return ", ".join(_code_cell(name) for name in action.option_strings)
    if action.metavar is not None:
        value = action.metavar
    elif action.choices is not None:
        value = "{" + ",".join(str(c) for c in action.choices) + "}"
    else:
        value = action.dest.upper()
    return _code_cell(f"{names} {value}")


def _command_section(path: tuple[str, ...], parser: argparse.ArgumentParser, summary: str) -> list[str]:
    lines = [f"## league {' '.join(path)}", ""]
    text = parser.description or f"{summary[:1].upper()}{summary[1:]}."
    lines += [" ".join(text.split()), ""]
    lines += ["```text", _usage(parser), "```", ""]
    for group in parser._action_groups:
        actions = [a for a in group._group_actions
                   if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))]
        if not actions:
            continue
        lines += [f"**{group.title[:1].upper()}{group.title[1:]}**", "", "| argument | default | meaning |",
                  "|---|---|---|"]
        for action in actions:
            shown = default_text(action)
            lines.append(f"| {_argument(action)} | {_code_cell(shown) if shown is not None else '—'} | "
                         f"{_cell(action.help or '')} |")
        lines.append("")
    if parser.epilog:
        example = [line.strip() for line in parser.epilog.splitlines()[1:] if line.strip()]
        lines += ["Example:", "", "```bash", *example, "```", ""]
    return lines


def render_markdown(parser: argparse.ArgumentParser | None = None) -> str:
    """The reference of every `league` subcommand: its purpose, usage, flags by group with
    their defaults and help, and its example."""
    parser = parser or build_parser()
    lines = [" ".join((parser.description or "").split()), "", "```text", _usage(parser), "```", ""]
    for path, sub, summary in subcommands(parser):
        lines += _command_section(path, sub, summary)
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    print(render_markdown(), end="")
