"""What a run leaves behind: ``report.json`` and the step table printed at the end.

The report is written whatever happened: a failed step, an abort, an interrupt. Steps never
reached are listed with reason ``skipped``. Schema (all times in seconds)::

    {task, task_sha256, controller, gains, seed, success, interrupted, sim_time_s, wall_time_s,
     real_time_factor, plan_time_s, vessel_held_after_abort,
     steps: [{name, success, reason, detail, t_start, t_end, duration_s, plan_time_s, attempts,
              origin, metrics, substates: [{name, reason, detail, t_start, t_end, attempt, metrics}]}],
     metrics: {...whole run...}}
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Iterable

from executive.outcome import Reason
from executive.runner import RunResult
from executive.task import TaskSpec

__all__ = ["report_dict", "write_report", "skipped_report", "step_table"]


def _clean(x: Any) -> Any:
    """JSON-safe: NaN/Inf become null, tuples lists, enums their value."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, Reason):
        return x.value
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if hasattr(x, "tolist"):
        return _clean(x.tolist())
    return x


def report_dict(result: RunResult, *, task_path: str, task_sha256: str) -> dict[str, Any]:
    steps = []
    for s in result.steps:
        steps.append({
            "name": s.name, "success": s.success, "reason": s.reason.value, "detail": s.detail,
            "t_start": s.t_start, "t_end": s.t_end, "duration_s": s.t_end - s.t_start,
            "plan_time_s": s.plan_time_s, "attempts": s.attempts, "origin": s.origin, "metrics": s.metrics,
            "substates": [{"name": u.name, "reason": u.reason.value, "detail": u.detail, "t_start": u.t_start,
                           "t_end": u.t_end, "attempt": u.attempt, "metrics": u.metrics} for u in s.substates],
        })
    return _clean({
        "task": task_path, "task_sha256": task_sha256, "controller": result.controller, "gains": result.gains,
        "seed": result.seed, "success": result.success, "interrupted": result.interrupted,
        "sim_time_s": result.sim_time_s, "wall_time_s": result.wall_time_s,
        "real_time_factor": result.sim_time_s / result.wall_time_s if result.wall_time_s > 0 else None,
        "plan_time_s": result.plan_time_s, "vessel_held_after_abort": result.vessel_held_after_abort,
        "steps": steps, "metrics": result.metrics,
    })


def skipped_report(task: TaskSpec, *, task_path: str, task_sha256: str, controller: str, reason: Reason,
                   detail: str, wall_time_s: float) -> dict[str, Any]:
    """A report for a run that ended before its first step (e.g. Ctrl-C during set-up)."""
    steps = [{"name": s.name, "success": False, "reason": (reason if i == 0 else Reason.SKIPPED).value,
              "detail": detail if i == 0 else "not reached", "t_start": 0.0, "t_end": 0.0, "duration_s": 0.0,
              "plan_time_s": 0.0, "attempts": 0, "origin": s.name, "metrics": {}, "substates": []}
             for i, s in enumerate(task.steps)]
    return _clean({"task": task_path, "task_sha256": task_sha256, "controller": controller, "gains": {},
                   "seed": task.seed, "success": False, "interrupted": reason is Reason.INTERRUPTED,
                   "sim_time_s": 0.0, "wall_time_s": wall_time_s, "real_time_factor": None, "plan_time_s": 0.0,
                   "vessel_held_after_abort": None, "steps": steps, "metrics": {}})


def write_report(report: dict[str, Any], directory: str | Path) -> Path:
    """Write ``directory/report.json`` atomically (a crash mid-write never leaves half a file)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    path = d / "report.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
    tmp.replace(path)
    return path


def step_table(steps: Iterable[dict[str, Any]], width: int = 72) -> str:
    """The end-of-run table: step, result, reason, detail, duration, planning time."""
    rows = [("step", "result", "reason", "duration", "planning", "detail")]
    for s in steps:
        detail = s["detail"] if len(s["detail"]) <= width else s["detail"][: width - 1] + "…"
        rows.append((s["name"], "ok" if s["success"] else ("-" if s["reason"] == "skipped" else "FAILED"),
                     s["reason"], f"{s['duration_s']:.1f} s", f"{s['plan_time_s']:.2f} s", detail))
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    lines = []
    for k, r in enumerate(rows):
        lines.append("  ".join(c.ljust(w) for c, w in zip(r[:5], widths)) + "  " + r[5])
        if k == 0:
            lines.append("  ".join("-" * w for w in widths) + "  " + "-" * min(width, 40))
    return "\n".join(lines)
