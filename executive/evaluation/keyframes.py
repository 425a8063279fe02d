"""Keyframes: a picture of the cell as each step ends, rendered headless.

:class:`KeyframeRecorder` is a ``keyframes`` callback for :func:`executive.execution.runner.run_task`:
the runner calls it as ``recorder(episode, step_name)`` when a step exits (success or
failure; skipped steps are never entered), and it writes ``directory/<step>.png`` with
PyBullet's TinyRenderer through :meth:`executive.sim.world.World.render` — no display needed.
A retried step is rendered again; the file keeps its last attempt, as the report does.

Images are small by default (480×320 px): TinyRenderer runs on the CPU and a render costs
tens of milliseconds at that size, against seconds at full HD.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["KeyframeRecorder", "KEYFRAME_SIZE"]

#: Default image size (width, height), px.
KEYFRAME_SIZE: tuple[int, int] = (480, 320)


class KeyframeRecorder:
    """Render each step's end state to ``directory/<step>.png``.

    Args:
        directory: where the PNGs go (created on the first frame).
        width, height: image size, px.
        camera: keyword arguments for ``World.render`` (``target``, ``distance``, ``yaw``,
            ``pitch``, ``fov``); the world's default view of the cell when omitted.

    Attributes:
        written: ``{step_name: path}`` of the frames written so far, in step order.
    """

    def __init__(self, directory: str | Path, *, width: int = KEYFRAME_SIZE[0], height: int = KEYFRAME_SIZE[1],
                 camera: dict[str, Any] | None = None) -> None:
        if width <= 0 or height <= 0:
            raise ValueError(f"KeyframeRecorder: image size must be positive, got {width}×{height}")
        self.directory = Path(directory)
        self.width = width
        self.height = height
        self.camera = dict(camera or {})
        self.written: dict[str, Path] = {}

    def __call__(self, episode: Any, step_name: str) -> None:
        """Called by the runner when ``step_name`` exits; ``episode.world`` is the live scene."""
        self.directory.mkdir(parents=True, exist_ok=True)
        path = self.directory / f"{step_name}.png"
        episode.world.render(path, width=self.width, height=self.height, **self.camera)
        self.written[step_name] = path
