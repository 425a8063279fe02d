"""Docks and drive steps in a task file: what is accepted, what is refused before the clock, and how steps are named."""

from __future__ import annotations

import pytest

from executive.errors import SpecError
from executive.task.spec import load_task

from conftest import DEFAULT_TASK

AISLE = {"aisle": {"xy": [-1.2, 0.3], "yaw": 0.4}}


@pytest.fixture(scope="module")
def task():
    return load_task(DEFAULT_TASK)


def _refused(task, changes: dict) -> str:
    with pytest.raises(SpecError) as exc:
        task.updated(changes)
    return str(exc.value)


def test_a_drive_names_its_step_instance_by_its_dock_and_repeats_are_numbered(task):
    # a report must tell the two drives to the same dock apart, and a paper step keeps its plain name
    t = task.updated({"scene.docks": AISLE, "steps": ["open_window", {"drive": {"to": "aisle"}}, {"drive": "start"},
                                                      {"drive": {"to": "aisle", "timeout": 30}}, {"drive": "start"}]})
    assert t.labels == ("open_window", "drive[aisle]", "drive[start]", "drive[aisle]#2", "drive[start]#2")
    assert t.steps[3].timeout == 30 and t.scene.mobile and not task.scene.mobile
    assert t.scene.dock_pose("start") == (*t.scene.robot.base_xy, t.scene.robot.base_yaw)


@pytest.mark.parametrize("changes, path, words", [
    ({"scene.docks": AISLE, "steps": [{"drive": {"to": "nowhere"}}]}, "steps[0].drive.to", "must name a dock"),
    ({"scene.docks": {"start": {"xy": [-1.0, 0.0]}}}, "scene.docks.start", "reserved"),
    ({"scene.docks": {"in_bench": {"xy": [0.9, 0.0]}}}, "scene.docks.in_bench.xy", "overlaps the bench"),
    ({"scene.docks": AISLE, "steps": [{"drive": {"to": "aisle", "speed": 2}}]}, "steps[0].drive.speed", "unknown key"),
    ({"scene.docks": AISLE, "steps": [{"drive": {}}]}, "steps[0].to", "needs the dock"),
    ({"steps": [{"name": "open_window", "to": "start"}]}, "steps[0].to", "only a drive goes somewhere"),
    ({"scene.docks": AISLE, "steps": [{"drive": "aisle"}, "open_window"]}, "steps[1]", "beyond the arm's"),
    ({"steps": ["open_window", "open_window"]}, "steps", "each step may appear once"),
])
def test_a_bad_dock_or_drive_is_refused_in_one_line_naming_its_key_path(task, changes, path, words):
    # every name resolves and every step after a drive reaches what it works at from that dock, before the clock
    msg = _refused(task, changes)
    assert "\n" not in msg and f": {path}: " in msg and words in msg, msg


def test_every_shipped_task_keeps_its_paper_step_names(task):
    # the five-step loop is a recipe over one dock: its labels are its step names, as its reports always had them
    assert task.labels == tuple(s.name for s in task.steps)
