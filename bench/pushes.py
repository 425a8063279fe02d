"""Which bumps during transport MBSMC rides out: a push at the TCP in the middle of the carry to the holder.

    python bench/pushes.py [--forces 10 20 40 60 80] [--durations 0.05 0.1 0.2] [--controller mbsmc]

A nominal run finds when ``carry_to_holder`` happens; each case then pushes the TCP
horizontally (across the carry, towards the robot) with ``force`` newtons for ``duration``
seconds starting halfway through it, and runs open_window → grasp_vessel → place_in_holder.
The monitors keep their limits. Prints a force × duration table of outcomes (ok, or the reason
that ended the step, with the peak liquid-surface tilt) and a final JSON line.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import executive as ex
from executive.execution.runner import run_task

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"
STEPS = ["open_window", "grasp_vessel", "place_in_holder"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--forces", type=float, nargs="+", default=[10.0, 20.0, 40.0, 60.0, 80.0])
    ap.add_argument("--durations", type=float, nargs="+", default=[0.05, 0.1, 0.2])
    ap.add_argument("--controller", default="mbsmc")
    args = ap.parse_args()
    base = ex.load_task(TASK).updated({"steps": STEPS, "plant.pulses": []})
    nominal = run_task(base, controller=args.controller, metrics=False, keep_log=False)
    carry = next(u for u in nominal.step("place_in_holder").substates if u.name == "carry_to_holder")
    t_push = round(0.5 * (carry.t_start + carry.t_end), 3)
    print(f"carry_to_holder runs {carry.t_start:.2f}–{carry.t_end:.2f} s; pushes start at {t_push:.2f} s")
    table: dict[str, dict[str, str]] = {}
    for f in args.forces:
        row = table.setdefault(f"{f:g} N", {})
        for d in args.durations:
            task = base.updated({"plant.pulses": [{"t": t_push, "duration": d, "force": [0.0, f, 0.0]}]})
            r = run_task(task, controller=args.controller, keep_log=False)
            s = r.step("place_in_holder")
            tilt = s.metrics.get("vessel_peak_liquid_tilt_rad")
            tilt_s = f"{math.degrees(tilt):.0f}°" if tilt is not None else "—"
            row[f"{d:g} s"] = f"ok ({tilt_s})" if s.success else f"{s.reason.value} ({tilt_s})"
            print(f"{f:5.0f} N × {d:4.2f} s ({f * d:5.1f} N·s): {row[f'{d:g} s']:24s} {s.detail[:100]}", flush=True)
    header = "| push | " + " | ".join(f"{d:g} s" for d in args.durations) + " |"
    print("\n" + header + "\n|" + "---|" * (len(args.durations) + 1))
    for f, row in table.items():
        print(f"| {f} | " + " | ".join(row[f"{d:g} s"] for d in args.durations) + " |")
    print(json.dumps({"controller": args.controller, "t_push_s": t_push, "table": table}))


if __name__ == "__main__":
    main()
