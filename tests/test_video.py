"""Videos and stills: the cameras frame the table and both arms, the scoreboard, the files."""

import mujoco
import numpy as np
import pytest

from agents.registry import make_agent
from envs import AirHockeyParallelEnv, EnvConfig
from envs import constants as C
from envs.rendering import SceneRenderer, rendering_available
from league.match import MatchConfig, play_match
from league.video import Scoreboard, VideoRecorder, clock_text, draw_scoreboard

needs_gl = pytest.mark.skipif(not rendering_available()[0], reason=f"no offscreen GL: {rendering_available()[1]}")


def test_clock_reads_minutes_and_seconds_of_game_time():
    assert clock_text(0.0) == "0:00"
    assert clock_text(59.99) == "0:59"
    assert clock_text(83.4) == "1:23"
    assert clock_text(2400.0) == "40:00"


def test_the_scoreboard_is_a_banner_across_the_top_and_leaves_the_rest():
    frame = np.full((720, 1280, 3), 90, dtype=np.uint8)
    drawn = draw_scoreboard(frame, Scoreboard(("baseline", "hold"), (2, 0), 83.4))
    assert drawn.shape == frame.shape and drawn.dtype == np.uint8
    changed_rows = np.flatnonzero((drawn != frame).any(axis=(1, 2)))
    assert changed_rows.min() == 0 and changed_rows.max() < 720 // 12  # only the banner
    # Names left and right of the score, the clock at the right edge: ink in each place.
    banner = drawn[: changed_rows.max()].astype(int)
    ink = (np.abs(banner - banner[:, :5].mean(axis=(0, 1))).sum(axis=2) > 120).any(axis=0)
    for x0, x1 in ((400, 620), (620, 660), (660, 900), (1180, 1280)):
        assert ink[x0:x1].any(), (x0, x1)
    other = draw_scoreboard(frame, Scoreboard(("baseline", "hold"), (3, 0), 83.4))
    assert (other[:, 600:680] != drawn[:, 600:680]).any()  # the score is what changed
    assert (other[:, :560] == drawn[:, :560]).all()


def _visible_bodies(camera: str, q_arm=C.Q_HOME) -> dict[str, int]:
    """Pixels of each body seen from `camera` (segmentation rendering), home pose."""
    env = AirHockeyParallelEnv(EnvConfig(render_camera=camera))
    env.reset(seed=0)
    model, data = env.sim.model, env.sim.data
    renderer = mujoco.Renderer(model, height=360, width=640)
    renderer.enable_segmentation_rendering()
    option = mujoco.MjvOption()
    option.geomgroup[3] = 1
    renderer.update_scene(data, camera=camera, scene_option=option)
    seg = renderer.render()
    renderer.close()
    geom_ids = seg[..., 0][seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM]
    counts: dict[str, int] = {}
    for gid, n in zip(*np.unique(geom_ids, return_counts=True)):
        body = model.body(model.geom_bodyid[gid]).name
        counts[body] = counts.get(body, 0) + int(n)
    return counts


@needs_gl
def test_the_broadcast_camera_shows_both_arms_links_and_the_whole_table():
    seen = _visible_bodies("broadcast")
    for robot in C.ROBOTS:
        links = [b for b in seen if b.startswith(f"{robot}/") and "link" in b]
        assert len(links) >= 5, (robot, sorted(seen))  # the arm's links, not only its rod
        assert seen.get(f"{robot}/mallet", 0) > 0
    assert seen.get(C.PUCK_BODY, 0) > 0


@needs_gl
def test_both_cameras_see_all_six_rims():
    model = AirHockeyParallelEnv().sim.model
    rim_bodies = {model.body(model.geom_bodyid[model.geom(g).id]).name for g in C.RIM_GEOMS}
    for camera in C.VIDEO_CAMERAS:
        seen = _visible_bodies(camera)
        assert rim_bodies <= set(seen), camera


def test_the_clis_size_bound_is_the_scenes_offscreen_buffer():
    from envs.rendering import max_render_size
    from league.cli import MAX_VIDEO_SIZE

    assert MAX_VIDEO_SIZE == max_render_size(AirHockeyParallelEnv().sim.model)


def test_bad_camera_or_size_is_a_clear_error():
    with pytest.raises(ValueError, match="render_camera"):
        EnvConfig(render_camera="side")
    model = AirHockeyParallelEnv().sim.model
    with pytest.raises(ValueError, match="within 1920 x 1080"):
        SceneRenderer(model, width=3840, height=2160)


@needs_gl
def test_a_match_video_streams_frames_with_the_scoreboard_and_a_still(tmp_path):
    import imageio.v2 as imageio

    video, still = tmp_path / "match.mp4", tmp_path / "still.png"
    env = EnvConfig(render_width=640, render_height=360)
    config = MatchConfig(steps=60, seed=1, video_path=video, snapshot_path=still, snapshot_step=30, env=env)
    play_match(make_agent("baseline"), make_agent("hold"), config)
    reader = imageio.get_reader(video)
    frames = [f for f in reader]
    reader.close()
    assert len(frames) == 30 and frames[0].shape == (360, 640, 3)  # 60 steps at 25 frames/s
    picture = imageio.imread(still)
    assert picture.shape == (360, 640, 3) and picture.std() > 10
    assert not list(tmp_path.glob(".*partial*"))  # renamed into place


def test_a_failed_match_leaves_no_partial_video(tmp_path):
    class Broken:
        name = "broken"

        def reset(self, seed=None):
            pass

        def act(self, obs):
            return np.full((2, 7), np.nan)

    video = tmp_path / "match.mp4"
    with pytest.raises(ValueError, match="NaN"):
        play_match(Broken(), make_agent("hold"), MatchConfig(steps=20, video_path=video,
                                                              env=EnvConfig(render_width=64, render_height=48)))
    assert not list(tmp_path.iterdir())


def test_recorder_rejects_other_formats(tmp_path):
    with pytest.raises(ValueError, match=".mp4 or .gif"):
        VideoRecorder(tmp_path / "match.avi", fps=25)
    with pytest.raises(ValueError, match="png"):
        MatchConfig(snapshot_path=tmp_path / "still.jpg")
    with pytest.raises(ValueError, match="snapshot step"):
        MatchConfig(steps=10, snapshot_path=tmp_path / "s.png", snapshot_step=10)
