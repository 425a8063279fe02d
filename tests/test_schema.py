"""The exported JSON Schema: in sync with the models, valid for every shipped task, every quantity bounded and explained.

Editors validate and complete task files against ``docs/task.schema.json``; campaign tools
check files with it. It is generated (``python -m executive.task.schema``), so these tests
keep the committed file — and the ranges table of ``docs/task_schema.md`` — equal to what the
models say today.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import pytest

from executive.errors import SpecError
from executive.task.loader import load_yaml, validate
from executive.task.schema import DEFAULT_PATH, DOC_PATH, doc_with_ranges, schema_text, task_json_schema
from executive.task.spec import TaskSpec

from conftest import DEFAULT_TASK, ROOT

TASKS = sorted((ROOT / "tasks").glob("*.yaml"))
VALIDATOR = jsonschema.Draft202012Validator(task_json_schema())


def test_the_committed_schema_is_what_the_models_generate():
    """A field, range or description changed without regenerating: `python -m executive.task.schema`."""
    assert json.loads(DEFAULT_PATH.read_text(encoding="utf-8")) == json.loads(schema_text())


def test_the_ranges_table_in_the_schema_docs_is_what_the_models_generate():
    """docs/task_schema.md's table of every quantity's default, range, unit and reason comes from the same models."""
    text = DOC_PATH.read_text(encoding="utf-8")
    assert doc_with_ranges(text) == text


def test_the_schema_is_a_valid_draft_2020_12_schema():
    """Editors and jsonschema must be able to use it as it is."""
    jsonschema.Draft202012Validator.check_schema(task_json_schema())


@pytest.mark.parametrize("path", TASKS, ids=[p.name for p in TASKS])
def test_every_shipped_task_validates_against_the_json_schema(path: Path):
    """The shipped files use the short forms too (bare step names, failure_policy: abort): the schema takes them."""
    doc, _ = load_yaml(path)
    errors = [f"{'.'.join(map(str, e.absolute_path))}: {e.message}" for e in VALIDATOR.iter_errors(doc)]
    assert not errors, errors


def _mutated(path: str, value) -> dict:
    doc = copy.deepcopy(load_yaml(DEFAULT_TASK)[0])
    node = doc
    *parents, last = path.split(".")
    for k in parents:
        node = node.setdefault(k, {})
    node[last] = value
    return doc


@pytest.mark.parametrize("path,value", [
    ("scene.station.sash.mass", 1e308), ("controller.gains.P1", 1e308), ("scene.holder.clearance", 1e-6),
    ("sim.gravity", 0.0), ("scene.station.sash.fricton", 5.0), ("steps", ["open_window", "fly_away"]),
    ("failure_policy", {"retry": 0}), ("scene.obstacles", {"../x": {"xyz": [1.8, 0, 0.9], "size": [0.1, 0.1, 0.1]}}),
    ("scene.robot.home", [0.0, 0.0, 0.0]), ("sim.gravity", "9.81"),
], ids=lambda v: str(v)[:30])
def test_what_the_schema_rejects_the_loader_rejects_too(path, value):
    """The schema and the loader draw the same field-level lines (the layout rules are the loader's alone)."""
    doc = _mutated(path, value)
    assert list(VALIDATOR.iter_errors(doc)), (path, value)
    with pytest.raises(SpecError):
        validate(TaskSpec, doc, "t.yaml")


def _numeric_leaves(schema: dict) -> list[tuple[str, dict]]:
    defs = schema["$defs"]
    out: list[tuple[str, dict]] = []

    def resolve(node: dict) -> dict:
        while "$ref" in node:
            node = defs[node["$ref"].split("/")[-1]]
        return node

    def visit(node: dict, path: str, depth: int, desc: str = "", unit: str | None = None) -> None:
        node = resolve(node)
        if depth > 12:
            return
        desc, unit = node.get("description", desc), node.get("unit", unit)  # a union's text covers its members
        for key, sub in node.get("properties", {}).items():
            visit(sub, f"{path}.{key}".lstrip("."), depth + 1)
        for m in node.get("anyOf", []) + node.get("oneOf", []):
            visit(m, path, depth + 1, desc, unit)
        for key, sub in node.get("patternProperties", {}).items():
            visit(sub, f"{path}.NAME", depth + 1)
        if node.get("type") == "array":
            for i, item in enumerate(node.get("prefixItems", [])):
                visit(item, f"{path}[{i}]", depth + 1, desc, unit)
            if isinstance(node.get("items"), dict):
                visit(node["items"], f"{path}[]", depth + 1)
        if node.get("type") in ("number", "integer"):
            out.append((path, {**node, "description": desc, "unit": unit}))

    visit(schema, "", 0)
    return out


def test_every_number_in_a_task_file_has_a_lower_and_an_upper_bound_and_a_description():
    """A sash of 1e308 kg is not a sash: no quantity is open-ended, and each says what it is and why its range."""
    leaves = _numeric_leaves(task_json_schema())
    assert len(leaves) > 100
    for path, node in leaves:
        has_lo = "minimum" in node or "exclusiveMinimum" in node
        has_hi = "maximum" in node or "exclusiveMaximum" in node
        assert has_lo and has_hi, path
        assert node.get("description"), path


def test_every_physical_quantity_states_its_unit_in_its_description():
    """Units travel with the range into the editor: the unit keyword and the description agree."""
    for path, node in _numeric_leaves(task_json_schema()):
        if node.get("unit"):
            assert node["unit"] in node["description"], (path, node["unit"], node["description"])
