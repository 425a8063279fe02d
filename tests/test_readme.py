"""The README tells the truth: its example is a real run, its layout is the tree, its reasons are the enum's.

The example table is re-run here (PID at the default seed: its place_in_holder fails, so the
run stops at about 35 simulated seconds); its wall-clock figures (the planning column and the
last line's tail) are not compared.
"""

from __future__ import annotations

import re

import pytest

import run_task
from executive.outcome import Reason

from conftest import ROOT

README = (ROOT / "README.md").read_text()
EXAMPLE_MARK = "<!-- example: python run_task.py --controller pid --quiet"


def _example_block() -> list[str]:
    start = README.index(EXAMPLE_MARK)
    block = README[start:].split("```", 2)[1]
    lines = block.strip("\n").splitlines()
    assert lines[0] == "$ python run_task.py --controller pid --quiet"
    return lines[1:]


def _layout_rows() -> dict[str, set[str]]:
    """``{folder: {names}}`` from the layout table: the first cell a backticked folder, the second its modules."""
    section = README.split("## Layout", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0].startswith("`") and cells[0].endswith("/`"):
            rows[cells[0].strip("`")] = set(re.findall(r"`([^`]+)`", cells[1]))
    return rows


def _no_clock(line: str) -> str:
    """A table row with its planning column (wall-clock seconds, after the simulated duration) masked."""
    return re.sub(r"(\d+\.\d s\s+)\d+\.\d\d s", r"\1-.-- s", line)


@pytest.mark.slow
def test_the_readme_example_is_what_the_cli_prints_now(capsys):
    """Regenerate the block from this test's output when a change moves a number (issue: examples must not go stale)."""
    code = run_task.main(["--controller", "pid", "--quiet"])
    out = capsys.readouterr().out.strip("\n").splitlines()
    expected = _example_block()
    assert code == 1  # PID fails a step at this seed (the README says so)
    assert [_no_clock(x) for x in out[:-1]] == [_no_clock(x) for x in expected[:-1]]
    deterministic = out[-1].split(" in ")[0]  # "FAILED · pid · seed 7 · simulated 35.4 s"; then wall-clock figures
    assert expected[-1].startswith(deterministic + " in ")


def test_the_layout_table_lists_every_module_of_every_package():
    """One row per package (``executive/`` and each sub-package under it), naming exactly its modules."""
    rows = _layout_rows()
    top = ROOT / "executive"
    for pkg in [top, *sorted(d for d in top.iterdir() if (d / "__init__.py").exists())]:
        assert f"{pkg.relative_to(ROOT)}/" in rows, f"README layout has no row for {pkg.relative_to(ROOT)}/"
    for folder, names in rows.items():
        path = ROOT / folder
        assert path.is_dir(), f"README layout lists {folder}, which does not exist"
        if (path / "__init__.py").exists():
            modules = {p.stem for p in path.glob("*.py") if p.stem != "__init__"}
            listed = {n for n in names if not n.endswith("/")}
            assert listed == modules, f"{folder}: README lists {sorted(listed - modules)} not in the tree, misses {sorted(modules - listed)}"
            for sub in (d for d in path.iterdir() if (d / "__init__.py").exists()):
                assert sub.name + "/" in names or f"{folder}{sub.name}/" in rows, f"README layout misses {folder}{sub.name}/"


def test_every_outcome_reason_is_documented():
    schema_doc = (ROOT / "docs" / "task_schema.md").read_text()
    for reason in Reason:
        assert f"`{reason.value}`" in README, f"README misses reason {reason.value}"
        assert f"`{reason.value}`" in schema_doc, f"docs/task_schema.md misses reason {reason.value}"
