#!/usr/bin/env python3
"""Run a lab task on the simulated UR5e + Hand-E and report each step's outcome.

    python run_task.py [--task PATH] [--controller {mbsmc,nmbsmc,pid,all}] [--seed N] [--gui]
                       [--report DIR] [--quiet]

``--controller all`` runs the three controllers one after the other on the same task, seed
and disturbances and writes a comparison (tables, plots, keyframes) into ``--report DIR``.

Exit codes: 0 every step succeeded; 1 a step failed (or the run was interrupted);
2 invalid input (bad flag, unreadable or invalid task file, missing asset).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent
DEFAULT_TASK = ROOT / "tasks" / "electrolyte_transfer.yaml"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, no usage dump
        sys.stderr.write(f"run_task.py: error: {message}\n")
        raise SystemExit(2)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    from executive.task.control import CONTROLLER_NAMES as CONTROLLERS  # the registry's names

    p = _Parser(description="Run a pick-and-place lab task (open the window, grasp the vessel, place it in the "
                            "holder, return it, close the window) in PyBullet with the chosen torque controller.")
    p.add_argument("--task", type=Path, default=DEFAULT_TASK,
                   help="task file (YAML); default: tasks/electrolyte_transfer.yaml")
    p.add_argument("--controller", choices=(*CONTROLLERS, "all"),
                   help="joint torque controller, or 'all' to compare the three (needs --report); "
                        "default: the task's controller.name, else mbsmc")
    p.add_argument("--seed", type=int, help="seed for every random draw (planner, noise); default: the task's seed")
    p.add_argument("--gui", action="store_true", help="show PyBullet's GUI, paced to real time (needs a display)")
    p.add_argument("--report", type=Path, metavar="DIR", help="write DIR/report.json (also after a failure or Ctrl-C)")
    p.add_argument("--quiet", action="store_true", help="no live progress; only the final table")
    args = p.parse_args(argv)
    if args.seed is not None and args.seed < 0:
        p.error(f"--seed: must be ≥ 0, got {args.seed}")
    if args.controller == "all" and args.report is None:
        p.error("--controller all: needs --report DIR (the comparison's files go there)")
    if args.controller == "all" and args.gui:
        p.error("--controller all: runs headless, drop --gui")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from executive.errors import ExecutiveError, SpecError
    from executive.outcome import Reason
    from executive.run.machine import Entered, Exited
    from executive.run.report import step_table, write_report
    from executive.run.result import not_run
    from executive.task.spec import load_task

    try:
        task = load_task(args.task)
    except SpecError as exc:
        sys.stderr.write(f"run_task.py: invalid task: {exc}\n")
        return 2
    if args.seed is not None:
        task = task.with_seed(args.seed)
    if args.controller == "all":
        return compare_main(task, report_dir=args.report, quiet=args.quiet)
    if args.controller is not None:
        task = task.with_controller(args.controller)
    from executive.run.runner import run_task

    def progress(path: str, event) -> None:
        if args.quiet:
            return
        parts = path.split("/")
        if isinstance(event, Entered) and len(parts) == 3:
            sys.stderr.write(f"[t = {event.t:7.2f} s] {parts[1]:16s} {parts[2]}\n")
        elif isinstance(event, Exited) and len(parts) == 2 and event.record.outcome.reason is not Reason.SKIPPED:
            o = event.record.outcome
            mark = "ok" if o.success else f"FAILED {o.reason.value}: {o.detail}"
            sys.stderr.write(f"[t = {event.record.t_end:7.2f} s] {parts[1]:16s} -> {mark}\n")

    if not args.quiet:
        sys.stderr.write(f"task {task.source} · controller {task.controller.name} · seed {task.seed}\n")
    wall0 = time.perf_counter()
    try:
        result = run_task(task, gui=args.gui, progress=progress)
    except ExecutiveError as exc:  # a fault (missing asset, simulator failure): say it in one line
        sys.stderr.write(f"run_task.py: {exc}\n")
        if args.report:
            write_report(not_run(task, Reason.NUMERICAL_FAULT, str(exc), wall_time_s=time.perf_counter() - wall0)
                         .report(), args.report)
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("run_task.py: interrupted before a result was available\n")
        if args.report:
            write_report(not_run(task, Reason.INTERRUPTED, "interrupted before the first step",
                                 wall_time_s=time.perf_counter() - wall0).report(), args.report)
        return 1
    report = result.report()
    if args.report:
        path = write_report(report, args.report)
    print(step_table(report["steps"]))
    print(f"\n{'SUCCESS' if result.success else 'FAILED'} · {result.controller} · seed {task.seed} · "
          f"simulated {result.sim_time_s:.1f} s in {result.wall_time_s:.1f} s wall "
          f"({result.real_time_factor or 0:.1f}x real time, planning {result.plan_time_s:.1f} s)")
    if args.report:
        print(f"report: {path}")
    return 0 if result.success else 1


def compare_main(task, *, report_dir: Path, quiet: bool) -> int:
    """``--controller all``: compare the three controllers and print the summary.

    Returns the exit code: 0 when every run completed (whatever their outcomes), 1 when one
    could not run or the comparison was interrupted.
    """
    from executive.run.compare import compare

    log = None if quiet else (lambda line: sys.stderr.write(line + "\n"))
    if not quiet:
        sys.stderr.write(f"task {task.source} · controllers mbsmc, nmbsmc, pid · seed {task.seed}\n")
    cmp = compare(task, report_dir=report_dir, log=log)
    print(cmp.outcomes())
    print()
    print(cmp.headline())
    print(f"\ncompared {len(cmp.runs)} controllers in {cmp.wall_time_s:.1f} s wall · "
          f"comparison: {Path(report_dir) / 'comparison.md'}")
    return 0 if cmp.complete else 1


if __name__ == "__main__":
    sys.exit(main())
