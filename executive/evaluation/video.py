"""An episode as an MP4: frames rendered headless through the episode's world, captioned, encoded by ffmpeg.

:class:`VideoRecorder` is attached to a run with ``run_task(..., on_episode=recorder.attach)``:
it sets the episode's frame hook (:attr:`Episode.frame`), which the one control loop calls
every cycle, and emits a frame each time the simulated clock passes the next frame time — so
the video's time is simulated time, at ``fps`` frames per simulated second (a stretch of
simulated time the loop did not run, if any, repeats the last frame rather than shortening
the video). Each frame is the world's TinyRenderer image (:meth:`World.render`, no display
needed) with a caption burnt in: the step, the running sub-state and the simulated time.

The MP4 is written by imageio's ffmpeg plugin (``imageio-ffmpeg`` ships its own ffmpeg
binary), imported only when a recorder is made: nothing of this runs, or is even imported,
unless ``--video`` asks for it. The caption is drawn with Pillow (imageio's own dependency).

Rendering dominates the cost (≈ 0.15 s per 480×320 frame on one core): a 75 s episode at
10 frames per simulated second takes about two minutes more than without a video.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["VideoRecorder", "VIDEO_SIZE", "VIDEO_FPS", "caption_of"]

#: Default frame size (width, height), px: multiples of 16, as H.264's macroblocks want.
VIDEO_SIZE: tuple[int, int] = (480, 320)
#: Default frames per simulated second.
VIDEO_FPS = 10.0


def caption_of(episode: Any) -> str:
    """``step | sub-state | t = 12.34 s`` for the episode as it is now."""
    step = getattr(episode, "step_name", "") or "start"
    sub = getattr(episode, "substate_name", "") or "–"
    return f"{step} | {sub} | t = {episode.world.time:6.2f} s"


class VideoRecorder:
    """Record an episode to ``path`` (module docstring).

    Args:
        path: the MP4 file (its directory must exist).
        fps: frames per simulated second (≥ 1).
        width, height: frame size, px (multiples of 16).
        camera: keyword arguments for ``World.render`` (``target``, ``distance``, ``yaw``, ``pitch``, ``fov``).
        title: text at the start of every caption (the controller, the episode …).

    Attributes:
        frames: frames written so far. sim_time_s: the simulated time they cover.
    """

    def __init__(self, path: str | Path, *, fps: float = VIDEO_FPS, width: int = VIDEO_SIZE[0],
                 height: int = VIDEO_SIZE[1], camera: dict[str, Any] | None = None, title: str = "") -> None:
        if fps < 1 or width <= 0 or height <= 0 or width % 16 or height % 16:
            raise ValueError(f"VideoRecorder: fps ≥ 1 and a size of multiples of 16 px, got {fps} fps, {width}×{height}")
        import imageio.v2 as iio  # late: only a recorder pays for imageio and ffmpeg

        self.path = Path(path)
        self.fps, self.width, self.height = float(fps), width, height
        self.camera = dict(camera or {})
        self.title = title
        self.frames = 0
        self.sim_time_s = 0.0
        self._next = 0.0
        self._last: np.ndarray | None = None
        self._writer = iio.get_writer(self.path, format="FFMPEG", mode="I", fps=self.fps, codec="libx264",
                                      quality=7, macro_block_size=16, ffmpeg_log_level="error",
                                      output_params=["-pix_fmt", "yuv420p"])

    def attach(self, episode: Any) -> None:
        """The runner's ``on_episode`` hook: render from this episode's world every cycle the clock allows."""
        episode.frame = self
        episode.frame_every = 1  # the recorder decides by simulated time, not by cycle count
        self._next = episode.world.time

    def __call__(self, episode: Any) -> None:
        t = episode.world.time
        if t + 1e-9 < self._next:
            return
        behind = int(math.floor((t - self._next) * self.fps + 1e-9))  # frame times the loop skipped
        if behind > 0 and self._last is not None:
            for _ in range(behind):
                self._writer.append_data(self._last)
            self.frames += behind
        frame = self._captioned(episode.world.render(None, width=self.width, height=self.height, **self.camera),
                                caption_of(episode))
        self._writer.append_data(frame)
        self._last = frame
        self.frames += 1
        self._next += (behind + 1) / self.fps
        self.sim_time_s = self.frames / self.fps

    def _captioned(self, rgb: np.ndarray, text: str) -> np.ndarray:
        from PIL import Image, ImageDraw

        img = Image.fromarray(np.ascontiguousarray(rgb[:, :, :3], dtype=np.uint8))
        draw = ImageDraw.Draw(img)
        line = f"{self.title} | {text}" if self.title else text
        font = self._font()
        band = draw.textbbox((0, 0), line, font=font)[3] + 6
        draw.rectangle([0, 0, self.width, band], fill=(0, 0, 0))
        draw.text((4, 3), line, fill=(255, 255, 255), font=font)
        return np.asarray(img)

    def _font(self) -> Any:
        if not hasattr(self, "_cached_font"):
            from PIL import ImageFont

            size = max(10, self.height // 24)
            try:  # Pillow's bundled scalable font (needs FreeType); else its bitmap one
                self._cached_font = ImageFont.load_default(size=size)
            except (TypeError, OSError, ImportError):
                self._cached_font = ImageFont.load_default()
        return self._cached_font

    def close(self) -> None:
        """Finish the file (idempotent)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self) -> "VideoRecorder":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
