"""Plots of a controller comparison: PNG files, drawn headless with matplotlib's Agg canvas.

Every function takes runs shaped like :class:`executive.run.result.RunResult` (``controller``,
``log`` — the per-cycle arrays ``t, q, qd, q_ref, qd_ref, tau`` — and ``steps`` with their
sub-states) and writes one PNG, returning its path. Runs with an empty log (a controller
that could not run) are left out of the curves and kept in the timeline.

Figures are built on :class:`matplotlib.figure.Figure` directly, never through ``pyplot``:
no global figure registry, no backend switch, nothing left open between calls.

The joint derivatives are the metrics' own (:mod:`executive.evaluation.metrics`): forward
differences of the *measured* angle on the evaluation grid (the log decimated to about
100 Hz), plotted at the centre of each difference stencil; the reference's are drawn the
same way, dashed. So the jerk and snap panels show what the table's JP and SP rows take the
maximum successive difference of — encoder noise included.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure

from executive.evaluation.smoothness import EVAL_RATE_HZ, evaluation_stride, finite_difference
from executive.outcome import Reason

__all__ = ["joint_profiles", "torques", "tcp_paths", "timeline", "OUTCOME_COLOURS", "CONTROLLER_COLOURS"]

#: Colour of each outcome in the timeline.
OUTCOME_COLOURS: dict[str, str] = {
    "ok": "#4caf50",
    "failed": "#e53935",
    "timeout": "#fb8c00",
    "skipped": "#bdbdbd",
    "interrupted": "#8e24aa",
}
#: One colour per controller across every figure.
CONTROLLER_COLOURS: dict[str, str] = {"mbsmc": "#1f77b4", "nmbsmc": "#ff7f0e", "pid": "#2ca02c"}
_JOINT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
_DPI = 110


def _colour(controller: str, k: int) -> str:
    return CONTROLLER_COLOURS.get(controller.lower(), _JOINT_COLOURS[k % len(_JOINT_COLOURS)])


def _has_log(run: Any) -> bool:
    log = getattr(run, "log", None) or {}
    return len(log.get("t", ())) > 5


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    return path


def _grid(log: dict[str, np.ndarray]) -> tuple[np.ndarray, float, int]:
    """The log's uniform time grid (s), its rate (Hz) and the stride to the evaluation rate."""
    t = np.asarray(log["t"], dtype=float)
    period = float(np.median(np.diff(t)))
    rate = 1.0 / period
    return t, rate, evaluation_stride(rate, EVAL_RATE_HZ)


def joint_profiles(run: Any, path: str | Path) -> Path:
    """The paper's figure set for one run: joint angle, velocity, acceleration, jerk, snap vs time.

    Five panels sharing the time axis, one curve per joint θ1…θ6 (measured: solid; reference:
    dashed, same colour). Derivatives as the metrics take them (module docstring).
    """
    t, rate, stride = _grid(run.log)
    te = t[::stride]
    eval_rate = rate / stride
    q = np.asarray(run.log["q"], dtype=float)[::stride]
    qr = np.asarray(run.log["q_ref"], dtype=float)[::stride]
    labels = ("angle (rad)", "velocity (rad/s)", "acceleration (rad/s²)", "jerk (rad/s³)", "snap (rad/s⁴)")
    fig = Figure(figsize=(10, 11), layout="constrained")
    axes = fig.subplots(5, 1, sharex=True)
    for n, (ax, label) in enumerate(zip(axes, labels)):
        if q.shape[0] <= n:
            continue
        d = q if n == 0 else finite_difference(q, eval_rate, n)
        dr = qr if n == 0 else finite_difference(qr, eval_rate, n)
        tn = te[: d.shape[0]] + 0.5 * n / eval_rate  # centre of the n-th difference stencil
        for j in range(d.shape[1]):
            c = _JOINT_COLOURS[j % len(_JOINT_COLOURS)]
            ax.plot(tn, d[:, j], color=c, lw=0.8, label=f"θ{j + 1}")
            ax.plot(tn, dr[:, j], color=c, lw=0.8, ls="--", alpha=0.6)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=6, fontsize=8, loc="upper right", title="solid: measured · dashed: reference",
                   title_fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{run.controller.upper()} — joint motion (derivatives by forward differences at "
                 f"{eval_rate:.0f} Hz)")
    return _save(fig, Path(path))


def torques(runs: Sequence[Any], path: str | Path, *, limits: Sequence[float] | None = None) -> Path:
    """Joint torques over time, one panel per controller, one curve per joint (N·m)."""
    runs = [r for r in runs if _has_log(r)]
    fig = Figure(figsize=(10, 2.8 * max(1, len(runs)) + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(max(1, len(runs)), 1, sharex=True, squeeze=False)[:, 0])
    for ax, run in zip(axes, runs):
        t = np.asarray(run.log["t"], dtype=float)
        tau = np.asarray(run.log["tau"], dtype=float)
        for j in range(tau.shape[1]):
            ax.plot(t, tau[:, j], lw=0.7, color=_JOINT_COLOURS[j % len(_JOINT_COLOURS)], label=f"τ{j + 1}")
        if limits is not None:
            top = float(np.max(np.abs(tau))) if tau.size else 1.0
            for lim in sorted(set(float(x) for x in limits)):
                if lim <= 1.5 * top:  # draw only the limits inside the plotted range
                    ax.axhline(lim, color="k", lw=0.5, ls=":")
                    ax.axhline(-lim, color="k", lw=0.5, ls=":")
        ax.set_title(run.controller.upper(), fontsize=10, loc="left")
        ax.set_ylabel("torque (N·m)")
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=6, fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Joint torques" + (" (dotted: limits)" if limits is not None else ""))
    return _save(fig, Path(path))


def tcp_paths(runs: Sequence[Any], path: str | Path, *, every: int = 10) -> Path:
    """The TCP path in 3-D (measured: solid; reference: dashed) and the position error over time.

    Reads the logs' world-frame TCP positions (``tcp``, ``tcp_ref``, (N, 3), m), which the
    runner computes by FK at the robot's base pose; runs without them are left out.

    Args:
        every: plot every n-th logged sample (the paths are smooth at 1 kHz).
    """
    runs = [r for r in runs if _has_log(r) and "tcp" in r.log]
    fig = Figure(figsize=(13, 6), layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    axe = fig.add_subplot(1, 2, 2)
    for k, run in enumerate(runs):
        c = _colour(run.controller, k)
        t = np.asarray(run.log["t"], dtype=float)
        idx = np.arange(0, t.size, every)
        p, pr = np.asarray(run.log["tcp"], dtype=float)[idx], np.asarray(run.log["tcp_ref"], dtype=float)[idx]
        name = run.controller.upper()
        ax3.plot(pr[:, 0], pr[:, 1], pr[:, 2], color=c, lw=1.0, ls="--", alpha=0.7, label=f"{name} reference")
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], color=c, lw=1.2, label=f"{name} measured")
        ax3.scatter(*p[0], color=c, marker="o", s=15)
        ax3.scatter(*p[-1], color=c, marker="x", s=25)
        err = np.linalg.norm(p - pr, axis=1)
        axe.semilogy(t[idx], np.maximum(err, 1e-7), color=c, lw=0.8, label=name)
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_title("TCP path in the world frame (o start, x end)", fontsize=10)
    ax3.legend(fontsize=7, loc="upper left")
    axe.axhline(5e-3, color="k", lw=0.8, ls=":", label="paper threshold 5 mm")
    axe.set_xlabel("time (s)")
    axe.set_ylabel("‖p − p_ref‖ (m)")
    axe.set_title("TCP position error against the reference", fontsize=10)
    axe.set_ylim(bottom=1e-6)
    axe.grid(alpha=0.3, which="both")
    axe.legend(fontsize=8)
    fig.suptitle("TCP path against the reference")
    return _save(fig, Path(path))


def _outcome(reason: Any) -> str:
    value = getattr(reason, "value", reason)
    if value == Reason.OK.value:
        return "ok"
    if value in (Reason.SKIPPED.value, Reason.TIMEOUT.value, Reason.INTERRUPTED.value):
        return value
    return "failed"


def timeline(runs: Sequence[Any], path: str | Path) -> Path:
    """Each run's steps (upper lane) and sub-states (lower lane) over simulated time, by outcome.

    Bars are coloured by outcome (:data:`OUTCOME_COLOURS`); step names are written in their
    bars, a failed sub-state is labelled with its reason. Steps never reached have no bar.
    """
    from matplotlib.patches import Patch

    fig = Figure(figsize=(13, 1.0 + 1.3 * max(1, len(runs))), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    yticks, ylabels = [], []
    t_max = max([max((s.t_end for s in r.steps), default=0.0) for r in runs] + [1.0])
    for i, run in enumerate(runs):
        y = -1.3 * i
        for s in run.steps:
            if s.t_end - s.t_start <= 0:
                continue
            ax.broken_barh([(s.t_start, s.t_end - s.t_start)], (y, 0.5), facecolors=OUTCOME_COLOURS[_outcome(s.reason)],
                           edgecolor="k", linewidth=0.6)
            ax.text(0.5 * (s.t_start + s.t_end), y + 0.25, s.name, ha="center", va="center", fontsize=7, clip_on=True)
            for u in s.substates:
                if u.t_end - u.t_start <= 0:
                    continue
                kind = _outcome(u.reason)
                ax.broken_barh([(u.t_start, u.t_end - u.t_start)], (y - 0.5, 0.45), facecolors=OUTCOME_COLOURS[kind],
                               edgecolor="k", linewidth=0.3, alpha=0.85)
                if u.t_end - u.t_start > 0.04 * t_max:
                    ax.text(0.5 * (u.t_start + u.t_end), y - 0.28, u.name, ha="center", va="center", fontsize=6,
                            clip_on=True)
                if kind != "ok":
                    ax.text(u.t_end, y - 0.28, f" {u.name}: {getattr(u.reason, 'value', u.reason)}", fontsize=7,
                            va="center", ha="left", color="#b71c1c")
        yticks += [y + 0.25, y - 0.28]
        ylabels += [f"{run.controller.upper()} steps", "sub-states"]
    ax.set_yticks(yticks, ylabels, fontsize=8)
    ax.set_xlim(0.0, t_max * 1.02)
    ax.set_xlabel("simulated time (s)")
    ax.grid(axis="x", alpha=0.3)
    fig.legend(handles=[Patch(facecolor=c, edgecolor="k", label=k) for k, c in OUTCOME_COLOURS.items()],
               ncol=len(OUTCOME_COLOURS), fontsize=8, loc="outside lower center")
    fig.suptitle("Timeline of steps and sub-states, by outcome")
    return _save(fig, Path(path))
