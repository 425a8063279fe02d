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
from pathlib import Path
from typing import Any, Iterable

__all__ = ["write_report", "step_table", "shorten"]


def write_report(report: dict[str, Any], directory: str | Path) -> Path:
    """Write ``directory/report.json`` atomically (a crash mid-write never leaves half a file).

    Raises:
        OSError: the directory cannot be made or the file written (disk full …); no temporary file is left.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    path = d / "report.json"
    tmp = path.with_suffix(".json.tmp")
    try:
        tmp.write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
        tmp.replace(path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise
    return path


def shorten(text: str, width: int) -> str:
    """``text`` in at most ``width`` characters: its start and its end, the middle cut to " … ".

    A detail's end carries its numbers (``… 29.9 mm above the socket floor, at t = 35.12 s``),
    so it is kept as well as the start that names the sub-state.
    """
    if len(text) <= width:
        return text
    keep = width - 3
    head = keep * 2 // 5
    return f"{text[:head].rstrip()} … {text[len(text) - (keep - head):].lstrip()}"


def step_table(steps: Iterable[dict[str, Any]], width: int = 100) -> str:
    """The end-of-run table: step, result, reason, duration, planning time, detail (one line per step).

    A detail longer than ``width`` characters keeps its start and end (:func:`shorten`).
    """
    rows = [("step", "result", "reason", "duration", "planning", "detail")]
    for s in steps:
        rows.append((s["name"], "ok" if s["success"] else ("-" if s["reason"] == "skipped" else "FAILED"),
                     s["reason"], f"{s['duration_s']:.1f} s", f"{s['plan_time_s']:.2f} s", shorten(s["detail"], width)))
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    lines = []
    for k, r in enumerate(rows):
        lines.append(("  ".join(c.ljust(w) for c, w in zip(r[:5], widths)) + "  " + r[5]).rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths) + "  " + "-" * min(width, 40))
    return "\n".join(lines)
