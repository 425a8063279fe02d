"""The base of every spec object, the field types the task sections share, and the validators' error.

Every spec is a :class:`Frozen` pydantic model: strict types (an integer fills a float,
nothing else is coerced), unknown keys rejected, immutable, and every float finite
(``.inf`` and ``.nan`` are rejected with the key path, whatever the field).

Every physical quantity also has a *plausible range*: :func:`span` puts it into the field
(pydantic's ``ge``/``le``/``gt``/``lt``) together with its unit and a one-line reason, so the
same numbers reject a value with its key path (``must be ≤ 30 kg, got 1e+308``) and appear in
the exported JSON Schema (``docs/task.schema.json``) that editors complete task files from.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, NoReturn

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

__all__ = ["Frozen", "FrozenMap", "ReadOnly", "Invalid", "span", "PosFloat", "NonNegFloat", "Coord", "XY", "Yaw",
           "Vec2", "Vec3", "Vec6", "WORLD_HALF_EXTENT", "TWO_PI"]

#: m; every position lies within ±5 m of the world origin: the simulated floor is 12 m × 12 m around it.
WORLD_HALF_EXTENT = 5.0
TWO_PI = 2.0 * math.pi


class Frozen(BaseModel):
    """Base of every spec object: strict types, unknown keys rejected, immutable, finite floats."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class Invalid(ValueError):
    """What a validator found wrong: the key path below the object it validates, and the message.

    The loader joins ``path`` to the object's own key path, so a validator on ``scene``
    raising ``Invalid("holder.xy", "…")`` reads ``scene.holder.xy: …``. ``path`` may be empty
    (the object itself is wrong). ``message`` follows the house form ``what is wrong, got X``.
    """

    def __init__(self, path: str, message: str) -> None:
        super().__init__(f"{path}: {message}" if path else message)
        self.path = path
        self.message = message


def _num(x: float) -> str:
    return f"{x:g}"


def span(lo: float | None, hi: float | None, unit: str, what: str, why: str, *,
         lo_open: bool = False, hi_open: bool = False) -> Any:
    """A field's plausible range, unit and reason, as a pydantic ``Field`` for ``Annotated[float, span(…)]``.

    Args:
        lo, hi: the bounds (``None``: unbounded on that side); inclusive unless ``lo_open``/``hi_open``.
        unit: SI unit as the message and the schema print it (``"m"``, ``"N·m"``, ``""`` for none).
        what: what the quantity is, in a few words.
        why: one line on why the range is what it is.
    """
    lo_s = "" if lo is None else f"{'>' if lo_open else '≥'} {_num(lo)}"
    hi_s = "" if hi is None else f"{'<' if hi_open else '≤'} {_num(hi)}"
    u = f" {unit}" if unit else ""
    rng = (f"{_num(lo)}–{_num(hi)}" if lo is not None and hi is not None and not (lo_open or hi_open)
           else " and ".join(s for s in (lo_s, hi_s) if s))
    desc = f"{what}{f' ({unit})' if unit else ''}; plausible range {rng}{u}: {why}"
    bounds: dict[str, float] = {}
    if lo is not None:
        bounds["gt" if lo_open else "ge"] = lo
    if hi is not None:
        bounds["lt" if hi_open else "le"] = hi
    return Field(description=desc, json_schema_extra={"unit": unit} if unit else None, **bounds)


PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
#: A horizontal world coordinate (m), within the simulated floor.
Coord = Annotated[float, Field(ge=-WORLD_HALF_EXTENT, le=WORLD_HALF_EXTENT)]
XY = tuple[Coord, Coord]
#: An angle about the vertical (rad): one turn either way is every orientation there is.
Yaw = Annotated[float, span(-TWO_PI, TWO_PI, "rad", "rotation about the world z axis",
                            "one turn either way covers every orientation")]
Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Vec6 = tuple[float, float, float, float, float, float]


class FrozenMap(dict):
    """A read-only ``dict``: a spec's mappings (obstacles, …) are as immutable as the spec.

    Reads, iteration, JSON dumping and pickling behave as for a ``dict``; every mutation raises.
    """

    __slots__ = ()

    def _read_only(self, *args: Any, **kwargs: Any) -> NoReturn:
        raise TypeError("a spec's mapping is read-only; build a new spec with model_copy")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = __ior__ = _read_only  # type: ignore[assignment]

    def __reduce__(self) -> tuple[type, tuple[dict]]:
        return (FrozenMap, (dict(self),))


#: A mapping field validated as a dict, then frozen: ``ReadOnly[dict[str, X]]``.
class _ReadOnly:
    def __class_getitem__(cls, item: Any) -> Any:
        return Annotated[item, AfterValidator(FrozenMap)]


ReadOnly = _ReadOnly
