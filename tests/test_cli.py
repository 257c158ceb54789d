"""The `league` command line: a real match, video, and clear errors on bad input."""

import json
import subprocess
import sys

import pytest

from envs.rendering import rendering_available
from league.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "league.cli", *args], capture_output=True, text=True, timeout=300)


def test_play_prints_a_summary(capsys):
    assert main(["play", "random", "hold", "--steps", "300", "--seed", "2"]) == 0
    out = capsys.readouterr().out
    assert "home=random  away=hold" in out and "score" in out and "steps/s" in out


def test_play_json_is_reproducible(capsys):
    results = []
    for _ in range(2):
        assert main(["play", "random", "random", "--steps", "400", "--seed", "5", "--json"]) == 0
        result = json.loads(capsys.readouterr().out)
        result.pop("wall_s"), result.pop("steps_per_s")
        results.append(result)
    assert results[0] == results[1]
    assert results[0]["steps"] == 400 and results[0]["episodes"] >= 1


def test_play_passes_the_physics_profile_to_the_match(capsys, monkeypatch):
    import league.match
    from envs.physics import PhysicsProfile

    configs = []
    real_play_match = league.match.play_match
    monkeypatch.setattr(league.match, "play_match", lambda h, a, config: configs.append(config) or real_play_match(h, a, config))
    assert main(["play", "baseline", "hold", "--steps", "100", "--json", "--physics", "real-table"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["physics"] == "real-table" and out["opponent_ee"] is False
    assert configs[0].env.physics is PhysicsProfile.REAL_TABLE and not configs[0].env.opponent_ee_in_obs
    assert main(["play", "baseline", "hold", "--steps", "100", "--json", "--opponent-ee"]) == 0
    assert json.loads(capsys.readouterr().out)["opponent_ee"] is True
    assert configs[1].env.opponent_ee_in_obs


@pytest.mark.parametrize(
    "args, message",
    [
        (["play", "nobody", "hold"], "unknown agent 'nobody'"),
        (["play", "hold", "hold", "--physics", "ice"], "invalid choice: 'ice'"),
        (["play", "hold", "hold", "--steps", "0"], "positive integer"),
        (["play", "hold", "hold", "--steps", "ten"], "positive integer"),
        (["play", "hold", "hold", "--video", "match.avi"], ".mp4 or .gif"),
    ],
)
def test_bad_input_is_one_clear_error(args, message):
    result = run_cli(*args)
    assert result.returncode == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr


def test_a_reader_that_stops_early_ends_the_command_quietly():
    """`league zoo list | head -0`: the pipe's reader is gone before the first line."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        result = subprocess.run([sys.executable, "-m", "league.cli", "zoo", "list"], stdout=write_end,
                                stderr=subprocess.PIPE, text=True, timeout=300)
    finally:
        os.close(write_end)
    assert result.returncode == 141  # 128 + SIGPIPE, what a shell reports for `yes | head`
    assert "Traceback" not in result.stderr and "BrokenPipeError" not in result.stderr


def test_play_writes_a_video(tmp_path):
    ok, reason = rendering_available()
    if not ok:
        pytest.skip(f"no offscreen GL backend: {reason}")
    video = tmp_path / "match.gif"
    result = run_cli("play", "hold", "random", "--steps", "50", "--video", str(video))
    assert result.returncode == 0, result.stderr
    assert video.stat().st_size > 1000
    import imageio.v2 as imageio

    frames = imageio.mimread(video)
    assert len(frames) == 25  # 50 steps at 50 Hz rendered at 25 fps
