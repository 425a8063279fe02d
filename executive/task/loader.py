"""Strict task-file loading: YAML → a plain document → validated, frozen specification objects.

A task file is read by :mod:`executive.task.reader` (bounded YAML 1.2: size, aliases,
nesting and keys limited; ``on/off/yes/no`` stay strings, ``1e-4`` is a float), then
validated by pydantic models that forbid unknown keys, take no coercions (``strict``), reject
non-finite floats and values outside each quantity's plausible range, and are frozen. Any
error becomes one :class:`~executive.errors.SpecError` whose message names the file, the key
path, what is wrong and what was found::

    tasks/bad.yaml: scene.holder.clearance: must be ≥ 0.0005 m, got -0.002

The path is the document's own: pydantic's internal labels (a union member such as
``constrained-float``, a tagged union's tag, a validator wrapper) are dropped by walking the
document along the error's location. Of a union's alternatives the informative one is kept
(a number out of range rather than "not a list"); if every alternative is a type mismatch
they are joined (``must be a number or a list, got string 'x'``).
"""

from __future__ import annotations

import json
import types
import typing
from typing import Any, TypeVar

from pydantic import BaseModel, TypeAdapter, ValidationError
from pydantic.fields import FieldInfo

from executive.errors import SpecError
from executive.task.reader import MAX_DEPTH, MAX_NODES, _short, format_loc, load_yaml
from executive.task.types import Invalid

__all__ = ["load_yaml", "validate", "format_loc"]

M = TypeVar("M", bound=BaseModel)

_TYPE_NAMES = {str: "string", int: "integer", float: "number", bool: "boolean", list: "list", dict: "mapping",
               type(None): "null"}
_EXPECTED = {"float_type": "a number", "int_type": "an integer", "tuple_type": "a list", "list_type": "a list",
             "dict_type": "a mapping", "model_type": "a mapping", "model_attributes_type": "a mapping",
             "string_type": "a string", "bool_type": "true or false", "none_required": "null",
             "int_from_float": "an integer", "literal_error": None}
_ADAPTERS: dict[int, TypeAdapter] = {}


def _adapter(tp: Any) -> TypeAdapter:
    key = id(tp)
    if key not in _ADAPTERS:
        _ADAPTERS[key] = TypeAdapter(tp)
    return _ADAPTERS[key]


def _got(value: Any) -> str:
    """The found value as messages show it: its YAML type and a short repr (``string '9.81'``, ``null``)."""
    if value is None:
        return "null"
    return f"{_TYPE_NAMES.get(type(value), type(value).__name__)} {_short(value)}"


# ----------------------------------------------------------------------------- the document's shape
def _check_shape(doc: Any, source: str) -> None:
    """Plain YAML values only, at most MAX_DEPTH levels and MAX_NODES nodes (no recursion: a loop and a stack)."""
    stack: list[tuple[Any, tuple[Any, ...]]] = [(doc, ())]
    nodes = 0
    while stack:
        node, loc = stack.pop()
        nodes += 1
        if nodes > MAX_NODES:
            raise SpecError(source, "", f"more than {MAX_NODES} nodes in the document")
        if isinstance(node, dict):
            if len(loc) >= MAX_DEPTH:
                raise SpecError(source, format_loc(loc), f"nesting deeper than {MAX_DEPTH} levels, got a mapping at "
                                                         f"level {len(loc) + 1}")
            for k, v in node.items():
                if not isinstance(k, str):
                    raise SpecError(source, format_loc(loc), f"mapping keys must be strings, got {_got(k)}")
                stack.append((v, (*loc, k)))
        elif isinstance(node, (list, tuple)):
            if len(loc) >= MAX_DEPTH:
                raise SpecError(source, format_loc(loc), f"nesting deeper than {MAX_DEPTH} levels, got a list at "
                                                         f"level {len(loc) + 1}")
            stack.extend((v, (*loc, i)) for i, v in enumerate(node))
        elif not isinstance(node, (str, int, float, bool, type(None))):
            raise SpecError(source, format_loc(loc), f"unsupported value, got {_got(node)}")


# ----------------------------------------------------------------------------- the schema's side
def _strip(tp: Any, infos: list[FieldInfo]) -> Any:
    while typing.get_origin(tp) is typing.Annotated:
        args = typing.get_args(tp)
        infos += [m for m in args[1:] if isinstance(m, FieldInfo)]
        tp = args[0]
    return tp


def _members(tp: Any) -> list[tuple[set[str], Any]]:
    """A union's members with the labels pydantic may put in a location (tag, class name, type label)."""
    out = []
    for m in typing.get_args(tp):
        labels: set[str] = set()
        if typing.get_origin(m) is typing.Annotated:
            labels |= {meta.tag for meta in m.__metadata__ if hasattr(meta, "tag")}
        inner = _strip(m, [])
        labels.add(getattr(inner, "__name__", str(inner)))
        out.append((labels, m))
    return out


def _walk(root: Any, raw: tuple[Any, ...]) -> tuple[Any, FieldInfo | None]:
    """The type at the raw location ``raw`` under ``root`` and the last field's FieldInfo (None: unknown)."""
    tp, field = root, None
    for part in raw:
        infos: list[FieldInfo] = []
        tp = _strip(tp, infos)
        field = infos[-1] if infos and infos[-1].description else field
        if typing.get_origin(tp) in (typing.Union, types.UnionType):
            members = _members(tp)
            named = [m for labels, m in members if isinstance(part, str) and (part in labels or part.startswith(
                tuple(lab.split("[")[0] + "[" for lab in labels if "[" in lab)))]
            if named:
                tp = named[0]
                continue
            tp = next((m for _l, m in members if _accepts(_strip(m, []), part)), members[0][1])
            tp = _strip(tp, infos)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            if not isinstance(part, str) or part not in tp.model_fields:
                if isinstance(part, str) and not part.isidentifier():
                    continue  # a validator's label (function-after[…]): not a key
                return None, field
            f = tp.model_fields[part]
            field, tp = f, f.annotation
            if f.metadata:
                tp = typing.Annotated[(tp, *f.metadata)]
        elif typing.get_origin(tp) is dict and isinstance(part, str):
            tp = typing.get_args(tp)[1] if part != "[key]" else typing.get_args(tp)[0]
        elif typing.get_origin(tp) in (tuple, list) and isinstance(part, int):
            args = typing.get_args(tp)
            tp = args[0] if (len(args) == 2 and args[1] is Ellipsis) or len(args) == 1 else args[min(part, len(args) - 1)]
        elif isinstance(part, str) and not isinstance(tp, type):
            continue  # a label on a scalar's validator
        else:
            return None, field
    return _strip(tp, []), field


def _accepts(tp: Any, part: Any) -> bool:
    if isinstance(part, int):
        return typing.get_origin(tp) in (tuple, list)
    return (isinstance(tp, type) and issubclass(tp, BaseModel) and part in tp.model_fields) or typing.get_origin(tp) is dict


def _unit(root: Any, raw: tuple[Any, ...]) -> str:
    _tp, field = _walk(root, raw)
    extra = field.json_schema_extra if field is not None else None
    return f" {extra['unit']}" if isinstance(extra, dict) and extra.get("unit") else ""


def _fixed_length(root: Any, raw: tuple[Any, ...]) -> int | None:
    tp, _f = _walk(root, raw)
    args = typing.get_args(tp) if typing.get_origin(tp) is tuple else ()
    return len(args) if args and Ellipsis not in args else None


# ----------------------------------------------------------------------------- one error → one line
def _clean(raw: tuple[Any, ...], doc: Any, kind: str) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
    """(the document's own key path, the raw prefix that reaches it): labels not in the document are dropped."""
    node, clean, reach = doc, [], 0
    for i, part in enumerate(raw):
        last = i == len(raw) - 1
        if isinstance(node, dict) and isinstance(part, str) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        elif last and kind == "missing" and (isinstance(node, dict) or isinstance(part, int)):
            node = None
        else:
            continue
        clean.append(part)
        reach = i + 1
    return tuple(clean), raw[:reach]


def _is_type_error(err: dict[str, Any]) -> bool:
    return err["type"] in _EXPECTED and err["type"] != "literal_error"


def _pick(errors: list[dict[str, Any]], doc: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The error to report and its union alternatives (errors at or under the same document path)."""
    first = errors[0]
    base, _ = _clean(first["loc"], doc, first["type"])
    if first["type"] == "missing" and base and isinstance(base[-1], int):
        base = base[:-1]
    alts = [e for e in errors if _clean(e["loc"], doc, e["type"])[0][: len(base)] == base]
    informative = [e for e in alts if not _is_type_error(e)]
    return (informative[0] if informative else first), alts


def _should(msg: str) -> str:
    text = msg.rstrip(".").replace("Input should be", "must be").replace("Input should", "must")
    return text[:1].lower() + text[1:]


def _describe(errors: list[dict[str, Any]], root: Any, doc: Any) -> tuple[str, str]:
    """Pydantic's errors → (key path, message) for the one that is reported."""
    err, alts = _pick(errors, doc)
    kind, msg, value, raw = err["type"], err["msg"], err.get("input"), tuple(err["loc"])
    loc, reach = _clean(raw, doc, kind)
    path = format_loc(loc)
    ctx = err.get("ctx") or {}
    if _is_type_error(err):
        wanted = [_EXPECTED[e["type"]] for e in alts if _is_type_error(e)]
        return path, f"must be {' or '.join(dict.fromkeys(wanted))}, got {_got(value)}"
    if kind == "extra_forbidden":
        tp, _f = _walk(root, reach[:-1])
        keys = list(tp.model_fields) if isinstance(tp, type) and issubclass(tp, BaseModel) else None
        return path, "unknown key" + (f", expected one of: {', '.join(keys)}" if keys else "")
    if kind == "controller_name":  # the controller union's tag is not a registered law
        name = value.get("name") if isinstance(value, dict) else value
        return format_loc((*loc, "name")), f"{msg.removeprefix('name: ')}, got {_short(name)}"
    if kind == "missing" and loc and isinstance(loc[-1], int):
        n = _fixed_length(root, reach[:-1]) or max(e["loc"][-1] for e in alts if e["type"] == "missing") + 1
        parent = doc
        for part in loc[:-1]:
            parent = parent[part]
        return format_loc(loc[:-1]), f"must have {n} items, got {len(parent)}: {_short(parent)}"
    if kind == "missing":
        return path, "required key is missing"
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length" if kind == "too_short" else "max_length")
        items = "item" if n == 1 else "items"
        bound = "at least" if kind == "too_short" else "at most"
        return path, f"must have {bound} {n} {items}, got {ctx.get('actual_length', '?')}: {_short(value)}"
    bounds = {"greater_than": ">", "greater_than_equal": "≥", "less_than": "<", "less_than_equal": "≤"}
    if kind in bounds:
        limit = next(iter(ctx.values()))
        return path, f"must be {bounds[kind]} {limit:g}{_unit(root, reach)}, got {_short(value)}" if isinstance(
            limit, float) else f"must be {bounds[kind]} {limit}{_unit(root, reach)}, got {_short(value)}"
    if kind == "finite_number":
        return path, f"must be a finite number, got {_short(value)}"
    if kind == "string_pattern_mismatch" and raw and raw[-1] == "[key]":
        return path, ("is not a valid name: a letter, then letters, digits, '_' or '-' (at most 64 characters), "
                      f"got {_short(value)}")
    if kind == "value_error":
        exc = ctx.get("error")
        if isinstance(exc, Invalid):
            sub = exc.path
            path = f"{path}.{sub}" if path and sub and not sub.startswith("[") else f"{path}{sub}" if path else sub
            return path, exc.message
        return path, f"{_should(msg.removeprefix('Value error, '))}, got {_short(value)}"
    return path, f"{_should(msg)}, got {_short(value)}"


def validate(model: Any, doc: Any, source: str) -> Any:
    """Validate a parsed document against ``model``; the first error becomes a SpecError.

    Validation runs in pydantic's strict JSON mode: a YAML list fills a tuple, an integer
    fills a float (``1`` for ``1.0``), and nothing else is coerced (``"1.5"`` is not a float,
    ``off`` is not a bool). A document that is not plain YAML values, or nests deeper than the
    reader's limits, is refused before pydantic sees it.
    """
    _check_shape(doc, source)
    text = json.dumps(doc, allow_nan=True)  # NaN/Inf pass as JSON extensions: the models reject them by key path
    try:
        if isinstance(model, type) and issubclass(model, BaseModel):
            return model.model_validate_json(text, strict=True)
        return _adapter(model).validate_json(text, strict=True)  # a union section (``controller``)
    except ValidationError as exc:
        path, message = _describe(exc.errors(), model, doc)
        raise SpecError(source, path, message) from None
