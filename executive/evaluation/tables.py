"""The comparison's tables: the paper's layout, the step-outcome matrix, markdown and CSV.

Pure builders (no simulator): they take runs shaped like a run result (:class:`RunLike`)
and return text. Compare mode (:mod:`executive.execution.compare`) runs the controllers and
writes these into ``comparison.md`` and ``comparison.csv``.

The tables use each run's whole-run metrics (``RunResult.metrics``, keys as
:func:`executive.evaluation.metrics.evaluate_run`), laid out like the paper's Table
"COMPARISON OF SIMULATION RESULTS": metric rows × θ1…θ6 (and x, y, z, α, β, γ for the
Cartesian RMSE), one block per controller. The paper sets its controllers side by side as
18 columns; here each metric row has one sub-row per controller, which keeps the same cells
in a table that fits a screen. Every value is marked against the paper's threshold
(✓ below it, ✗ not; no mark where the paper sets none), and the paper's published
simulation values stand beside ours with the ratio ours / paper.

The builders (:func:`metric_cells`, :func:`comparison_markdown`, :func:`comparison_csv`)
take anything shaped like :class:`RunLike` (an :class:`executive.execution.runner.RunResult` is
one), so they are tested without a simulator.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Protocol, Sequence

from executive.evaluation import paper
from executive.outcome import Reason

__all__ = [
    "CARTESIAN_ROWS",
    "PAPER_ROWS",
    "SubstateLike",
    "StepLike",
    "RunLike",
    "Cell",
    "metric_cells",
    "success_matrix",
    "headline",
    "comparison_markdown",
    "comparison_csv",
    "RATE_DEPENDENT",
    "rate_caveat",
]


class SubstateLike(Protocol):
    """One sub-state of a step, as the tables and the timeline read it."""

    @property
    def name(self) -> str: ...
    @property
    def reason(self) -> Reason: ...
    @property
    def t_start(self) -> float: ...
    @property
    def t_end(self) -> float: ...


class StepLike(Protocol):
    """One step's outcome, as the tables read it (:class:`executive.execution.runner.StepResult`)."""

    @property
    def name(self) -> str: ...
    @property
    def reason(self) -> Reason: ...
    @property
    def detail(self) -> str: ...
    @property
    def origin(self) -> str: ...
    @property
    def t_start(self) -> float: ...
    @property
    def t_end(self) -> float: ...
    @property
    def substates(self) -> Sequence[SubstateLike]: ...


class RunLike(Protocol):
    """One controller's run, as the tables read it (:class:`executive.execution.runner.RunResult`)."""

    @property
    def controller(self) -> str: ...
    @property
    def metrics(self) -> Mapping[str, Any]: ...
    @property
    def steps(self) -> Sequence[StepLike]: ...
    @property
    def sim_time_s(self) -> float: ...
    @property
    def wall_time_s(self) -> float: ...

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

#: The paper's smoothness rows: maximum successive differences, so their values scale with the evaluation rate.
RATE_DEPENDENT: frozenset[str] = frozenset({"velocity_continuity_rad_s", "acceleration_profile_rad_s2",
                                            "jerk_profile_rad_s3", "snap_profile_rad_s4"})
_DAGGER = "†"


def rate_caveat(rate: float | None) -> str:
    """The note that goes right under every table with a smoothness row (marked †)."""
    at = f"{rate:.0f} Hz" if rate else "the evaluation rate (eval_rate_hz)"
    return (f"{_DAGGER} *Rate-dependent rows:* velocity continuity, acceleration, jerk and snap profiles are maximum "
            f"successive differences at {at}; they scale with 1/rate and the paper does not state its rate, so a "
            f"{_FAIL} on these rows compares orders of magnitude, not a controller's failure "
            "(see `executive/evaluation/metrics.py`).")


def _label(key: str, label: str) -> str:
    return f"**{label}** {_DAGGER}" if key in RATE_DEPENDENT else f"**{label}**"


def _eval_rate(runs: Sequence[Any]) -> float | None:
    return next((m.get("eval_rate_hz") for r in runs if (m := r.metrics or {}).get("eval_rate_hz")), None)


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


def metric_cells(runs: Sequence[RunLike]) -> list[Cell]:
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


def success_matrix(runs: Sequence[RunLike]) -> str:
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
                where = s.origin.split("/")[-1] if s.origin else n
                detail = s.detail.removeprefix(f"{where}: ") or "(no detail)"  # the runner prefixes the origin
                failures.append(f"- **{run.controller.upper()} · {n}** — `{r}` in `{where}` at t = {s.t_end:.2f} s: "
                                f"{detail}")
        ok = bool(run.steps) and all(_reason(s.reason) == "ok" for s in run.steps)
        rows.append([f"**{run.controller.upper()}**", *cells, "**success**" if ok else "**failed**"])
    text = _md_table(["controller", *names, "run"], rows, ["l", *["c"] * len(names), "c"])
    if failures:
        text += "\n\nWhy each failed step ended:\n\n" + "\n".join(failures)
    return text


def _paper_layout(cells: Sequence[Cell], runs: Sequence[RunLike], render: Callable[[Cell], str],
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
                row = [_label(key, label) if k == 0 else "", run.controller.upper()]
                row += [render(index[(key, run.controller, a)]) for a in (*key_axes, "max")]
                if with_threshold:
                    row.append(("—" if th is None else f"< {th:.0e}") if k == 0 else "")
                rows.append(row)
        table = _md_table(header, rows, ["l", "l", *["r"] * (len(header) - 2)])
        if RATE_DEPENDENT & set(keys):
            table += "\n\n" + rate_caveat(_eval_rate(runs))
        blocks.append(table)
    return "\n\n".join(blocks)


def _extra_table(runs: Sequence[RunLike]) -> str:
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
    rows.append(["simulated time (s)"] + [f"{r.sim_time_s:.1f}" for r in runs])
    rows.append(["wall time (s)"] + [f"{r.wall_time_s:.1f}" for r in runs])
    return _md_table(["metric (whole run)", *[r.controller.upper() for r in runs]], rows)


def headline(cells: Sequence[Cell], runs: Sequence[RunLike]) -> str:
    index = {(c.metric, c.controller, c.axis): c for c in cells}
    rows = []
    for key, (label, _axes) in PAPER_ROWS.items():
        for k, run in enumerate(runs):
            c = index[(key, run.controller, "max")]
            rows.append([_label(key, label) if k == 0 else "", run.controller.upper(), _fmt(c.value) + _mark(c),
                         _fmt(c.paper_simulation), "—" if c.ratio is None else f"{c.ratio:.3g}",
                         "—" if c.threshold is None else f"< {c.threshold:.0e}"])
    table = _md_table(["metric (max over axes)", "controller", "ours", "paper (simulation)", "ours / paper",
                       "threshold"], rows, ["l", "l", "r", "r", "r", "r"])
    return table + "\n\n" + rate_caveat(_eval_rate(runs))


def comparison_markdown(runs: Sequence[RunLike], *, context: Sequence[tuple[str, str]] = (),
                        images: Sequence[str] = ()) -> str:
    """The whole ``comparison.md``.

    Args:
        runs: RunResult-like runs, in the order of the columns.
        context: ``(label, value)`` lines for the header (task, seed, conditions).
        images: paths relative to the markdown file, shown at the end.
    """
    cells = metric_cells(runs)
    rate = _eval_rate(runs)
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
            headline(cells, runs), "",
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


def comparison_csv(runs: Sequence[RunLike]) -> str:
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


