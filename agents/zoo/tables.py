"""The zoo's tables, computed from the cards: the agents table of the README, the docs home
and the zoo page, each card's match table, and `league zoo list`'s lines.

A card's `matches` are the only place its results are written; the pages hold the tables
between markers that this module rewrites, so a new match changes every page at once:

    python -m agents.zoo.tables            # rewrite the blocks in the checkout's pages
    python -m agents.zoo.tables --check    # exit 1 if a page differs from its cards

A block is `<!-- zoo:NAME -->` ... `<!-- /zoo:NAME -->`; NAME is `agents`, `list` or `matches`
(the last in a MODEL_CARD.md, for its own card).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from agents.zoo import MATCH_STEPS, OPPONENTS, ZOO_DIR, ZOO_PREFIX, ZooCard, score_text, zoo_cards


def _goal_difference_per_match(result: dict) -> float:
    return (result["goals"] - result["concedes"]) / result["seeds"]


def agents_table(cards: list[ZooCard]) -> str:
    """Every agent's goals : concedes per opponent, summed over its matches; in bold the best
    goal difference a match against each opponent; the violation steps over all its matches."""
    best = {}
    for who in OPPONENTS:
        scored = [_goal_difference_per_match(c.results[who]) for c in cards if who in c.results]
        best[who] = max(scored) if scored else None
    lines = ["| agent | trained with | budget (2 cores) | " + " | ".join(f"vs `{w}`" for w in OPPONENTS)
             + " | violation steps |",
             "|---" * (4 + len(OPPONENTS)) + "|"]
    for card in cards:
        cells = []
        for who in OPPONENTS:
            result = card.results.get(who)
            if result is None:
                cells.append("—")
                continue
            text = score_text(result).replace(":", " : ", 1)
            cells.append(f"**{text}**" if _goal_difference_per_match(result) == best[who] else text)
        matches = sum(r["seeds"] for r in card.results.values())
        violations = sum(r.get("violations", 0) for r in card.results.values())
        lines.append(f"| `{ZOO_PREFIX}{card.name}` | {card.recipe or card.command} | {card.budget_short or card.budget} | "
                     + " | ".join(cells) + f" | {violations} of {matches * MATCH_STEPS:,} |")
    return "\n".join(lines)


def _per_seed(records: tuple[dict, ...], key: str, fmt: str = "{}") -> str:
    if not all(key in r for r in records):
        return "—"
    return ", ".join(fmt.format(r[key]) for r in records)


def match_table(card: ZooCard) -> str:
    """One card's matches: per opponent, each seed's score, faults, hits and strikes, and the sums."""
    lines = ["| opponent | seeds | goals : concedes per seed | total | faults per seed | hits per seed "
             "| strikes out, median m/s per seed | violation steps |",
             "|---|---|---|---|---|---|---|---|"]
    for who, records in card.matches.items():
        total = card.results[who]
        speeds = (", ".join(f"{r['strikes']} at {r['strike_speed_median']:.2f}" for r in records)
                  if all("strikes" in r and "strike_speed_median" in r for r in records) else "—")
        lines.append(f"| {who} | {', '.join(str(r['seed']) for r in records)} "
                     f"| {', '.join(str(r['goals']) + ':' + str(r['concedes']) for r in records)} "
                     f"| **{total['goals']} : {total['concedes']}** | {_per_seed(records, 'faults')} "
                     f"| {_per_seed(records, 'hits')} | {speeds} | {total.get('violations', '—')} |")
    return "\n".join(lines)


def zoo_list(cards: list[ZooCard]) -> str:
    """`league zoo list`'s output."""
    header = f"{'name':26s} {'sha256':12s}  40-minute matches summed, goals:concedes  (training budget)"
    return "\n".join([header, *(card.summary() for card in cards)])


def blocks(cards: list[ZooCard]) -> dict[str, str]:
    return {"agents": agents_table(cards), "list": "```text\n$ league zoo list\n" + zoo_list(cards) + "\n```"}


def render(text: str, generated: dict[str, str], path: Path | str = "the page") -> str:
    """`text` with each `<!-- zoo:NAME -->` block's body replaced by `generated[NAME]`."""
    def replace(match: re.Match) -> str:
        name = match.group(1)
        if name not in generated:
            raise ValueError(f"{path}: unknown zoo block {name!r} (known: {', '.join(sorted(generated))})")
        return f"<!-- zoo:{name} -->\n{generated[name]}\n<!-- /zoo:{name} -->"

    return re.sub(r"<!-- zoo:([a-z]+) -->\n.*?<!-- /zoo:\1 -->", replace, text, flags=re.S)


def checkout_pages(root: Path) -> list[Path]:
    """The checkout's pages with zoo blocks: README, the docs home, the zoo page, every MODEL_CARD."""
    return [root / "README.md", root / "docs" / "index.md", root / "docs" / "zoo.md",
            *sorted((root / "agents" / "zoo").glob("*/MODEL_CARD.md"))]


def sync(pages: list[Path], cards: list[ZooCard], write: bool) -> list[Path]:
    """The pages whose blocks differ from the cards; rewritten when `write`."""
    shared = blocks(cards)
    by_folder = {card.folder.resolve(): card for card in cards}
    stale = []
    for page in pages:
        text = page.read_text()
        generated = dict(shared)
        card = by_folder.get(page.parent.resolve())
        if card is not None:
            generated["matches"] = match_table(card)
        new = render(text, generated, page)
        if new != text:
            stale.append(page)
            if write:
                page.write_text(new)
    return stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m agents.zoo.tables", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="only report pages that differ from the cards")
    parser.add_argument("--root", type=Path, default=ZOO_DIR.parents[1], help="the checkout (default: this one)")
    args = parser.parse_args(argv)
    stale = sync(checkout_pages(args.root), zoo_cards(args.root / "agents" / "zoo"), write=not args.check)
    for page in stale:
        print(f"{'differs from the cards' if args.check else 'rewritten'}: {page}", file=sys.stderr)
    return 1 if stale and args.check else 0


if __name__ == "__main__":
    raise SystemExit(main())
