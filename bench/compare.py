"""Wall time of compare mode on the default task: three controllers, reports, plots, keyframes.

Prints each run's outcome and timing, then a final JSON line: total wall time, per-controller
wall and simulated time, the time spent outside the runs (plots, tables), and the outcomes.

    python bench/compare.py [--task PATH] [--out DIR] [--seed N]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from executive.execution.compare import compare
from executive.task.spec import load_task

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", type=Path, default=TASK)
    ap.add_argument("--out", type=Path, help="report directory (default: a temporary one, removed)")
    ap.add_argument("--seed", type=int)
    args = ap.parse_args()
    task = load_task(args.task)
    if args.seed is not None:
        task = task.with_seed(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        t0 = time.perf_counter()
        cmp = compare(task, report_dir=out)
        wall = time.perf_counter() - t0
        for r in cmp.runs:
            failed = next((s for s in r.steps if s.reason.value not in ("ok", "skipped")), None)
            outcome = "success" if failed is None else f"failed at {failed.name} ({failed.reason.value})"
            print(f"{r.controller:7s} {outcome:40s} sim {r.sim_time_s:6.1f} s  wall {r.wall_time_s:5.1f} s")
        runs_wall = sum(r.wall_time_s for r in cmp.runs)
        print(json.dumps({
            "wall_time_s": round(wall, 2),
            "runs_wall_s": {r.controller: round(r.wall_time_s, 2) for r in cmp.runs},
            "sim_time_s": {r.controller: round(r.sim_time_s, 2) for r in cmp.runs},
            "overhead_s": round(wall - runs_wall, 2),
            "outcomes": {r.controller: next((s.reason.value for s in r.steps if s.reason.value != "ok"), "ok")
                         for r in cmp.runs},
            "files": len(cmp.files), "seed": task.seed,
        }))


if __name__ == "__main__":
    main()
