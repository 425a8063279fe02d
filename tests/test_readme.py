"""The README tells the truth: its example is a real run, its layout is the tree, its reasons are the enum's.

The example table is re-run here (PID at the default seed: its place_in_holder fails, so the
run stops at about 35 simulated seconds); its wall-clock figures (the planning column and the
last line's tail) are not compared, and its other figures agree to 1 %: Bullet's and Eigen's
vectorised kernels take different paths on different CPUs, so a contact-force peak moves in
its last digits between machines (42.95 N on one, 43.09 N on another, same code and seed).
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


_NUMBER = re.compile(r"\d+\.\d+|\d+")


def _same_within(line: str, expected: str, rel: float = 0.01) -> bool:
    """The same words, and every number within ``rel`` of the README's (on the clock-masked rows)."""
    a, b = _no_clock(line), _no_clock(expected)
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
        return False
    return all(abs(float(x) - float(y)) <= rel * max(abs(float(y)), 1.0)
               for x, y in zip(_NUMBER.findall(a), _NUMBER.findall(b), strict=True))


def test_the_example_comparison_tells_a_moved_figure_from_a_rounding():
    row = "place_in_holder  FAILED  glass_overload  5.8 s     0.07 s    contact force on the glass 42.95 N > 40.0 N"
    assert _same_within(row.replace("42.95", "43.09").replace("0.07 s", "0.31 s"), row)  # another CPU, another clock
    assert not _same_within(row.replace("42.95", "44.50"), row)  # a figure that moved is a stale example
    assert not _same_within(row.replace("glass_overload", "collision"), row)


@pytest.mark.slow
def test_the_readme_example_is_what_the_cli_prints_now(capsys):
    """Regenerate the block from this test's output when a change moves a number (issue: examples must not go stale)."""
    code = run_task.main(["--controller", "pid", "--quiet"])
    out = capsys.readouterr().out.strip("\n").splitlines()
    expected = _example_block()
    assert code == 1  # PID fails a step at this seed (the README says so)
    assert len(out) == len(expected)
    for line, want in zip(out[:-1], expected[:-1], strict=True):
        assert _same_within(line, want), f"README example row is stale:\n  now    {line}\n  README {want}"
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
