"""The executive end to end on the simulated cell: successes, and failures that are outcomes."""

from __future__ import annotations

import json

import numpy as np
import pytest

import run_task
from executive.outcome import Reason
from executive.execution.runner import run_task as run
from executive.task.spec import TaskSpec, load_task

from conftest import DEFAULT_TASK

pytestmark = pytest.mark.slow

#: The first success-rate regression floor: MBSMC on the default task, these seeds, all five steps.
REGRESSION_SEEDS = (7, 1, 2, 3)


def _task(**updates) -> TaskSpec:
    task = load_task(DEFAULT_TASK)
    doc = task.model_dump(mode="json")

    def merge(base, upd):
        for k, v in upd.items():
            base[k] = merge(base.get(k, {}), v) if isinstance(v, dict) and isinstance(base.get(k), dict) else v
        return base

    return TaskSpec.model_validate_json(json.dumps(merge(doc, updates)), strict=True)


#: every shipped task but the default, which runs as shipped in the seed-7 regression run below (same task, same seed),
#: and the transfer across the lab, which tests/test_drive.py runs as shipped with its own checks
TASKS = sorted(p for p in DEFAULT_TASK.parent.glob("*.yaml") if p.name not in (DEFAULT_TASK.name, "ecms_transfer.yaml"))


@pytest.mark.parametrize("path", TASKS, ids=[p.stem for p in TASKS])
def test_every_shipped_task_succeeds_with_mbsmc(path):
    """A task in tasks/ is a promise to users: run as shipped, MBSMC completes every step, checked physically."""
    result = run(load_task(path), controller="mbsmc", metrics=False, keep_log=False)
    assert result.success, [(s.name, s.reason.value, s.detail) for s in result.steps if not s.success]


def test_metrics_see_the_tcp_where_the_world_has_it_when_the_base_is_moved():
    """A docked base off the origin: the Cartesian log must be the world's TCP, not the model's at the origin."""
    seen = {}

    def at_end(ep, name):
        seen[name] = (ep.world.time, ep.world.tcp_pose()[0])

    task = _task(scene={"robot": {"base_xy": [0.02, -0.015], "base_yaw": 0.02}}, steps=["open_window"])
    result = run(task, keyframes=at_end)
    assert result.success, result.steps[0].detail
    t_end, p_world = seen["open_window"]
    # the step ends holding still: the last logged TCP is where the world reports it (to tracking accuracy)
    assert np.linalg.norm(result.log["tcp"][-1] - p_world) < 2e-3


@pytest.mark.parametrize("seed", REGRESSION_SEEDS)
def test_mbsmc_completes_every_step_of_the_default_task(seed):
    """MBSMC tracks to ~1e-3 rad: sash up, vessel out, into the holder, back, sash down — each checked physically.

    No constraint fakes a grasp at any time: after each step the world's only constraint is the Hand-E's gear."""
    constraints: dict[str, list] = {}

    def after_step(ep, name):
        constraints[name] = ep.world.constraints()

    result = run(_task(seed=seed), controller="mbsmc", metrics=False, keyframes=after_step)
    failed = [(s.name, s.reason.value, s.detail) for s in result.steps if not s.success]
    assert result.success, failed
    assert [s.name for s in result.steps] == ["open_window", "grasp_vessel", "place_in_holder", "return_vessel", "close_window"]
    gear = [("robot", "hande_left_finger", "robot", "hande_right_finger")]
    assert len(constraints) == 5 and all(c == gear for c in constraints.values()), constraints
    # MBSMC's ≈ 1 mm of TCP tracking deviation stays inside the 3 mm padding its motions were planned with
    checked = [u.metrics["clearance_shortfall_mm"] for s in result.steps for u in s.substates
               if "clearance_shortfall_mm" in u.metrics]
    assert len(checked) >= 15 and max(checked) == 0.0, max(checked)


def test_a_sash_stiffer_than_the_arm_may_push_fails_open_window_with_window_stuck():
    """60 N of guide friction exceeds the 35 N the executive may apply to the handle."""
    task = _task(scene={"station": {"sash": {"friction": 60.0}}}, steps=["open_window", "grasp_vessel"])
    result = run(task, metrics=False)
    ow = result.steps[0]
    assert ow.reason is Reason.WINDOW_STUCK, ow.detail
    assert "N" in ow.detail and result.steps[1].reason is Reason.SKIPPED


def test_a_spill_limit_below_what_the_lift_produces_fails_with_spill_risk():
    """Lifting at 0.25 m/s² tilts the liquid's surface by ≈ 1.5°, more than a 0.5° limit allows."""
    task = _task(safety={"spill_tilt_deg": 0.5}, steps=["open_window", "grasp_vessel"])
    result = run(task, metrics=False)
    assert result.steps[0].success
    gv = result.steps[1]
    assert gv.reason is Reason.SPILL_RISK, gv.detail
    assert "°" in gv.detail and "t =" in gv.detail


def test_run_task_writes_a_valid_report_even_when_a_step_fails(tmp_path):
    """The report is written whatever happens; unreached steps are listed as skipped."""
    bad = tmp_path / "stuck.yaml"
    bad.write_text(DEFAULT_TASK.read_text().replace("friction: 6.0 ", "friction: 60.0"))
    code = run_task.main(["--task", str(bad), "--report", str(tmp_path / "out"), "--quiet"])
    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert code == 1 and rep["success"] is False
    assert [s["reason"] for s in rep["steps"]] == ["window_stuck"] + ["skipped"] * 4
    for key in ("task", "controller", "seed", "sim_time_s", "wall_time_s", "task_sha256", "gains"):
        assert key in rep
    step = rep["steps"][0]
    for key in ("name", "success", "reason", "detail", "t_start", "t_end", "plan_time_s", "metrics"):
        assert key in step


def test_ctrl_c_mid_run_still_leaves_a_valid_report(tmp_path):
    """SIGINT is a user's Ctrl-C: the running sub-state is marked interrupted, the rest skipped, exit 1."""
    import signal
    import subprocess
    import sys
    import time

    from conftest import ROOT

    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, str(ROOT / "run_task.py"), "--report", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    started = ""
    while time.time() < deadline and "approach_handle" not in started:  # wait until the arm moves
        started += proc.stderr.readline()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    rep = json.loads((out / "report.json").read_text())
    assert proc.returncode == 1 and "Traceback" not in err
    assert rep["interrupted"] is True and rep["success"] is False
    assert rep["steps"][0]["reason"] == "interrupted"
    assert all(s["reason"] == "skipped" for s in rep["steps"][1:])


def test_the_same_seed_gives_the_same_run():
    """One seed drives every random draw (planner, IK restarts, encoder noise): two runs are identical."""
    import numpy as np

    task = _task(steps=["open_window"])
    a, b = run(task, metrics=False), run(task, metrics=False)
    assert a.log["q"].shape == b.log["q"].shape
    assert np.array_equal(a.log["q"], b.log["q"]) and np.array_equal(a.log["tau"], b.log["tau"])


def test_after_an_abort_the_arm_holds_under_control_and_keeps_the_vessel():
    """Abort policy: stop, hold position for hold_after_abort, never open the fingers on the vessel."""
    task = _task(safety={"spill_tilt_deg": 0.5}, steps=["open_window", "grasp_vessel"])
    result = run(task, metrics=False)
    assert result.steps[1].reason is Reason.SPILL_RISK
    t_trip = result.steps[1].t_end
    assert result.sim_time_s >= t_trip + task.safety.hold_after_abort - 0.01  # the hold ran its full second
    assert result.vessel_held_after_abort is True


def test_retry_backs_off_replans_and_tries_the_step_again_from_where_it_failed():
    """retry: 1 on a stuck sash: the second attempt re-approaches and regrips (no invalid start), then sticks again."""
    task = _task(scene={"station": {"sash": {"friction": 60.0}}}, steps=["open_window"],
                 failure_policy={"mode": "retry", "times": 1})
    result = run(task, metrics=False)
    step = result.steps[0]
    assert step.attempts == 2 and step.reason is Reason.WINDOW_STUCK, step.detail
    second = [u for u in step.substates if u.attempt == 2]
    assert [u.reason for u in second if u.name == "grip_handle"] == [Reason.OK]
