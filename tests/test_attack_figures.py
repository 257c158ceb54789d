"""Attack figures of a match (league.episode.AttackTally): strikes and the puck's speed after
them, the mallet's speed at contact, blocks and their return speed, stuck pucks after a touch."""

import pytest

from envs.rules import Contact, StepEvents
from league.episode import AttackTally
from league.match import MatchConfig, play_match
from agents import HoldAgent
from agents.baseline import BaselineAgent


def _info(contacts=(), puck_speed=0.0, outcome=None, last_toucher=None):
    hits = tuple(c.robot for c in contacts)
    return {"events": StepEvents(hits, contacts=tuple(contacts)), "puck_speed": puck_speed, "outcome": outcome,
            "last_toucher": last_toucher}


def test_figures_by_hand():
    tally = AttackTally("home")
    # A strike of a resting puck by a mallet at 1.2 m/s; 0.1 s (5 steps) later the puck runs at 1.8.
    tally.add_step(_info([Contact("home", (1.2, 0.0), (0.0, 0.0))], puck_speed=0.5))
    for speed in (1.0, 1.5, 1.7, 1.75):
        tally.add_step(_info(puck_speed=speed))
    assert tally.figures()["strikes"] == 0  # not read yet
    tally.add_step(_info(puck_speed=1.8))
    # A block: the puck came at home's end (world -x) at 2 m/s; away's touches are not home's.
    tally.add_step(_info([Contact("home", (0.1, 0.0), (-2.0, 0.3)), Contact("away", (0.0, 0.0), (0.0, 0.0))]))
    for _ in range(4):
        tally.add_step(_info(puck_speed=0.5))
    tally.add_step(_info(puck_speed=0.9))
    # A strike that ends the episode at once (a goal): read at the episode's end.
    tally.add_step(_info([Contact("home", (0.0, 0.6), (0.1, 0.0))], puck_speed=2.5, outcome="goal"))
    # A stuck puck home touched last counts; one away touched last does not.
    tally.add_step(_info(outcome="stuck", last_toucher="home"))
    tally.add_step(_info(outcome="stuck", last_toucher="away"))
    figures = tally.figures()
    assert figures["strikes"] == 2 and figures["blocks"] == 1 and figures["stuck_after_touch"] == 1
    assert figures["strike_speed_median"] == pytest.approx((1.8 + 2.5) / 2)
    assert figures["mallet_speed_median"] == pytest.approx((1.2 + 0.6) / 2)
    assert figures["block_return_median"] == pytest.approx(0.9)
    assert AttackTally("away").figures()["strike_speed_median"] is None


def test_a_match_reports_the_baselines_strikes_against_hold():
    result = play_match(BaselineAgent(), HoldAgent(), MatchConfig(steps=1500, seed=2))
    home, away = result.players["home"], result.players["away"]
    assert home.strikes >= 3
    # A held mallet never strikes: at most the puck runs into it (a touch at mallet speed 0).
    assert away.mallet_speed_median is None or away.mallet_speed_median == pytest.approx(0.0, abs=0.01)
    # A strike at a resting puck sends it off faster than the mallet (the profile's ~1.48).
    assert 1.2 < home.strike_speed_median / home.mallet_speed_median < 1.8
    assert "attack" in result.summary() and "strikes" in result.summary()


class _WidthRecorder(HoldAgent):
    """A held mallet that records the observation widths it is given."""

    def __init__(self) -> None:
        super().__init__()
        self.widths: set[int] = set()

    def act(self, obs):
        self.widths.add(len(obs))
        return super().act(obs)


def test_with_the_opponent_ee_in_view_each_agent_gets_the_width_it_takes(monkeypatch):
    """`league play --opponent-ee`: the baseline sees 23 floats (and aims past the defender),
    an agent without `observes_opponent_ee` the 20 it always had."""
    from envs import EnvConfig

    seen = []
    act = BaselineAgent.act
    monkeypatch.setattr(BaselineAgent, "act", lambda self, obs: seen.append(len(obs)) or act(self, obs))
    other = _WidthRecorder()
    play_match(BaselineAgent(), other, MatchConfig(steps=100, env=EnvConfig(opponent_ee_in_obs=True)))
    assert set(seen) == {23} and other.widths == {20}
    seen.clear()
    play_match(BaselineAgent(), HoldAgent(), MatchConfig(steps=50))
    assert set(seen) == {20}
