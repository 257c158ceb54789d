"""The zoo of shipped agents: cards, checked weights, loading by zoo:NAME, the CLI."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from agents.registry import make_agent
from checkpoints.files import sha256_file
from agents.zoo import ZooError, zoo_cards, zoo_folder, zoo_names
from league.cli import main

TRAINED = Path(__file__).parent / "data" / "tsac-game-hold-50k"


def _zoo(tmp_path: Path, name: str = "tiny") -> Path:
    folder = tmp_path / name
    shutil.copytree(TRAINED, folder)
    card = {"command": "league train --task game --opponent hold --steps 50000", "budget": "50,000 env steps",
            "seed": 0, "sha256": sha256_file(folder / "policy.safetensors"),
            "matches": {"hold": [{"seed": 0, "goals": 1, "concedes": 0, "faults": 3}]}}
    (folder / "card.json").write_text(json.dumps(card))
    return tmp_path


def test_a_zoo_lists_its_cards_and_checks_the_weights(tmp_path):
    zoo = _zoo(tmp_path)
    assert zoo_names(zoo) == ("zoo:tiny",)
    (card,) = zoo_cards(zoo)
    assert card.seed == 0 and card.results["hold"] == {"goals": 1, "concedes": 0, "faults": 3, "seeds": 1}
    assert zoo_folder("zoo:tiny", zoo) == zoo / "tiny" == zoo_folder("tiny", zoo)
    with pytest.raises(ZooError, match="unknown zoo agent 'zoo:nobody'; the zoo has: zoo:tiny"):
        zoo_folder("zoo:nobody", zoo)
    weights = zoo / "tiny" / "policy.safetensors"
    weights.write_bytes(weights.read_bytes()[:-8] + b"\0" * 8)  # corrupted: the card's sha256 no longer matches
    with pytest.raises(ZooError, match="does not match the sha256"):
        zoo_folder("zoo:tiny", zoo)


def test_a_card_without_its_fields_is_a_zoo_error(tmp_path):
    zoo = _zoo(tmp_path)
    (zoo / "tiny" / "card.json").write_text('{"command": "x"}')
    with pytest.raises(ZooError, match="no valid card.json"):
        zoo_cards(zoo)


def test_unknown_zoo_agent_is_a_clear_cli_error(capsys):
    assert main(["play", "zoo:nobody", "hold", "--steps", "10"]) == 2
    assert "unknown zoo agent 'zoo:nobody'" in capsys.readouterr().err


@pytest.mark.parametrize("name", zoo_names())
def test_every_shipped_agent_loads_by_name_and_plays_without_violations(name):
    from envs import AirHockeyParallelEnv

    card = next(c for c in zoo_cards() if f"zoo:{c.name}" == name)
    assert (card.folder / "MODEL_CARD.md").is_file() and card.command.startswith("league ")
    assert sha256_file(card.folder / "policy.safetensors") == card.sha256
    assert not list(card.folder.glob("replay*")), "a zoo agent ships its policy only"
    agent = make_agent(name)
    hold = make_agent("hold")
    env = AirHockeyParallelEnv()
    obs, _ = env.reset(seed=3)
    agent.reset(seed=3)
    for _ in range(300):
        actions = {"home": agent.act(obs["home"]), "away": hold.act(obs["away"])}
        assert np.isfinite(actions["home"]).all()
        obs, _, term, trunc, infos = env.step(actions)
        assert infos["home"]["episode_violations"] == 0
        if term["home"] or trunc["home"]:
            break


def test_zoo_list_prints_every_shipped_agent(capsys):
    assert main(["zoo", "list"]) == 0
    out = capsys.readouterr().out
    for name in zoo_names():
        assert name in out


def test_a_tournament_of_all_agents_includes_the_zoo(tmp_path):
    import csv

    out = tmp_path / "tour"
    assert main(["tournament", "--agents", "all", "--steps", "20", "--seeds", "1", "--local", "--out", str(out)]) == 0
    with open(out / "games.csv") as f:
        players = {row[side] for row in csv.DictReader(f) for side in ("home", "away")}
    assert set(zoo_names()) <= players and {"baseline", "baseline-weak", "hold"} <= players
