"""Property tests over the task spec: any document either validates or raises the one SpecError, nothing else.

Three families of documents, each as Hypothesis builds them: the default task with random
YAML values put at real and random key paths (or keys removed); documents built from the
exported JSON Schema (mostly well-typed, so they reach the range and layout checks with
random geometry); and arbitrary nested mappings. Whatever comes in, ``validate`` returns a
TaskSpec or raises :class:`SpecError` with a one-line message — no ``TypeError``,
``ValueError``, ``ZeroDivisionError``, ``RecursionError`` or ``OverflowError`` escapes.
"""

from __future__ import annotations

import copy
import math
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from executive.errors import SpecError
from executive.task import layout
from executive.task.loader import load_yaml, validate
from executive.task.reader import load_yaml_text
from executive.task.schema import task_json_schema
from executive.task.spec import TaskSpec

from conftest import DEFAULT_TASK

SOURCE = "prop.yaml"
DEFAULT: dict[str, Any] = load_yaml(DEFAULT_TASK)[0]
SCHEMA = task_json_schema()
PROPS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Plain YAML values: what a reader can hand the validator (numbers of every size, text, nesting).
scalars = (st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.integers(-10, 10)
           | st.floats(allow_nan=True, allow_infinity=True) | st.floats(-2.0, 2.0)
           | st.text(max_size=12) | st.sampled_from(["abort", "pid", "open_window", "off", "1e-4", ""]))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=7)
                      | st.dictionaries(st.text(max_size=8), inner, max_size=5), max_leaves=25)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _schema_paths() -> list[tuple]:
    """Every property path the schema names, sections with defaults included (planning.ik.seeds …)."""
    defs = SCHEMA["$defs"]
    out: list[tuple] = []

    def visit(node: dict, prefix: tuple, depth: int) -> None:
        while "$ref" in node:
            node = defs[node["$ref"].split("/")[-1]]
        for m in node.get("anyOf", []) + node.get("oneOf", []):
            if depth < 6:
                visit(m, prefix, depth + 1)
        for k, sub in node.get("properties", {}).items():
            out.append((*prefix, k))
            if depth < 6:
                visit(sub, (*prefix, k), depth + 1)

    visit(SCHEMA, (), 0)
    return sorted(set(out), key=str)


PATHS = sorted(set(_paths(DEFAULT)) | set(_schema_paths()), key=str)


def _set(doc: dict, path: tuple, value: Any, delete: bool) -> None:
    node: Any = doc
    for part in path[:-1]:
        if isinstance(node, dict):
            node = node.setdefault(part, {}) if isinstance(part, str) else node
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            return
    last = path[-1]
    if isinstance(node, dict) and isinstance(last, str):
        if delete:
            node.pop(last, None)
        else:
            node[last] = value
    elif isinstance(node, list) and isinstance(last, int) and last < len(node):
        if delete:
            del node[last]
        else:
            node[last] = value


def _holds(doc: Any) -> None:
    """The property: a TaskSpec (that passes its own layout check again), or one SpecError line."""
    try:
        task = validate(TaskSpec, doc, SOURCE)
    except SpecError as exc:
        text = str(exc)
        assert "\n" not in text and text.startswith(f"{SOURCE}: "), text
        return
    layout.check(task)


mutations = st.lists(st.tuples(st.sampled_from(PATHS), values, st.booleans()), min_size=1, max_size=4)


@PROPS
@given(mutations)
def test_random_values_at_real_key_paths_validate_or_raise_spec_error(changes):
    """A user edits a key (or deletes one): whatever they write, the loader answers in one line or accepts it."""
    doc = copy.deepcopy(DEFAULT)
    for path, value, delete in changes:
        _set(doc, path, value, delete)
    _holds(doc)


@PROPS
@given(st.dictionaries(st.sampled_from([*DEFAULT, "variation", "x"]) | st.text(max_size=6), values, max_size=8))
def test_arbitrary_documents_validate_or_raise_spec_error(doc):
    """Not a task file at all: still one SpecError."""
    _holds(doc)


def _from_schema(node: dict, depth: int = 0) -> st.SearchStrategy:
    """Documents of the schema's types, mostly within its bounds (sometimes just outside: the range checks)."""
    defs = SCHEMA["$defs"]
    while "$ref" in node:
        node = defs[node["$ref"].split("/")[-1]]
    if "const" in node:
        return st.just(node["const"])
    if "enum" in node:
        return st.sampled_from(node["enum"])
    members = node.get("anyOf") or node.get("oneOf")
    if members:
        return st.one_of([_from_schema(m, depth + 1) for m in members])
    kind = node.get("type")
    if kind == "object" and "properties" in node:
        props = node["properties"]
        required = [k for k in props if k in set(node.get("required", ()))]
        optional = [k for k in props if k not in required]
        subs = {k: _from_schema(v, depth + 1) for k, v in props.items()}
        base = st.fixed_dictionaries({k: subs[k] for k in required})
        if not optional or depth > 8:
            return base
        # a few optional keys at a time: every key is reached, and a document stays small enough to build
        extra = st.lists(st.sampled_from(optional), max_size=3, unique=True).flatmap(
            lambda keys: st.fixed_dictionaries({k: subs[k] for k in keys}))
        return st.tuples(base, extra).map(lambda d: {**d[0], **d[1]})
    if kind == "object" and "patternProperties" in node:
        (pattern, sub), = node["patternProperties"].items()
        return st.dictionaries(st.from_regex(pattern, fullmatch=True).filter(lambda s: len(s) <= 64),
                               _from_schema(sub, depth + 1), max_size=3)
    if kind == "array" and "prefixItems" in node:
        return st.tuples(*(_from_schema(i, depth + 1) for i in node["prefixItems"])).map(list)
    if kind == "array":
        return st.lists(_from_schema(node.get("items", {}), depth + 1), min_size=node.get("minItems", 0),
                        max_size=min(node.get("maxItems", 4), 4))
    if kind in ("number", "integer"):
        lo = node.get("minimum", node.get("exclusiveMinimum", -1e6))
        hi = node.get("maximum", node.get("exclusiveMaximum", 1e6))
        if kind == "integer":
            return st.integers(int(max(lo, -(2**63))), int(min(hi, 2**63)))
        return st.floats(float(lo), float(hi), allow_nan=False, allow_infinity=False)
    if kind == "boolean":
        return st.booleans()
    if kind == "string":
        return st.text(max_size=10)
    return values


@PROPS
@given(_from_schema(SCHEMA), st.lists(st.tuples(st.sampled_from(PATHS), values | st.sampled_from(
    [math.inf, -math.inf, math.nan, 1e308, -1e-300]), st.booleans()), max_size=1))
def test_documents_built_from_the_json_schema_validate_or_raise_spec_error(doc, changes):
    """Well-typed documents with random geometry reach the layout check (one edit may break them): one line, no crash."""
    for path, value, delete in changes:
        _set(doc, path, value, delete)
    _holds(doc)


def _placed(doc: dict) -> dict:
    """The schema's random scene with the vessel put inside its station and the bench under both (deeper rules run)."""
    scene = doc["scene"]
    st_ = scene["station"]
    yaw, depth = st_.get("yaw", 0.0), st_.get("depth", 0.45)
    fx, fy = st_["front_xy"]
    vx, vy = fx + 0.5 * depth * math.cos(yaw), fy + 0.5 * depth * math.sin(yaw)
    if abs(vx) <= 5 and abs(vy) <= 5:
        scene["vessel"]["xy"] = [vx, vy]
        scene["bench"]["center_xy"] = [max(-5.0, min(5.0, vx)), max(-5.0, min(5.0, vy))]
        scene["bench"]["size_xy"] = [5.0, 5.0]
    return doc


@PROPS
@given(_from_schema(SCHEMA).map(_placed))
def test_placed_random_scenes_reach_the_overlap_reach_and_home_rules_without_a_crash(doc):
    """Random stations, holders, obstacles and robot poses with the vessel in its station: one line, or a valid task."""
    _holds(doc)


@PROPS
@given(mutations)
def test_the_same_documents_as_yaml_text_validate_or_raise_spec_error(changes):
    """Through the reader too: the dumped text (tags, quoting, big numbers) ends in a spec or one SpecError."""
    import yaml

    doc = copy.deepcopy(DEFAULT)
    for path, value, delete in changes:
        _set(doc, path, value, delete)
    try:
        text = yaml.safe_dump(doc, sort_keys=False)
    except (yaml.YAMLError, RecursionError):
        return
    try:
        parsed = load_yaml_text(text, SOURCE)
    except SpecError as exc:
        assert "\n" not in str(exc)
        return
    _holds(parsed)
