"""The base of every spec object and the field types the task sections share.

Every spec is a :class:`Frozen` pydantic model: strict types (an integer fills a float,
nothing else is coerced), unknown keys rejected, immutable, and every float finite
(``.inf`` and ``.nan`` are rejected with the key path, whatever the field).
"""

from __future__ import annotations

from typing import Annotated, Any, NoReturn

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

__all__ = ["Frozen", "FrozenMap", "ReadOnly", "PosFloat", "NonNegFloat", "Vec2", "Vec3", "Vec6"]


class Frozen(BaseModel):
    """Base of every spec object: strict types, unknown keys rejected, immutable, finite floats."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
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
