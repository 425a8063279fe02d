#!/usr/bin/env python3
"""Run a lab task on the simulated UR5e + Hand-E and report each step's outcome.

    python run_task.py [--task PATH] [--controller LAW[,LAW...]|all] [--gains {nominal,robust}]
                       [--seed N] [--gui] [--video PATH.mp4] [--report DIR] [--quiet] [--check]
    python run_task.py --task T --episodes N [--controller LAW[,LAW...]|all] [--workers K | --cluster ADDRESS]
                       --report DIR                                     (a campaign)

LAW is a registered controller (mbsmc, nmbsmc, pid, ctc, pidg). Several laws (``mbsmc,pid``)
or ``all`` (every registered law) run one after the other on the same task, seed and
disturbances and write a comparison (tables, plots, keyframes) into ``--report DIR``.
``--episodes N`` runs a success-rate campaign instead (:mod:`executive.execution.campaign`): N
episodes per controller, each with its own scene drawn from the task's ``variation`` section,
on K local worker processes (default: the cores available) or a Dask scheduler, results in
``--report DIR`` (resumed when run again). ``--video`` records one run headless to an MP4.
``--check`` validates the task file (schema, ranges, layout, step order, variation) without
running it; with ``--episodes N`` it also draws and validates the N scenes.

Exit codes: 0 every step succeeded (compare mode: every run completed; campaign: every episode
is recorded, whatever its outcome; ``--check``: the file is valid); 1 a step failed or the run
(campaign) was interrupted; 2 invalid input (bad flag, unreadable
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
  0  every step succeeded (compare mode: every run completed; campaign: every episode is
     recorded, whatever its outcome; --check: the file is valid)
  1  a step failed, or the run (campaign) was interrupted (Ctrl-C)
  2  invalid input (bad flag, unreadable or invalid task file or variation, a drawn scene that
     breaks a rule, unusable --report DIR, another campaign in DIR, an unreachable --cluster)
     or a fault before the run could start (no display for --gui, a missing asset)
campaigns: DIR/episodes.jsonl gets one line per finished episode at once; running the same
command again resumes (finished episodes are skipped); Ctrl-C stops, keeps what finished and
writes DIR/summary.md for it.
--report DIR is checked before the run (created, written to); if writing the report fails
once the run has ended, one line says so, the table is still printed and the exit code is
the run's. The first Ctrl-C stops the run in order; further ones are ignored until the
report is written."""


def parse_controllers(value: str, names: tuple[str, ...]) -> tuple[str, ...]:
    """``--controller``'s value as the laws it names, in the order given: one law, several joined by
    commas, or ``all`` (every registered law, the registry's order).

    Raises:
        ValueError: one line naming the flag, the bad value and the valid names.
    """
    valid = f"valid: {', '.join(names)}, all, or several joined by commas (e.g. {','.join(names[:2])})"
    if value.strip() == "all":
        return names
    items = [v.strip() for v in value.split(",")]
    for item in items:
        if item == "all":
            raise ValueError(f"--controller: 'all' (every law) stands alone, got {value!r}; {valid}")
        if item not in names:
            what = "an empty name" if not item else f"unknown law {item!r}"
            raise ValueError(f"--controller: {what} in {value!r}; {valid}")
        if items.count(item) > 1:
            raise ValueError(f"--controller: {item!r} named twice in {value!r}; {valid}")
    return tuple(items)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, no usage dump
        sys.stderr.write(f"run_task.py: error: {message}\n")
        raise SystemExit(2)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    from executive.task.control import CONTROLLER_NAMES as CONTROLLERS  # the registry's names
    from executive.task.robust_gains import GAIN_SETS

    p = _Parser(description="Run a pick-and-place lab task (open the window, grasp the vessel, place it in the "
                            "holder, return it, close the window) in PyBullet with the chosen torque controller.",
                epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", type=Path, default=DEFAULT_TASK,
                   help="task file (YAML); default: tasks/electrolyte_transfer.yaml")
    p.add_argument("--controller", metavar="LAW[,LAW...]|all",
                   help=f"joint torque controller ({', '.join(CONTROLLERS)}); several joined by commas "
                        "(mbsmc,pid) or 'all' (every law) compare those laws (needs --report DIR) or, with "
                        "--episodes, run a campaign of each; default: the task's controller.name, else mbsmc")
    p.add_argument("--seed", type=int, help="seed for every random draw (planner, noise); default: the task's seed")
    p.add_argument("--gui", action="store_true", help="show PyBullet's GUI, paced to real time (needs a display)")
    p.add_argument("--no-localise", dest="no_localise", action="store_true",
                   help="trust the map: no look at the fixtures' tags or the vessel (perception.localise: false)")
    p.add_argument("--report", type=Path, metavar="DIR",
                   help="write DIR/report.json (also after a failure or Ctrl-C); DIR is checked before the run")
    p.add_argument("--quiet", action="store_true", help="no live progress; only the final table")
    p.add_argument("--check", action="store_true",
                   help="validate the task file (schema, ranges, layout, step order, variation) without running "
                        "it: print a one-line summary and exit 0, or the error and exit 2; with --episodes N it "
                        "also draws and validates the N scenes")
    p.add_argument("--gains", choices=GAIN_SETS, default="nominal",
                   help="nominal: the task's gains for the law it names, else the law's defaults (PSO on the nominal "
                        "plant); robust: the gains tuned over the lab's plant variation (executive/task/robust_gains.py)")
    p.add_argument("--video", type=Path, metavar="PATH.mp4",
                   help="record the run headless (TinyRenderer) to an MP4, 10 frames per simulated second, "
                        "captioned with the step, sub-state and simulated time")
    p.add_argument("--episodes", type=int, metavar="N",
                   help="run a campaign: N episodes per controller, each scene drawn from the task's variation "
                        "section (needs --report DIR)")
    p.add_argument("--workers", type=int, metavar="K",
                   help="campaign: local worker processes (default: the cores available)")
    p.add_argument("--cluster", metavar="ADDRESS",
                   help="campaign: run the episodes on the Dask scheduler at ADDRESS (tcp://host:8786) instead")
    p.add_argument("--sequential", action="store_true",
                   help="campaign of several controllers: look after 25/50/75/100 %% of N and stop once every pair "
                        "is decided at α = 0.05 (per pair; executive/evaluation/sequential.py)")
    args = p.parse_args(argv)
    try:  # the laws named, in order (None: the task's); two or more is a comparison
        args.controllers = None if args.controller is None else parse_controllers(args.controller, CONTROLLERS)
    except ValueError as exc:
        p.error(str(exc))
    several = args.controllers is not None and len(args.controllers) > 1
    if args.seed is not None and not 0 <= args.seed < 2**64:
        p.error(f"--seed: must be ≥ 0 and < 2^64, got {args.seed}")
    if args.episodes is not None:
        if not 1 <= args.episodes <= 1_000_000:
            p.error(f"--episodes: must be from 1 to 1000000, got {args.episodes}")
        if args.report is None and not args.check:
            p.error("--episodes: needs --report DIR (the campaign's results go there)")
        for flag, value in (("--gui", args.gui), ("--video", args.video)):
            if value:
                p.error(f"--episodes: a campaign runs headless and records no video, drop {flag} (replay one "
                        "episode with --video)")
    for flag, value in (("--workers", args.workers), ("--cluster", args.cluster), ("--sequential", args.sequential or None)):
        if value is not None and args.episodes is None:
            p.error(f"{flag}: only for a campaign (--episodes N)")
    if args.sequential and not several:
        p.error("--sequential: compares controllers, name several (--controller mbsmc,pid) or all")
    if args.workers is not None and args.cluster is not None:
        p.error("--workers and --cluster exclude each other (the cluster's workers are its own)")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        p.error(f"--workers: must be from 1 to 1024, got {args.workers}")
    if args.cluster is not None and "://" not in args.cluster:
        p.error(f"--cluster: must be a scheduler address such as tcp://host:8786, got {args.cluster!r}")
    if several and args.report is None and not args.check:
        p.error(f"--controller {args.controller}: a comparison, needs --report DIR (the comparison's files go there)")
    if several and args.gui:
        p.error(f"--controller {args.controller}: a comparison runs headless, drop --gui")
    if args.video is not None:
        if several and args.episodes is None:
            p.error("--video: records one run, not a comparison (pick one --controller)")
        if args.video.suffix.lower() != ".mp4":
            p.error(f"--video: must be an .mp4 file, got {str(args.video)!r}")
    return args


# ----------------------------------------------------------------------------- --check
def variation_summary(task: Any) -> str:
    """The task's variation section in a few words (its factors), for ``--check``'s summary line."""
    variation = getattr(task, "variation", None)
    if variation is None:
        return "variation: none"
    names = list(variation.names)
    return f"variation: {len(names)} factor{'s' if len(names) != 1 else ''} ({', '.join(names)})"


def check_summary(task: Any, controller: str) -> str:
    """``--check``'s one line: steps, controller, seed, the variation's factors."""
    names = list(task.labels)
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


def video_path_problem(path: Path) -> str | None:
    """Why ``path`` cannot take the video (one line), or None: its directory is created and a probe file written."""
    problem = report_dir_problem(path.parent if str(path.parent) else Path("."))
    if problem is not None:
        return problem.replace("--report", "--video", 1)
    if path.exists() and path.is_dir():
        return f"--video {path}: is a directory"
    return None


def _with_gains(task: Any, name: str, gains: str) -> Any:
    """``task`` run by law ``name`` with gain set ``gains`` (the controller section replaced, the task revalidated)."""
    from executive.task.robust_gains import controller_for

    return task.updated({"controller": controller_for(task, name, gains).model_dump(mode="json")})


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
            from executive.execution.machine import Entered, Exited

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
    if args.no_localise:
        task = task.without_localisation()
    if args.check:
        names = args.controllers or (task.controller.name,)
        controller = f"{', '.join(names)} (compare)" if len(names) > 1 else names[0]
        line = check_summary(task, controller)
        if args.episodes is not None:
            from executive.task.draw import draw_episode

            try:
                for i in range(args.episodes):
                    draw_episode(task, task.seed, i)
            except SpecError as exc:
                sys.stderr.write(f"run_task.py: invalid task: {exc}\n")
                return 2
            line += f" · {args.episodes} scene{'s' if args.episodes != 1 else ''} drawn, all valid"
        print(line)
        return 0
    if args.report is not None and (problem := report_dir_problem(args.report)):
        sys.stderr.write(f"run_task.py: {problem}\n")
        return 2
    if args.video is not None and (problem := video_path_problem(args.video)):
        sys.stderr.write(f"run_task.py: {problem}\n")
        return 2
    if args.episodes is not None:
        previous = signal.getsignal(signal.SIGINT)
        try:
            return campaign_main(task, args)
        finally:
            signal.signal(signal.SIGINT, previous if sigint_after is None else sigint_after)
    with Interrupts(after=sigint_after) as interrupts:
        if args.controllers is not None and len(args.controllers) > 1:
            return compare_main(task, report_dir=args.report, quiet=args.quiet, interrupts=interrupts,
                                gains=args.gains, controllers=args.controllers)
        name = args.controllers[0] if args.controllers else None
        if args.gains != "nominal":
            task = _with_gains(task, name or task.controller.name, args.gains)
        if name is not None:
            task = task.with_controller(name)
        return run_main(task, args, interrupts)


def run_main(task: Any, args: argparse.Namespace, interrupts: Interrupts) -> int:
    """One run: progress, the run, the report, the table; returns the exit code."""
    from executive.errors import ExecutiveError
    from executive.outcome import Reason
    from executive.execution.machine import Entered, Exited
    from executive.execution.result import not_run
    from executive.execution.runner import run_task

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
    recorder = None
    try:
        if args.video is not None:
            from executive.evaluation.video import VideoRecorder

            recorder = VideoRecorder(args.video, title=f"{task.controller.name} seed {task.seed}")
        result = run_task(task, gui=args.gui, progress=interrupts.watch(progress),
                          on_episode=None if recorder is None else recorder.attach)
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
    finally:
        if recorder is not None:
            recorder.close()
    from executive.execution.report import step_table

    path = _write(result, args.report) if args.report else None
    report = result.report()
    print(step_table(report["steps"]))
    print(f"\n{'SUCCESS' if result.success else 'FAILED'} · {result.controller} · seed {task.seed} · "
          f"simulated {result.sim_time_s:.1f} s in {result.wall_time_s:.1f} s wall "
          f"({result.real_time_factor or 0:.1f}x real time, planning {result.plan_time_s:.1f} s)")
    if path is not None:
        print(f"report: {path}")
    if recorder is not None:
        print(f"video: {args.video} ({recorder.frames} frames, {recorder.fps:g} per simulated second)")
    return 0 if result.success else 1


def _write(result: Any, directory: Path) -> Path | None:
    """Write the report; a failure (disk full, directory gone) is one line on stderr, not a traceback."""
    from executive.execution import report

    try:
        return report.write_report(result.report(), directory)
    except OSError as exc:
        sys.stderr.write(f"run_task.py: could not write the report: {exc.strerror or exc} "
                         f"({Path(directory) / 'report.json'})\n")
        return None


def compare_main(task: Any, *, report_dir: Path, quiet: bool, interrupts: Interrupts | None = None,
                 gains: str = "nominal", controllers: tuple[str, ...] | None = None) -> int:
    """``--controller a,b`` or ``all``: compare those controllers (default every registered one) and print the summary.

    Returns the exit code: 0 when every run completed (whatever their outcomes), 1 when one
    could not run or the comparison was interrupted.
    """
    from executive.execution import compare as compare_mode
    from executive.task.control import CONTROLLER_NAMES

    names = CONTROLLER_NAMES if controllers is None else tuple(controllers)
    log = None if quiet else (lambda line: sys.stderr.write(line + "\n"))
    if not quiet:
        sys.stderr.write(f"task {task.source} · controllers {', '.join(names)} · {gains} gains · seed {task.seed}\n")
    try:
        cmp = compare_mode.compare(task, controllers=names, report_dir=report_dir, log=log, gains=gains,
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


def campaign_main(task: Any, args: argparse.Namespace) -> int:
    """``--episodes N``: run (or resume) the campaign in ``--report DIR`` and print its headline tables.

    Returns 0 when every episode is recorded (whatever the outcomes), 1 when it was interrupted,
    2 when it could not start (another campaign in DIR, a drawn scene breaking a rule, no scheduler).
    """
    from executive.errors import SpecError
    from executive.execution.campaign import CampaignError, CampaignPlan, run_campaign

    names = args.controllers or (task.controller.name,)
    plan = CampaignPlan(task, args.episodes, tuple(names), args.gains, sequential=args.sequential)
    where = f"the Dask scheduler at {args.cluster}" if args.cluster else \
        f"{args.workers or 'all available'} local worker{'s' if (args.workers or 2) != 1 else ''}"
    if not args.quiet:
        sys.stderr.write(f"campaign {task.source} · {args.episodes} episodes × {', '.join(names)} · seed {task.seed} · "
                         f"{args.gains} gains · {where} · results in {args.report}\n")
    try:
        result = run_campaign(plan, args.report, workers=args.workers, cluster=args.cluster, progress=not args.quiet)
    except (SpecError, CampaignError) as exc:
        sys.stderr.write(f"run_task.py: {'invalid task: ' if isinstance(exc, SpecError) else ''}{exc}\n")
        return 2
    except OSError as exc:
        sys.stderr.write(f"run_task.py: {exc.strerror or exc}\n")
        return 2
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the summary is written: nothing left to stop
    s, ctrl = result.summary, result.summary["controllers"]
    print("| controller | n | successes | rate | Wilson 95 % | crashed |\n|---|---|---|---|---|---|")
    for c, d in ctrl.items():
        rate = "–" if d["rate"] is None else f"{100 * d['rate']:.1f} %"
        print(f"| {c} | {d['n']} | {d['successes']} | {rate} | {100 * d['wilson95'][0]:.1f}–"
              f"{100 * d['wilson95'][1]:.1f} % | {d['crashed']} |")
    for c in s["comparisons"]:
        verdict = "supported" if c["supported"] else "not supported by the data"
        print(f"{c['claim']}: {verdict} (Boschloo one-sided p = {c['p_value']:.3g})")
    for d in s.get("sequential", ()):
        print(f"sequential {d['a']} vs {d['b']}: {d['decision']}" + (f" at n = {d['n']}" if d["look"] >= 0 else ""))
    state = "interrupted: " if result.interrupted else "stopped early, every pair decided: " if result.stopped_early else ""
    print(f"\n{state}{len(result.records)} of {args.episodes * len(names)} episodes recorded "
          f"({result.resumed} from an earlier run) in {result.wall_time_s:.1f} s wall · summary: "
          f"{Path(args.report) / 'summary.md'}")
    if result.write_errors:
        sys.stderr.write(f"run_task.py: could not write the summary: {result.write_errors[0]}\n")
    return 0 if result.complete else 1


if __name__ == "__main__":
    try:
        sys.exit(main(sigint_after=signal.SIG_IGN))
    except KeyboardInterrupt:  # Ctrl-C while the task file was being read: nothing ran
        sys.stderr.write("run_task.py: interrupted before the first step\n")
        sys.exit(1)
