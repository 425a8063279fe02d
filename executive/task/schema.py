"""The task file's JSON Schema (draft 2020-12), generated from the models, for editors and campaign tools.

``python -m executive.task.schema`` writes ``docs/task.schema.json``; a test keeps that file
equal to what the models generate. Every quantity's description carries its unit and
plausible range (:func:`executive.task.types.span`), and ``unit`` is a keyword of its own.
YAML editors with a JSON-Schema language server validate and complete a task file against
it, e.g. with ``# yaml-language-server: $schema=../docs/task.schema.json`` as its first line.

The schema states what one field can check; the rules across fields (the layout, the steps'
order: :mod:`executive.task.layout`) are the loader's alone, so ``python run_task.py --task T
--check`` remains the one full check.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from executive.task.spec import TaskSpec

__all__ = ["task_json_schema", "schema_text", "ranges_markdown", "doc_with_ranges", "DEFAULT_PATH", "DOC_PATH"]

#: Where the repository keeps the exported schema.
DEFAULT_PATH = Path(__file__).resolve().parents[2] / "docs" / "task.schema.json"


def task_json_schema() -> dict[str, Any]:
    """The JSON Schema of a whole task file, as a dict."""
    schema = TaskSpec.model_json_schema(mode="validation")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "Task file (executive)",
        "description": "A pick-and-place task for the UR5e + Hand-E cell; SI units (m, kg, s, N, rad) unless a key "
                       "says otherwise (*_deg). Generated from executive.task's models by "
                       "`python -m executive.task.schema`; the layout and step-order rules are checked by "
                       "`python run_task.py --task FILE --check`. " + (schema.pop("description", "") or ""),
        **{k: v for k, v in schema.items() if k != "title"},
    }


def schema_text() -> str:
    """The schema as the file holds it: sorted keys, two-space indent, UTF-8 characters kept, final newline."""
    return json.dumps(task_json_schema(), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def _bounds(node: dict[str, Any]) -> str:
    lo = ("> " + _g(node["exclusiveMinimum"])) if "exclusiveMinimum" in node else \
        ("≥ " + _g(node["minimum"])) if "minimum" in node else ""
    hi = ("< " + _g(node["exclusiveMaximum"])) if "exclusiveMaximum" in node else \
        ("≤ " + _g(node["maximum"])) if "maximum" in node else ""
    if lo.startswith("≥") and hi.startswith("≤"):
        return f"{lo[2:]} … {hi[2:]}"
    return ", ".join(x for x in (lo, hi) if x)


def _g(x: Any) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _leaf(node: dict[str, Any]) -> tuple[str, str]:
    """(range, shape) of a leaf property: numbers, integers, lists of them, or a number-or-list union."""
    if "anyOf" in node or "oneOf" in node:
        members = node.get("anyOf", node.get("oneOf"))
        scalar = next((m for m in members if m.get("type") in ("number", "integer")), None)
        listed = next((m for m in members if m.get("type") == "array"), None)
        if scalar is not None:
            optional = any(m.get("type") == "null" for m in members)
            n = len(listed.get('prefixItems', ())) if listed is not None else 0
            return _bounds(scalar), (f"one value or {'six' if n == 6 else n}" if listed is not None
                                     else "or unset" if optional else "")
    if node.get("type") == "array" and "prefixItems" in node:
        items = node["prefixItems"]
        ranges = list(dict.fromkeys(_bounds(i) for i in items))
        return (ranges[0] if len(ranges) == 1 else " · ".join(ranges)), f"{len(items)} values"
    return _bounds(node), ""


def ranges_markdown() -> str:
    """Every quantity's key path, default, plausible range, unit and reason, as a markdown table."""
    schema = task_json_schema()
    defs = schema["$defs"]
    rows: list[str] = []

    def resolve(node: dict[str, Any]) -> dict[str, Any]:
        while "$ref" in node:
            node = defs[node["$ref"].split("/")[-1]]
        return node

    def visit(node: dict[str, Any], path: str) -> None:
        node = resolve(node)
        if "properties" in node:
            for key, sub in node["properties"].items():
                visit(sub, f"{path}.{key}" if path else key)
            return
        members = node.get("oneOf") or node.get("anyOf") or []
        models = [resolve(m) for m in members if "properties" in resolve(m)]
        if models and path in ("controller",):
            for m in models:
                law = m["properties"]["name"].get("const", m["properties"]["name"].get("default"))
                visit(m["properties"]["gains"], f"controller.gains ({law})")
            return
        if models:  # a bare-or-mapping form (steps, failure_policy): the mapping's keys
            return visit(models[0], path)
        if node.get("type") == "array" and isinstance(node.get("items"), dict):
            return visit(node["items"], f"{path}[]")
        if "patternProperties" in node:
            return visit(next(iter(node["patternProperties"].values())), f"{path}.NAME")
        rng, shape = _leaf(node)
        desc = node.get("description", "")
        unit = node.get("unit", "")
        what, _, rest = desc.partition("; plausible range ")
        why = f"{what.rsplit(' (', 1)[0] if unit else what} — {rest.partition(': ')[2]}" if rest else desc
        default = node.get("default", "")
        default = "" if isinstance(default, (dict, list)) and len(json.dumps(default)) > 40 else "unset" if (
            default is None) else json.dumps(default, ensure_ascii=False) if default != "" else ""
        rows.append(f"| `{path}` | {default} | {rng}{' (' + shape + ')' if shape else ''} | {unit} | "
                    f"{why.replace('|', '/')} |")

    visit(schema, "")
    return "\n".join(["| key | default | plausible range | unit | why |", "|---|---|---|---|---|", *rows])


BEGIN, END = "<!-- ranges:begin (python -m executive.task.schema) -->", "<!-- ranges:end -->"
DOC_PATH = DEFAULT_PATH.parent / "task_schema.md"


def doc_with_ranges(text: str) -> str:
    """``docs/task_schema.md`` with its generated ranges section replaced by the current one."""
    head, _, rest = text.partition(BEGIN)
    _, _, tail = rest.partition(END)
    return f"{head}{BEGIN}\n{ranges_markdown()}\n{END}{tail}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write the task file's JSON Schema and the ranges table of its docs.")
    ap.add_argument("path", nargs="?", type=Path, default=DEFAULT_PATH, help=f"output file (default {DEFAULT_PATH})")
    args = ap.parse_args(argv)
    args.path.write_text(schema_text(), encoding="utf-8")
    sys.stderr.write(f"wrote {args.path}\n")
    if DOC_PATH.is_file() and BEGIN in (text := DOC_PATH.read_text(encoding="utf-8")):
        DOC_PATH.write_text(doc_with_ranges(text), encoding="utf-8")
        sys.stderr.write(f"wrote the ranges section of {DOC_PATH}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
