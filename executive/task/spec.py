"""A task file, whole: every section validated strictly into one frozen :class:`TaskSpec`.

Sections (schema: ``docs/task_schema.md``): ``seed``, ``sim``, ``scene``, ``controller``,
``planning``, ``smoothing``, ``cartesian``, ``plant``, ``safety``, ``steps``,
``failure_policy``. Every section but ``scene`` and ``steps`` has documented defaults;
a key that is not in the schema is an error, never ignored.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, Self

from pydantic import Field, PrivateAttr, model_validator

from executive.errors import SpecError
from executive.task.control import MBSMCSpec, ControllerSpec, PlantSpec, controller_spec
from executive.task.loader import load_yaml, validate
from executive.task.motion import CartesianSpec, PlanningConfig, SmoothingConfig
from executive.task.scene import SceneSpec, SimSpec
from executive.task.types import Frozen, PosFloat

__all__ = ["STEP_NAMES", "StepName", "PolicySpec", "StepSpec", "SafetySpec", "TaskSpec", "load_task"]

#: The steps an executive knows, in the paper's loop order: the one list of step names.
STEP_NAMES: tuple[str, ...] = ("open_window", "grasp_vessel", "place_in_holder", "return_vessel", "close_window")
StepName = Literal[STEP_NAMES]  # type: ignore[valid-type]  # a Literal of the tuple's strings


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
    controller: ControllerSpec = MBSMCSpec()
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

    _source: str = PrivateAttr(default="<memory>")
    _sha256: str = PrivateAttr(default="")

    def policy_for(self, step: StepSpec) -> PolicySpec:
        """The failure policy of ``step``: its own ``on_failure``, else the task's."""
        return step.on_failure or self.failure_policy

    @property
    def source(self) -> str:
        """The file this task was loaded from (``<memory>`` for one built in code)."""
        return self._source

    @property
    def sha256(self) -> str:
        """SHA-256 of the file's bytes as loaded, or of the canonical JSON of a task built in code."""
        return self._sha256 or hashlib.sha256(self.model_dump_json().encode()).hexdigest()

    def with_controller(self, name: str) -> "TaskSpec":
        """The same task run by law ``name``: the task's own gains if it names that law, else the law's defaults."""
        if name == self.controller.name:
            return self
        return self._derived(controller=controller_spec(name))

    def with_seed(self, seed: int) -> "TaskSpec":
        """The same task with another seed (every random stream is spawned from it)."""
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed: must be an integer ≥ 0, got {seed!r}")
        return self if seed == self.seed else self._derived(seed=seed)

    def updated(self, changes: Mapping[str, Any]) -> "TaskSpec":
        """A new task with ``changes`` applied and the whole task validated again.

        Args:
            changes: ``{key path: value}`` in the task file's terms, e.g.
                ``{"scene.vessel.xy": [0.9, 0.12], "steps": ["open_window"]}``; a path's parents
                must exist (sections with defaults count) and values are plain YAML/JSON values.

        Raises:
            SpecError: a path that is not in the schema, or a value it rejects (with the key path).
        """
        doc = self.model_dump(mode="json")
        for path, value in changes.items():
            node, keys = doc, path.split(".")
            for k in keys[:-1]:
                if not isinstance(node.get(k), dict):
                    raise SpecError(self.source, path, f"no section {k!r} to change")
                node = node[k]
            node[keys[-1]] = value
        out = validate(TaskSpec, doc, self.source)
        out._source = self._source
        return out

    def _derived(self, **update: Any) -> "TaskSpec":
        out = self.model_copy(update=update)
        out._sha256 = ""  # no longer the file's bytes
        return out


def load_task(path: str | Path) -> TaskSpec:
    """Read and validate a task file; the spec remembers its :attr:`~TaskSpec.source` and :attr:`~TaskSpec.sha256`.

    Raises:
        SpecError: one line, naming the file and the key path.
    """
    doc, digest = load_yaml(path)
    if not isinstance(doc, dict):
        raise SpecError(str(path), "", f"the top level must be a mapping of sections, got {type(doc).__name__}")
    task = validate(TaskSpec, doc, str(path))
    task._source, task._sha256 = str(path), digest
    return task
