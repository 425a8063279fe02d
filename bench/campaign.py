"""Campaign throughput: the same episodes on 1 and on 2 local workers, episodes per hour and the scaling.

    python bench/campaign.py [--task PATH] [--episodes 8] [--controller NAME] [--workers 1 2]

Runs one campaign per worker count (each in its own temporary directory, no progress bar, no
plots), checks that every count produced the same records (the wall-clock field aside), and
prints the wall time, episodes per hour and the speed-up over one worker, then a final JSON
line. The goal is ≥ 1.8× on 2 cores: the episodes are independent processes, so anything
below that is the machine (a core shared with something else, memory bandwidth) or the
parent's overhead (drawing, writing each line, the summary).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from executive.evaluation.records import WALL_CLOCK
from executive.execution.campaign import CampaignPlan, run_campaign
from executive.execution.pool import available_cores
from executive.task.spec import load_task

TASK = Path(__file__).resolve().parent.parent / "tasks" / "lab_variation.yaml"


def _records(result) -> list[dict]:
    out = []
    for r in result.records:
        d = r.to_json()
        d.pop(WALL_CLOCK)
        d.pop("task_file")
        out.append(d)
    return sorted(out, key=lambda d: (d["index"], d["controller"]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", type=Path, default=TASK)
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--controller", default="mbsmc")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args(argv)
    task = load_task(args.task)
    plan = CampaignPlan(task, args.episodes, (args.controller,))
    print(f"{args.episodes} episodes of {args.task} ({args.controller}) on {args.workers} workers; "
          f"{available_cores()} cores available")
    rows, reference = [], None
    for k in args.workers:
        with tempfile.TemporaryDirectory(prefix=f"bench-campaign-{k}-") as d:
            t0 = time.perf_counter()
            result = run_campaign(plan, d, workers=k, plots=False)
            wall = time.perf_counter() - t0
        records = _records(result)
        same = reference is None or records == reference
        reference = reference or records
        episode_s = sum(r.wall.get("time_s", 0.0) for r in result.records) / max(1, len(result.records))
        rows.append({"workers": k, "wall_s": round(wall, 2), "episodes_per_hour": round(3600 * args.episodes / wall, 1),
                     "mean_episode_wall_s": round(episode_s, 2), "successes": sum(r.success for r in result.records),
                     "same_records": same})
        print(f"{k} worker{'s' if k != 1 else ' '}: {wall:7.1f} s wall · {rows[-1]['episodes_per_hour']:7.1f} episodes/h "
              f"· {episode_s:5.1f} s per episode · {rows[-1]['successes']}/{args.episodes} ok · "
              f"{'same records' if same else 'RECORDS DIFFER'}")
    base = rows[0]["wall_s"]
    for row in rows:
        row["speedup"] = round(base / row["wall_s"], 3)
    print("scaling: " + ", ".join(f"{r['workers']} → {r['speedup']:.2f}×" for r in rows))
    print(json.dumps({"task": str(args.task), "episodes": args.episodes, "controller": args.controller,
                      "cores": available_cores(), "runs": rows}))
    return 0 if all(r["same_records"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
