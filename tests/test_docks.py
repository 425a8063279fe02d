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


@pytest.mark.parametrize("steps, path, words", [
    ([{"pick": {"from": "holder"}}], "steps[0]", "takes the vessel from the holder, but it is in the station"),
    (["open_window", {"place": {"into": "holder"}}], "steps[1]", "needs the vessel in the gripper"),
    (["open_window", {"pick": "station"}, {"place": "holder"}, "close_window", {"pick": "holder"},
      {"place": "station"}], "steps[5]", "place[station] needs the sash open"),
    ([{"pick": {"from": "cupboard"}}], "steps[0]", "station"),
])
def test_picks_and_places_follow_the_vessel_and_the_sash(task, steps, path, words):
    # a recipe is checked as the vessel moves: taken only from where it is, put down only when held, through an open sash
    msg = _refused(task, {"steps": steps})
    assert f": {path}" in msg and words in msg, msg


def test_the_paper_loop_as_picks_and_places_is_accepted_and_named_by_fixture(task):
    t = task.updated({"steps": ["open_window", {"pick": {"from": "station"}}, {"place": {"into": "holder"}},
                                {"pick": {"from": "holder"}}, {"place": {"into": "station"}}, "close_window"]})
    assert t.labels == ("open_window", "pick[station]", "place[holder]", "pick[holder]", "place[station]",
                        "close_window")


def test_a_holder_on_another_bench_must_name_it_and_be_reachable_from_some_dock(task):
    # the ECMS machine's bench across the lab: its holder is only reachable once the robot has driven there
    far = {"scene.benches": {"ecms": {"center_xy": [1.03, -3.5], "size_xy": [0.7, 1.2], "height": 0.8}},
           "scene.holder.xy": [0.82, -3.92], "scene.obstacles": {}}
    assert "holder.bench" in _refused(task, {**far, "scene.holder.bench": "nowhere"})
    assert "beyond the arm's" in _refused(task, {**far, "scene.holder.bench": "ecms"})
    t = task.updated({**far, "scene.holder.bench": "ecms", "scene.docks": {"ecms": {"xy": [0.0, -3.5]}},
                      "steps": ["open_window", "grasp_vessel", {"drive": "ecms"}, "place_in_holder"]})
    assert t.scene.holder_bench().height == 0.8
    assert "from where it starts" in _refused(t, {"steps": ["open_window", "grasp_vessel", "place_in_holder"]})
