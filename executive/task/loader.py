"""Strict task-file loading: YAML → a plain document → validated, frozen specification objects.

A task file is read by :mod:`executive.task.reader` (bounded YAML 1.2: size, aliases,
nesting and keys limited; ``on/off/yes/no`` stay strings, ``1e-4`` is a float), then
validated by pydantic models that forbid unknown keys, take no coercions (``strict``), reject
non-finite floats and are frozen. Any error becomes one :class:`~executive.errors.SpecError`
whose message names the file and the key path::

    tasks/bad.yaml: scene.holder.clearance: must be > 0 m, got -0.002
"""

from __future__ import annotations

import json
import types
import typing
from functools import lru_cache
from typing import Any, TypeVar


from pydantic import BaseModel, TypeAdapter, ValidationError

from executive.errors import SpecError
from executive.task.reader import format_loc, load_yaml

__all__ = ["load_yaml", "validate", "format_loc"]

M = TypeVar("M", bound=BaseModel)


_UNION_TAGS = frozenset({"mbsmc", "nmbsmc", "pid", "unknown"})


@lru_cache(maxsize=16)
def _adapter(tp: Any) -> TypeAdapter:
    return TypeAdapter(tp)

def _keys_at(root: Any, loc: tuple[Any, ...]) -> list[str] | None:
    """The keys a section accepts: the fields of the model at ``loc`` under ``root`` (None if unknown)."""
    tp = root
    for part in loc:
        if part in _UNION_TAGS and _is_tagged_union(tp):
            tp = _unwrap(tp, part)  # the tag in the path selects the union's member
            continue
        tp = _unwrap(tp, None)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            field = tp.model_fields.get(part) if isinstance(part, str) else None
            if field is None:
                return None
            tp = field.annotation
        elif typing.get_origin(tp) in (dict, typing.get_origin(typing.Mapping)) and isinstance(part, str):
            tp = typing.get_args(tp)[1]
        elif typing.get_origin(tp) in (tuple, list) and isinstance(part, int):
            args = typing.get_args(tp)
            tp = args[0] if len(args) == 2 and args[1] is Ellipsis or len(args) == 1 else args[min(part, len(args) - 1)]
        else:
            return None
    tp = _unwrap(tp, None)
    return list(tp.model_fields) if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _is_tagged_union(tp: Any) -> bool:
    while typing.get_origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    return typing.get_origin(tp) in (typing.Union, types.UnionType) and any(
        typing.get_origin(m) is typing.Annotated and hasattr(m.__metadata__[0], "tag") for m in typing.get_args(tp))


def _unwrap(tp: Any, part: Any) -> Any:
    """Strip Annotated and unions (a tagged union by its tag ``part``, else the first model in it)."""
    while True:
        origin = typing.get_origin(tp)
        if origin is typing.Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (typing.Union, types.UnionType):
            members = typing.get_args(tp)
            tagged = {m.__metadata__[0].tag: typing.get_args(m)[0] for m in members
                      if typing.get_origin(m) is typing.Annotated and hasattr(m.__metadata__[0], "tag")}
            if tagged:
                return tagged.get(part, next(iter(tagged.values())))
            models = [m for m in members if isinstance(m, type) and issubclass(m, BaseModel)]
            tp = models[0] if models else members[0]
        else:
            return tp


def _format_error(err: dict[str, Any], root: Any = None) -> tuple[str, str]:
    """One pydantic error → (key path, human message)."""
    raw = err["loc"]
    # a tagged union (the controller section) puts its tag in the path: controller.mbsmc.gains → controller.gains
    loc = tuple(p for i, p in enumerate(raw) if p not in ("function-after",)
                and not (i > 0 and raw[i - 1] == "controller" and isinstance(p, str) and p in _UNION_TAGS))
    kind, msg, value = err["type"], err["msg"], err.get("input")
    path = format_loc(loc)
    if kind == "extra_forbidden":
        keys = _keys_at(root, tuple(p for p in raw if p != "function-after")[:-1]) if root is not None else None
        return path, "unknown key" + (f", expected one of: {', '.join(keys)}" if keys else "")
    if kind == "controller_name":  # the controller union's tag is not a registered law
        name = value.get("name") if isinstance(value, dict) else value
        return format_loc((*loc, "name")), f"{msg.removeprefix('name: ')}, got {name!r}"
    if kind == "missing":
        return path, "required key is missing"
    if kind == "greater_than":
        return path, f"must be > {err['ctx']['gt']}, got {value!r}"
    if kind == "greater_than_equal":
        return path, f"must be ≥ {err['ctx']['ge']}, got {value!r}"
    if kind == "less_than_equal":
        return path, f"must be ≤ {err['ctx']['le']}, got {value!r}"
    if kind == "less_than":
        return path, f"must be < {err['ctx']['lt']}, got {value!r}"
    if kind == "value_error":
        # our validators write "key: message" — fold the key into the path
        text = msg.removeprefix("Value error, ")
        if ": " in text:
            sub, text = text.split(": ", 1)
            path = f"{path}.{sub}" if path else sub
        return path, text
    if kind.endswith("_type") or kind in ("tuple_type", "list_type", "dict_type", "model_type"):
        return path, f"{msg.lower().rstrip('.')}, got {type(value).__name__} {value!r}"
    return path, f"{msg.rstrip('.')}, got {value!r}"


def validate(model: Any, doc: Any, source: str) -> Any:
    """Validate a parsed document against ``model``; the first error becomes a SpecError.

    Validation runs in pydantic's strict JSON mode: a YAML list fills a tuple, an integer
    fills a float (``1`` for ``1.0``), and nothing else is coerced (``"1.5"`` is not a float,
    ``off`` is not a bool).
    """
    try:
        text = json.dumps(doc, allow_nan=True)
    except (TypeError, ValueError) as exc:
        raise SpecError(source, "", f"unsupported YAML value ({exc})") from None
    try:
        if isinstance(model, type) and issubclass(model, BaseModel):
            return model.model_validate_json(text, strict=True)
        return _adapter(model).validate_json(text, strict=True)  # a union section (``controller``)
    except ValidationError as exc:
        path, message = _format_error(exc.errors()[0], model)
        raise SpecError(source, path, message) from None
