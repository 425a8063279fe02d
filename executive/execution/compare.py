"""Compare mode: the three controllers on one task, side by side with the paper's numbers.

:func:`compare` runs MBSMC, NMBSMC and PID one after the other on the same task, seed and
disturbances (the task's plant mismatch, encoder noise and delay — all drawn from the one
seed, so every run sees the same cell) and, given a report directory, writes::

    comparison.md               the tables (executive.evaluation.tables), readable as rendered markdown
    comparison.csv              the same numbers, one tidy row per value
    <controller>/report.json    each run's own report (executive.execution.report schema)
    <controller>/keyframes/<step>.png   the cell as each step ended (headless TinyRenderer)
    plots/joints_<controller>.png       joint angle, velocity, acceleration, jerk, snap vs time
    plots/torques.png, plots/tcp_path.png, plots/timeline.png

Placement runs as the paper's position-only set-down in every controller's run, whatever
the task says, so the comparison stays the paper's.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from executive.errors import ExecutiveError
from executive.evaluation.keyframes import KeyframeRecorder
from executive.evaluation.tables import comparison_csv, comparison_markdown, headline, metric_cells, \
    success_matrix
from executive.outcome import Reason
from executive.robot import TORQUE_LIMITS
from executive.execution.machine import Entered, Event, Exited
from executive.execution.report import write_report
from executive.execution.result import RunResult, not_run
from executive.execution.runner import run_task
from executive.task.control import CONTROLLER_NAMES
from executive.task.robust_gains import GAIN_SETS, controller_for
from executive.task.spec import TaskSpec

__all__ = ["Comparison", "compare"]


@dataclass
class Comparison:
    """What :func:`compare` did.

    Attributes:
        runs: one result per controller that was started (:func:`~executive.execution.result.not_run`
            for one that could not run: its first step carries the fault).
        errors: ``{controller: one-line fault}`` for the runs that could not run.
        files: every file written, markdown and CSV first (none without a report directory).
        interrupted: the user stopped the comparison (Ctrl-C).
        wall_time_s: the whole comparison, s.
        write_errors: one line per file that could not be written (disk full …); the runs are kept.
    """

    runs: list[RunResult] = field(default_factory=list)
    errors: dict[str, str] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    interrupted: bool = False
    wall_time_s: float = 0.0
    write_errors: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """Every run ran to its end (whatever its outcome)."""
        return not self.errors and not self.interrupted and all(not r.interrupted for r in self.runs)

    def outcomes(self) -> str:
        """Markdown: controller × step outcome matrix, then why each failed step ended."""
        return success_matrix(self.runs)

    def headline(self) -> str:
        """Markdown: the paper's headline figures (maxima over axes), ours against the paper's."""
        return headline(metric_cells(self.runs), self.runs)


def _progress(name: str, log: Callable[[str], None] | None,
              hook: Callable[[str, Event], None] | None = None) -> Callable[[str, Event], None] | None:
    if log is None:
        return hook

    def progress(path: str, event: Event) -> None:
        if hook is not None:
            hook(path, event)
        parts = path.split("/")
        if isinstance(event, Entered) and len(parts) == 3:
            log(f"[{name:6s} t = {event.t:7.2f} s] {parts[1]:16s} {parts[2]}")
        elif isinstance(event, Exited) and len(parts) == 2 and event.record.outcome.reason is not Reason.SKIPPED:
            o = event.record.outcome
            mark = "ok" if o.success else f"FAILED {o.reason.value}: {o.detail}"
            log(f"[{name:6s} t = {event.record.t_end:7.2f} s] {parts[1]:16s} -> {mark}")

    return progress


def compare(task: TaskSpec, *, controllers: Sequence[str] = CONTROLLER_NAMES, seed: int | None = None,
            report_dir: str | Path | None = None, keyframes: bool = True,
            log: Callable[[str], None] | None = None, progress: Callable[[str, Event], None] | None = None,
            gains: str = "nominal") -> Comparison:
    """Run ``controllers`` one after the other on ``task`` (same seed, same cell) and write the comparison.

    Args:
        task: the validated task; ``seed`` overrides its seed for every run.
        report_dir: output directory (created); ``None`` writes nothing.
        keyframes: render each step's end state (``<controller>/keyframes/<step>.png``).
        log: receives one progress line per state entry / step exit; ``None`` for silence.
        progress: also called with every (path, event) of every run (the CLI's Ctrl-C guard).
        gains: the gain set every law runs with (:data:`~executive.task.robust_gains.GAIN_SETS`).

    A file that cannot be written (``OSError``: disk full, directory gone) is recorded in
    :attr:`Comparison.write_errors`; the runs go on and are returned.
    """
    if gains not in GAIN_SETS:
        raise ValueError(f"gains: expected one of {', '.join(GAIN_SETS)}, got {gains!r}")
    wall0 = time.perf_counter()
    if seed is not None:
        task = task.with_seed(seed)
    out = None if report_dir is None else Path(report_dir)
    cmp = Comparison()
    keyframe_paths: list[Path] = []
    for name in controllers:
        if gains != "nominal":  # this law's section of the chosen set; the task then names the law
            task = task.updated({"controller": controller_for(task, name, gains).model_dump(mode="json")})
        recorder = KeyframeRecorder(out / name / "keyframes") if keyframes and out is not None else None
        t0 = time.perf_counter()
        try:
            result = run_task(task, controller=name, progress=_progress(name, log, progress),
                              keyframes=None if recorder is None else _guarded(recorder, cmp.write_errors))
        except ExecutiveError as exc:  # a fault: this run could not run; the others still do
            cmp.errors[name] = str(exc)
            result = not_run(task.with_controller(name), Reason.NUMERICAL_FAULT, str(exc),
                             wall_time_s=time.perf_counter() - t0)
            if log is not None:
                log(f"[{name:6s}] could not run: {exc}")
        except KeyboardInterrupt:
            cmp.interrupted = True
            result = not_run(task.with_controller(name), Reason.INTERRUPTED, "interrupted before the first step",
                             wall_time_s=time.perf_counter() - t0)
        cmp.runs.append(result)
        if out is not None:
            try:
                cmp.files.append(write_report(result.report(), out / name))
            except OSError as exc:
                cmp.write_errors.append(f"{out / name / 'report.json'}: {exc.strerror or exc}")
        if recorder is not None:
            keyframe_paths += list(recorder.written.values())
        if cmp.interrupted or result.interrupted:
            cmp.interrupted = True
            break
    if out is not None:
        try:
            _write(cmp, task, out, keyframe_paths)
        except OSError as exc:
            cmp.write_errors.append(f"{getattr(exc, 'filename', None) or out}: {exc.strerror or exc}")
    cmp.wall_time_s = time.perf_counter() - wall0
    return cmp


def _guarded(recorder: KeyframeRecorder, errors: list[str]) -> Callable[..., None]:
    """The keyframe callback, with a failed image write recorded instead of ending the run."""
    def keyframes(episode, step_name: str) -> None:
        try:
            recorder(episode, step_name)
        except OSError as exc:
            errors.append(f"keyframe {step_name}: {exc.strerror or exc}")
    return keyframes


def _write(cmp: Comparison, task: TaskSpec, out: Path, keyframe_paths: list[Path]) -> None:
    from executive.evaluation import plots  # matplotlib loads only when a comparison is drawn

    plot_dir = out / "plots"
    plotted = [r for r in cmp.runs if len(r.log.get("t", ())) > 5]
    figures = [plots.joint_profiles(r, plot_dir / f"joints_{r.controller}.png") for r in plotted]
    if plotted:
        figures += [plots.torques(plotted, plot_dir / "torques.png", limits=TORQUE_LIMITS),
                    plots.tcp_paths(plotted, plot_dir / "tcp_path.png")]
    figures.append(plots.timeline(cmp.runs, plot_dir / "timeline.png"))
    plant = task.plant
    context = [
        ("task", f"`{task.source}` (sha256 `{task.sha256[:12]}…`)"),
        ("seed", str(task.seed)),
        ("steps", ", ".join(task.labels)),
        ("same conditions for every run", f"link masses ×{plant.link_mass_scale}, model payload "
         f"{plant.model_payload_mass} kg (real vessel carried), encoder noise {plant.encoder_noise} rad, "
         f"command delay {plant.delay_cycles} cycle(s), time step {task.sim.time_step} s"),
        ("controllers", ", ".join(f"{r.controller.upper()} {r.gains or ''}".strip() for r in cmp.runs)),
    ]
    if cmp.errors:
        context.append(("could not run", "; ".join(f"{k}: {v}" for k, v in cmp.errors.items())))
    if cmp.interrupted:
        context.append(("interrupted", "the comparison was stopped; later controllers did not run"))
    images = [p.relative_to(out).as_posix() for p in figures + keyframe_paths]
    md = out / "comparison.md"
    md.write_text(comparison_markdown(cmp.runs, context=context, images=images))
    csv_path = out / "comparison.csv"
    csv_path.write_text(comparison_csv(cmp.runs))
    cmp.files = [md, csv_path, *cmp.files, *figures, *keyframe_paths]
