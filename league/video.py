"""Match videos and stills: frames streamed to the encoder, a scoreboard drawn on each.

    recorder = VideoRecorder(Path("match.mp4"), fps=25)
    recorder.add(draw_scoreboard(frame, Scoreboard(("baseline", "hold"), (2, 0), clock_s=83.4)))
    recorder.close()                     # the file appears complete, or not at all

Frames go to ffmpeg (libx264, through imageio-ffmpeg) as they come, so a 40-minute match
does not sit in memory; GIFs (short clips) are collected and written at the end.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

VIDEO_SUFFIXES = (".mp4", ".gif")


@dataclass(frozen=True)
class Scoreboard:
    names: tuple[str, str]
    """(home, away): home plays from the left of the broadcast view."""
    score: tuple[int, int]
    clock_s: float
    """Game time since the match began (50 control steps per second)."""


def clock_text(seconds: float) -> str:
    """m:ss of game time (minutes not capped: a 40-minute match reads 40:00)."""
    whole = int(seconds)
    return f"{whole // 60}:{whole % 60:02d}"


@functools.cache
def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size)  # Pillow's bundled FreeType font


def draw_scoreboard(frame: np.ndarray, board: Scoreboard) -> np.ndarray:
    """The frame with a banner across its top: home name, score, away name, and the clock."""
    from PIL import Image, ImageDraw

    height, width = frame.shape[:2]
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image, "RGBA")
    size = max(height // 24, 8)
    font, small = _font(size), _font(max(size * 3 // 4, 6))
    banner_h = int(size * 1.9)
    draw.rectangle((0, 0, width, banner_h), fill=(15, 20, 30, 190))
    middle, y = width // 2, banner_h // 2
    score = f"{board.score[0]} : {board.score[1]}"
    draw.text((middle, y), score, font=font, fill=(255, 255, 255), anchor="mm")
    gap = draw.textlength(score, font=font) / 2 + size
    draw.text((middle - gap, y), board.names[0], font=font, fill=(255, 190, 120), anchor="rm")
    draw.text((middle + gap, y), board.names[1], font=font, fill=(150, 200, 255), anchor="lm")
    draw.text((width - size // 2, y), clock_text(board.clock_s), font=small, fill=(220, 220, 220), anchor="rm")
    return np.asarray(image)


class VideoRecorder:
    """Streams frames to an MP4 or GIF, renamed into place on close."""

    def __init__(self, path: Path, fps: int) -> None:
        import imageio.v2 as imageio

        self.path = Path(path)
        if self.path.suffix.lower() not in VIDEO_SUFFIXES:
            raise ValueError(f"video must end in .mp4 or .gif, got {self.path}")
        self.fps = fps
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.name}.partial{self.path.suffix}")
        self._gif_frames: list[np.ndarray] | None = [] if self.path.suffix.lower() == ".gif" else None
        self._writer = None if self._gif_frames is not None else imageio.get_writer(
            self._tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8,
            output_params=["-preset", "veryfast"])

    def add(self, frame: np.ndarray) -> None:
        if self._writer is not None:
            self._writer.append_data(frame)
        else:
            self._gif_frames.append(frame)

    def close(self) -> Path:
        import imageio.v2 as imageio

        if self._writer is not None:
            self._writer.close()
        else:
            imageio.mimsave(self._tmp, self._gif_frames, duration=1.0 / self.fps, loop=0)
        self._tmp.replace(self.path)
        return self.path

    def abort(self) -> None:
        """Drop the partial file (the match failed)."""
        if self._writer is not None:
            self._writer.close()
        self._tmp.unlink(missing_ok=True)


def save_snapshot(path: Path, frame: np.ndarray) -> Path:
    """A PNG of one frame, written atomically."""
    from PIL import Image

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"snapshot must end in .png, got {path}")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial.png")
    Image.fromarray(frame).save(tmp)
    tmp.replace(path)
    return path
