"""One finished campaign episode as a typed record, and its one JSON line in ``episodes.jsonl``.

A record is what the campaign keeps of a run (:mod:`executive.execution.campaign`): which episode
and controller, its seed and drawn values, the outcome of every step, the simulated time and
a few key metrics per step. Everything in it is a pure function of (task, controller, campaign
seed, index) **except** the ``wall`` mapping — wall-clock time of the episode and its planning
— which is the one place machine- and load-dependent numbers go, so a determinism check drops
exactly :data:`WALL_CLOCK` and compares the rest.

Key metrics per reached step (SI, from the run's own metrics):

* ``tracking_error_rad`` — the largest joint tracking error |q − q_ref| over the step;
* ``glass_force_N`` — peak contact force on the glass from anything but the pads;
* ``liquid_tilt_deg`` — peak effective tilt of the liquid surface (acceleration included);
* ``set_down_force_N`` — the support's force on the vessel when a force-guided set-down
  stopped (only where the step set the vessel down that way).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["StepRecord", "EpisodeRecord", "WALL_CLOCK", "KEY_METRICS", "key_metrics", "json_safe"]

#: The record's only non-deterministic field (wall-clock seconds).
WALL_CLOCK = "wall"
#: The per-step metrics a record keeps, with their units, in the summary's order.
KEY_METRICS: Mapping[str, str] = {"tracking_error_rad": "rad", "glass_force_N": "N", "liquid_tilt_deg": "°",
                                  "set_down_force_N": "N"}


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One step's outcome: its name, reason (``ok``, ``skipped``, a failure) and one-line detail."""

    name: str
    reason: str
    detail: str = ""


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode of one controller (module docstring).

    Attributes:
        index: the episode (its scene), 0-based; every controller of a campaign runs the same ``index``.
        controller, gains: the law and the gain set (``nominal`` / ``robust``).
        seed: the episode's task seed.
        drawn: ``{key path: value}`` drawn for it (pushes as ``push[k].<what>``).
        success: every step succeeded.
        steps: every step of the task, in order.
        sim_time_s: simulated time (s).
        metrics: ``{step: {metric: value}}`` (:data:`KEY_METRICS`) for the steps reached.
        task_file: the concrete task that replays it, relative to the campaign directory.
        pulses: the pushes as they happened: ``{step, t, duration, force}`` (absolute simulated time, s; N).
        wall: wall-clock figures (``time_s``, ``plan_time_s``): the only non-deterministic field.
    """

    index: int
    controller: str
    gains: str
    seed: int
    drawn: Mapping[str, Any]
    success: bool
    steps: tuple[StepRecord, ...]
    sim_time_s: float
    metrics: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    task_file: str = ""
    pulses: tuple[Mapping[str, Any], ...] = ()
    wall: Mapping[str, float] = field(default_factory=dict)

    @property
    def key(self) -> tuple[int, str]:
        """(index, controller): what identifies an episode in a campaign."""
        return (self.index, self.controller)

    @property
    def reasons(self) -> dict[str, str]:
        """``{step: reason}``, the funnel's and the Pareto's view."""
        return {s.name: s.reason for s in self.steps}

    @property
    def failure(self) -> StepRecord | None:
        """The step that ended the episode, if one failed."""
        return next((s for s in self.steps if s.reason not in ("ok", "skipped")), None)

    @property
    def crashed(self) -> bool:
        return any(s.reason == "worker_crashed" for s in self.steps)

    def to_json(self) -> dict[str, Any]:
        """The JSON object of its line (strict JSON: non-finite numbers become null)."""
        return _finite({
            "index": self.index, "controller": self.controller, "gains": self.gains, "seed": self.seed,
            "success": self.success, "drawn": dict(self.drawn),
            "steps": [{"name": s.name, "reason": s.reason, "detail": s.detail} for s in self.steps],
            "sim_time_s": self.sim_time_s, "metrics": {k: dict(v) for k, v in self.metrics.items()},
            "task_file": self.task_file, "pulses": [dict(p) for p in self.pulses], WALL_CLOCK: dict(self.wall),
        })

    def line(self) -> str:
        """One line of ``episodes.jsonl`` (no newline inside; keys in a fixed order)."""
        return json.dumps(self.to_json(), ensure_ascii=False, allow_nan=False, separators=(",", ":"))

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "EpisodeRecord":
        """The record a line holds.

        Raises:
            KeyError, TypeError, ValueError: not a record's line.
        """
        steps = tuple(StepRecord(str(s["name"]), str(s["reason"]), str(s.get("detail", ""))) for s in d["steps"])
        return cls(index=int(d["index"]), controller=str(d["controller"]), gains=str(d.get("gains", "nominal")),
                   seed=int(d["seed"]), drawn=dict(d.get("drawn", {})), success=bool(d["success"]), steps=steps,
                   sim_time_s=float(d["sim_time_s"] or 0.0), metrics=dict(d.get("metrics", {})),
                   task_file=str(d.get("task_file", "")), pulses=tuple(d.get("pulses", ())),
                   wall=dict(d.get(WALL_CLOCK, {})))


def json_safe(x: Any) -> Any:
    """Strict-JSON values: non-finite floats become null, tuples lists (recursively)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    return x


_finite = json_safe


def _max(x: Any) -> float | None:
    if isinstance(x, (list, tuple)):
        vals = [float(v) for v in x if isinstance(v, (int, float)) and math.isfinite(v)]
        return max(vals) if vals else None
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def key_metrics(metrics: Mapping[str, Any]) -> dict[str, float]:
    """A step's :data:`KEY_METRICS` from its full metrics (the runner's names); missing ones are left out."""
    out: dict[str, float] = {}
    if (v := _max(metrics.get("joint_max_abs_error_rad"))) is not None:
        out["tracking_error_rad"] = v
    if (v := _max(metrics.get("glass_peak_force_N"))) is not None:
        out["glass_force_N"] = v
    if (v := _max(metrics.get("vessel_peak_liquid_tilt_rad"))) is not None:
        out["liquid_tilt_deg"] = math.degrees(v)
    set_down = [v for k, x in metrics.items() if k.endswith("contact_force_n") and (v := _max(x)) is not None]
    if set_down:
        out["set_down_force_N"] = max(set_down)
    return out
