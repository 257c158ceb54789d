"""Recording speed of `league play --video`: frames of game recorded per second of wall time.

    python benchmarks/video_recording.py [--steps 1500] [--size 1280x720] [--camera broadcast] [--json]

In one run: the same seeded `baseline` vs `baseline` match played without a video, then with
an MP4 at 25 frames/s (render, scoreboard, encode), then the render alone (no match, no
encoder) at the same size. Prints the video's frames per wall second (target >= 25 at
1280 x 720), the match's steps/s with and without it, and where a frame's time goes.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from agents.registry import make_agent
from envs import AirHockeyParallelEnv, EnvConfig
from league.match import MatchConfig, play_match
from league.video import Scoreboard, draw_scoreboard


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500, help="control steps of the match (default 1500: 30 s)")
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--camera", default="broadcast")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.split("x"))
    env = EnvConfig(render_width=width, render_height=height, render_camera=args.camera)

    def match(video: Path | None) -> float:
        start = time.perf_counter()
        play_match(make_agent("baseline"), make_agent("baseline"),
                   MatchConfig(steps=args.steps, seed=0, video_path=video, env=env))
        return time.perf_counter() - start

    bare_s = match(None)
    with tempfile.TemporaryDirectory() as tmp:
        video_s = match(Path(tmp) / "match.mp4")
    frames = args.steps // 2  # 25 frames/s of a 50 Hz game

    renderer_env = AirHockeyParallelEnv(env, render_mode="rgb_array")
    renderer_env.reset(seed=0)
    renderer_env.render()  # the GL context and buffers
    n = 50
    start = time.perf_counter()
    for _ in range(n):
        frame = renderer_env.render()
    render_ms = (time.perf_counter() - start) / n * 1e3
    start = time.perf_counter()
    for _ in range(n):
        draw_scoreboard(frame, Scoreboard(("baseline", "baseline"), (1, 2), 61.0))
    board_ms = (time.perf_counter() - start) / n * 1e3
    renderer_env.close()

    result = {
        "size": f"{width}x{height}", "camera": args.camera, "steps": args.steps,
        "video_frames_per_wall_s": frames / video_s,
        "match_steps_per_s_without_video": args.steps / bare_s, "match_steps_per_s_with_video": args.steps / video_s,
        "render_ms_per_frame": render_ms, "scoreboard_ms_per_frame": board_ms,
        "encode_and_rest_ms_per_frame": (video_s - bare_s) / frames * 1e3 - render_ms - board_ms,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"{width}x{height}, {args.camera} camera, baseline vs baseline, {args.steps} steps ({frames} frames at 25/s)")
    print(f"recording       {result['video_frames_per_wall_s']:6.1f} frames of game per wall second (target >= 25)")
    print(f"match           {result['match_steps_per_s_with_video']:6.0f} steps/s with the video, "
          f"{result['match_steps_per_s_without_video']:.0f} without "
          f"({result['match_steps_per_s_without_video'] / result['match_steps_per_s_with_video']:.1f} x)")
    print(f"per frame       render {render_ms:.1f} ms, scoreboard {board_ms:.1f} ms, "
          f"encoding and the rest {result['encode_and_rest_ms_per_frame']:.1f} ms")


if __name__ == "__main__":
    main()
