"""A task file, whole: every section validated strictly into one frozen :class:`TaskSpec`.

Sections (schema: ``docs/task_schema.md``): ``seed``, ``sim``, ``scene``, ``controller``,
``planning``, ``smoothing``, ``cartesian``, ``plant``, ``safety``, ``steps``,
``failure_policy``. Every section but ``scene`` and ``steps`` has documented defaults;
a key that is not in the schema is an error, never ignored.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Self

from pydantic import Field, model_validator

from executive.control.config import ControllerSpec, PlantSpec
from executive.errors import SpecError
from executive.motion.config import PlanningConfig, SmoothingConfig
from executive.spec import Frozen, SceneSpec, SimSpec, load_yaml, validate

__all__ = ["STEP_NAMES", "PolicySpec", "StepSpec", "CartesianSpec", "SafetySpec", "TaskSpec", "load_task"]

#: The steps an executive knows, in the paper's loop order.
STEP_NAMES = ("open_window", "grasp_vessel", "place_in_holder", "return_vessel", "close_window")
StepName = Literal["open_window", "grasp_vessel", "place_in_holder", "return_vessel", "close_window"]
PosFloat = Annotated[float, Field(gt=0)]


class PolicySpec(Frozen):
    """What a failure does: ``abort`` (stop, hold under control, keep the vessel) or ``retry: N``.

    In YAML: ``abort`` or ``{retry: 2}``.
    """

    mode: Literal["abort", "retry"] = "abort"
    times: Annotated[int, Field(ge=0, le=10)] = 0

    @model_validator(mode="before")
    @classmethod
    def _short_forms(cls, v: Any) -> Any:
        if v == "abort":
            return {"mode": "abort"}
        if isinstance(v, dict) and set(v) == {"retry"}:
            return {"mode": "retry", "times": v["retry"]}
        if isinstance(v, str):
            raise ValueError(f"must be 'abort' or {{retry: N}}, got {v!r}")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        if self.mode == "retry" and self.times < 1:
            raise ValueError(f"retry: must be ≥ 1, got {self.times}")
        return self


class StepSpec(Frozen):
    """One step of the task; in YAML a bare name or ``{name: …, on_failure: …, timeout: …}``."""

    name: StepName
    on_failure: PolicySpec | None = None  #: overrides the task's failure_policy for this step
    timeout: PosFloat = 90.0  #: simulated seconds the step may take

    @model_validator(mode="before")
    @classmethod
    def _bare_name(cls, v: Any) -> Any:
        return {"name": v} if isinstance(v, str) else v


class CartesianSpec(Frozen):
    """Straight-line TCP motions (approach, retreat, lifting the sash, lowering into the holder).

    Each runs on a jerk-limited profile along the line. Defaults are gentle: a filled
    glass vessel and a sash handle are moved at 5 cm/s.
    """

    speed: PosFloat = 0.05  #: m/s
    acceleration: PosFloat = 0.25  #: m/s²
    jerk: PosFloat = 2.5  #: m/s³
    window_opening: PosFloat = 0.25  #: how far the sash is raised (m)
    carry_speed: PosFloat = 0.15  #: m/s while carrying the open vessel between the station and the holder
    carry_acceleration: PosFloat = 0.5  #: m/s²: a free liquid surface tilts atan(0.5 / 9.81) ≈ 2.9°
    carry_jerk: PosFloat = 2.5  #: m/s³
    carry_clearance: PosFloat = 0.10  #: rise over a midpoint when the direct carry line is blocked (m)
    settle: PosFloat = 0.3  #: rest at the end of every line before the next action (s)


class SafetySpec(Frozen):
    """Limits the monitors check every control cycle while a step runs.

    * ``spill_tilt_deg``: the liquid surface's effective tilt (the angle between the vessel axis
      and the apparent gravity g − a, which includes the vessel's acceleration). 200 mL in
      the 250 mL beaker leave 35 mm of freeboard over a 33 mm inner radius, so a flat surface
      reaches the rim at ≈ 46°; 20° leaves room for sloshing (factor ≈ 2) [chosen].
    * ``vessel_tilt_deg``: the glass itself; 10° [chosen].
    * ``glass_force``: contact force on the glass from anything but the fingers. Thin
      borosilicate at a point or edge contact; 40 N [chosen] (the socket floor carries the
      vessel's 3.5 N weight).
    * ``grip_force``: squeeze per finger, 70 N [chosen]; the task's grip (40 N) stays below.
    * ``handle_force``: the largest force the arm may apply to the sash handle (N); the sash
      is designed for ≤ 22.2 N (ADA §309.4), so 35 N means something is stuck.
    * ``tracking_error``: joint tracking error that aborts the step (rad).
    * ``saturation_time``: continuous torque saturation that aborts the step (s).
    """

    spill_tilt_deg: Annotated[float, Field(gt=0, lt=90)] = 20.0  #: degrees
    vessel_tilt_deg: Annotated[float, Field(gt=0, lt=90)] = 10.0  #: degrees
    glass_force: PosFloat = 40.0  #: N
    grip_force: PosFloat = 70.0  #: N per finger
    handle_force: PosFloat = 35.0  #: N
    tracking_error: PosFloat = 0.05  #: rad
    saturation_time: PosFloat = 0.25  #: s
    acceleration_filter: PosFloat = 10.0  #: Hz; low-pass on the vessel's acceleration (a liquid's slosh modes are 3–6 Hz)
    hold_after_abort: Annotated[float, Field(ge=0)] = 1.0  #: s the arm holds position after an abort


class TaskSpec(Frozen):
    """A whole task file."""

    seed: Annotated[int, Field(ge=0)] = 0
    sim: SimSpec = SimSpec()
    scene: SceneSpec
    controller: ControllerSpec = ControllerSpec()
    planning: PlanningConfig = PlanningConfig()
    smoothing: SmoothingConfig = SmoothingConfig()
    cartesian: CartesianSpec = CartesianSpec()
    plant: PlantSpec = PlantSpec(payload_mass=0.0)
    safety: SafetySpec = SafetySpec()
    steps: Annotated[tuple[StepSpec, ...], Field(min_length=1)]
    failure_policy: PolicySpec = PolicySpec()

    @model_validator(mode="after")
    def _steps(self) -> Self:
        names = [s.name for s in self.steps]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"steps: each step may appear once, repeated: {', '.join(dup)}")
        if self.plant.payload_mass > 0:
            raise ValueError(
                "plant.payload_mass: must be 0 in a task (the executive carries the real vessel; "
                "use plant.model_payload_mass for what the controller's model believes)"
            )
        if self.cartesian.window_opening > self.scene.station.sash.travel:
            raise ValueError(
                f"cartesian.window_opening: must be ≤ the sash travel {self.scene.station.sash.travel} m, "
                f"got {self.cartesian.window_opening}"
            )
        return self

    def policy_for(self, step: StepSpec) -> PolicySpec:
        return step.on_failure or self.failure_policy


def load_task(path: str | Path) -> tuple[TaskSpec, str]:
    """Read and validate a task file. Returns ``(spec, sha256 of the file)``.

    Raises:
        SpecError: one line, naming the file and the key path.
    """
    doc, digest = load_yaml(path)
    if not isinstance(doc, dict):
        raise SpecError(str(path), "", f"the top level must be a mapping of sections, got {type(doc).__name__}")
    return validate(TaskSpec, doc, str(path)), digest
