"""Wall time, simulated time and real-time factor of the default episode, planning included.

    python bench/episode.py [--task PATH] [--controller NAME]

Prints the step table's essentials, then a final JSON line.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from executive.run.runner import run_task
from executive.task.spec import load_task

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", type=Path, default=TASK)
    ap.add_argument("--controller", default="mbsmc")
    args = ap.parse_args()
    task = load_task(args.task)
    t0 = time.perf_counter()
    r = run_task(task, controller=args.controller, metrics=False)
    wall = time.perf_counter() - t0
    for s in r.steps:
        print(f"{s.name:16s} {s.reason.value:16s} {s.t_end - s.t_start:6.1f} s sim  planning {s.plan_time_s:5.2f} s")
    cycles = len(r.log["t"])
    print(json.dumps({"controller": r.controller, "success": r.success, "sim_time_s": round(r.sim_time_s, 3),
                      "wall_time_s": round(wall, 3), "rtf": round(r.sim_time_s / wall, 2),
                      "plan_time_s": round(r.plan_time_s, 3),
                      "us_per_cycle_excluding_planning": round((wall - r.plan_time_s) / cycles * 1e6, 1)}))


if __name__ == "__main__":
    main()
