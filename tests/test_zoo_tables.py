"""The zoo's tables are computed from the cards: sums over seeds, the best cell in bold, and
every page of the checkout (README, docs home, zoo page, model cards) as its cards say."""

import json
from pathlib import Path

import pytest

from agents.zoo import ZooError, read_card, score_text, sum_matches, zoo_cards
from agents.zoo.tables import agents_table, checkout_pages, match_table, render, sync, zoo_list
from league.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _card(tmp_path: Path, name: str, matches: dict) -> Path:
    folder = tmp_path / name
    folder.mkdir()
    (folder / "card.json").write_text(json.dumps({
        "command": "league start", "recipe": f"recipe {name}", "budget": "1,000 env steps", "budget_short": "1k",
        "seed": 0, "sha256": "0" * 64, "matches": matches}))
    return folder


def test_a_card_sums_its_matches_over_the_seeds(tmp_path):
    folder = _card(tmp_path, "a", {"baseline": [
        {"seed": 2, "goals": 1, "concedes": 5, "faults": 7, "violations": 0, "strikes": 10},
        {"seed": 0, "goals": 3, "concedes": 2, "faults": 4, "violations": 1},
        {"seed": 1, "goals": 0, "concedes": 4, "faults": 1, "violations": 0, "strikes": 30}]})
    card = read_card(folder)
    assert [r["seed"] for r in card.matches["baseline"]] == [0, 1, 2]
    # strikes are missing from one match, so they are not summed.
    assert card.results["baseline"] == {"goals": 4, "concedes": 11, "faults": 12, "violations": 1, "seeds": 3}
    assert score_text(card.results["baseline"]) == "4:11"
    assert score_text(sum_matches([{"seed": 0, "goals": 2, "concedes": 1}] * 2)) == "4:2 (two matches)"
    assert "baseline 4:11" in card.summary() and "(1k)" in card.summary()


def test_a_card_that_repeats_a_seed_or_lacks_a_score_is_a_zoo_error(tmp_path):
    _card(tmp_path, "twice", {"hold": [{"seed": 0, "goals": 1, "concedes": 0}, {"seed": 0, "goals": 2, "concedes": 0}]})
    with pytest.raises(ZooError, match="'twice'.*repeat a seed"):
        read_card(tmp_path / "twice")
    _card(tmp_path, "scoreless", {"hold": [{"seed": 0, "goals": 1}]})
    with pytest.raises(ZooError, match="'scoreless' has no valid card.json"):
        read_card(tmp_path / "scoreless")


def test_the_agents_table_bolds_the_best_goal_difference_a_match(tmp_path):
    _card(tmp_path, "three", {"hold": [{"seed": s, "goals": 4, "concedes": 0, "violations": 0} for s in range(3)]})
    # One match of 5 : 0 beats three of 4 : 0 a match, though its sum is smaller.
    _card(tmp_path, "one", {"hold": [{"seed": 0, "goals": 5, "concedes": 0, "violations": 2}]})
    cards = zoo_cards(tmp_path)
    table = agents_table(cards)
    rows = {line.split("|")[1].strip(): line for line in table.splitlines()[2:]}
    assert "| **5 : 0 (one match)** |" in rows["`zoo:one`"] and "| 2 of 120,000 |" in rows["`zoo:one`"]
    assert "| 12 : 0 |" in rows["`zoo:three`"] and "| 0 of 360,000 |" in rows["`zoo:three`"]
    assert rows["`zoo:one`"].count("—") == 2  # no matches against baseline-weak, baseline
    assert "| hold | 0, 1, 2 | 4:0, 4:0, 4:0 | **12 : 0** |" in match_table(cards[1])


def test_render_replaces_each_block_and_names_an_unknown_one():
    page = "intro\n<!-- zoo:agents -->\nstale\n<!-- /zoo:agents -->\nend\n"
    assert render(page, {"agents": "fresh"}) == "intro\n<!-- zoo:agents -->\nfresh\n<!-- /zoo:agents -->\nend\n"
    with pytest.raises(ValueError, match="README.md: unknown zoo block 'nope'"):
        render("<!-- zoo:nope -->\n<!-- /zoo:nope -->", {"agents": ""}, "README.md")


def test_every_page_of_the_checkout_shows_what_the_cards_say():
    stale = sync(checkout_pages(ROOT), zoo_cards(), write=False)
    assert stale == [], f"run `python -m agents.zoo.tables`: {stale}"
    assert "<!-- zoo:agents -->" in (ROOT / "README.md").read_text()
    assert all("<!-- zoo:matches -->" in (c.folder / "MODEL_CARD.md").read_text() for c in zoo_cards())


def test_zoo_list_prints_the_sums_from_the_cards(capsys):
    assert main(["zoo", "list"]) == 0
    out = capsys.readouterr().out.strip()
    assert out == zoo_list(zoo_cards())
    for card in zoo_cards():
        for who, result in card.results.items():
            assert f"{who} {score_text(result)}" in out


def _match(name: str, opponent: str, seed: int, goals: int, concedes: int, steps: int = 120_000) -> dict:
    stats = {"faults": 2, "hits": 9, "violation_steps": 0, "strikes": 7, "strike_speed_median": 1.23456}
    return {"names": {"home": name, "away": opponent}, "steps": steps, "seed": seed, "acting": "mean",
            "players": {"home": {"goals": goals} | stats, "away": {"goals": concedes} | stats}}


def test_a_played_match_is_added_to_its_card_once(tmp_path):
    from agents.zoo.record import add_match, main as record_main

    _card(tmp_path, "a", {"hold": [{"seed": 0, "goals": 3, "concedes": 0}]})
    card_path, opponent, record = add_match(_match("zoo:a", "hold", 2, 5, 1), tmp_path)
    assert opponent == "hold" and record == {"seed": 2, "goals": 5, "concedes": 1, "faults": 2, "hits": 9,
                                             "violations": 0, "strikes": 7, "strike_speed_median": 1.2346}
    assert read_card(card_path.parent).results["hold"]["goals"] == 8
    with pytest.raises(ZooError, match="already has its seed-2 match against 'hold'"):
        add_match(_match("zoo:a", "hold", 2, 5, 1), tmp_path)
    with pytest.raises(ZooError, match="120,000-step matches; this one has 3,000"):
        add_match(_match("zoo:a", "baseline", 0, 1, 1, steps=3000), tmp_path)
    with pytest.raises(ZooError, match="home side is 'hold', not a zoo agent"):
        add_match(_match("hold", "zoo:a", 0, 1, 1), tmp_path)
    assert read_card(card_path.parent).results["hold"]["seeds"] == 2  # the refused ones left it as it was
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert record_main([str(bad)]) == 2


def test_league_play_json_carries_what_a_card_records(capsys):
    from agents.zoo.record import match_record

    assert main(["play", "zoo:tsac-skills-prior-22k", "hold", "--steps", "200", "--seed", "4", "--json"]) == 0
    match = json.loads(capsys.readouterr().out)
    record = match_record(match)
    assert record["seed"] == 4 and match["names"] == {"home": "zoo:tsac-skills-prior-22k", "away": "hold"}
    assert record["goals"] == match["players"]["home"]["goals"] and match["acting"] == "mean"
