"""--video: an episode recorded headless, at ≥ 10 frames per simulated second, captioned, read back as an MP4.

A failure found by a campaign is looked at by replaying its episode with ``--video``; the
recording must cover simulated time at a steady rate whatever the control loop does between
frames, and cost nothing when it is off (imageio is imported only by a recorder).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import executive.execution.runner  # noqa: F401 - imported before a test patches the runner it binds
import run_task
from executive.evaluation.video import VideoRecorder, caption_of
from executive.execution.result import RunResult, StepResult
from executive.outcome import Reason
from executive.task.spec import load_task

from conftest import DEFAULT_TASK, ROOT


def _read(path: Path) -> tuple[int, float, tuple[int, int, int]]:
    import imageio.v2 as iio

    reader = iio.get_reader(path)
    try:
        return reader.count_frames(), float(reader.get_meta_data()["fps"]), reader.get_data(0).shape
    finally:
        reader.close()


class _FakeWorld:
    def __init__(self) -> None:
        self.time = 0.0

    def render(self, path=None, *, width, height, **camera):
        img = np.zeros((height, width, 3), dtype=np.uint8)
        img[:, : int(width * (self.time % 1.0)), 1] = 200  # a bar that grows each simulated second
        return img


def test_frames_follow_simulated_time_even_when_the_loop_skips_some(tmp_path: Path):
    """3 s at 1 kHz, the hook called every cycle but for a 0.5 s gap: 30 frames at 10 fps, the gap filled."""
    ep = SimpleNamespace(world=_FakeWorld(), step_name="open_window", substate_name="lift_sash", frame=None,
                         frame_every=100)
    with VideoRecorder(tmp_path / "v.mp4", width=64, height=48) as rec:
        rec.attach(ep)
        assert ep.frame is rec and ep.frame_every == 1
        for k in range(3000):
            ep.world.time = k * 1e-3
            if not 1.0 <= ep.world.time < 1.5:
                ep.frame(ep)
    n, fps, shape = _read(tmp_path / "v.mp4")
    assert n == rec.frames == 30 and fps == 10.0 and shape == (48, 64, 3)


def test_the_caption_names_the_step_the_substate_and_the_simulated_time():
    ep = SimpleNamespace(world=SimpleNamespace(time=12.3456), step_name="grasp_vessel", substate_name="close_on_vessel")
    assert caption_of(ep) == "grasp_vessel | close_on_vessel | t =  12.35 s"


def test_video_flag_wires_a_recorder_into_the_run_and_reports_the_file(monkeypatch, tmp_path: Path, capsys):
    """The CLI hands the recorder to the runner's on_episode hook and closes the file after the run."""
    def fake_run(task, *, gui=False, progress=None, on_episode=None, **kw):
        ep = SimpleNamespace(world=_FakeWorld(), step_name="open_window", substate_name="plan", frame=None,
                             frame_every=100)
        on_episode(ep)
        for k in range(1500):
            ep.world.time = k * 1e-3
            ep.frame(ep)
        steps = tuple(StepResult(s.name, Reason.OK, "", 0.0, 1.5, 0.0, 1, s.name) for s in task.steps)
        return RunResult(task.source, task.sha256, task.controller.name, {}, task.seed, steps, 1.5, 0.1, 0.0)

    monkeypatch.setattr("executive.execution.runner.run_task", fake_run)
    out = tmp_path / "videos" / "e.mp4"
    assert run_task.main(["--task", str(DEFAULT_TASK), "--video", str(out), "--quiet"]) == 0
    assert f"video: {out} (15 frames, 10 per simulated second)" in capsys.readouterr().out
    assert _read(out)[0] == 15


def test_a_run_without_video_never_imports_imageio():
    code = ("import sys, run_task; run_task.parse_args(['--quiet']); from executive.execution import runner, campaign; "
            "print('imageio' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.slow
def test_a_real_episode_is_recorded_at_ten_frames_per_simulated_second(tmp_path: Path):
    """open_window (≈ 15 s simulated) to an MP4 through the episode's own world: ≥ 10 frames per simulated second."""
    from executive.execution.runner import run_task

    task = load_task(DEFAULT_TASK).updated({"steps": ["open_window"]})
    with VideoRecorder(tmp_path / "ep.mp4", width=160, height=112, title="mbsmc") as rec:
        result = run_task(task, keep_log=False, metrics=False, on_episode=rec.attach)
    n, fps, shape = _read(tmp_path / "ep.mp4")
    assert result.success and shape == (112, 160, 3) and fps == 10.0
    assert n >= 10 * result.sim_time_s - 1, (n, result.sim_time_s)
