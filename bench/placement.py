"""Set-down in the holder by strategy and clearance: success over seeds, the peak set-down force, timing.

    python bench/placement.py [--seeds 10] [--clearances 0.001 0.002 0.003] [--strategies position search]

Runs open_window → grasp_vessel → place_in_holder with MBSMC for each (strategy, clearance,
seed), then prints a table and a final JSON line: per (strategy, clearance) the successes, the
failure reasons, the median place_in_holder duration and the largest set-down contact force.
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import Counter
from pathlib import Path

from executive.execution.runner import run_task
from executive.task.spec import load_task

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--clearances", type=float, nargs="+", default=[0.001, 0.002, 0.003])
    ap.add_argument("--strategies", nargs="+", default=["position", "search"])
    args = ap.parse_args()
    base = load_task(TASK)
    out = {}
    for strategy in args.strategies:
        for c in args.clearances:
            ok, reasons, durations, forces = 0, Counter(), [], []
            for seed in range(args.seeds):
                task = base.updated({"scene.holder.clearance": c, "placement.strategy": strategy, "seed": seed,
                                     "steps": ["open_window", "grasp_vessel", "place_in_holder"]})
                r = run_task(task, keep_log=False)
                s = r.step("place_in_holder")
                ok += s.success
                reasons[s.reason.value] += 1
                durations.append(s.t_end - s.t_start)
                f = s.metrics.get("lower_into_holder.contact_force_n") or s.metrics.get("glass_peak_force_N")
                forces.append(f or 0.0)
                print(f"{strategy:8s} {c * 1e3:.1f} mm seed {seed}: {s.reason.value:16s} {s.t_end - s.t_start:5.1f} s "
                      f"{s.detail[:110]}", flush=True)
            key = f"{strategy}@{c * 1e3:.1f}mm"
            out[key] = {"success": ok, "runs": args.seeds, "reasons": dict(reasons),
                        "median_duration_s": round(statistics.median(durations), 2),
                        "max_glass_force_N": round(max(forces), 1)}
            print(f"== {key}: {ok}/{args.seeds}, {dict(reasons)}", flush=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
