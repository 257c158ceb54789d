"""The league's progress line: 'warm-up' while it lasts, then the rate since it ended and the
time left at that rate — not a rate smoothed over the warm-up's fast steps."""

from __future__ import annotations

import pytest

from agents.tsac import TsacConfig
from league.progress import MIN_SECONDS, SteadyRate, format_seconds, learner_warmup_steps


def test_the_warmup_is_the_latest_of_the_learners_warmups():
    assert learner_warmup_steps(TsacConfig()) == 20_000
    config = TsacConfig(critic_warmup=1_000, actor_warmup=5_000, termination_warmup=8_000)
    assert learner_warmup_steps(config) == 8_000
    # A fixed termination has no warm-up of its own.
    assert learner_warmup_steps(TsacConfig(critic_warmup=1_000, actor_warmup=5_000, termination_warmup=8_000,
                                           fixed_beta=0.5)) == 5_000


def test_the_rate_is_measured_from_the_end_of_the_warmup():
    rate = SteadyRate(warmup_steps=20_000)
    # The warm-up: 20,000 steps in 17 s (the workers' speed), then the learner's 10 steps/s.
    assert rate.estimate(10_000, 200_000, now=8.5).text() == "warm-up"
    first = rate.estimate(20_000, 200_000, now=17.0)
    assert not first.warming_up and first.rate is None and first.text() == "measuring the rate"
    assert rate.estimate(20_030, 200_000, now=20.0).rate is None  # under MIN_SECONDS
    later = rate.estimate(20_000 + 10 * 180, 200_000, now=17.0 + 180)
    assert later.rate == pytest.approx(10.0)
    assert later.seconds_left == pytest.approx((200_000 - 21_800) / 10.0)
    assert later.text() == "10.0 steps/s, 4:57:00 left"
    # What a rate smoothed over the whole run would have said: far too fast.
    assert 21_800 / 197.0 > 10 * later.rate


def test_a_resumed_run_measures_from_its_first_point():
    rate = SteadyRate(warmup_steps=20_000)
    rate.estimate(150_000, 200_000, now=1000.0)  # resumed past the warm-up
    estimate = rate.estimate(150_000 + 300, 200_000, now=1000.0 + MIN_SECONDS * 6)
    assert estimate.rate == pytest.approx(300 / (MIN_SECONDS * 6))
    assert rate.estimate(200_500, 200_000, now=2000.0).seconds_left == 0.0


def test_seconds_read_as_a_clock():
    assert format_seconds(59.4) == "0:59"
    assert format_seconds(3600 + 61) == "1:01:01"
