"""Grasp candidates: the nominal grasp first, turned and shifted grasps where walls block it, no_grasp when none fits.

The vessel (radius 35 mm) is gripped with the pads 80 mm apart and the fingers 11 mm thick
outboard of them, so a finger's outer face is 51 mm from the vessel's axis: the nominal
grasp, closing along the station's width, needs 16 mm between the vessel and a side wall
(19 mm with the planner's 3 mm padding), and its approach passes the front frame's posts,
which stand 10 mm inside the walls. Turned about the vertical by ψ, the wall-side finger
reaches only 51·cos ψ + 20·sin ψ (its tip is 20 mm beyond the TCP) towards the wall.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from executive.motion.collision import FINGERS, HANDLE_GRIP
from executive.motion.grasps import (CollisionModels, GraspChecks, Grasps, Kind, Mode, fixed, handle_candidates,
                                     height_band, holder_candidates, select, station_candidates)
from executive.motion.candidates import HANDLE_MARGIN, geometric_rejection
from executive.motion.ik import solve_ik
from executive.motion.poses import CLEAR_OF_SASH, FINGERTIP, HOLDER_RETREAT, PRE_HANDLE, GraspGeometry
from executive.outcome import Reason
from executive.sim.model import ArmModel
from executive.sim.scene import build_scene
from executive.task.layout import PAD_HALF_HEIGHT
from executive.task.motion import PlanningConfig

from conftest import DEFAULT_TASK, scene_spec

NEAR = tuple((f, "vessel") for f in FINGERS)
OPEN = 0.25  # the default task's window opening (m)


class Cell:
    """The default scene with the arm where open_window leaves it (at the raised handle's stand-off)."""

    def __init__(self) -> None:
        self.spec = scene_spec()
        self.layout = build_scene(self.spec)
        self.G = GraspGeometry(self.layout)
        self.arm = ArmModel()
        self.cfg = PlanningConfig()
        self.models = CollisionModels(self.layout, padding=self.cfg.padding)
        out, self.q0 = solve_ik(self.arm, self.G.pre_handle(OPEN), np.array(self.spec.robot.home))
        assert out.success, out.detail

    def bottom(self, x_S: float, y_S: float) -> np.ndarray:
        """A vessel bottom on the station floor at station-frame (x, y) (m)."""
        return self.layout.X_WS[:3, :3] @ np.array([x_S, y_S, 0.010]) + self.layout.X_WS[:3, 3]

    def beside_wall(self, clearance: float, side: int = 1, x_S: float | None = None) -> np.ndarray:
        """The vessel ``clearance`` (m) from a side wall's inner face, at the default vessel's depth."""
        st, v = self.spec.station, self.spec.vessel
        x = x_S if x_S is not None else float((self.layout.X_WS[:3, :3].T @ (self.layout.vessel_home_W
                                                                             - self.layout.X_WS[:3, 3]))[0])
        return self.bottom(x, side * (st.width / 2 - st.wall - v.radius - clearance))

    def pick(self, bottom: np.ndarray) -> GraspChecks:
        free = self.models.get(sash_opening=OPEN, vessel_W=bottom, allowed=NEAR)
        held = lambda c: self.models.held(OPEN, c.height)  # noqa: E731
        return GraspChecks(self.G, self.arm, self.q0, free=fixed(free), held=held, moved=held, ik=self.cfg.ik, seed=1)


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


# ---------------------------------------------------------------------------- candidates
def test_the_nominal_candidate_is_the_old_fixed_grasp_pose_for_pose(cell):
    """yaw 0 at the spec's height must reproduce the poses the task used before candidates existed."""
    G, c = cell.G, station_candidates(cell.G)[0]
    assert c.nominal and c.yaw == 0.0 and c.height == cell.spec.vessel.grasp_height
    assert np.array_equal(c.X_grasp, G.vessel_grasp()) and np.array_equal(c.X_lift, G.vessel_lifted())
    assert np.array_equal(c.X_pre, G.pre_vessel()) and np.array_equal(c.X_carry, G.pre_vessel(lifted=True))
    h = holder_candidates(G)[0]
    assert np.array_equal(h.X_pre, G.holder_retreat()) and np.array_equal(h.X_lift, G.above_holder())
    assert np.allclose(G.holder_retreat()[:3, 3], G.holder_grasp()[:3, 3] - HOLDER_RETREAT * G.approach)
    bar = handle_candidates(G, 0.0, OPEN)[0]
    assert bar.nominal and np.array_equal(bar.X_pre, G.pre_handle(0.0)) and np.array_equal(bar.X_carry, G.pre_handle(OPEN))


def test_every_vessel_candidate_keeps_the_tcp_y_axis_vertical_so_the_vessel_stays_upright(cell):
    """The vessel rides along TCP +y: any turn about the vertical keeps it upright, anything else would tilt it."""
    for c in (*station_candidates(cell.G), *holder_candidates(cell.G)):
        for X in (c.X_pre, c.X_grasp, c.X_lift, c.X_carry):
            assert np.allclose(X[:3, 1], (0.0, 0.0, 1.0), atol=1e-12)


def test_a_turned_stand_off_lies_on_its_approach_line_with_the_fingertips_clear_of_the_sash(cell):
    """The transit ends at X_pre and the line runs to X_grasp: X_pre must be behind the grasp on the TCP's z
    axis, and the 20 mm fingertips 50 mm in front of the sash's front face however oblique the approach."""
    G = cell.G
    for c in station_candidates(G):
        d = c.X_grasp[:3, 3] - c.X_pre[:3, 3]
        a = c.X_grasp[:3, 2]
        assert np.allclose(d / np.linalg.norm(d), a, atol=1e-9)
        tip = c.X_pre[:3, 3] + FINGERTIP * a
        assert float((G.sash_front_W - tip) @ G.approach) == pytest.approx(CLEAR_OF_SASH, abs=1e-9)


def test_candidate_heights_keep_the_pads_on_the_glass_and_above_the_socket_rim(cell):
    """The same grasp seats the vessel in the holder: the 21 mm pads must clear its 30 mm rim and the glass's top."""
    lo, hi = height_band(cell.G)
    spec = cell.spec
    assert lo - PAD_HALF_HEIGHT > spec.holder.depth and hi + PAD_HALF_HEIGHT < spec.vessel.height
    heights = {c.height for c in station_candidates(cell.G)}
    assert spec.vessel.grasp_height in heights and len(heights) > 1
    assert all(lo - 1e-9 <= h <= hi + 1e-9 for h in heights)


def test_handle_candidates_slide_along_the_bar_and_stay_off_its_end_supports(cell):
    """The fingers are 21 mm wide and each end of the 160 mm bar stands on a 20 mm support."""
    G = cell.G
    cands = handle_candidates(G, 0.0, OPEN)
    offsets = [c.offset for c in cands]
    assert offsets[0] == 0.0 and len(offsets) == len(set(offsets)) > 3
    half = cell.spec.station.sash.handle_length / 2
    for c in cands:
        assert abs(c.offset) + PAD_HALF_HEIGHT <= half - 0.02 - HANDLE_MARGIN + 1e-9
        assert np.allclose(c.X_grasp[:3, :3], G.R_handle) and c.yaw == 0.0
        assert np.allclose(c.X_grasp[:3, 3] - c.X_pre[:3, 3], PRE_HANDLE * G.approach)


def test_an_approach_through_the_side_wall_is_rejected_before_any_ik(cell):
    """A vessel near the +y wall approached turned away from it (−60°) would need the line through the wall."""
    c = next(c for c in station_candidates(cell.G, cell.beside_wall(0.015)) if c.yaw == pytest.approx(-math.radians(60)))
    why = geometric_rejection(c, cell.G)
    assert why is not None and "front frame" in why


# ---------------------------------------------------------------------------- selection
def test_the_default_vessel_takes_the_nominal_grasp_and_checks_nothing_else(cell):
    """The task as designed must run as before: a feasible nominal grasp is taken at once."""
    out, choice = select(station_candidates(cell.G), cell.pick(cell.layout.vessel_home_W))
    assert out.success, out.detail
    assert choice.candidate.nominal and out.metrics["grasp_nominal"] is True
    assert out.metrics["evaluated"] == 1 and out.metrics["not_evaluated"] == out.metrics["candidates"] - 1


def test_a_vessel_15_mm_from_the_far_side_wall_is_gripped_turned_by_55_to_65_degrees(cell):
    """The nominal fingers need 16 mm and its body passes the post 10 mm further in; turned 55–65° towards the wall
    the wall-side finger reaches 51·cos ψ + 20·sin ψ ≤ 47 mm and the approach crosses the front frame mid-opening."""
    checks = cell.pick(cell.beside_wall(0.015))
    cands = station_candidates(cell.G, cell.beside_wall(0.015))
    nominal, _ = select(cands[:1], checks)
    assert nominal.reason is Reason.NO_GRASP and nominal.metrics["rejected_grasp_collision"] == 1
    out, choice = select(cands, checks)
    assert out.success, out.detail
    assert math.radians(55) - 1e-9 <= choice.candidate.yaw <= math.radians(65) + 1e-9
    assert choice.score.clearance_m > 0.003  # the padded checks passed: the real shapes keep more than the padding
    m = out.metrics
    rejected = sum(v for k, v in m.items() if k.startswith("rejected_"))
    assert rejected + m["not_evaluated"] + 1 <= m["candidates"] and m["rejected_geometry"] > 0
    assert f"yaw +{math.degrees(choice.candidate.yaw):.0f}°" in m["grasp"]


def test_a_vessel_5_mm_from_a_side_wall_is_no_grasp_with_the_rejections_counted_by_cause(cell):
    """The 37.5 mm Hand-E body cannot pass the post 30 mm from the vessel's axis line: no candidate fits."""
    b = cell.beside_wall(0.005)
    out, choice = select(station_candidates(cell.G, b), cell.pick(b))
    assert choice is None and out.reason is Reason.NO_GRASP
    m = out.metrics
    assert sum(v for k, v in m.items() if k.startswith("rejected_")) == m["candidates"]
    assert "geometry" in out.detail and "candidates" in out.detail and "mm" in out.detail


def test_a_vessel_out_of_the_arms_reach_is_ik_unreachable_whichever_way_it_is_gripped(cell):
    """Every possible candidate failing IK is a reach problem, not a grasp problem: the IK's own reason and distance."""
    b = cell.layout.vessel_home_W + np.array([0.9, 0.0, 0.0])
    out, choice = select(station_candidates(cell.G, b), cell.pick(cell.layout.vessel_home_W))
    assert choice is None and out.reason is Reason.IK_UNREACHABLE, out.detail
    m = out.metrics
    assert "mm" in out.detail and m["rejected_ik"] > 0 and m["rejected_ik"] + m["rejected_geometry"] == m["candidates"]


def test_the_default_handle_is_gripped_at_the_bar_centre(cell):
    """Nothing blocks the bar's centre in the default cell: the sash steps must grip where they always did."""
    grip = tuple(HANDLE_GRIP)
    free = cell.models.get(sash_opening=0.0, vessel_W=cell.layout.vessel_home_W, allowed=grip)
    moved = cell.models.get(sash_opening=OPEN, vessel_W=cell.layout.vessel_home_W, allowed=grip)
    checks = GraspChecks(cell.G, cell.arm, np.array(cell.spec.robot.home), free=fixed(free), held=fixed(None),
                         moved=fixed(moved), ik=cell.cfg.ik, seed=1)
    out, choice = select(handle_candidates(cell.G, 0.0, OPEN), checks)
    assert out.success, out.detail
    assert choice.candidate.kind is Kind.HANDLE and choice.candidate.offset == 0.0 and out.metrics["evaluated"] == 1


def test_placing_the_default_vessel_in_the_holder_takes_the_nominal_yaw(cell):
    """The holder is open on every side: the vessel is set in as it always was, with the fingers' retreat checked."""
    h = cell.spec.vessel.grasp_height
    out, q = solve_ik(cell.arm, cell.G.pre_vessel(lifted=True), cell.q0)
    assert out.success
    after = cell.models.get(sash_opening=OPEN, vessel_W=cell.layout.holder_seat_W, allowed=NEAR)
    checks = GraspChecks(cell.G, cell.arm, q, free=fixed(after), held=fixed(cell.models.held(OPEN, h)),
                         moved=fixed(None), ik=cell.cfg.ik, seed=1)
    out, choice = select(holder_candidates(cell.G, heights=[h]), checks, mode=Mode.PLACE)
    assert out.success, out.detail
    assert choice.candidate.nominal and choice.candidate.kind is Kind.HOLDER


def test_the_put_down_after_a_drive_chooses_its_way_into_the_station_again_at_the_height_it_holds(cell):
    """A pick's choice was checked from where the base stood then: put back 15 mm from the far side wall, the pick's
    nominal yaw collides, and the put-down turns the way in (55–65°, as a pick there would) at the held height."""
    from types import SimpleNamespace

    from executive.execution.steps.vessel import place_in_station
    from executive.task.spec import load_task

    task = load_task(DEFAULT_TASK)
    spec = scene_spec(vessel={"xy": [float(x) for x in cell.beside_wall(0.015)[:2]]})
    layout = build_scene(spec)
    G = GraspGeometry(layout)
    picked = station_candidates(G)[0]  # the nominal yaw, at the nominal height: what a pick from elsewhere kept
    out, q = solve_ik(cell.arm, G.pre_vessel(lifted=True), cell.q0)
    assert out.success
    ep = SimpleNamespace(grasps=Grasps(CollisionModels(layout, padding=cell.cfg.padding)), refresh_models=lambda: None,
                         belief=SimpleNamespace(sash_opening=OPEN), layout=layout, geometry=G, kin=cell.arm, q_hold=q,
                         task=task, streams=SimpleNamespace(ik=np.random.default_rng(1)), plan_time=0.0, dock=None)
    ep.grasps.station = picked
    leaf = next(u for u in place_in_station(task) if u.name == "choose_station_place")
    out = leaf.run(ep)
    assert out.success, out.detail
    chosen = ep.grasps.station
    assert math.radians(55) - 1e-9 <= chosen.yaw <= math.radians(65) + 1e-9 and chosen.height == picked.height
    assert out.metrics["evaluated"] > 1 and out.metrics["grasp_nominal"] is False


def test_no_grasp_is_a_reason_of_the_closed_set():
    """Reports and campaigns read reasons by value: the new one must be there under its documented name."""
    assert Reason("no_grasp") is Reason.NO_GRASP


# ---------------------------------------------------------------------------- the floor, before and after
def _floor_grid(cell: Cell, step: float = 0.02) -> list[tuple[float, float]]:
    """Station-frame (x, y) every ``step`` wherever the vessel fits (the layout rule: clear of the walls)."""
    st, v = cell.spec.station, cell.spec.vessel
    x0, x1, y1 = st.wall + v.radius, st.depth - st.wall - v.radius, st.width / 2 - st.wall - v.radius
    xs = [x for x in np.arange(math.ceil(x0 / step) * step, x1, step) if x0 < x < x1]
    ys = [y for y in np.arange(-math.floor(y1 / step) * step, y1, step) if abs(y) < y1]
    return [(round(float(x), 4), round(float(y), 4)) for x in xs for y in ys]


@pytest.mark.slow
def test_candidates_grasp_at_least_wherever_the_nominal_did_and_more_near_the_side_walls(cell):
    """Every 2 cm of the station floor: the nominal is the first candidate, so adding candidates can only help;
    within 25 mm of a side wall the nominal fingers hit the wall or the post, turned ones need not."""
    st, v = cell.spec.station, cell.spec.vessel
    inner = st.width / 2 - st.wall
    before, after, near = {}, {}, set()
    for x, y in _floor_grid(cell):
        b = cell.bottom(x, y)
        checks = cell.pick(b)
        cands = station_candidates(cell.G, b)
        before[x, y] = select(cands[:1], checks)[0].success
        after[x, y] = select(cands, checks)[0].success
        if inner - (abs(y) + v.radius) <= 0.025 + 1e-9:
            near.add((x, y))
    worse = [p for p in before if before[p] and not after[p]]
    assert not worse, worse

    def frac(d: dict, pts) -> float:
        pts = list(pts)
        return sum(d[p] for p in pts) / len(pts)

    far = set(before) - near
    report = {"points": len(before), "near_wall_points": len(near),
              "before": frac(before, before), "after": frac(after, after),
              "near_walls_before": frac(before, near), "near_walls_after": frac(after, near),
              "elsewhere_before": frac(before, far), "elsewhere_after": frac(after, far)}
    print("graspable fraction of the station floor (2 cm grid):", json.dumps(report))
    assert report["near_walls_after"] > report["near_walls_before"]
    assert report["after"] > report["before"]


@pytest.mark.slow
def test_mbsmc_completes_the_whole_task_from_15_mm_beside_the_far_side_wall(cell):
    """15 mm from the +y wall (the far one from the robot): the pick turns 55–65°, the rest of the task follows it.
    (Beside the −y wall the same turn would bring the forearm down onto the bench: see the report.)"""
    from executive.execution.runner import run_task
    from executive.task.spec import TaskSpec, load_task

    task = load_task(DEFAULT_TASK)
    b = cell.beside_wall(0.015)
    doc = task.model_dump(mode="json")
    doc["scene"]["vessel"]["xy"] = [float(b[0]), float(b[1])]
    task = TaskSpec.model_validate_json(json.dumps(doc), strict=True)
    result = run_task(task, controller="mbsmc", metrics=False, keep_log=False)
    failed = [(s.name, s.reason.value, s.detail) for s in result.steps if not s.success]
    assert result.success, failed
    grasp = result.steps[1].metrics
    assert grasp["choose_vessel_grasp.grasp_nominal"] is False
    assert math.radians(55) - 1e-9 <= math.radians(grasp["choose_vessel_grasp.grasp_yaw_deg"]) <= math.radians(65) + 1e-9


@pytest.mark.slow
def test_the_default_task_takes_every_nominal_grasp():
    """Nothing in the default cell blocks a nominal grasp: every choose sub-state that runs keeps it, checking one."""
    from executive.execution.runner import run_task
    from executive.task.spec import load_task

    result = run_task(load_task(DEFAULT_TASK), controller="mbsmc", metrics=False, keep_log=False)
    chosen = [u for s in result.steps for u in s.substates if u.name.startswith("choose_")]
    assert chosen
    for u in chosen:
        assert u.reason is Reason.OK and u.metrics["grasp_nominal"] is True and u.metrics["evaluated"] == 1, u.detail
