"""The drive step on the simulated cell: the Ridgeback carries the vessel between docks under the chosen controller,
its odometry's error removed by a look, and its liquid kept in by limits derived from the slosh model."""

from __future__ import annotations

import sys

import pytest

from executive.execution.episode import Episode
from executive.execution.machine import run
from executive.execution.runner import run_task
from executive.execution.steps import build_task
from executive.motion.navigation import time_path
from executive.outcome import Reason
from executive.task.spec import load_task

from conftest import DEFAULT_TASK

ECMS = DEFAULT_TASK.parent / "ecms_transfer.yaml"


@pytest.mark.slow
def test_mbsmc_completes_the_ecms_transfer_and_its_looks_remove_the_docking_error():
    # the shipped transfer across the lab, nominal: the odometry errs by 1 % (the default), so the 3.5 m drive ends
    # centimetres from where the robot believes, unseen, until the holder's look puts the holder back where it is
    res = run_task(load_task(ECMS), controller="mbsmc")
    assert [s.name for s in res.steps] == ["open_window", "pick[station]", "drive[ecms]", "place[holder]",
                                           "pick[holder]", "drive[start]", "place[station]", "close_window"]
    assert res.success, [(s.name, s.reason, s.detail) for s in res.steps]
    away, there = res.steps[2].metrics, res.steps[3].metrics
    assert away["navigate.path_m"] > 3.5 and away["navigate.docking_error_mm"] > 20.0  # ≈ 1 % of 3.5 m
    assert there["localise.holder.correction_mm"] > 20.0  # the look found the docking error …
    assert there["localise.holder.residual_holder_error_mm"] < 2.0  # … and removed it


def _full(freeboard: float):
    """The default task's vessel filled to ``freeboard`` below the rim, the sash already open: grasp, then drive."""
    task = load_task(DEFAULT_TASK)
    v = task.scene.vessel
    h = v.height - v.wall_thickness - freeboard
    return task.updated({"scene.docks": {"aisle": {"xy": [-0.8, 0.0]}}, "scene.station.sash.initial_opening": 0.25,
                         "scene.vessel.fill_height": h, "scene.vessel.fill_mass": v.fill_mass * h / v.fill_height,
                         "steps": ["grasp_vessel", {"drive": {"to": "aisle"}}]})


def _drive(task, monkeypatch, harder: float | None):
    """Run the task on an episode; with ``harder``, the drive is timed at that many times the limits it derived."""
    drive = sys.modules["executive.execution.steps.drive"]
    derived = drive.slowed_until_safe
    seen = {}

    def timed(path, limits, slosh, held, **kw):
        out, traj, lim = derived(path, limits, slosh, held, **kw)
        seen["limits"] = lim
        if harder is not None:
            lim = lim.scaled(harder)
            out, traj = time_path(path, lim, slosh.dt)
        return out, traj, lim

    monkeypatch.setattr(drive, "slowed_until_safe", timed)
    ep = Episode(task)
    try:
        trace = run(build_task(task), ep, clock=ep.robot.time)
    finally:
        ep.close()
    return {r.path: r.outcome for r in trace.records}, seen["limits"]


@pytest.mark.slow
@pytest.mark.parametrize("harder", [None, 2.0])
def test_driving_a_nearly_full_vessel_keeps_it_in_at_the_derived_limits_and_spills_at_twice_them(monkeypatch, harder):
    # 9 mm of freeboard: the slosh model, not the Ridgeback's 1 m/s², sets the limit; the judges' own slosh model on
    # the world's vessel finds no spill at it, and the wave past the rim at twice it
    out, limits = _drive(_full(0.009), monkeypatch, harder)
    assert out["task/grasp_vessel"].success
    assert limits.a_lin < 0.7  # the liquid binds, not the base
    drove = out["task/drive[aisle]/navigate"]
    if harder is None:
        assert drove.success, drove.detail
    else:
        assert drove.reason is Reason.SPILL_RISK, drove


@pytest.mark.parametrize("reason, metrics, moves", [
    ("spill_risk", {}, 1),
    ("collision", {"contact_a": "held", "contact_b": "bench_ecms.bench"}, 1),  # the judges saw the vessel strike
    ("collision", {"sensed_by": "ft"}, 4),  # the robot's own stop on a contact it still felt: every look pose is tried
])
def test_a_look_that_harms_the_cell_ends_the_look_with_that_verdict(monkeypatch, reason, metrics, moves):
    # after a drive the robot looks with the vessel in hand: a move that spilled it, or struck the cell, is the verdict,
    # not a reason to try the next look pose (and then report not_localised)
    import numpy as np

    from executive.execution import localise as L
    from executive.outcome import Outcome

    class Robot:
        def time(self):
            return 0.0

    class Ep:
        task = load_task(DEFAULT_TASK)
        robot = Robot()
        moves = 0

        def reach(self, X):
            return Outcome.ok()

        def move(self, X):
            Ep.moves += 1
            return Outcome.fail(Reason(reason), "the liquid reaches the rim or the vessel struck the bench", **metrics)

    group = L.TagGroup("holder", {}, np.eye(4), np.zeros(3), np.array([-1.0, 0.0, 0.0]), (0.1,), (0.3,))
    monkeypatch.setattr(L, "tag_groups", lambda ep, fixture: [group, group])
    monkeypatch.setattr(L, "look_sets", lambda ep, g: [[np.eye(4)], [np.eye(4)]])
    out = L.localise_holder(Ep())
    assert Ep.moves == moves
    assert out.reason is (Reason(reason) if moves == 1 else Reason.NOT_LOCALISED)


def test_a_look_whose_tags_the_held_vessel_cut_moves_on_to_the_next_look_pose(monkeypatch):
    # the vessel in the fingers hides the holder's tags from some look poses (its rim's edge gave a fit 175 mm off):
    # those views are not fitted; the next look pose's are, and the first fit within the limits is the outcome
    import numpy as np

    from executive.execution import localise as L
    from executive.outcome import Outcome
    from executive.perception.fiducials import Detection, View

    class Ep:
        task = load_task(DEFAULT_TASK)

        def reach(self, X):
            return Outcome.ok()

        def move(self, X):
            return Outcome.ok()

    quad = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    shots = iter([((), 3), ((Detection(10, quad),), 2), ((Detection(10, quad), Detection(11, quad)), 0)])

    def capture(ep, ids):
        dets, cut = next(shots)
        return View(dets, np.eye(4), np.eye(3)), 0.01, cut

    fits = []

    def fit(views, spent):
        fits.append(len(views))
        return Outcome.ok("fitted", tags=2)

    group = L.TagGroup("holder", {10: None, 11: None, 12: None}, np.eye(4), np.zeros(3), np.array([-1.0, 0.0, 0.0]),
                       (0.1,), (0.3,))
    monkeypatch.setattr(L, "capture_tags", capture)
    monkeypatch.setattr(L, "look_sets", lambda ep, g: [[np.eye(4)]] * 4)
    out = L.look_until_fitted(Ep(), group, fit)
    assert out.success and fits == [2] and out.metrics["looks"] == 3 and out.metrics["tags_cut"] == 5  # both views with tags


def _redock_case(monkeypatch, *, first: Reason, off_m: float, dock: str | None = "start",
                 route: Reason = Reason.OK):
    """``redocking`` around a move that first ends with ``first``, the localised base ``off_m`` beside ``dock``:
    (the outcome, the calls made in order)."""
    from types import SimpleNamespace

    from executive.execution.steps import drive
    from executive.outcome import Outcome

    calls = []

    def step(name, out):
        return lambda *_: (lambda ep: calls.append(name) or out)

    monkeypatch.setattr(drive, "stow", step("stow", Outcome.ok()))
    monkeypatch.setattr(drive, "navigate", step("navigate", Outcome(route, "no path", {"docking_error_mm": 4.0})))
    monkeypatch.setattr(drive, "localise", lambda ep: calls.append("localise") or Outcome.ok())
    robot = SimpleNamespace(base_xy=(0.0, off_m), base_yaw=0.0)
    ep = SimpleNamespace(dock=dock, belief=SimpleNamespace(scene=SimpleNamespace(robot=robot), localised={"station": 0}),
                         task=SimpleNamespace(scene=SimpleNamespace(dock_pose=lambda name: (0.0, 0.0, 0.0))))
    tries = iter([Outcome.fail(first, "the insertion line meets the bench") if first is not Reason.OK else Outcome.ok(),
                  Outcome.ok("carried")])
    out = drive.redocking(lambda ep: calls.append("move") or next(tries))(ep)
    return out, calls


def test_a_sub_state_with_no_way_from_where_the_drive_left_the_base_docks_again_and_tries_once_more(monkeypatch):
    # ECMS episode 30: the drive back ended 68 mm beside the dock, and from there the insertion into the station swung
    # the upper arm through the bench from every branch; docked again from the localised pose, the carry is clear
    out, calls = _redock_case(monkeypatch, first=Reason.IN_COLLISION, off_m=0.068)
    assert calls == ["move", "stow", "navigate", "localise", "move"]
    assert out.success and "re-docked: the base stood 68.0 mm" in out.detail, out.detail
    assert out.metrics["redocked_from_mm"] == pytest.approx(68.0) and out.metrics["redock_error_mm"] == 4.0


@pytest.mark.parametrize("first, off_m, dock", [
    (Reason.OK, 0.068, "start"),  # it found its way
    (Reason.COLLISION, 0.068, "start"),  # it moved and met something: the judges' verdict, not a planning question
    (Reason.IN_COLLISION, 0.068, None),  # no drive brought it here: the start pose is the map's
    (Reason.IN_COLLISION, 0.005, "start"),  # it stands at its dock: docking again gives the arm no other workspace
])
def test_no_redock_when_it_moved_or_no_drive_brought_it_or_it_stands_at_its_dock(monkeypatch, first, off_m, dock):
    out, calls = _redock_case(monkeypatch, first=first, off_m=off_m, dock=dock)
    assert calls == ["move"] and out.reason is first


def test_a_redock_the_base_has_no_way_into_keeps_the_first_failure(monkeypatch):
    out, calls = _redock_case(monkeypatch, first=Reason.IN_COLLISION, off_m=0.068, route=Reason.NO_PLAN)
    assert calls == ["move", "stow", "navigate"]
    assert out.reason is Reason.IN_COLLISION and "not re-docked: no path" in out.detail
