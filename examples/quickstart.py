"""Quickstart: the public API from a script or a notebook.

    python examples/quickstart.py [--steps open_window]

Loads the default task, runs it with PID at seed 3 (only its first step unless ``--steps``
says otherwise, to stay short), prints each step's outcome, and shows that a result pickles
— an episode is a pure function of (task, controller, seed).
"""

from __future__ import annotations

import argparse
import pickle
from pathlib import Path

import executive as ex

TASK = Path(__file__).resolve().parent.parent / "tasks" / "electrolyte_transfer.yaml"


def main(argv: list[str] | None = None) -> ex.RunResult:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", nargs="+", default=["open_window"], help="the steps to run (default: open_window)")
    args = ap.parse_args(argv)

    task = ex.load_task(TASK)  # strict: a bad file raises ex.SpecError naming the key path
    task = task.updated({"steps": args.steps})  # validated again, like a file
    result = ex.run(task, controller="pid", seed=3, keep_log=False)

    for step in result.steps:
        print(f"{step.name:16s} {step.reason.value:16s} {step.t_end - step.t_start:5.1f} s  {step.detail}")
    print(f"success: {result.success} · simulated {result.sim_time_s:.1f} s in {result.wall_time_s:.1f} s wall")
    assert pickle.loads(pickle.dumps(result)).report() == result.report()  # picklable, as campaigns need
    return result


if __name__ == "__main__":
    main()
