"""The task file's ``variation`` section: how a real lab cell differs from the nominal task, as distributions.

A campaign (:mod:`executive.execution.campaign`) runs many episodes of one task; episode *i* draws
its own concrete scene from this section (:mod:`executive.task.draw`). The section maps key
paths of the task schema — the same paths the loader's errors name — to distributions::

    variation:
      scene.vessel.xy: {normal: {std: 0.003, truncate: [-0.008, 0.008]}, offset: true,
                        why: "placed by hand on a marked spot: ±3 mm (1 σ), never beyond 8 mm"}
      scene.vessel.fill_mass: {uniform: [0.18, 0.30], why: "150–250 mL at 1.2 g/mL"}
      plant.delay_cycles: {choice: {values: [1, 2], weights: [0.8, 0.2]}}
      plant.pulses:                       # pushes at random times within a named step
        - {step: place_in_holder, start: [0.0, 6.0], duration: 0.1, force: [5.0, 15.0]}

A factor (:class:`Factor`) holds exactly one distribution:

* ``uniform: [low, high]``;
* ``normal: {mean, std, truncate: [low, high]}`` (``mean`` defaults to 0);
* ``choice: [v, …]`` or ``choice: {values: [v, …], weights: [w, …]}`` (weights need not sum to 1).

``offset: true`` adds the draw to the nominal value (the map's), ``scale: true`` multiplies it.
A drawn ``scene`` value is the world's alone by default: the episode's concrete task keeps the
map as written and puts the drawn value under ``actual`` (:mod:`executive.task.actual`), so
the robot has to find out by sensing; ``known: true`` writes it into the map as well. Factors
with the same ``group`` draw from one stream, so they move together — the same quantile of
their own ranges (fill mass and fill height: one fill). On a
vector (``scene.vessel.xy``, ``plant.viscous``) ``uniform`` and ``normal`` draw each component
independently, and ``choice`` picks whole vectors; ``scene.vessel.xy[0]`` addresses one
component. Integers (``plant.delay_cycles``) take ``choice`` only; strings and booleans take
``choice`` without offset or scale.

What the loader checks (:func:`check_variation`, run by the task's own validator, so every
problem is one :class:`~executive.errors.SpecError` naming ``variation.<key path>``):

* every key path exists in the task (defaults count) and names a value, not a section; the
  campaign owns ``seed`` and the controller (``--controller``, ``--gains``), so those are refused;
* the distribution suits the value (a number, an integer, a vector of the right length);
* **the support stays valid**: the task is validated again with each factor at each end of
  its support (every value of a choice), the others nominal — a negative mass, a clearance
  ≤ 0 or a vessel pushed into the station wall is refused before anything runs. A normal
  without ``truncate`` can produce any value, and every quantity of a task is bounded
  (``docs/task_schema.md``), so a normal needs ``truncate``;
* a push names one of the task's steps.

Factors interact (a vessel offset and a station yaw together), so the extremes checked one at
a time do not prove every joint draw valid: a campaign draws and validates all its scenes
before its first episode, and a drawn scene that breaks a rule is exit 2 with its key path
and episode (:func:`executive.task.draw.draw_episode`) — never an episode outcome, and never
silently redrawn, because the ranges are meant to describe the cell the lab really has.
"""

from __future__ import annotations

import copy
import re
from typing import Annotated, Any, Self

from pydantic import Field, StringConstraints, model_serializer, model_validator

from executive.errors import SpecError
from executive.task.loader import validate
from executive.task.types import Frozen, FrozenMap, Invalid, ReadOnly, span

__all__ = ["KEY_PATH", "KeyPath", "Value", "parse_path", "NormalSpec", "ChoiceSpec", "Factor", "PushSpec", "VariationSpec",
           "check_variation", "resolve", "support", "MAX_FACTORS", "MAX_PUSHES"]

#: A key path of the task schema: ``scene.vessel.xy``, ``scene.vessel.xy[0]``, ``scene.obstacles.ecms.xyz``.
KEY_PATH = r"^[A-Za-z_][A-Za-z0-9_-]*(?:\.[A-Za-z_][A-Za-z0-9_-]*|\[[0-9]{1,3}\])*$"
_PART = re.compile(r"\.?([A-Za-z_][A-Za-z0-9_-]*)|\[([0-9]{1,3})\]")
MAX_FACTORS, MAX_PUSHES = 64, 20
#: Roots a factor may not vary: the campaign owns the seed and the controller; a variation does not nest.
_OWNED = {"seed": "the campaign derives each episode's seed from its own (--seed)",
          "controller": "the campaign chooses the controller and its gains (--controller, --gains)",
          "variation": "a variation cannot vary itself"}
_BIG = 1e6  #: a bound on every number of the section: far beyond any quantity of a task, so a typo still fails
_Num = Annotated[float, span(-_BIG, _BIG, "", "a value in the units of the key it varies",
                             "every quantity of a task lies well within ±1e6 of its unit")]
_Int = Annotated[int, Field(ge=-1_000_000, le=1_000_000, description="an integer value of the key it varies (a count "
                                                                    "of cycles …); within ±1e6")]
#: A value a key of the task can take and a distribution or the ``actual`` section can give it.
Value = _Value = _Num | _Int | bool | Annotated[str, StringConstraints(max_length=64)] | Annotated[
    tuple[_Num, ...], Field(min_length=1, max_length=6)]
_Why = Annotated[str, Field(max_length=400, description="why the range is what it is (shown in the campaign summary)")]
KeyPath = Annotated[str, StringConstraints(pattern=KEY_PATH, max_length=200)]


def _tuples(x: Any) -> Any:
    """Lists → tuples, recursively: what a before-validator hands on is validated in (strict) Python mode,
    where a tuple field takes only a tuple — the JSON document's lists must be turned into them first."""
    if isinstance(x, list):
        return tuple(_tuples(v) for v in x)
    if isinstance(x, dict):
        return {k: _tuples(v) for k, v in x.items()}
    return x


def parse_path(path: str) -> tuple[str | int, ...]:
    """``"scene.vessel.xy[0]"`` → ``("scene", "vessel", "xy", 0)``."""
    return tuple(m[1] if m[1] else int(m[2]) for m in _PART.finditer(path))


class NormalSpec(Frozen):
    """``normal: {mean, std, truncate: [low, high]}``; drawn by inverse CDF inside ``truncate``."""

    mean: _Num = 0.0
    std: Annotated[float, span(0, _BIG, "", "standard deviation, in the units of the key", "positive",
                               lo_open=True)]
    truncate: tuple[_Num, _Num] | None = Field(None, description="[low, high]: the draw's support (needed: every "
                                                                 "quantity of a task is bounded)")

    @model_validator(mode="after")
    def _bounds(self) -> Self:
        if self.truncate is not None and not self.truncate[0] < self.truncate[1]:
            raise Invalid("truncate", f"must be [low, high] with low < high, got {list(self.truncate)}")
        if self.truncate is not None and not self.truncate[0] <= self.mean <= self.truncate[1]:
            raise Invalid("truncate", f"must contain the mean {self.mean:g}, got {list(self.truncate)}")
        return self


class ChoiceSpec(Frozen):
    """``choice: [v, …]`` or ``choice: {values: [v, …], weights: [w, …]}``."""

    values: Annotated[tuple[_Value, ...], Field(min_length=1, max_length=100, description="the values to pick from")]
    weights: Annotated[tuple[Annotated[float, span(0, _BIG, "", "relative weight of a value",
                                                   "weights are normalised to sum to 1")], ...] | None,
                       Field(description="relative weights (default: equal)")] = None

    @model_validator(mode="before")
    @classmethod
    def _bare_list(cls, v: Any) -> Any:
        return {"values": _tuples(v)} if isinstance(v, (list, tuple)) else v

    @model_validator(mode="after")
    def _weights(self) -> Self:
        if self.weights is not None:
            if len(self.weights) != len(self.values):
                raise Invalid("weights", f"must have one weight per value ({len(self.values)}), got {len(self.weights)}")
            if sum(self.weights) <= 0:
                raise Invalid("weights", f"must not all be 0, got {list(self.weights)}")
        return self

    @model_serializer(mode="wrap")
    def _compact(self, handler: Any) -> Any:
        out = handler(self)
        return out["values"] if self.weights is None else out

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema: Any, handler: Any) -> dict[str, Any]:
        full = handler(core_schema)
        values = handler.resolve_ref_schema(full)["properties"]["values"]
        return {"anyOf": [values, full], "description": "[v, …], or {values: [v, …], weights: [w, …]}"}


class Factor(Frozen):
    """One varied key: exactly one of ``uniform``, ``normal``, ``choice``; ``offset``/``scale`` relative to nominal."""

    uniform: tuple[_Num, _Num] | None = Field(None, description="[low, high]")
    normal: NormalSpec | None = None
    choice: ChoiceSpec | None = None
    offset: bool = Field(False, description="the draw is added to the nominal value")
    scale: bool = Field(False, description="the nominal value is multiplied by the draw")
    group: Annotated[str, StringConstraints(pattern=r"^[A-Za-z0-9_-]{0,32}$")] = Field(
        "", description="factors of one group draw from one stream: the same quantile of their ranges")
    known: bool | None = Field(None, description="scene keys only: true puts the drawn value in the map as well (a "
                                                 "lab that measures it for the robot); by default it is the world's "
                                                 "alone, written under the episode's actual section")
    why: _Why = ""

    @model_validator(mode="after")
    def _one(self) -> Self:
        given = [k for k in ("uniform", "normal", "choice") if getattr(self, k) is not None]
        if len(given) != 1:
            raise Invalid("", f"must give exactly one distribution (uniform, normal or choice), got "
                              f"{', '.join(given) or 'none'}")
        if self.uniform is not None and not self.uniform[0] < self.uniform[1]:
            raise Invalid("uniform", f"must be [low, high] with low < high, got {list(self.uniform)}")
        if self.offset and self.scale:
            raise Invalid("scale", "offset and scale exclude each other, got both")
        return self

    @property
    def kind(self) -> str:
        return "uniform" if self.uniform is not None else "normal" if self.normal is not None else "choice"

    def describe(self) -> str:
        """The distribution in a few words: ``uniform [0.18, 0.3]``, ``+ normal(0, 0.003) in [-0.008, 0.008]``."""
        rel = "+ " if self.offset else "× " if self.scale else ""
        if self.uniform is not None:
            return f"{rel}uniform [{self.uniform[0]:g}, {self.uniform[1]:g}]"
        if self.normal is not None:
            n = self.normal
            cut = f" in [{n.truncate[0]:g}, {n.truncate[1]:g}]" if n.truncate else ""
            return f"{rel}normal({n.mean:g}, {n.std:g}){cut}"
        c = self.choice
        w = f" weights {list(c.weights)}" if c.weights else ""
        return f"{rel}choice {list(c.values)}{w}"

    @model_serializer(mode="wrap")
    def _compact(self, handler: Any) -> Any:
        out = handler(self)
        return {k: v for k, v in out.items() if v is not None and v is not False and v != ""}


_Range = Annotated[float, span(0, 3600, "s", "time after the step's first entry", "within an hour's step")]
_Force = Annotated[float, span(0, 500, "N", "push magnitude", "a person leaning on the arm pushes ≈ 100–300 N")]
_Dur = Annotated[float, span(0, 60, "s", "how long the push lasts", "a brush to a lean", lo_open=True)]
_Az = Annotated[float, span(-360, 360, "°", "push direction about the world z axis", "one turn either way")]


class PushSpec(Frozen):
    """A horizontal push at the TCP at a random time within a named step (``plant.pulses``).

    Each number is fixed (``0.1``) or drawn uniformly (``[0.05, 0.2]``). The drawn push is
    applied while the episode runs, ``start`` seconds after the step's first entry (a step
    never reached gets no push), and the concrete task the episode writes holds it as an
    ordinary ``plant.pulses`` entry at the absolute time it happened — so the replay is exact.
    """

    step: Annotated[str, Field(description="the step it happens in (one of the task's steps)")]
    start: _Range | tuple[_Range, _Range] = Field(description="s after the step's first entry: a value or [low, high]")
    duration: _Dur | tuple[_Dur, _Dur] = Field(0.1, description="s: a value or [low, high]")
    force: _Force | tuple[_Force, _Force] = Field(description="N, magnitude: a value or [low, high]")
    azimuth_deg: tuple[_Az, _Az] = Field((0.0, 360.0), description="direction range in the horizontal plane (°)")
    probability: Annotated[float, span(0, 1, "", "chance that the push happens at all", "a probability")] = 1.0
    why: _Why = ""

    @model_validator(mode="after")
    def _ranges(self) -> Self:
        for key in ("start", "duration", "force", "azimuth_deg"):
            v = getattr(self, key)
            if isinstance(v, tuple) and v[0] > v[1]:
                raise Invalid(key, f"must be [low, high] with low ≤ high, got {list(v)}")
        return self

    @model_serializer(mode="wrap")
    def _compact(self, handler: Any) -> Any:
        out = handler(self)
        return {k: v for k, v in out.items() if not (k == "why" and v == "")}


class VariationSpec(Frozen):
    """The ``variation`` section: ``{key path: factor}``, and pushes under ``plant.pulses`` (module docstring)."""

    factors: Annotated[ReadOnly[dict[KeyPath, Factor]], Field(default_factory=FrozenMap, max_length=MAX_FACTORS)]
    pushes: Annotated[tuple[PushSpec, ...], Field(alias="plant.pulses", max_length=MAX_PUSHES)] = ()

    @model_validator(mode="before")
    @classmethod
    def _flat(cls, v: Any) -> Any:
        if not isinstance(v, dict):
            return v
        rest = {k: _tuples(x) for k, x in v.items() if k != "plant.pulses"}
        return {"factors": rest, "plant.pulses": _tuples(v.get("plant.pulses", ()))}

    @model_serializer(mode="wrap")
    def _flat_out(self, handler: Any) -> Any:
        out = handler(self)
        flat = dict(out["factors"])
        pushes = out.get("plant.pulses", out.get("pushes"))
        if pushes:
            flat["plant.pulses"] = pushes
        return flat

    @property
    def names(self) -> tuple[str, ...]:
        """What varies: the factors' key paths, then ``push[k] in <step>`` for each push."""
        return (*self.factors, *(f"push[{k}] in {p.step}" for k, p in enumerate(self.pushes)))

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema: Any, handler: Any) -> dict[str, Any]:
        full = handler.resolve_ref_schema(handler(core_schema))
        factor = full["properties"]["factors"]
        factor = factor.get("additionalProperties") or next(iter(factor["patternProperties"].values()))
        pushes = full["properties"]["plant.pulses"]
        pushes = {k: v for k, v in pushes.items() if k != "title"}
        return {"type": "object", "maxProperties": MAX_FACTORS + 1, "additionalProperties": False,
                "description": "how a real cell differs from this task: {key path: distribution}; pushes under "
                               "plant.pulses (docs/task_schema.md, executive.task.variation)",
                "properties": {"plant.pulses": pushes},
                "patternProperties": {"^(?!plant\\.pulses$)" + KEY_PATH[1:]: factor}}  # pushes are not a factor


# ----------------------------------------------------------------------------- key paths
def resolve(doc: Any, path: str) -> Any:
    """The value at ``path`` in a task document (``model_dump(mode="json")``).

    Raises:
        Invalid: an unknown key or index, named with the part of the path that exists.
    """
    node, seen = doc, ""
    for part in parse_path(path):
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                n = len(node) if isinstance(node, list) else 0
                raise Invalid("", f"unknown key path: {seen or 'it'} has no item [{part}]"
                                  f"{f' (it has {n})' if n else ' (it is not a list)'}")
            node, seen = node[part], f"{seen}[{part}]"
        else:
            if not isinstance(node, dict) or part not in node:
                keys = f", expected one of: {', '.join(node)}" if isinstance(node, dict) else " (it is a value)"
                raise Invalid("", f"unknown key path: no key {part!r} in {seen or 'the task'}{keys}")
            node, seen = node[part], f"{seen}.{part}" if seen else part
    return node


def _kind(value: Any) -> str:
    if isinstance(value, bool) or isinstance(value, str):
        return "label"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "number"
    if isinstance(value, list) and value and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
        return "vector"
    if isinstance(value, dict):
        return "section"
    return "other"


def _suits(f: Factor, nominal: Any) -> str | None:
    """Why ``f`` cannot vary a value like ``nominal`` (None: it can)."""
    kind = _kind(nominal)
    if kind == "section":
        return f"names a section, not a value; vary one of its keys: {', '.join(nominal)}"
    if kind == "other":
        return f"has no value a distribution can vary, got {nominal!r}"
    if kind in ("label", "integer") and f.kind != "choice":
        return f"is {'an integer' if kind == 'integer' else 'a label'}: it takes choice, got {f.kind}"
    if kind == "label" and (f.offset or f.scale):
        return "is a label: offset and scale need a number"
    if f.choice is not None:
        for v in f.choice.values:
            if kind == "vector" and not (isinstance(v, tuple) and len(v) == len(nominal)):
                return f"is a vector of {len(nominal)}: each choice must be {len(nominal)} numbers, got {v!r}"
            if kind == "integer" and (isinstance(v, bool) or not isinstance(v, int)):
                return f"is an integer: each choice must be an integer, got {v!r}"
            if kind == "number" and (isinstance(v, (bool, str, tuple))):
                return f"is a number: each choice must be a number, got {v!r}"
            if kind == "label" and type(v) is not type(nominal):
                return f"is a {type(nominal).__name__}: each choice must be one too, got {v!r}"
    return None


def support(f: Factor) -> tuple[Any, ...] | None:
    """The draws at the ends of ``f``'s support (every value of a choice); None: unbounded (an untruncated normal)."""
    if f.uniform is not None:
        return f.uniform
    if f.normal is not None:
        return f.normal.truncate
    return f.choice.values


def apply(f: Factor, nominal: Any, draw: Any) -> Any:
    """The value a draw gives: the draw itself, or nominal + draw / nominal × draw (componentwise on vectors)."""
    if not (f.offset or f.scale):
        return list(draw) if isinstance(draw, tuple) else draw
    op = (lambda a, b: a + b) if f.offset else (lambda a, b: a * b)
    if isinstance(nominal, list):
        d = list(draw) if isinstance(draw, (list, tuple)) else [draw] * len(nominal)
        return [op(a, b) for a, b in zip(nominal, d)]
    return op(nominal, draw)


def set_path(doc: Any, path: str, value: Any) -> None:
    """Write ``value`` at ``path`` in a task document (the path exists: :func:`resolve` first)."""
    parts = parse_path(path)
    node = doc
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]] = value


def _extremes(f: Factor, nominal: Any) -> list[Any]:
    """The values to validate: each end of the support (on vectors: every corner up to 3 components, else both
    all-low and all-high), relative factors applied."""
    ends = support(f)
    if f.choice is not None or not isinstance(nominal, list):
        return [apply(f, nominal, e) for e in ends]
    n = len(nominal)
    corners = [[ends[(k >> j) & 1] for j in range(n)] for k in range(2**n)] if n <= 3 else [[ends[0]] * n, [ends[1]] * n]
    return [apply(f, nominal, c) for c in corners]


def check_variation(task: Any) -> None:
    """Validate ``task.variation`` against ``task`` itself (module docstring); raises :class:`Invalid`."""
    var: VariationSpec = task.variation
    doc = task.model_dump(mode="json")
    doc.pop("variation", None)
    steps = list(task.labels)
    for k, push in enumerate(var.pushes):
        if push.step not in steps:
            raise Invalid(f"variation.plant.pulses[{k}].step", f"must be one of the task's steps "
                                                              f"({', '.join(steps)}), got {push.step!r}")
    groups: dict[str, tuple[str, str]] = {}
    for path, f in var.factors.items():
        where = f"variation.{path}"
        if f.group:
            first = groups.setdefault(f.group, (path, f.kind))
            if first[1] != f.kind:
                raise Invalid(f"{where}.group", f"the factors of group {f.group!r} must share one kind of "
                                                f"distribution: {first[0]} is {first[1]}, got {f.kind}")
        root = parse_path(path)[0]
        if root in _OWNED:
            raise Invalid(where, f"cannot be varied: {_OWNED[root]}")
        try:
            nominal = resolve(doc, path)
        except Invalid as exc:
            raise Invalid(where, exc.message) from None
        if (why := _suits(f, nominal)) is not None:
            raise Invalid(where, f"{path} {why}")
        if f.known is not None and root != "scene":
            raise Invalid(f"{where}.known", f"only a scene key has a map value the robot may or may not know; "
                                            f"{root} is {'the world' + chr(39) + 's alone' if root == 'plant' else 'the robot' + chr(39) + 's own setting'}, got known: {str(f.known).lower()}")
        if f.group and isinstance(nominal, list) and f.choice is None:
            raise Invalid(f"{where}.group", f"{path} is a vector: a group moves scalars together, vary its "
                                            "components ([0], [1] …) instead")
        if support(f) is None:
            raise Invalid(f"{where}.normal.truncate", f"is needed: a normal without truncate can produce any value, "
                                                      f"and {path} is bounded (docs/task_schema.md)")
        for value in _extremes(f, nominal):
            trial = copy.deepcopy(doc)
            set_path(trial, path, value)
            try:
                validate(type(task), trial, task.source)
            except SpecError as exc:
                raise Invalid(where, f"{f.describe()} can give {path} = {_fmt(value)}, which the task rejects: "
                                     f"{exc.path + ': ' if exc.path else ''}{exc.message}") from None


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return repr(value)
