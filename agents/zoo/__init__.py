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
    results: dict
    """40-minute match results per opponent: {"hold": {"goals": .., "concedes": .., ...}}."""

    def summary(self) -> str:
        """One line: name, sha256 prefix, 40-minute goals:concedes per opponent, budget."""
        scores = ", ".join(f"{who} {r['goals']}:{r['concedes']}" for who, r in self.results.items())
        return f"{ZOO_PREFIX + self.name:24s} {self.sha256[:12]}  {scores or '-'}  ({self.budget})"


def read_card(folder: Path) -> ZooCard:
    try:
        obj = json.loads((folder / CARD).read_text())
        return ZooCard(name=folder.name, folder=folder, command=str(obj["command"]), budget=str(obj["budget"]),
                       seed=int(obj["seed"]), sha256=str(obj["sha256"]), results=dict(obj.get("results", {})))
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
