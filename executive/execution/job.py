"""One campaign episode, as a worker runs it: a job in, a record (and the replay file's text) out.

:func:`run_episode` is the one function every backend calls — a local worker process or a Dask
worker on another machine — so a campaign's results do not depend on where they ran. It is a
pure function of the job: the concrete task (drawn by the parent, :mod:`executive.task.draw`)
is run by :func:`executive.execution.runner.run_task` with its own PyBullet DIRECT client, opened
and closed inside the call.

Pushes "at a random time within a named step" (:class:`~executive.task.variation.PushSpec`)
cannot be put at an absolute time before the run: when a step starts depends on the run. So
:class:`LivePushes` schedules each one on the plant as its step is first entered (``start``
seconds later), and the job returns the concrete task with those pushes written as ordinary
``plant.pulses`` at the absolute times they got — a pulse changes nothing before its time, so
that file replays the episode exactly. The parent writes it over the pre-run file.

Faults (:class:`~executive.errors.ExecutiveError`: a missing asset, a simulator that went away)
become a record whose first step is ``numerical_fault``: the campaign goes on.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from executive.errors import ExecutiveError
from executive.evaluation.records import EpisodeRecord, StepRecord, key_metrics
from executive.outcome import Reason
from executive.execution.machine import Entered, Event
from executive.execution.result import RunResult, not_run
from executive.task.draw import DrawnPush, concrete_yaml, with_pulses
from executive.task.spec import TaskSpec

__all__ = ["EpisodeJob", "EpisodeOutput", "LivePushes", "run_episode", "crashed_record", "record_of"]


@dataclass(frozen=True)
class EpisodeJob:
    """What a worker needs for one episode (picklable, small).

    Attributes:
        index, controller, gains: the episode, the law and its gain set.
        task: the concrete task (drawn values applied, seed set, the controller section of this law).
        drawn: the drawn values, for the record.
        pushes: the pushes that happen, by step.
        task_file: where the parent keeps its replay file, relative to the campaign directory.
        header: the replay file's comment lines.
    """

    index: int
    controller: str
    gains: str
    task: TaskSpec
    drawn: Mapping[str, Any] = field(default_factory=dict)
    pushes: tuple[DrawnPush, ...] = ()
    task_file: str = ""
    header: tuple[str, ...] = ()


@dataclass(frozen=True)
class EpisodeOutput:
    """What a worker returns: the record, and the replay file's text when the run added pushes to it (else None)."""

    record: EpisodeRecord
    task_yaml: str | None = None


class LivePushes:
    """Schedules drawn pushes on the running episode's plant as their steps are first entered.

    Use ``run_task(..., on_episode=pushes.attach, progress=pushes.progress)``; :attr:`pulses`
    are then the pushes as they happened (``{step, t, duration, force}``, absolute times).
    """

    def __init__(self, pushes: Sequence[DrawnPush]) -> None:
        self._pending: dict[str, list[DrawnPush]] = {}
        for p in pushes:
            self._pending.setdefault(p.step, []).append(p)
        self._plant: Any = None
        self.pulses: list[dict[str, Any]] = []

    def attach(self, episode: Any) -> None:
        self._plant = episode.plant

    def progress(self, path: str, event: Event) -> None:
        parts = path.split("/")
        if not (isinstance(event, Entered) and len(parts) == 2 and parts[1] in self._pending):
            return
        for p in self._pending.pop(parts[1]):  # the step's first entry only: a retry is not pushed again
            t0 = float(event.t) + p.start
            self._plant.push(t0, p.duration, np.array(p.force, dtype=float))
            self.pulses.append({"step": p.step, "t": t0, "duration": p.duration, "force": list(p.force)})


def record_of(job: EpisodeJob, result: RunResult, *, wall_s: float, pulses: Sequence[Mapping[str, Any]] = ()
              ) -> EpisodeRecord:
    """The record of a finished run."""
    steps = tuple(StepRecord(s.name, s.reason.value, s.detail) for s in result.steps)
    metrics = {s.name: m for s in result.steps if s.reached and (m := key_metrics(s.metrics))}
    wall = {"time_s": wall_s, "plan_time_s": result.plan_time_s,
            **{f"plan_time_s.{s.name}": s.plan_time_s for s in result.steps if s.reached}}
    return EpisodeRecord(index=job.index, controller=job.controller, gains=job.gains, seed=job.task.seed,
                         drawn=dict(job.drawn), success=result.success, steps=steps, sim_time_s=result.sim_time_s,
                         metrics=metrics, task_file=job.task_file, pulses=tuple(pulses), wall=wall)


def crashed_record(job: EpisodeJob, detail: str, *, wall_s: float = 0.0) -> EpisodeRecord:
    """The record of an episode whose worker died: its first step ``worker_crashed``, the rest skipped."""
    names = job.task.labels
    steps = tuple(StepRecord(n, Reason.WORKER_CRASHED.value if i == 0 else Reason.SKIPPED.value,
                             detail if i == 0 else "not reached") for i, n in enumerate(names))
    return EpisodeRecord(index=job.index, controller=job.controller, gains=job.gains, seed=job.task.seed,
                         drawn=dict(job.drawn), success=False, steps=steps, sim_time_s=0.0, task_file=job.task_file,
                         wall={"time_s": wall_s})


def run_episode(job: EpisodeJob) -> EpisodeOutput:
    """Run one episode (module docstring); expected failures and faults are in the record, never raised."""
    from executive.execution.runner import run_task  # late: the parent process never needs the simulator

    wall0 = time.perf_counter()
    pushes = LivePushes(job.pushes)
    try:
        result = run_task(job.task, metrics=True, keep_log=False, on_episode=pushes.attach, progress=pushes.progress)
    except ExecutiveError as exc:
        result = not_run(job.task, Reason.NUMERICAL_FAULT, str(exc).replace("\n", " "))
    record = record_of(job, result, wall_s=time.perf_counter() - wall0, pulses=pushes.pulses)
    text = None
    if pushes.pulses:
        ran = with_pulses(job.task, [{k: p[k] for k in ("t", "duration", "force")} for p in pushes.pulses])
        text = concrete_yaml(ran, header=(*job.header, *(f"push during {p['step']}: t = {p['t']!r} s (the step's "
                                                          "first entry + the drawn start)" for p in pushes.pulses)))
    return EpisodeOutput(record, text)
