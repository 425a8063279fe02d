"""Compare mode: the three controllers on one task, side by side with the paper's numbers.

:func:`compare` runs MBSMC, NMBSMC and PID one after the other on the same task, seed and
disturbances (the task's plant mismatch, encoder noise and delay — all drawn from the one
seed, so every run sees the same cell) and writes into the report directory::

    comparison.md               the tables below, readable as rendered markdown
    comparison.csv              the same numbers, one tidy row per value
    <controller>/report.json    each run's own report (executive.report schema)
    <controller>/keyframes/<step>.png   the cell as each step ended (headless TinyRenderer)
    plots/joints_<controller>.png       joint angle, velocity, acceleration, jerk, snap vs time
    plots/torques.png, plots/tcp_path.png, plots/timeline.png

The tables use each run's whole-run metrics (``RunResult.metrics``, keys as
:func:`executive.evaluation.metrics.evaluate_run`), laid out like the paper's Table
"COMPARISON OF SIMULATION RESULTS": metric rows × θ1…θ6 (and x, y, z, α, β, γ for the
Cartesian RMSE), one block per controller. The paper sets its controllers side by side as
18 columns; here each metric row has one sub-row per controller, which keeps the same cells
in a table that fits a screen. Every value is marked against the paper's threshold
(✓ below it, ✗ not; no mark where the paper sets none), and the paper's published
simulation values stand beside ours with the ratio ours / paper.

The builders (:func:`metric_cells`, :func:`comparison_markdown`, :func:`comparison_csv`)
take anything shaped like a :class:`~executive.runner.RunResult` — ``controller``,
``metrics``, ``steps`` (``name, reason, detail, origin, t_start, t_end, substates``) — so
they are tested without a simulator.
"""

from __future__ import annotations

import csv
import io
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from executive.evaluation import paper
from executive.outcome import Reason

__all__ = [
    "CONTROLLERS",
    "CARTESIAN_ROWS",
    "PAPER_ROWS",
    "Cell",
    "Comparison",
    "metric_cells",
    "success_matrix",
    "comparison_markdown",
    "comparison_csv",
    "compare",
    "compare_main",
]

#: The controllers compared, in the paper's order.
CONTROLLERS: tuple[str, ...] = ("mbsmc", "nmbsmc", "pid")

#: The Cartesian rows: the paper's one "RMSE (Trajectory Error)" row, split by unit.
CARTESIAN_ROWS: Mapping[str, tuple[str, tuple[str, ...]]] = {
    "cartesian_rmse_m": ("RMSE of trajectory, position (m)", tuple(f"{a} (m)" for a in paper.CARTESIAN_POSITION_AXES)),
    "cartesian_rmse_rad": ("RMSE of trajectory, orientation (rad)",
                           tuple(f"{a} (rad)" for a in paper.CARTESIAN_ANGLE_AXES)),
}

#: Every row of the paper's tables, in the paper's order: key → (label, axis names).
PAPER_ROWS: Mapping[str, tuple[str, tuple[str, ...]]] = {
    **{k: (label, paper.JOINTS) for k, label in paper.JOINT_ROWS.items()},
    **CARTESIAN_ROWS,
}

# Whole-run figures the paper has no row for: (key, label, how a per-joint list is reduced).
_EXTRA_ROWS: tuple[tuple[str, str, str], ...] = (
    ("joint_max_abs_error_rad", "max |joint error| (rad), worst joint", "max"),
    ("joint_rms_jerk_rad_s3", "RMS jerk (rad/s³), worst joint", "max"),
    ("joint_speed_ldlj", "LDLJ of joint speed (closer to 0 is smoother)", "value"),
    ("joint_speed_sparc", "SPARC of joint speed (closer to 0 is smoother)", "value"),
    ("tcp_rms_jerk_m_s3", "TCP RMS jerk (m/s³)", "value"),
    ("tcp_speed_sparc", "SPARC of TCP speed", "value"),
    ("cartesian_position_rmse_m", "TCP position RMSE ‖p − p_ref‖ (m)", "value"),
    ("cartesian_max_position_error_m", "max TCP position error (m)", "value"),
    ("cartesian_max_angle_error_rad", "max TCP orientation error (rad)", "value"),
    ("effort_tau2_total_N2m2s", "control effort ∫τ² dt, all joints (N²·m²·s)", "value"),
    ("effort_abs_tau_total_Nms", "control effort ∫|τ| dt, all joints (N·m·s)", "value"),
    ("chattering_index", "chattering index (share of torque power > 10 Hz), worst joint", "max"),
    ("chatter_rms_Nm", "torque RMS above 10 Hz (N·m), worst joint", "max"),
    ("saturation_fraction_any", "share of cycles with any torque saturated", "value"),
    ("vessel_peak_tilt_rad", "peak vessel tilt (rad)", "value"),
    ("vessel_peak_liquid_tilt_rad", "peak liquid-surface tilt (rad)", "value"),
    ("vessel_peak_acceleration_m_s2", "peak vessel acceleration (m/s²)", "value"),
    ("glass_peak_force_N", "peak contact force on the glass (N)", "value"),
    ("grip_peak_force_N", "peak grip force (N)", "value"),
)

_PASS, _FAIL = "✓", "✗"


# --------------------------------------------------------------------------------------
# Table builders (pure: no simulator)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Cell:
    """One value of the paper-layout table.

    Attributes:
        metric: the metrics key (units in its name), e.g. ``joint_rmse_rad``.
        controller: the controller's name as run (``mbsmc``).
        axis: ``θ1``…``θ6``, ``x (m)``…``γ (rad)``, or ``max`` (the worst axis).
        value: our whole-run value; None when undefined (no settling window, no metrics).
        threshold: the paper's bound (value must be strictly below), None where it sets none.
        passed: ``value < threshold``; None when either is missing.
        paper_simulation, paper_experiment: the paper's published value, None if none.
        ratio: ``value / paper_simulation``; None when either is missing or the paper's is 0.
    """

    metric: str
    controller: str
    axis: str
    value: float | None
    threshold: float | None
    passed: bool | None
    paper_simulation: float | None
    ratio: float | None
    paper_experiment: float | None


def _finite(x: Any) -> float | None:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return None
    return float(x) if math.isfinite(x) else None


def _paper_value(table: paper.Table, controller: str, key: str, i: int | None) -> float | None:
    row = table.get(controller.upper(), {}).get(key)
    if row is None:
        return None
    return max(row) if i is None else row[i]


def _cell(metric: str, controller: str, axis: str, value: float | None, i: int | None) -> Cell:
    threshold = paper.THRESHOLDS.get(metric)
    sim = _paper_value(paper.SIMULATION, controller, metric, i)
    return Cell(metric=metric, controller=controller, axis=axis, value=value, threshold=threshold,
                passed=None if value is None or threshold is None else value < threshold,
                paper_simulation=sim,
                ratio=None if value is None or not sim else value / sim,
                paper_experiment=_paper_value(paper.EXPERIMENT, controller, metric, i))


def metric_cells(runs: Sequence[Any]) -> list[Cell]:
    """Every cell of the paper-layout table: each paper row × axis (and its max) × controller.

    A run without metrics (it could not run, or the log was too short) still gets every
    cell, with ``value=None`` — the table never loses a row.
    """
    cells: list[Cell] = []
    for key, (_label, axes) in PAPER_ROWS.items():
        for run in runs:
            raw = (run.metrics or {}).get(key)
            values = [_finite(v) for v in raw] if isinstance(raw, (list, tuple)) and len(raw) == len(axes) else [None] * len(axes)
            for i, (axis, v) in enumerate(zip(axes, values)):
                cells.append(_cell(key, run.controller, axis, v, i))
            defined = [v for v in values if v is not None]
            cells.append(_cell(key, run.controller, "max", max(defined) if len(defined) == len(values) else None, None))
    return cells


def _fmt(x: float | None) -> str:
    if x is None:
        return "—"
    return f"{x:.1e}" if x != 0 else "0"


def _mark(c: Cell) -> str:
    return "" if c.passed is None else (" " + (_PASS if c.passed else _FAIL))


def _reason(r: Any) -> str:
    return str(getattr(r, "value", r))


def _md_table(header: Sequence[str], rows: Iterable[Sequence[str]], align: Sequence[str] | None = None) -> str:
    align = align or ["l"] + ["r"] * (len(header) - 1)
    rule = ["---:" if a == "r" else ":---:" if a == "c" else "---" for a in align]
    esc = lambda s: str(s).replace("|", "\\|")  # noqa: E731 - a cell's pipe would split it
    lines = ["| " + " | ".join(esc(h) for h in header) + " |", "| " + " | ".join(rule) + " |"]
    lines += ["| " + " | ".join(esc(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def success_matrix(runs: Sequence[Any]) -> str:
    """Markdown: controller × step, each cell the step's outcome; then one line per failure."""
    names: list[str] = []
    for run in runs:
        names += [s.name for s in run.steps if s.name not in names]
    rows, failures = [], []
    for run in runs:
        by_name = {s.name: s for s in run.steps}
        cells = []
        for n in names:
            s = by_name.get(n)
            r = "—" if s is None else _reason(s.reason)
            cells.append("—" if s is None else f"{_PASS} ok" if r == "ok" else "– skipped" if r == "skipped" else f"{_FAIL} {r}")
            if s is not None and r not in ("ok", "skipped"):
                where = s.origin.split("/")[-1] if getattr(s, "origin", "") else n
                detail = s.detail.removeprefix(f"{where}: ") or "(no detail)"  # the runner prefixes the origin
                failures.append(f"- **{run.controller.upper()} · {n}** — `{r}` in `{where}` at t = {s.t_end:.2f} s: "
                                f"{detail}")
        ok = bool(run.steps) and all(_reason(s.reason) == "ok" for s in run.steps)
        rows.append([f"**{run.controller.upper()}**", *cells, "**success**" if ok else "**failed**"])
    text = _md_table(["controller", *names, "run"], rows, ["l", *["c"] * len(names), "c"])
    if failures:
        text += "\n\nWhy each failed step ended:\n\n" + "\n".join(failures)
    return text


def _paper_layout(cells: Sequence[Cell], runs: Sequence[Any], render: Callable[[Cell], str],
                  with_threshold: bool) -> str:
    """The paper's table: one block of joint rows (θ1…θ6) and one of Cartesian rows (x…γ)."""
    index = {(c.metric, c.controller, c.axis): c for c in cells}
    blocks = []
    for keys, axes in ((list(paper.JOINT_ROWS), list(paper.JOINTS)),
                       (list(CARTESIAN_ROWS), ["x / α", "y / β", "z / γ"])):
        header = ["metric", "controller", *axes, "max"] + (["threshold"] if with_threshold else [])
        rows = []
        for key in keys:
            label, key_axes = PAPER_ROWS[key]
            th = paper.THRESHOLDS.get(key)
            for k, run in enumerate(runs):
                row = [f"**{label}**" if k == 0 else "", run.controller.upper()]
                row += [render(index[(key, run.controller, a)]) for a in (*key_axes, "max")]
                if with_threshold:
                    row.append(("—" if th is None else f"< {th:.0e}") if k == 0 else "")
                rows.append(row)
        blocks.append(_md_table(header, rows, ["l", "l", *["r"] * (len(header) - 2)]))
    return "\n\n".join(blocks)


def _extra_table(runs: Sequence[Any]) -> str:
    rows = []
    for key, label, how in _EXTRA_ROWS:
        row = [label]
        for run in runs:
            raw = (run.metrics or {}).get(key)
            if isinstance(raw, (list, tuple)):
                vals = [_finite(v) for v in raw]
                v = max(vals) if vals and None not in vals else None
            else:
                v = _finite(raw)
            row.append(_fmt(v))
        rows.append(row)
    ref = next((r for r in runs if r.controller == "mbsmc"), None)
    base = _finite((ref.metrics or {}).get("effort_tau2_total_N2m2s")) if ref is not None else None
    if base:
        rows.append(["∫τ² dt relative to MBSMC"] + [
            "—" if (v := _finite((r.metrics or {}).get("effort_tau2_total_N2m2s"))) is None else f"{v / base:.2f}×"
            for r in runs])
    rows.append(["simulated time (s)"] + [f"{getattr(r, 'sim_time_s', 0.0):.1f}" for r in runs])
    rows.append(["wall time (s)"] + [f"{getattr(r, 'wall_time_s', 0.0):.1f}" for r in runs])
    return _md_table(["metric (whole run)", *[r.controller.upper() for r in runs]], rows)


def _headline(cells: Sequence[Cell], runs: Sequence[Any]) -> str:
    index = {(c.metric, c.controller, c.axis): c for c in cells}
    rows = []
    for key, (label, _axes) in PAPER_ROWS.items():
        for k, run in enumerate(runs):
            c = index[(key, run.controller, "max")]
            rows.append([f"**{label}**" if k == 0 else "", run.controller.upper(), _fmt(c.value) + _mark(c),
                         _fmt(c.paper_simulation), "—" if c.ratio is None else f"{c.ratio:.3g}",
                         "—" if c.threshold is None else f"< {c.threshold:.0e}"])
    return _md_table(["metric (max over axes)", "controller", "ours", "paper (simulation)", "ours / paper",
                      "threshold"], rows, ["l", "l", "r", "r", "r", "r"])


def comparison_markdown(runs: Sequence[Any], *, context: Sequence[tuple[str, str]] = (),
                        images: Sequence[str] = ()) -> str:
    """The whole ``comparison.md``.

    Args:
        runs: RunResult-like runs, in the order of the columns.
        context: ``(label, value)`` lines for the header (task, seed, conditions).
        images: paths relative to the markdown file, shown at the end.
    """
    cells = metric_cells(runs)
    rate = next((m.get("eval_rate_hz") for r in runs if (m := r.metrics or {}).get("eval_rate_hz")), None)
    out = ["# Controller comparison", ""]
    out += [f"- **{k}:** {v}" for k, v in context]
    out += ["", "## 1. Outcome of every step", "", success_matrix(runs), "",
            "## 2. Our results in the paper's layout (whole run)", "",
            f"Each value is marked against the paper's threshold: {_PASS} below it, {_FAIL} at or above it; "
            "no mark where the paper sets none. `—`: undefined (e.g. no steady-state window because the "
            "reference was still moving at the end of the run).", "",
            _paper_layout(cells, runs, lambda c: _fmt(c.value) + _mark(c), with_threshold=True), "",
            "## 3. Side by side with the paper's published simulation results", "",
            "Maxima over the six joints / three axes, as the paper's text quotes them; the ratio is ours / paper.", "",
            _headline(cells, runs), "",
            "Per joint and axis — each cell is *ours · paper (ours / paper)*:", "",
            _paper_layout(cells, runs, lambda c: "—" if c.value is None and c.paper_simulation is None else
                          f"{_fmt(c.value)} · {_fmt(c.paper_simulation)} ({'—' if c.ratio is None else f'{c.ratio:.2g}'})",
                          with_threshold=False), "",
            "How far these compare:", "",
            f"- Velocity continuity, acceleration, jerk and snap profiles are maximum successive differences at "
            f"the evaluation rate ({'%.0f Hz' % rate if rate else 'see eval_rate_hz'}); they scale with 1/rate, "
            "and the paper does not state its rate, so their ratios compare orders of magnitude, not values "
            "(see `executive/evaluation/metrics.py`).",
            "- The paper's simulation ran in Gazebo on its own trajectory; ours run this task's steps in PyBullet "
            "with the task's plant mismatch. Our values are measured, never fitted to the paper's.",
            "- The orientation axes α, β, γ are the rotation-vector components of R_ref⊤·R; the paper does not "
            "state its convention.", "",
            "## 4. Further whole-run metrics", "", _extra_table(runs), ""]
    if images:
        out += ["## 5. Figures and keyframes", ""]
        out += [f"![{Path(p).stem}]({p})" for p in images]
        out.append("")
    return "\n".join(out)


def comparison_csv(runs: Sequence[Any]) -> str:
    """The whole ``comparison.csv``: one tidy row per value.

    Columns: ``section`` (``paper_table`` | ``outcome`` | ``metric``), ``metric``, ``controller``,
    ``axis``, ``value``, ``threshold``, ``pass``, ``paper_simulation``, ``ratio``,
    ``paper_experiment``, ``detail``. Outcome rows carry the step name in ``metric`` and the
    reason in ``value``; empty fields are undefined values.
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["section", "metric", "controller", "axis", "value", "threshold", "pass", "paper_simulation", "ratio",
                "paper_experiment", "detail"])
    num = lambda x: "" if x is None else repr(float(x))  # noqa: E731 - full precision, round-trips
    for c in metric_cells(runs):
        w.writerow(["paper_table", c.metric, c.controller, c.axis, num(c.value), num(c.threshold),
                    "" if c.passed is None else str(c.passed).lower(), num(c.paper_simulation), num(c.ratio),
                    num(c.paper_experiment), ""])
    for run in runs:
        for s in run.steps:
            w.writerow(["outcome", s.name, run.controller, "", _reason(s.reason), "", "", "", "", "", s.detail])
    for run in runs:
        for key, _label, _how in _EXTRA_ROWS:
            raw = (run.metrics or {}).get(key)
            if isinstance(raw, (list, tuple)):
                for j, v in enumerate(raw):
                    w.writerow(["metric", key, run.controller, f"θ{j + 1}", num(_finite(v)), "", "", "", "", "", ""])
            else:
                w.writerow(["metric", key, run.controller, "", num(_finite(raw)), "", "", "", "", "", ""])
    return buf.getvalue()


# --------------------------------------------------------------------------------------
# Running the comparison
# --------------------------------------------------------------------------------------


@dataclass
class Comparison:
    """What :func:`compare` did.

    Attributes:
        runs: one RunResult per controller that was started (a stand-in with no log and a
            ``numerical_fault`` first step for one that could not run).
        errors: ``{controller: one-line fault}`` for the runs that could not run.
        files: every file written, markdown and CSV first.
        interrupted: the user stopped the comparison (Ctrl-C).
        wall_time_s: the whole comparison, s.
    """

    runs: list[Any] = field(default_factory=list)
    errors: dict[str, str] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    interrupted: bool = False
    wall_time_s: float = 0.0

    @property
    def complete(self) -> bool:
        """Every run ran to its end (whatever its outcome)."""
        return not self.errors and not self.interrupted and all(not r.interrupted for r in self.runs)


def _stand_in(task: Any, controller: str, reason: Reason, detail: str) -> Any:
    """A RunResult for a controller that could not run: first step carries the fault, the rest skipped."""
    from executive.runner import RunResult, StepResult

    steps = tuple(StepResult(s.name, reason if i == 0 else Reason.SKIPPED, detail if i == 0 else "not reached",
                             0.0, 0.0, 0.0, 0, s.name) for i, s in enumerate(task.steps))
    return RunResult(controller=controller, gains={}, seed=task.seed, steps=steps, sim_time_s=0.0, wall_time_s=0.0,
                     plan_time_s=0.0, metrics={}, log={}, vessel_held_after_abort=None)


def compare(task: Any, *, task_path: str, task_sha256: str, report_dir: str | Path,
            controllers: Sequence[str] = CONTROLLERS, keyframes: bool = True,
            log: Callable[[str], None] | None = None) -> Comparison:
    """Run ``controllers`` one after the other on ``task`` and write every comparison file.

    Args:
        task: the validated TaskSpec (its seed is every run's seed).
        task_path, task_sha256: for the reports' headers.
        report_dir: output directory (created).
        keyframes: render each step's end state (``<controller>/keyframes/<step>.png``).
        log: receives one progress line per state entry / step exit; None for silence.
    """
    from executive.errors import ExecutiveError
    from executive.evaluation import plots
    from executive.evaluation.keyframes import KeyframeRecorder
    from executive.machine import Entered, Exited
    from executive.report import report_dict, skipped_report, write_report
    from executive.runner import run_task
    from executive.world import TORQUE_LIMITS

    wall0 = time.perf_counter()
    out = Path(report_dir)
    out.mkdir(parents=True, exist_ok=True)
    cmp = Comparison()
    keyframe_paths: list[Path] = []
    for name in controllers:
        def progress(path: str, event: Any, _name: str = name) -> None:
            if log is None:
                return
            parts = path.split("/")
            if isinstance(event, Entered) and len(parts) == 3:
                log(f"[{_name:6s} t = {event.t:7.2f} s] {parts[1]:16s} {parts[2]}")
            elif isinstance(event, Exited) and len(parts) == 2 and event.record.outcome.reason is not Reason.SKIPPED:
                o = event.record.outcome
                mark = "ok" if o.success else f"FAILED {o.reason.value}: {o.detail}"
                log(f"[{_name:6s} t = {event.record.t_end:7.2f} s] {parts[1]:16s} -> {mark}")

        recorder = KeyframeRecorder(out / name / "keyframes") if keyframes else None
        t0 = time.perf_counter()
        try:
            result = run_task(task, controller=name, progress=progress, keyframes=recorder)
            report = report_dict(result, task_path=task_path, task_sha256=task_sha256)
        except ExecutiveError as exc:  # a fault: this run could not run; the others still do
            cmp.errors[name] = str(exc)
            reason, result = Reason.NUMERICAL_FAULT, _stand_in(task, name, Reason.NUMERICAL_FAULT, str(exc))
            report = skipped_report(task, task_path=task_path, task_sha256=task_sha256, controller=name, reason=reason,
                                    detail=str(exc), wall_time_s=time.perf_counter() - t0)
            if log is not None:
                log(f"[{name:6s}] could not run: {exc}")
        except KeyboardInterrupt:
            cmp.interrupted = True
            result = _stand_in(task, name, Reason.INTERRUPTED, "interrupted before the first step")
            report = skipped_report(task, task_path=task_path, task_sha256=task_sha256, controller=name,
                                    reason=Reason.INTERRUPTED, detail="interrupted before the first step",
                                    wall_time_s=time.perf_counter() - t0)
        cmp.runs.append(result)
        cmp.files.append(write_report(report, out / name))
        if recorder is not None:
            keyframe_paths += list(recorder.written.values())
        if cmp.interrupted or result.interrupted:
            cmp.interrupted = True
            break

    plot_dir = out / "plots"
    plotted = [r for r in cmp.runs if len(r.log.get("t", ())) > 5]
    figures = [plots.joint_profiles(r, plot_dir / f"joints_{r.controller}.png") for r in plotted]
    if plotted:
        figures += [plots.torques(plotted, plot_dir / "torques.png", limits=list(TORQUE_LIMITS)),
                    plots.tcp_paths(plotted, plot_dir / "tcp_path.png")]
    figures.append(plots.timeline(cmp.runs, plot_dir / "timeline.png"))

    plant = task.plant
    context = [
        ("task", f"`{task_path}` (sha256 `{task_sha256[:12]}…`)"),
        ("seed", str(task.seed)),
        ("steps", ", ".join(s.name for s in task.steps)),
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
    cmp.wall_time_s = time.perf_counter() - wall0
    return cmp


def compare_main(task_path: Path, *, seed: int | None, report_dir: Path, quiet: bool) -> int:
    """``run_task.py --controller all``: compare the three controllers and print the summary.

    Returns the exit code: 0 when every run completed (whatever their outcomes), 1 when one
    could not run or the comparison was interrupted, 2 for an invalid task file.
    """
    from executive.errors import SpecError
    from executive.task import load_task

    try:
        task, digest = load_task(task_path)
    except SpecError as exc:
        sys.stderr.write(f"run_task.py: invalid task: {exc}\n")
        return 2
    if seed is not None:
        task = task.model_copy(update={"seed": seed})
    log = None if quiet else (lambda line: sys.stderr.write(line + "\n"))
    if not quiet:
        sys.stderr.write(f"task {task_path} · controllers {', '.join(CONTROLLERS)} · seed {task.seed}\n")
    cmp = compare(task, task_path=str(task_path), task_sha256=digest, report_dir=report_dir, log=log)
    cells = metric_cells(cmp.runs)
    print(success_matrix(cmp.runs))
    print()
    print(_headline(cells, cmp.runs))
    print(f"\ncompared {len(cmp.runs)} controllers in {cmp.wall_time_s:.1f} s wall · "
          f"comparison: {Path(report_dir) / 'comparison.md'}")
    return 0 if cmp.complete else 1
