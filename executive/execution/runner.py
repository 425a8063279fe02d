"""Run a task end to end and collect what happened: per-step outcomes, timings and metrics.

:func:`run_task` builds the episode (world, plant, controller), runs the task's state
machine on simulated time, holds the arm under control after an abort (the vessel is never
dropped on purpose), and returns a :class:`~executive.execution.result.RunResult` — always, also
after a failure or Ctrl-C. A run is a pure function of (task, controller, seed): nothing it
uses outlives it (its PyBullet client is closed, its models and logs are its own).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from executive.evaluation.metrics import RunLog, evaluate_run
from executive.outcome import Reason
from executive.robot import TORQUE_LIMITS
from executive.execution.episode import Episode
from executive.execution.machine import Entered, Event, Exited, Trace, run
from executive.execution.result import RunResult, StepResult, SubResult
from executive.execution.steps import build_task
from executive.sim.model import ArmModel
from executive.sim.scene import build_scene
from executive.task.spec import TaskSpec

__all__ = ["run_task", "Progress", "Keyframes"]

#: Live progress: called with (path, event) on every entry and exit of a state.
Progress = Callable[[str, Event], None]
#: Called as ``keyframes(episode, step_name)`` when each step ends (images, video).
Keyframes = Callable[[Episode, str], None]


def run_task(task: TaskSpec, *, controller: str | None = None, gui: bool = False, connect_direct: bool = False,
             progress: Progress | None = None, metrics: bool = True, keep_log: bool = True,
             keyframes: Keyframes | None = None, on_episode: Callable[[Episode], None] | None = None) -> RunResult:
    """Run every step of ``task`` with the chosen controller (default: the task's).

    Args:
        controller: a registered law's name; the task's gains if it names the same law, else the law's defaults.
        gui, connect_direct: PyBullet's GUI (``connect_direct`` keeps DIRECT: the GUI code path, headless).
        progress: live progress callback.
        metrics: compute the whole-run and per-step metrics.
        keep_log: keep the per-cycle arrays in the result (drop them for campaigns).
        keyframes: called when each step ends.
        on_episode: called once with the episode after it is built, before the first step (a video
            recorder sets its frame hook, a campaign its live pushes).
    """
    wall0 = time.perf_counter()
    if controller is not None:
        task = task.with_controller(controller)
    ep = Episode(task, gui=gui, connect_direct=connect_direct)
    if on_episode is not None:
        try:
            on_episode(ep)
        except BaseException:
            ep.close()
            raise
    plan_times: dict[str, float] = {}

    def on_transition(path: str, event: Event) -> None:
        parts = path.split("/")
        if isinstance(event, Entered) and len(parts) == 3:
            ep.substate_name = parts[2]
        if isinstance(event, Exited) and len(parts) == 2 and event.record.outcome.reason is not Reason.SKIPPED:
            plan_times[parts[1]] = plan_times.get(parts[1], 0.0) + ep.plan_time
            if keyframes is not None:
                keyframes(ep, parts[1])
        if progress is not None:
            progress(path, event)

    try:
        trace = run(build_task(task), ep, clock=ep.robot.time, on_transition=on_transition)
        held = None
        if not trace.outcome.success and trace.outcome.reason is not Reason.INTERRUPTED:
            held = _hold_after_abort(ep)
        sim_time = ep.robot.time()
        perception_s = ep.perception_time
        base = ep.world_layout.bodies["robot"]
        knowledge = ep.judge.knowledge(build_scene(task.scene, root=ep.files), ep.layout,
                                       vessel_W=None if ep.vessel_in_hand else ep.belief.vessel_W)
        log = ep.log.take() if metrics or keep_log else {}
        gains = ep.controller.gains.model_dump(mode="json")
        name = ep.controller_spec.name
    finally:
        ep.close()
    steps = _steps(task, trace)
    run_metrics: dict[str, Any] = {}
    for a in log.values():
        a.setflags(write=False)  # the result's log is read-only, and the metrics' RunLog shares it
    if metrics and len(log.get("t", ())) > 2:
        runlog = _runlog(log, task, ArmModel(base_xyz=base.xyz, base_yaw=base.yaw))  # the robot where it really stands
        log["tcp"], log["tcp_ref"] = runlog.tcp_pos, runlog.tcp_pos_ref  # world frame, for the TCP-path plot
        run_metrics = _safe_metrics(runlog, task)
        steps = tuple(
            _with_metrics(s, _safe_metrics(runlog, task, s.t_start, s.t_end)) if s.reached and s.t_end - s.t_start > 0.01 else s
            for s in steps)
    steps = tuple(_with_plan_time(s, plan_times.get(s.name, 0.0)) for s in steps)
    return RunResult(task_source=task.source, task_sha256=task.sha256, controller=name, gains=gains, seed=task.seed,
                     steps=steps, sim_time_s=sim_time, wall_time_s=time.perf_counter() - wall0,
                     plan_time_s=sum(plan_times.values()), metrics=run_metrics, log=log if keep_log else {},
                     vessel_held_after_abort=held, perception_time_s=perception_s, knowledge=knowledge)


def _hold_after_abort(ep: Episode) -> bool:
    """Abort policy: stay put under control; report whether the vessel is still in the fingers (the judges')."""
    ep.step_deadline = float("inf")
    ep.hold(ep.task.safety.hold_after_abort, monitored=False)  # whatever tripped, the arm holds where it is
    return ep.vessel_in_hand and ep.judge.held()


def _steps(task: TaskSpec, trace: Trace) -> tuple[StepResult, ...]:
    by_step: dict[str, list] = {}
    subs: dict[str, list[SubResult]] = {}
    for r in trace.records:
        parts = r.path.split("/")
        if len(parts) == 2:
            by_step.setdefault(parts[1], []).append(r)
        elif len(parts) == 3:
            subs.setdefault(parts[1], []).append(SubResult(parts[2], r.outcome.reason, r.outcome.detail,
                                                            r.t_start, r.t_end, r.attempt, dict(r.outcome.metrics)))
    out = []
    for s in task.steps:
        name = s.label
        recs = by_step.get(name)
        if not recs:
            out.append(StepResult(name, Reason.SKIPPED, "not reached", 0.0, 0.0, 0.0, 0, name))
            continue
        last = recs[-1]
        first_entered = next((r for r in recs if r.outcome.reason is not Reason.SKIPPED), last)
        attempts = sum(1 for r in recs if r.outcome.reason is not Reason.SKIPPED)
        detail = last.outcome.detail
        if last.outcome.reason not in (Reason.OK, Reason.SKIPPED) and last.origin != last.path:
            detail = f"{last.origin.split('/')[-1]}: {detail}"
        measured: dict[str, Any] = {}  # what the sub-states measured (grip forces, sash opening …), last attempt
        for u in subs.get(name, ()):
            if u.attempt == max(v.attempt for v in subs[name] if v.name == u.name):
                measured.update({f"{u.name}.{k}": v for k, v in u.metrics.items()})
        measured.update(last.outcome.metrics)
        out.append(StepResult(name, last.outcome.reason, detail, first_entered.t_start, last.t_end, 0.0, attempts,
                              last.origin, measured, tuple(subs.get(name, ()))))
    return tuple(out)


def _with_metrics(s: StepResult, m: dict[str, Any]) -> StepResult:
    return replace(s, metrics={**s.metrics, **m})


def _with_plan_time(s: StepResult, t: float) -> StepResult:
    return replace(s, plan_time_s=t)


def _runlog(log: dict[str, np.ndarray], task: TaskSpec, arm: ArmModel) -> RunLog:
    """The metrics' view of the log: TCP paths by FK of the measured and reference joints.

    ``arm`` stands at the robot's true base pose in the world (the world's ``scene.robot``), so the
    Cartesian figures are world-frame TCP positions, as the world reports them.
    """
    n = len(log["t"])
    P, Pr = np.empty((n, 3)), np.empty((n, 3))
    R, Rr = np.empty((n, 3, 3)), np.empty((n, 3, 3))
    for k in range(n):
        P[k], R[k] = arm.fk(log["q"][k])
        Pr[k], Rr[k] = arm.fk(log["q_ref"][k])
    t = np.arange(n) * task.sim.time_step  # the control grid (the log's times are its samples)
    for a in (t, P, Pr, R, Rr):
        a.setflags(write=False)  # handed to RunLog without a copy
    return RunLog(t=t, q=log["q"], qd=log["qd"], q_ref=log["q_ref"], qd_ref=log["qd_ref"], tau=log["tau"],
                  tau_limit=np.array(TORQUE_LIMITS), tcp_pos=P, tcp_pos_ref=Pr, tcp_rot=R, tcp_rot_ref=Rr,
                  vessel_axis=log["vessel_axis"], vessel_acc=log["vessel_acc"], glass_force=log["glass_force"],
                  grip_force=log["grip_force"], sigma_peak=log["sigma_peak"])


def _safe_metrics(runlog: RunLog, task: TaskSpec, t0: float | None = None, t1: float | None = None) -> dict[str, Any]:
    try:
        return evaluate_run(runlog, t0=t0, t1=t1, gravity=(0.0, 0.0, -task.sim.gravity))
    except ValueError as exc:  # too short a slice: say so instead of inventing numbers
        return {"metrics_error": str(exc)}

