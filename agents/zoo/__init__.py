"""Trained agents shipped with the package: `make_agent("zoo:NAME")`, `league zoo list`.

Each agent is a folder `agents/zoo/NAME/` of package data:

    policy.json, policy.safetensors   the acting policy (no replay buffer, no optimiser state),
                                      as `agents.tsac.policy.save_policy` writes it
    card.json                         what the card says, machine-readable: the command that
                                      trained it, budget, seed, the policy's sha256, results
    MODEL_CARD.md                     the same for people, with its training curves

The policy's sha256 is checked against the card before it loads (a corrupted or swapped
file is an error, not a different agent).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

ZOO_DIR = Path(__file__).resolve().parent
ZOO_PREFIX = "zoo:"
CARD = "card.json"


class ZooError(ValueError):
    """An unknown zoo agent, or one whose files do not match its card."""


MATCH_STEPS = 120_000
"""A card's matches are 40-minute ones: `league play zoo:NAME OPPONENT --steps 120000 --seed S`."""
OPPONENTS = ("hold", "baseline-weak", "baseline")
"""The opponents every card is judged against, weakest first: the order of its tables."""
SUMMED = ("goals", "concedes", "faults", "hits", "violations", "strikes")
"""Per-match counts a card sums over its seeds (each only where every match has it)."""


@dataclass(frozen=True)
class ZooCard:
    name: str
    folder: Path
    command: str
    """The command that trained it."""
    budget: str
    """Env steps and wall time of the training."""
    seed: int
    sha256: str
    """sha256 of policy.safetensors."""
    matches: dict[str, tuple[dict, ...]]
    """40-minute matches per opponent, one record per seed: {"hold": ({"seed": 0, "goals": .., ...}, ..)}.
    The only place a card's results are written: every sum, table and summary is computed from it."""
    recipe: str = ""
    """How it was trained, in a few words (the tables' "trained with" column)."""
    budget_short: str = ""
    """The budget in a few words (the tables' budget column)."""
    acting: str = "mean"
    """The acting mode its matches were played in."""

    @property
    def results(self) -> dict[str, dict]:
        """Per opponent, the matches summed: goals, concedes, faults, ... and how many seeds."""
        return {who: sum_matches(records) for who, records in self.matches.items()}

    def summary(self) -> str:
        """One line: name, sha256 prefix, 40-minute goals:concedes per opponent summed over its seeds, budget."""
        scores = ", ".join(f"{who} {score_text(r)}" for who, r in self.results.items())
        return f"{ZOO_PREFIX + self.name:26s} {self.sha256[:12]}  {scores or '-'}  ({self.budget_short or self.budget})"


def sum_matches(records: tuple[dict, ...] | list[dict]) -> dict:
    """One opponent's matches summed: each of `SUMMED` that every record has, and `seeds`."""
    total = {key: sum(int(r[key]) for r in records) for key in SUMMED if records and all(key in r for r in records)}
    return total | {"seeds": len(records)}


def score_text(result: dict) -> str:
    """`goals:concedes`, and how many matches where fewer than three: `72:0 (one match)`."""
    text = f"{result['goals']}:{result['concedes']}"
    seeds = result["seeds"]
    return text if seeds == 3 else f"{text} ({_MATCH_COUNT.get(seeds, str(seeds))} match{'es' if seeds != 1 else ''})"


_MATCH_COUNT = {1: "one", 2: "two", 4: "four", 5: "five"}


def _matches(obj: dict) -> dict[str, tuple[dict, ...]]:
    given = dict(obj.get("matches", {}))
    order = sorted(given, key=lambda who: (OPPONENTS.index(who) if who in OPPONENTS else len(OPPONENTS), who))
    matches = {str(who): tuple(sorted((dict(r) for r in given[who]), key=lambda r: int(r["seed"]))) for who in order}
    for who, records in matches.items():
        seeds = [int(r["seed"]) for r in records]
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"the matches against {who!r} repeat a seed: {seeds}")
        for r in records:
            for key in ("goals", "concedes"):
                int(r[key])
    return matches


def read_card(folder: Path) -> ZooCard:
    try:
        obj = json.loads((folder / CARD).read_text())
        return ZooCard(name=folder.name, folder=folder, command=str(obj["command"]), budget=str(obj["budget"]),
                       seed=int(obj["seed"]), sha256=str(obj["sha256"]), matches=_matches(obj),
                       recipe=str(obj.get("recipe", "")), budget_short=str(obj.get("budget_short", "")),
                       acting=str(obj.get("acting", "mean")))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ZooError(f"zoo agent {folder.name!r} has no valid {CARD} ({exc})") from None


def zoo_cards(zoo_dir: Path = ZOO_DIR) -> list[ZooCard]:
    """The shipped agents, by name."""
    return [read_card(f) for f in sorted(zoo_dir.iterdir()) if (f / CARD).is_file()]


def zoo_names(zoo_dir: Path = ZOO_DIR) -> tuple[str, ...]:
    return tuple(ZOO_PREFIX + c.name for c in zoo_cards(zoo_dir))


def zoo_folder(name: str, zoo_dir: Path = ZOO_DIR) -> Path:
    """The checked policy folder of `zoo:NAME` (or NAME); a `ZooError` names the known ones."""
    from checkpoints.files import sha256_file

    short = name.removeprefix(ZOO_PREFIX)
    folder = zoo_dir / short
    if not (folder / CARD).is_file():
        known = ", ".join(zoo_names(zoo_dir)) or "none"
        raise ZooError(f"unknown zoo agent {name!r}; the zoo has: {known}")
    card = read_card(folder)
    weights = folder / "policy.safetensors"
    if not weights.is_file() or sha256_file(weights) != card.sha256:
        raise ZooError(f"zoo agent {name!r}: policy.safetensors does not match the sha256 on its card")
    return folder
