#!/usr/bin/env python3
"""Run a lab task on the simulated UR5e + Hand-E and report each step's outcome.

    python run_task.py [--task PATH] [--controller {mbsmc,nmbsmc,pid,all}] [--seed N] [--gui]
                       [--report DIR] [--quiet] [--check]

``--controller all`` runs the three controllers one after the other on the same task, seed
and disturbances and writes a comparison (tables, plots, keyframes) into ``--report DIR``.
``--check`` validates the task file (schema, ranges, layout, step order) without running it.

Exit codes: 0 every step succeeded (compare mode: every run completed; ``--check``: the file
is valid); 1 a step failed or the run was interrupted; 2 invalid input (bad flag, unreadable
or invalid task file, an unusable ``--report DIR``) or a fault before the run could start
(no display for ``--gui``, a missing asset) — one line on stderr, no traceback. A report that
cannot be written once the run has ended is said in one line; the table is printed and the
exit code is still the run's.

Ctrl-C: the first one stops the run in order (the running sub-state is recorded as
interrupted, the rest as skipped); further ones are ignored until the report is written.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent
DEFAULT_TASK = ROOT / "tasks" / "electrolyte_transfer.yaml"

EPILOG = """\
exit codes:
  0  every step succeeded (compare mode: every run completed; --check: the file is valid)
  1  a step failed, or the run was interrupted (Ctrl-C)
  2  invalid input (bad flag, unreadable or invalid task file, unusable --report DIR) or a
     fault before the run could start (no display for --gui, a missing asset)
--report DIR is checked before the run (created, written to); if writing the report fails
once the run has ended, one line says so, the table is still printed and the exit code is
the run's. The first Ctrl-C stops the run in order; further ones are ignored until the
report is written."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, no usage dump
        sys.stderr.write(f"run_task.py: error: {message}\n")
        raise SystemExit(2)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    from executive.task.control import CONTROLLER_NAMES as CONTROLLERS  # the registry's names

    p = _Parser(description="Run a pick-and-place lab task (open the window, grasp the vessel, place it in the "
                            "holder, return it, close the window) in PyBullet with the chosen torque controller.",
                epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", type=Path, default=DEFAULT_TASK,
                   help="task file (YAML); default: tasks/electrolyte_transfer.yaml")
    p.add_argument("--controller", choices=(*CONTROLLERS, "all"),
                   help="joint torque controller, or 'all' to compare the three (needs --report); "
                        "default: the task's controller.name, else mbsmc")
    p.add_argument("--seed", type=int, help="seed for every random draw (planner, noise); default: the task's seed")
    p.add_argument("--gui", action="store_true", help="show PyBullet's GUI, paced to real time (needs a display)")
    p.add_argument("--report", type=Path, metavar="DIR",
                   help="write DIR/report.json (also after a failure or Ctrl-C); DIR is checked before the run")
    p.add_argument("--quiet", action="store_true", help="no live progress; only the final table")
    p.add_argument("--check", action="store_true",
                   help="validate the task file (schema, ranges, layout, step order) without running it: "
                        "print a one-line summary and exit 0, or the error and exit 2")
    args = p.parse_args(argv)
    if args.seed is not None and not 0 <= args.seed < 2**64:
        p.error(f"--seed: must be ≥ 0 and < 2^64, got {args.seed}")
    if args.controller == "all" and args.report is None and not args.check:
        p.error("--controller all: needs --report DIR (the comparison's files go there)")
    if args.controller == "all" and args.gui:
        p.error("--controller all: runs headless, drop --gui")
    return args


# ----------------------------------------------------------------------------- --check
def variation_summary(task: Any) -> str:
    """The task's variation section in a few words (its factors), for ``--check``'s summary line."""
    variation = getattr(task, "variation", None)
    if variation is None:
        return "variation: none"
    factors = getattr(variation, "factors", None)
    return f"variation: {', '.join(factors) if factors else variation}"


def check_summary(task: Any, controller: str) -> str:
    """``--check``'s one line: steps, controller, seed, the variation's factors."""
    names = [s.name for s in task.steps]
    return (f"{task.source}: ok · {len(names)} step{'s' if len(names) != 1 else ''} ({', '.join(names)}) · "
            f"controller {controller} · seed {task.seed} · {variation_summary(task)}")


# ----------------------------------------------------------------------------- --report DIR
def report_dir_problem(directory: Path) -> str | None:
    """Why ``directory`` cannot take the report (one line), or None: it is created and a probe file written."""
    if directory.exists() and not directory.is_dir():
        return f"--report {directory}: exists and is not a directory"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        probe = directory / f".run_task-probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        return f"--report {directory}: cannot write there ({exc.strerror or exc})"
    return None


# ----------------------------------------------------------------------------- Ctrl-C
class Interrupts:
    """SIGINT during a run: the first stops it in order, further ones are ignored until the report is written.

    The first Ctrl-C raises ``KeyboardInterrupt`` while a state machine runs (it then records
    the running state as interrupted and returns its result) or before one starts. After a
    machine has ended (metrics, report, plots) it only asks the next run not to start: the
    result in hand is complete and is reported as it is. :meth:`watch` wraps a progress
    callback to know which phase a run is in.
    """

    def __init__(self, after: Any = None) -> None:
        self.after = after  #: the SIGINT handler to leave behind (None: the one found on entry)
        self.count = 0
        self.running = False  #: a state machine is between its root's entry and exit
        self.ended = False  #: a machine has ended since the last interrupt-able phase
        self.pending = False  #: a Ctrl-C came after a machine ended: interrupt the next one at its start
        self._previous: Any = None

    def __enter__(self) -> "Interrupts":
        self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc: Any) -> None:
        signal.signal(signal.SIGINT, self._previous if self.after is None else self.after)

    def _handle(self, signum: int, frame: Any) -> None:
        self.count += 1
        if self.count == 1 and not self.ended:
            raise KeyboardInterrupt
        if self.count == 1:
            self.pending = True
            sys.stderr.write("run_task.py: stopping… (the run had ended; its result is kept)\n")
        else:
            sys.stderr.write("run_task.py: stopping… (Ctrl-C again is ignored until the report is written)\n")

    def watch(self, progress: Any) -> Any:
        def wrapped(path: str, event: Any) -> None:
            from executive.run.machine import Entered, Exited

            if "/" not in path and isinstance(event, Entered):
                self.running, self.ended = True, False
                if self.pending:
                    self.pending = False
                    raise KeyboardInterrupt  # the machine records its root as interrupted
            if progress is not None:
                progress(path, event)
            if "/" not in path and isinstance(event, Exited):
                self.running, self.ended = False, True
        return wrapped


# ----------------------------------------------------------------------------- main
def main(argv: list[str] | None = None, *, sigint_after: Any = None) -> int:
    """The CLI; returns the exit code.

    Args:
        sigint_after: the SIGINT handler once the run is reported (default: the caller's). The
            script passes ``SIG_IGN``: the interpreter's shutdown resets Python-level handlers, so a
            Ctrl-C arriving then would kill a process whose result is already out.
    """
    args = parse_args(argv)
    from executive.errors import SpecError
    from executive.task.spec import load_task

    try:
        task = load_task(args.task)
    except SpecError as exc:
        sys.stderr.write(f"run_task.py: invalid task: {exc}\n")
        return 2
    if args.seed is not None:
        task = task.with_seed(args.seed)
    if args.check:
        controller = "mbsmc, nmbsmc, pid (compare)" if args.controller == "all" else args.controller or task.controller.name
        print(check_summary(task, controller))
        return 0
    if args.report is not None and (problem := report_dir_problem(args.report)):
        sys.stderr.write(f"run_task.py: {problem}\n")
        return 2
    with Interrupts(after=sigint_after) as interrupts:
        if args.controller == "all":
            return compare_main(task, report_dir=args.report, quiet=args.quiet, interrupts=interrupts)
        if args.controller is not None:
            task = task.with_controller(args.controller)
        return run_main(task, args, interrupts)


def run_main(task: Any, args: argparse.Namespace, interrupts: Interrupts) -> int:
    """One run: progress, the run, the report, the table; returns the exit code."""
    from executive.errors import ExecutiveError
    from executive.outcome import Reason
    from executive.run.machine import Entered, Exited
    from executive.run.result import not_run
    from executive.run.runner import run_task

    header = [f"task {task.source} · controller {task.controller.name} · seed {task.seed}\n"]

    def progress(path: str, event) -> None:
        if args.quiet:
            return
        if header:  # once the world is built: an error before it stays the one line on stderr
            sys.stderr.write(header.pop())
        parts = path.split("/")
        if isinstance(event, Entered) and len(parts) == 3:
            sys.stderr.write(f"[t = {event.t:7.2f} s] {parts[1]:16s} {parts[2]}\n")
        elif isinstance(event, Exited) and len(parts) == 2 and event.record.outcome.reason is not Reason.SKIPPED:
            o = event.record.outcome
            mark = "ok" if o.success else f"FAILED {o.reason.value}: {o.detail}"
            sys.stderr.write(f"[t = {event.record.t_end:7.2f} s] {parts[1]:16s} -> {mark}\n")

    wall0 = time.perf_counter()
    try:
        result = run_task(task, gui=args.gui, progress=interrupts.watch(progress))
    except ExecutiveError as exc:  # a fault (no display, missing asset, simulator failure): one line
        sys.stderr.write(f"run_task.py: {exc}\n")
        if args.report:
            _write(not_run(task, Reason.NUMERICAL_FAULT, str(exc), wall_time_s=time.perf_counter() - wall0), args.report)
        return 2
    except KeyboardInterrupt:  # before the state machine started: nothing ran
        sys.stderr.write("run_task.py: interrupted before the first step\n")
        if args.report:
            _write(not_run(task, Reason.INTERRUPTED, "interrupted before the first step",
                           wall_time_s=time.perf_counter() - wall0), args.report)
        return 1
    from executive.run.report import step_table

    path = _write(result, args.report) if args.report else None
    report = result.report()
    print(step_table(report["steps"]))
    print(f"\n{'SUCCESS' if result.success else 'FAILED'} · {result.controller} · seed {task.seed} · "
          f"simulated {result.sim_time_s:.1f} s in {result.wall_time_s:.1f} s wall "
          f"({result.real_time_factor or 0:.1f}x real time, planning {result.plan_time_s:.1f} s)")
    if path is not None:
        print(f"report: {path}")
    return 0 if result.success else 1


def _write(result: Any, directory: Path) -> Path | None:
    """Write the report; a failure (disk full, directory gone) is one line on stderr, not a traceback."""
    from executive.run import report

    try:
        return report.write_report(result.report(), directory)
    except OSError as exc:
        sys.stderr.write(f"run_task.py: could not write the report: {exc.strerror or exc} "
                         f"({Path(directory) / 'report.json'})\n")
        return None


def compare_main(task: Any, *, report_dir: Path, quiet: bool, interrupts: Interrupts | None = None) -> int:
    """``--controller all``: compare the three controllers and print the summary.

    Returns the exit code: 0 when every run completed (whatever their outcomes), 1 when one
    could not run or the comparison was interrupted.
    """
    from executive.run import compare as compare_mode

    log = None if quiet else (lambda line: sys.stderr.write(line + "\n"))
    if not quiet:
        sys.stderr.write(f"task {task.source} · controllers mbsmc, nmbsmc, pid · seed {task.seed}\n")
    try:
        cmp = compare_mode.compare(task, report_dir=report_dir, log=log,
                                   progress=None if interrupts is None else interrupts.watch(None))
    except KeyboardInterrupt:  # before the first run's machine started
        sys.stderr.write("run_task.py: interrupted before the first step\n")
        return 1
    print(cmp.outcomes())
    print()
    print(cmp.headline())
    print(f"\ncompared {len(cmp.runs)} controllers in {cmp.wall_time_s:.1f} s wall · "
          f"comparison: {Path(report_dir) / 'comparison.md'}")
    if cmp.write_errors:
        more = f" (and {len(cmp.write_errors) - 1} more)" if len(cmp.write_errors) > 1 else ""
        sys.stderr.write(f"run_task.py: could not write the report: {cmp.write_errors[0]}{more}\n")
    return 0 if cmp.complete else 1


if __name__ == "__main__":
    try:
        sys.exit(main(sigint_after=signal.SIG_IGN))
    except KeyboardInterrupt:  # Ctrl-C while the task file was being read: nothing ran
        sys.stderr.write("run_task.py: interrupted before the first step\n")
        sys.exit(1)
