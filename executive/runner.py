"""Run a task end to end and collect what happened: per-step outcomes, timings and metrics.

:func:`run_task` builds the episode (world, plant, controller), runs the task's state
machine on simulated time, holds the arm under control after an abort (the vessel is never
dropped on purpose), and returns a :class:`RunResult` — always, also after a failure or
Ctrl-C — from which :mod:`executive.report` writes ``report.json`` and the table.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from executive.episode import Episode
from executive.evaluation.metrics import RunLog, evaluate_run
from executive.machine import Event, Exited, Trace, run
from executive.model import ArmModel
from executive.outcome import Reason
from executive.steps import build_task
from executive.task import TaskSpec
from executive.world import TORQUE_LIMITS

__all__ = ["SubResult", "StepResult", "RunResult", "run_task", "Progress"]

#: Live progress: called with (path, event) on every entry and exit of a state.
Progress = Callable[[str, Event], None]


@dataclass(frozen=True, slots=True)
class SubResult:
    name: str
    reason: Reason
    detail: str
    t_start: float
    t_end: float
    attempt: int
    metrics: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class StepResult:
    """One step's outcome (the last attempt's) and what it measured."""

    name: str
    reason: Reason
    detail: str
    t_start: float
    t_end: float
    plan_time_s: float
    attempts: int
    origin: str
    metrics: dict[str, Any] = field(default_factory=dict)
    substates: tuple[SubResult, ...] = ()

    @property
    def success(self) -> bool:
        return self.reason is Reason.OK


@dataclass(frozen=True, slots=True)
class RunResult:
    """A finished run."""

    controller: str
    gains: dict[str, Any]
    seed: int
    steps: tuple[StepResult, ...]
    sim_time_s: float
    wall_time_s: float
    plan_time_s: float
    metrics: dict[str, Any]
    log: dict[str, np.ndarray]
    vessel_held_after_abort: bool | None

    @property
    def success(self) -> bool:
        return bool(self.steps) and all(s.success for s in self.steps)

    @property
    def interrupted(self) -> bool:
        return any(s.reason is Reason.INTERRUPTED for s in self.steps)


def run_task(task: TaskSpec, *, controller: str | None = None, gui: bool = False, connect_direct: bool = False,
             progress: Progress | None = None, metrics: bool = True,
             keyframes: Callable[[Episode, str], None] | None = None) -> RunResult:
    """Run every step of ``task`` with the chosen controller (default: the task's).

    Args:
        keyframes: called as ``keyframes(episode, step_name)`` when each step ends (images).
    """
    wall0 = time.perf_counter()
    ep = Episode(task, controller_name=controller, gui=gui, connect_direct=connect_direct)
    plan_times: dict[str, float] = {}

    def on_transition(path: str, event: Event) -> None:
        parts = path.split("/")
        if isinstance(event, Exited) and len(parts) == 2 and event.record.outcome.reason is not Reason.SKIPPED:
            plan_times[parts[1]] = plan_times.get(parts[1], 0.0) + ep.plan_time
            if keyframes is not None:
                keyframes(ep, parts[1])
        if progress is not None:
            progress(path, event)

    try:
        trace = run(build_task(task), ep, clock=lambda: ep.world.time, on_transition=on_transition)
        held = None
        if not trace.outcome.success and trace.outcome.reason is not Reason.INTERRUPTED:
            held = _hold_after_abort(ep)
        sim_time = ep.world.time
        log = ep.log.arrays()
        gains = dict(ep.controller.gains.model_dump()) if hasattr(ep.controller, "gains") else {}
        name = ep.controller_spec.name
    finally:
        ep.close()
    steps = _steps(task, trace)
    run_metrics: dict[str, Any] = {}
    if metrics and len(log["t"]) > 2:
        runlog = _runlog(log, task)
        run_metrics = _safe_metrics(runlog)
        steps = tuple(
            _with_metrics(s, _safe_metrics(runlog, s.t_start, s.t_end)) if s.reason is not Reason.SKIPPED and s.t_end - s.t_start > 0.01 else s
            for s in steps)
    steps = tuple(_with_plan_time(s, plan_times.get(s.name, 0.0)) for s in steps)
    return RunResult(controller=name, gains=gains, seed=task.seed, steps=steps, sim_time_s=sim_time,
                     wall_time_s=time.perf_counter() - wall0, plan_time_s=sum(plan_times.values()),
                     metrics=run_metrics, log=log, vessel_held_after_abort=held)


def _hold_after_abort(ep: Episode) -> bool:
    """Abort policy: stay put under control; report whether the vessel is still in the fingers."""
    ep.step_deadline = float("inf")
    ep.hold(ep.task.safety.hold_after_abort, monitored=False)  # whatever tripped, the arm holds where it is
    if not ep.vessel_in_hand:
        return False
    left = ep.world.contact_force("robot", "vessel", link_a="hande_left_finger")
    right = ep.world.contact_force("robot", "vessel", link_a="hande_right_finger")
    return left > 0.5 and right > 0.5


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
        recs = by_step.get(s.name)
        if not recs:
            out.append(StepResult(s.name, Reason.SKIPPED, "not reached", 0.0, 0.0, 0.0, 0, s.name))
            continue
        last = recs[-1]
        first_entered = next((r for r in recs if r.outcome.reason is not Reason.SKIPPED), last)
        attempts = sum(1 for r in recs if r.outcome.reason is not Reason.SKIPPED)
        detail = last.outcome.detail
        if last.outcome.reason not in (Reason.OK, Reason.SKIPPED) and last.origin != last.path:
            detail = f"{last.origin.split('/')[-1]}: {detail}"
        measured: dict[str, Any] = {}  # what the sub-states measured (grip forces, sash opening …), last attempt
        for u in subs.get(s.name, ()):
            if u.attempt == max(v.attempt for v in subs[s.name] if v.name == u.name):
                measured.update({f"{u.name}.{k}": v for k, v in u.metrics.items()})
        measured.update(last.outcome.metrics)
        out.append(StepResult(s.name, last.outcome.reason, detail, first_entered.t_start, last.t_end, 0.0, attempts,
                              last.origin, measured, tuple(subs.get(s.name, ()))))
    return tuple(out)


def _with_metrics(s: StepResult, m: dict[str, Any]) -> StepResult:
    return StepResult(s.name, s.reason, s.detail, s.t_start, s.t_end, s.plan_time_s, s.attempts, s.origin,
                      {**s.metrics, **m}, s.substates)


def _with_plan_time(s: StepResult, t: float) -> StepResult:
    return StepResult(s.name, s.reason, s.detail, s.t_start, s.t_end, t, s.attempts, s.origin, s.metrics, s.substates)


def _runlog(log: dict[str, np.ndarray], task: TaskSpec) -> RunLog:
    """The metrics' view of the log: TCP paths from the model's FK of the measured and reference joints."""
    arm = ArmModel()
    n = len(log["t"])
    P, Pr = np.empty((n, 3)), np.empty((n, 3))
    R, Rr = np.empty((n, 3, 3)), np.empty((n, 3, 3))
    for k in range(n):
        P[k], R[k] = arm.fk(log["q"][k])
        Pr[k], Rr[k] = arm.fk(log["q_ref"][k])
    t = np.arange(n) * task.sim.time_step  # the control grid (the log's times are its samples)
    return RunLog(t=t, q=log["q"], qd=log["qd"], q_ref=log["q_ref"], qd_ref=log["qd_ref"], tau=log["tau"],
                  tau_limit=TORQUE_LIMITS, tcp_pos=P, tcp_pos_ref=Pr, tcp_rot=R, tcp_rot_ref=Rr,
                  vessel_axis=log["vessel_axis"], vessel_acc=log["vessel_acc"], glass_force=log["glass_force"],
                  grip_force=log["grip_force"])


def _safe_metrics(runlog: RunLog, t0: float | None = None, t1: float | None = None) -> dict[str, Any]:
    try:
        return evaluate_run(runlog, t0=t0, t1=t1, gravity=(0.0, 0.0, -9.81))
    except ValueError as exc:  # too short a slice: say so instead of inventing numbers
        return {"metrics_error": str(exc)}

