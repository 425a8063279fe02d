"""A task file, whole: every section validated strictly into one frozen :class:`TaskSpec`.

Sections (schema: ``docs/task_schema.md``): ``seed``, ``sim``, ``scene``, ``controller``,
``planning``, ``smoothing``, ``cartesian``, ``placement``, ``perception``, ``plant``, ``safety``,
``steps``, ``failure_policy``, the optional ``actual`` (what the world holds that the map —
``scene`` as written — does not: :mod:`executive.task.actual`) and the optional ``variation``
(what a campaign varies: :mod:`executive.task.variation`). Every section but ``scene`` and
``steps`` has documented defaults; a key that is not in the schema is an error, never ignored.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, Self

from pydantic import Field, PrivateAttr, model_validator

from executive.errors import SpecError
from executive.task.actual import MAX_ACTUAL, check_actual, world_document
from executive.task.control import MBSMCSpec, ControllerSpec, PlantSpec, controller_spec
from executive.task.layout import check_task
from executive.task.loader import load_yaml, validate
from executive.task.motion import CartesianSpec, PlacementSpec, PlanningConfig, SmoothingConfig
from executive.task.perception import PerceptionSpec
from executive.task.scene import DOCK_PATTERN, START_DOCK, DockName, SceneSpec, SimSpec
from executive.task.types import Frozen, FrozenMap, Invalid, ReadOnly, span
from executive.task.variation import KeyPath, Value, VariationSpec, check_variation

__all__ = ["STEP_NAMES", "DRIVE", "PICK", "PLACE", "StepName", "PolicySpec", "StepSpec", "SafetySpec", "TaskSpec", "load_task"]

#: The steps an executive knows, in the paper's loop order: the one list of step names.
STEP_NAMES: tuple[str, ...] = ("open_window", "grasp_vessel", "place_in_holder", "return_vessel", "close_window")
#: The parametrised steps, which a task may repeat: the base's ``{drive: {to: <dock>}}``, and the vessel's
#: ``{pick: {from: station | holder}}`` and ``{place: {into: holder | station}}`` (the paper's grasp_vessel is
#: pick from the station, place_in_holder place into the holder, return_vessel pick from the holder and place into
#: the station, in one step).
DRIVE, PICK, PLACE = "drive", "pick", "place"
_PARAMETRISED = {DRIVE: ("to", "to"), PICK: ("from", "at"), PLACE: ("into", "at")}  #: YAML key, field
StepName = Literal[(*STEP_NAMES, DRIVE, PICK, PLACE)]  # type: ignore[valid-type]  # a Literal of the tuple's strings
MAX_STEPS = 64  #: a recipe's steps; the paper's loop has five, a day's workflow a few dozen


class PolicySpec(Frozen):
    """What a failure does: ``abort`` (stop, hold under control, keep the vessel) or ``retry: N``.

    In YAML: ``abort`` or ``{retry: 2}``.
    """

    mode: Literal["abort", "retry"] = Field("abort", description="abort: stop and hold; retry: run the step again")
    times: Annotated[int, Field(ge=0, le=10, description="retries after the first attempt (retry only); 1–10: "
                                                         "each retry replans from where the last one stopped")] = 0

    @model_validator(mode="before")
    @classmethod
    def _short_forms(cls, v: Any) -> Any:
        if isinstance(v, str) and v == "abort":
            return {"mode": "abort"}
        if isinstance(v, dict) and set(v) == {"retry"}:
            n = v["retry"]
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10:
                raise Invalid("retry", f"must be an integer from 1 to 10, got {n!r}")
            return {"mode": "retry", "times": n}
        if isinstance(v, str):
            raise Invalid("", f"must be 'abort' or {{retry: N}}, got {v!r}")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        if self.mode == "retry" and self.times < 1:
            raise Invalid("retry", f"must be ≥ 1, got {self.times}")
        return self

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema: Any, handler: Any) -> dict[str, Any]:
        full = handler(core_schema)
        return {"anyOf": [{"const": "abort"},
                          {"type": "object", "properties": {"retry": {"type": "integer", "minimum": 1, "maximum": 10,
                                                      "description": "run a failed step again up to N more times"}},
                           "required": ["retry"], "additionalProperties": False}, full],
                "description": "abort, or {retry: N} (1 ≤ N ≤ 10)"}


class StepSpec(Frozen):
    """One step of the task; in YAML a bare name, ``{name: …, on_failure: …, timeout: …}``, or a drive:
    ``{drive: {to: <dock>}}`` (with ``on_failure`` and ``timeout`` beside ``to`` if wanted)."""

    name: StepName = Field(description=f"the step: one of {', '.join((*STEP_NAMES, DRIVE))}")
    to: DockName | None = Field(None, description="drive only: the dock to drive to (a name in scene.docks, or "
                                                  "'start')")
    at: Literal["station", "holder"] | None = Field(None, description="pick and place only: the fixture the vessel "
                                                                      "is taken from (pick) or put into (place)")
    on_failure: PolicySpec | None = Field(None, description="overrides the task's failure_policy for this step")
    timeout: Annotated[float, span(0, 3600, "s", "simulated time the step may take",
                                   "a step takes 5–40 s; an hour is surely a mistake", lo_open=True)] = 90.0
    _label: str = PrivateAttr(default="")

    @model_validator(mode="before")
    @classmethod
    def _bare_name(cls, v: Any) -> Any:
        if isinstance(v, str):
            return {"name": v}
        kind = next((k for k in _PARAMETRISED if isinstance(v, dict) and k in v), None)
        if kind is None:
            return v
        key, field = _PARAMETRISED[kind]
        if len(v) != 1:
            extra = sorted(str(k) for k in v if k != kind)
            raise Invalid(extra[0], f"a {kind} step is {{{kind}: {{{key}: …}}}} alone, got keys {sorted(map(str, v))}")
        body = v[kind]
        if isinstance(body, str):
            return {"name": kind, field: body}
        if not isinstance(body, dict):
            raise Invalid(kind, f"must be {{{key}: …}}, got {str(body)[:80]!r}")
        extra = [k for k in body if k not in (key, "on_failure", "timeout")]
        if extra:
            raise Invalid(f"{kind}.{str(extra[0])[:64]}", f"unknown key, expected one of: {key}, on_failure, timeout")
        out = {"name": kind, **{k: b for k, b in body.items() if k != key}}
        if key in body:
            out[field] = body[key]
        return out

    @model_validator(mode="after")
    def _to(self) -> Self:
        if self.name == DRIVE and self.to is None:
            raise Invalid("to", "a drive needs the dock it goes to: {drive: {to: <dock>}}")
        if self.name != DRIVE and self.to is not None:
            raise Invalid("to", f"only a drive goes somewhere; {self.name} works where the robot stands, got "
                                f"{self.to!r}")
        if self.name in (PICK, PLACE) and self.at is None:
            key = _PARAMETRISED[self.name][0]
            raise Invalid(key, f"a {self.name} needs the fixture: {{{self.name}: {{{key}: station | holder}}}}")
        if self.name not in (PICK, PLACE) and self.at is not None:
            raise Invalid("at", f"only a pick or a place names a fixture; {self.name} has its own, got {self.at!r}")
        return self

    @property
    def fixtures(self) -> tuple[str, ...]:
        """The fixtures the step works at (``station``, ``holder``): where it looks before it works."""
        if self.at is not None:
            return (self.at,)
        return {"open_window": ("station",), "close_window": ("station",), "grasp_vessel": ("station",),
                "place_in_holder": ("holder",), "return_vessel": ("holder", "station")}.get(self.name, ())

    @property
    def label(self) -> str:
        """The step instance's name in the machine and the report: the step's name; ``drive[<dock>]``,
        ``pick[<fixture>]``, ``place[<fixture>]`` for the parametrised ones (``drive[<dock>]#2`` the second
        time the same)."""
        arg = self.to if self.to is not None else self.at
        return self._label or (self.name if arg is None else f"{self.name}[{arg}]")

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema: Any, handler: Any) -> dict[str, Any]:
        full = handler(core_schema)
        props = full.get("properties", {})
        rest = {k: props[k] for k in ("on_failure", "timeout") if k in props}
        params = {
            DRIVE: {"type": "string", "pattern": DOCK_PATTERN,
                    "description": "the dock to drive to (a name in scene.docks, or 'start')"},
            PICK: {"enum": ["station", "holder"], "description": "the fixture the vessel is taken from"},
            PLACE: {"enum": ["holder", "station"], "description": "the fixture the vessel is put into"},
        }
        forms = []
        for kind, arg in params.items():
            key = _PARAMETRISED[kind][0]
            body = {"type": "object", "additionalProperties": False, "required": [key],
                    "properties": {key: arg, **rest}}
            forms.append({"type": "object", "properties": {kind: {"anyOf": [arg, body]}}, "required": [kind],
                          "additionalProperties": False})
        return {"anyOf": [{"enum": list(STEP_NAMES)}, *forms, full],
                "description": "a step name; {drive: {to: <dock>}}, {pick: {from: <fixture>}}, "
                               "{place: {into: <fixture>}}; or {name, to, at, on_failure, timeout}"}


class SafetySpec(Frozen):
    """Limits the monitors check every control cycle while a step runs.

    * The spill itself is not a limit to set: the liquid spills when its slosh wave reaches the
      rim (:class:`~executive.evaluation.slosh.SloshModel`: the first slosh mode driven by the
      vessel's acceleration and tilt, against the freeboard, rim height minus fill height).
    * ``spill_tilt_deg`` (optional, off by default): an operating limit on the surface's
      quasi-static tilt (the angle between the vessel axis and the apparent gravity g − a,
      low-passed at the slosh mode), for a lab that wants the liquid kept off the walls; 200 mL
      in the beaker reach the rim only at a steady ≈ 44°.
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

    spill_tilt_deg: Annotated[float | None, span(0, 90, "°", "an operating limit on the liquid surface's quasi-static "
                                                 "tilt, besides the spill itself (the wave at the rim); unset: none",
                                                 "beyond 90° the vessel is upside down", lo_open=True,
                                                 hi_open=True)] = None
    vessel_tilt_deg: Annotated[float, span(0, 90, "°", "the glass's tilt limit",
                                           "beyond 90° the vessel is on its side", lo_open=True, hi_open=True)] = 10.0
    glass_force: Annotated[float, span(0, 500, "N", "contact force on the glass from anything but the fingers",
                                       "thin borosilicate breaks far below 500 N", lo_open=True)] = 40.0
    grip_force: Annotated[float, span(0, 500, "N", "squeeze per finger that aborts",
                                      "the Hand-E squeezes at most 185 N", lo_open=True)] = 70.0
    handle_force: Annotated[float, span(0, 500, "N", "largest force the arm may apply to the sash handle",
                                        "a sash is designed for ≤ 22.2 N (ADA §309.4); 500 N would break one",
                                        lo_open=True)] = 35.0
    tracking_error: Annotated[float, span(0, math.pi, "rad", "joint tracking error that aborts the step",
                                          "half a turn is no longer tracking", lo_open=True)] = 0.05
    saturation_time: Annotated[float, span(0, 10, "s", "continuous torque saturation that aborts the step",
                                           "a saturated arm is out of control within seconds", lo_open=True)] = 0.25
    acceleration_filter: Annotated[float | None, span(0, 500, "Hz", "low-pass on the vessel's acceleration before "
                                                      "the liquid-surface tilt; unset: the vessel's first slosh "
                                                      "mode (3–4 Hz for 200 mL in the default beaker)",
                                                      "a free surface follows the apparent gravity no faster "
                                                      "than its slosh mode; 500 Hz is 1 kHz's Nyquist",
                                                      lo_open=True)] = None
    hold_after_abort: Annotated[float, span(0, 60, "s", "the arm holds position after an abort",
                                            "0 to a minute")] = 1.0


class TaskSpec(Frozen):
    """A whole task file."""

    seed: Annotated[int, Field(ge=0, lt=2**64, description="the one seed every random stream is spawned from; "
                                                          "0 ≤ seed < 2⁶⁴ (an unsigned 64-bit integer)")] = 0
    sim: SimSpec = SimSpec()
    scene: SceneSpec
    controller: ControllerSpec = MBSMCSpec()
    planning: PlanningConfig = PlanningConfig()
    smoothing: SmoothingConfig = SmoothingConfig()
    cartesian: CartesianSpec = CartesianSpec()
    placement: PlacementSpec = PlacementSpec()
    perception: PerceptionSpec = PerceptionSpec()
    plant: PlantSpec = PlantSpec(payload_mass=0.0)
    safety: SafetySpec = SafetySpec()
    steps: Annotated[tuple[StepSpec, ...], Field(min_length=1, max_length=MAX_STEPS,
                                                 description="the steps to run, in order; each at most once but "
                                                             "drive, which may repeat")]
    failure_policy: PolicySpec = PolicySpec()
    actual: Annotated[ReadOnly[dict[KeyPath, Value]],
                      Field(default_factory=FrozenMap, max_length=MAX_ACTUAL,
                            description="what the world holds that the map does not: {scene key path: the world's "
                                        "value} (executive.task.actual); the robot knows only the map and what it "
                                        "senses")]
    variation: VariationSpec | None = Field(None, description="what a campaign varies from episode to episode: "
                                                               "{key path: distribution} (executive.task.variation)")

    @model_validator(mode="after")
    def _steps(self) -> Self:
        names = [s.name for s in self.steps]
        dup = sorted({n for n in names if names.count(n) > 1 and n not in _PARAMETRISED})
        if dup:
            raise Invalid("steps", f"each step may appear once, repeated: {', '.join(dup)}, got {names} (only a "
                                  f"drive may repeat)")
        seen: dict[str, int] = {}
        for i, st in enumerate(self.steps):
            if st.to is not None and st.to != START_DOCK and st.to not in self.scene.docks:
                known = ", ".join([START_DOCK, *self.scene.docks])
                raise Invalid(f"steps[{i}].drive.to", f"must name a dock of scene.docks or '{START_DOCK}' "
                                                      f"({known}), got {st.to!r}")
            if st.name in _PARAMETRISED:
                st._label = ""
                base = st.label
                seen[base] = seen.get(base, 0) + 1
                st._label = base if seen[base] == 1 else f"{base}#{seen[base]}"
        if self.plant.payload_mass > 0:
            raise Invalid("plant.payload_mass",
                          "must be 0 in a task (the executive carries the real vessel; use plant.model_payload_mass "
                          f"for what the controller's model believes), got {self.plant.payload_mass}")
        check_task(self)  # step order, sash openings, the handle within reach
        if self.actual:
            check_actual(self)  # scene key paths only, and the world they make is a valid cell
        if self.variation is not None:
            check_variation(self)  # key paths, distributions, each factor's support validated at its ends
        return self

    _source: str = PrivateAttr(default="<memory>")
    _sha256: str = PrivateAttr(default="")
    _world: "TaskSpec | None" = PrivateAttr(default=None)

    def world(self) -> "TaskSpec":
        """The task as the world holds it: ``actual`` applied (a task without one is its own world).

        Only the simulator and the judges build from it; the robot's map is ``self.scene``.
        """
        if not self.actual:
            return self
        if self._world is None:
            doc = world_document(self.model_dump(mode="json"), dict(self.actual))
            world = validate(TaskSpec, doc, self.source)
            world._source = self._source
            self._world = world
        return self._world

    @property
    def labels(self) -> tuple[str, ...]:
        """The step instances' names, in order (:attr:`StepSpec.label`)."""
        return tuple(s.label for s in self.steps)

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
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
            raise ValueError(f"seed: must be an integer ≥ 0 and < 2^64, got {seed!r}")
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

    def without_localisation(self) -> "TaskSpec":
        """The same task with ``perception.localise`` off: the robot trusts the map (``--no-localise``)."""
        if not self.perception.localise:
            return self
        return self._derived(perception=self.perception.model_copy(update={"localise": False}))

    def without_variation(self) -> "TaskSpec":
        """The nominal task: the same without its ``variation`` section (a run ignores that section anyway)."""
        return self if self.variation is None else self._derived(variation=None)

    def _derived(self, **update: Any) -> "TaskSpec":
        out = self.model_copy(update=update)
        out._sha256 = ""  # no longer the file's bytes
        out._world = None  # built again from the new task when asked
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
