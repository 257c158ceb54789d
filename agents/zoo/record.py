"""Add a played 40-minute match to a zoo card, from `league play --json`'s output:

    league play zoo:NAME OPPONENT --steps 120000 --seed S --acting mean --json > match.json
    python -m agents.zoo.record match.json
    python -m agents.zoo.tables        # the pages from the cards

The match must be the card's kind (120,000 steps, its acting mode, the zoo agent at home) and
its seed new against that opponent; the card is rewritten atomically.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.zoo import CARD, MATCH_STEPS, ZOO_DIR, ZOO_PREFIX, ZooError, read_card
from checkpoints.files import atomic_write_bytes


def match_record(match: dict) -> dict:
    """The card's record of one match (`league play --json`'s object): the home side's counts."""
    home, away = match["players"]["home"], match["players"]["away"]
    record = {"seed": int(match["seed"]), "goals": int(home["goals"]), "concedes": int(away["goals"]),
              "faults": int(home["faults"]), "hits": int(home["hits"]), "violations": int(home["violation_steps"]),
              "strikes": int(home["strikes"])}
    if home.get("strike_speed_median") is not None:
        record["strike_speed_median"] = round(float(home["strike_speed_median"]), 4)
    return record


def add_match(match: dict, zoo_dir: Path = ZOO_DIR) -> tuple[Path, str, dict]:
    """Append `match` to its zoo agent's card; returns the card, the opponent and the record."""
    name, opponent = match["names"]["home"], match["names"]["away"]
    if not str(name).startswith(ZOO_PREFIX):
        raise ZooError(f"the match's home side is {name!r}, not a zoo agent")
    folder = zoo_dir / name.removeprefix(ZOO_PREFIX)
    card = read_card(folder)
    if match["steps"] != MATCH_STEPS:
        raise ZooError(f"a card holds {MATCH_STEPS:,}-step matches; this one has {match['steps']:,}")
    if match.get("acting") != card.acting:
        raise ZooError(f"{name}'s matches act {card.acting!r}; this one acted {match.get('acting')!r}")
    record = match_record(match)
    if any(r["seed"] == record["seed"] for r in card.matches.get(opponent, ())):
        raise ZooError(f"{name} already has its seed-{record['seed']} match against {opponent!r}")
    obj = json.loads((folder / CARD).read_text())
    obj.setdefault("matches", {}).setdefault(opponent, []).append(record)
    obj["matches"][opponent].sort(key=lambda r: r["seed"])
    atomic_write_bytes(folder / CARD, (json.dumps(obj, indent=1) + "\n").encode())
    return folder / CARD, opponent, record


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m agents.zoo.record", description=__doc__.split("\n\n")[0])
    parser.add_argument("match_json", type=Path, nargs="+", help="`league play ... --json` output files")
    args = parser.parse_args(argv)
    for path in args.match_json:
        try:
            card, opponent, record = add_match(json.loads(path.read_text()))
        except (OSError, ValueError, KeyError, TypeError) as error:
            print(f"zoo record: error: {path}: {error}", file=sys.stderr)
            return 2
        print(f"{card}: against {opponent} {record}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
