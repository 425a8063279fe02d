"""The Ridgeback's floor navigation: exact clearances, collision-free SE(2) paths, limit-true timing, carry limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from executive.evaluation.slosh import SloshModel
from executive.motion.drive_limits import carry_limits, slowed_until_safe, wave_along
from executive.motion.navigation import RIDGEBACK, BaseLimits, Rect, Shape, plan_path, pose_clear, time_path
from executive.outcome import Reason
from executive.task.scene import VesselSpec
from executive.task.spec import load_task

from conftest import DEFAULT_TASK

G = 9.81
SQUARE = Shape(0.5, 0.5)
#: the Ridgeback's footprint (0.96 m × 0.79 m) with a disc where the arm's envelope overhangs the front
RIDGEBACK_SHAPE = Shape(0.48, 0.395, ((0.55, 0.0, 0.2),))
FLOOR = (-3.0, 6.0, -4.0, 4.0)
WALL = Rect(1.5, 0.0, 0.1, 1.2)  # between (0, 0) and (3, 0)


def _corners(cx, cy, hx, hy, yaw) -> np.ndarray:
    """A rectangle's corners in order round it (world), (4, 2)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]) @ np.array([[c, s], [-s, c]]) + [cx, cy]


def _outline(corners: np.ndarray, step=2e-4) -> np.ndarray:
    """Points every ``step`` m along a polygon's outline, (k, 2)."""
    edges = zip(corners, np.roll(corners, -1, axis=0))
    return np.vstack([a + np.linspace(0.0, 1.0, int(np.linalg.norm(b - a) / step) + 2)[:, None] * (b - a)
                      for a, b in edges])


def _to_outline(points: np.ndarray, corners: np.ndarray) -> float:
    """The least distance (m) from sampled points to a polygon's edges (point–segment, exact)."""
    best = math.inf
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        s = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        best = min(best, float(np.min(np.linalg.norm(points - a - s[:, None] * (b - a), axis=1))))
    return best


def _dense_poses(path, step=0.005, yaw_step=math.radians(0.5)) -> np.ndarray:
    """The path's poses every ``step`` m of translation and ``yaw_step`` of yaw (shortest angle), ends included."""
    out = []
    for a, b in zip(path[:-1], path[1:]):
        d = np.array([b[0] - a[0], b[1] - a[1], (b[2] - a[2] + math.pi) % (2 * math.pi) - math.pi])
        n = max(1, math.ceil(math.hypot(d[0], d[1]) / step), math.ceil(abs(d[2]) / yaw_step))
        out.append(np.array(a) + np.linspace(0.0, 1.0, n + 1)[:, None] * d)
    return np.vstack(out)


# --- pose_clear ---------------------------------------------------------------------------------------------


def test_a_square_one_metre_from_a_rectangle_reports_one_metre_minus_the_padding():
    # faces parallel, 1.5 − 0.5 = 1.0 m apart: the clearance is that gap less the asked padding
    assert pose_clear((0.0, 0.0, 0.0), SQUARE, [Rect(2.0, 0.3, 0.5, 0.8)], 0.1) == pytest.approx(0.9, abs=1e-12)


def test_a_turned_square_reports_the_corner_distance_a_dense_outline_sampling_finds():
    # at 45° the corner leads, √2·0.5 m from the centre: 1.5 − 0.7071 m to the face; and random poses agree
    assert pose_clear((0.0, 0.0, math.pi / 4), SQUARE, [Rect(2.0, 0.0, 0.5, 0.5)], 0.0) == pytest.approx(
        1.5 - math.sqrt(0.5), abs=1e-12)
    rng = np.random.default_rng(4)
    for _ in range(20):  # apart by construction: the square reaches x ≤ 1.01 m, the obstacle starts at x ≥ 1.03 m
        pose = (*rng.uniform(-0.3, 0.3, 2), rng.uniform(-math.pi, math.pi))
        ob = Rect(rng.uniform(1.6, 2.2), rng.uniform(-0.8, 0.8), *rng.uniform(0.05, 0.4, 2), rng.uniform(-math.pi, math.pi))
        a, b = _corners(*pose[:2], 0.5, 0.5, pose[2]), _corners(ob.cx, ob.cy, ob.hx, ob.hy, ob.yaw)
        brute = min(_to_outline(_outline(a), b), _to_outline(_outline(b), a))
        assert abs(pose_clear(pose, SQUARE, [ob], 0.0) - brute) < 1e-3, (pose, ob, brute)


def test_a_disc_on_the_shape_is_measured_from_its_rim():
    # a 0.2 m disc centred 1.0 m ahead of a small base, a wall face at x = 1.5: 0.3 m from the disc's rim
    shape = Shape(0.2, 0.2, ((1.0, 0.0, 0.2),))
    assert pose_clear((0.0, 0.0, 0.0), shape, [Rect(2.0, 0.0, 0.5, 0.5)], 0.0) == pytest.approx(0.3, abs=1e-12)
    # turned by 90° the disc points along +y, away from the wall: the base's corner is now the closest point
    assert pose_clear((0.0, 0.0, math.pi / 2), shape, [Rect(2.0, 0.0, 0.5, 0.5)], 0.0) == pytest.approx(1.3, abs=1e-12)


def test_overlapping_shapes_report_a_negative_clearance_the_size_of_the_overlap():
    # 0.1 m of overlap along x is the penetration depth: the least translation that separates them
    assert pose_clear((0.0, 0.0, 0.0), SQUARE, [Rect(0.9, 0.0, 0.5, 0.5)], 0.0) == pytest.approx(-0.1, abs=1e-12)
    assert pose_clear((0.0, 0.0, 0.3), SQUARE, [Rect(0.0, 0.0, 0.1, 0.1)], 0.0) < -0.5  # swallowed whole


# --- plan_path ----------------------------------------------------------------------------------------------


def test_a_clear_floor_gives_the_straight_segment():
    # nothing in the way: the straight segment is the shortest path, and the planner returns just its ends
    out, path = plan_path((0.0, 0.0, 0.0), (3.0, 1.0, 1.0), RIDGEBACK_SHAPE, [Rect(1.5, 3.0, 1.0, 0.2)], padding=0.05,
                          bounds=FLOOR, seed=1)
    assert out.success, out.detail
    assert path == [(0.0, 0.0, 0.0), (3.0, 1.0, 1.0)] and out.metrics["straight"] == 1


def test_a_wall_between_start_and_goal_is_driven_around_with_every_pose_clear():
    # the straight line runs through the wall; the path goes round it, clear at every 5 mm and 0.5° along the way
    start, goal = (0.0, 0.0, 0.0), (3.0, 0.0, 0.5)
    assert min(pose_clear(p, RIDGEBACK_SHAPE, [WALL], 0.05) for p in _dense_poses([start, goal])) < 0.0
    out, path = plan_path(start, goal, RIDGEBACK_SHAPE, [WALL], padding=0.05, bounds=FLOOR, seed=2)
    assert out.success, out.detail
    assert path[0] == start and path[-1] == goal and len(path) >= 3
    clear = [pose_clear(p, RIDGEBACK_SHAPE, [WALL], 0.05) for p in _dense_poses(path)]
    assert min(clear) >= 0.0, f"a pose {min(clear) * 1e3:.2f} mm inside the padding"


def test_a_start_in_collision_is_refused_naming_the_start():
    # the base stands 0.2 m deep in the wall: there is nothing to plan from, and the detail says where and how much
    out, path = plan_path((1.5, 0.0, 0.0), (4.0, 0.0, 0.0), RIDGEBACK_SHAPE, [WALL], padding=0.05, bounds=FLOOR, seed=0)
    assert out.reason is Reason.NO_PLAN and path == []
    assert out.detail.startswith("start in collision") and "mm" in out.detail


def test_a_boxed_in_goal_gives_no_plan():
    # four walls round the goal, each gap smaller than the base: no exact path exists, so none is returned
    box = [Rect(3.0, 1.2, 1.3, 0.1), Rect(3.0, -1.2, 1.3, 0.1), Rect(1.8, 0.0, 0.1, 1.3), Rect(4.2, 0.0, 0.1, 1.3)]
    out, path = plan_path((0.0, 0.0, 0.0), (3.0, 0.0, 0.0), RIDGEBACK_SHAPE, box, padding=0.05, bounds=FLOOR, seed=0,
                          max_iterations=150)
    assert out.reason is Reason.NO_PLAN and path == []
    assert "150 iterations" in out.detail


def test_the_same_seed_gives_the_same_path():
    # OMPL is re-seeded per plan: a plan with another seed in between changes nothing
    args = ((0.0, 0.0, 0.0), (3.0, 0.0, 0.5), RIDGEBACK_SHAPE, [WALL])
    first = plan_path(*args, padding=0.05, bounds=FLOOR, seed=5)[1]
    plan_path(*args, padding=0.05, bounds=FLOOR, seed=6)
    assert first and plan_path(*args, padding=0.05, bounds=FLOOR, seed=5)[1] == first


# --- time_path ----------------------------------------------------------------------------------------------

#: straight, translate-and-turn, sideways (the mecanum base), a turn in place, and a short drive the turn dominates
PATH = [(0.0, 0.0, 0.0), (2.5, 0.0, 0.0), (2.5, 1.5, 2.0), (0.5, 2.0, 2.0), (0.5, 2.0, -1.0), (0.8, 2.0, 2.0)]
DT = 0.005


@pytest.fixture(scope="module")
def timed():
    out, traj = time_path(PATH, RIDGEBACK, DT)
    assert out.success, out.detail
    return out, traj


def test_the_timed_path_keeps_the_speed_and_acceleration_limits(timed):
    # the translation speed in any direction, the yaw rate and their derivatives stay within the Ridgeback's limits,
    # and the 2.5 m straight reaches full speed (the profile is time-optimal, not merely slow)
    _, traj = timed
    tol = 1 + 1e-6
    speed, acc = np.linalg.norm(traj.vel[:, :2], axis=1), np.linalg.norm(traj.acc[:, :2], axis=1)
    assert speed.max() <= RIDGEBACK.v_lin * tol and acc.max() <= RIDGEBACK.a_lin * tol
    assert np.abs(traj.vel[:, 2]).max() <= RIDGEBACK.v_yaw * tol and np.abs(traj.acc[:, 2]).max() <= RIDGEBACK.a_yaw * tol
    assert speed.max() > 0.99 * RIDGEBACK.v_lin


def test_the_trajectory_ends_at_rest_on_the_goal(timed):
    # the last sample is the goal pose, with no velocity or acceleration left
    _, traj = timed
    assert np.allclose(traj.pose[-1], PATH[-1], atol=1e-6)
    assert np.abs(traj.vel[-1]).max() < 1e-6 and np.abs(traj.acc[-1]).max() < 1e-6


def test_the_base_stops_at_each_waypoint(timed):
    # stop-to-stop: at each waypoint's time the base stands on it (within what half a sample of jerk-limited start moves)
    out, traj = timed
    for wp, t in zip(PATH, out.metrics["waypoint_times_s"]):
        k = int(round(t / DT))
        assert np.allclose(traj.pose[k], wp, atol=1e-4), (wp, traj.pose[k])
        assert np.linalg.norm(traj.vel[k, :2]) < 1e-3 and abs(traj.vel[k, 2]) < 5e-3


def test_a_turn_in_place_keeps_the_yaw_limits_and_stays_put():
    # 2.5 rad on the spot: the yaw rate reaches but never exceeds 4 rad/s, its acceleration 25 rad/s²; no translation
    out, traj = time_path([(1.0, 2.0, 0.0), (1.0, 2.0, 2.5)], RIDGEBACK, 0.002)
    assert out.success, out.detail
    w, al = np.abs(traj.vel[:, 2]), np.abs(traj.acc[:, 2])
    assert w.max() <= RIDGEBACK.v_yaw * (1 + 1e-6) and al.max() <= RIDGEBACK.a_yaw * (1 + 1e-6)
    assert w.max() > 0.99 * RIDGEBACK.v_yaw
    assert np.abs(traj.pose[:, :2] - [1.0, 2.0]).max() < 1e-12 and traj.pose[-1, 2] == pytest.approx(2.5, abs=1e-9)


def test_yaw_turns_the_short_way_across_pi():
    # from 3.0 rad to −3.0 rad is 0.28 rad through ±π, not 6 rad back round
    _, traj = time_path([(0.0, 0.0, 3.0), (0.0, 0.0, -3.0)], RIDGEBACK, 0.002)
    assert traj.pose[-1, 2] == pytest.approx(2 * math.pi - 3.0, abs=1e-9)
    assert np.all(np.diff(traj.pose[:, 2]) >= -1e-12)


def test_a_waypoint_that_is_not_a_number_is_refused_as_an_invalid_trajectory():
    # NaN would silently poison every sample after it: it is a failure with the waypoints in the detail
    out, traj = time_path([(0.0, 0.0, 0.0), (math.nan, 0.0, 0.0)], RIDGEBACK, 0.01)
    assert out.reason is Reason.TRAJECTORY_INVALID and traj is None and "nan" in out.detail


def test_the_pose_is_the_integral_of_the_velocity(timed):
    # each step's change is the trapezoid of the derivative, up to the rule's own error: dt³·j/12 for the pose
    # (|v''| = |jerk| ≤ j), j·dt²/4 for the velocity (the acceleration kinks by at most 2j where the jerk switches)
    _, traj = timed
    j = np.array([RIDGEBACK.j_lin, RIDGEBACK.j_lin, RIDGEBACK.j_yaw])
    for x, v, bound in ((traj.pose, traj.vel, j * DT**3 / 12), (traj.vel, traj.acc, j * DT**2 / 4)):
        err = np.abs(np.diff(x, axis=0) - 0.5 * DT * (v[1:] + v[:-1]))
        assert np.all(err <= bound + 1e-12), (err.max(axis=0), bound)


# --- carry_limits -------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def vessel() -> VesselSpec:
    return load_task(str(DEFAULT_TASK)).scene.vessel


def _fuller(v: VesselSpec, freeboard: float) -> VesselSpec:
    """The same beaker filled to ``freeboard`` below the rim (fill mass in proportion), validated as a task would be."""
    h = v.height - v.wall_thickness - freeboard
    return VesselSpec.model_validate({**v.model_dump(), "fill_height": h, "fill_mass": v.fill_mass * h / v.fill_height})


def _drive(slosh: SloshModel, limits: BaseLimits, distance: float) -> tuple[float, bool]:
    """Least headroom (m) below the spill threshold over a rest-to-rest drive and 1.5 periods after it; spilled?"""
    _, traj = time_path([(0.0, 0.0, 0.0), (distance, 0.0, 0.0)], limits, slosh.dt)
    acc = np.r_[np.diff(traj.vel[:, 0]) / slosh.dt, np.zeros(int(1.5 / (slosh.frequency * slosh.dt)) + 1)]
    slosh.reset()
    room, spilled = math.inf, False
    for a in acc:
        slosh.step_slopes(-a / G, 0.0)
        room, spilled = min(room, slosh.freeboard - slosh.margin - slosh.wave), spilled or slosh.spill_risk
    slosh.reset()
    return room, spilled


def test_the_default_vessel_lets_the_ridgeback_use_its_own_acceleration(vessel):
    # 200 mL with 35 mm freeboard: at 1 m/s² the wave stays far below the rim, so the base's own limit binds
    slosh = SloshModel.from_vessel(vessel, dt=0.002, gravity=G)
    limits, why = carry_limits(slosh)
    assert limits is RIDGEBACK and why["binding"] == "base"
    assert 0.0 < why["peak_wave"] < why["freeboard"] - 0.003 and why["headroom"] > 0.01


def test_a_nearly_full_vessel_is_limited_by_slosh_and_spills_at_twice_the_limits(vessel):
    # 5 mm freeboard: the derived limits keep the asked 0.5 mm below the spill threshold on every drive, 5 % more
    # loses it somewhere, and twice the limits spill on the worst drive
    slosh = SloshModel.from_vessel(_fuller(vessel, 0.005), dt=0.002, gravity=G)
    limits, why = carry_limits(slosh, margin=0.0005)
    assert why["binding"] == "slosh" and limits.a_lin < RIDGEBACK.a_lin
    assert limits.j_lin / limits.a_lin == pytest.approx(RIDGEBACK.j_lin / RIDGEBACK.a_lin)
    assert (slosh.p1, slosh.r1, slosh.s1) == (0.0, 0.0, 0.0)  # left reset
    for d in (0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, why["worst_distance"]):
        assert _drive(slosh, limits, d)[0] >= 0.0005 - 1e-12, d
    harder = BaseLimits(1.0, 1.05 * limits.a_lin, 1.05 * limits.j_lin, 4.0, 25.0, 100.0)
    assert min(_drive(slosh, harder, d)[0] for d in (0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0)) < 0.0005
    assert _drive(slosh, limits.scaled(2.0), why["worst_distance"])[1]


def test_a_grip_just_above_the_weight_binds(vessel):
    # the pads hold 0.1 % over the weight: only √((F/m)² − g²) ≈ 0.44 m/s² of horizontal acceleration is left
    m = vessel.mass
    cap = 1.001 * m * G
    slosh = SloshModel.from_vessel(vessel, dt=0.002, gravity=G)
    limits, why = carry_limits(slosh, grip_capacity=cap, vessel_mass=m)
    assert why["binding"] == "grip"
    assert limits.a_lin == pytest.approx(math.sqrt((cap / m) ** 2 - G**2), rel=1e-9) and limits.a_lin < 0.5
    assert m * math.hypot(G, limits.a_lin) <= cap * (1 + 1e-12)


def test_the_wave_along_a_straight_drive_is_the_one_its_acceleration_profile_gives(vessel):
    # wave_along derives the vessel's acceleration from its path, the profile check from Ruckig's velocity: the same
    # drive must give the same least headroom (to the finite differences' 0.1 mm)
    slosh = SloshModel.from_vessel(_fuller(vessel, 0.008), dt=0.002, gravity=G)
    _, traj = time_path([(0.0, 0.0, 0.0), (0.4, 0.0, 0.0)], RIDGEBACK, slosh.dt)
    room, _ = wave_along(slosh, traj, (0.3, 0.0), G)
    assert room == pytest.approx(_drive(slosh, RIDGEBACK, 0.4)[0], abs=1e-4)


def test_a_turn_in_place_moves_the_liquid_only_of_a_vessel_held_off_the_centre(vessel):
    # a vessel on the turning axis feels no acceleration; 0.3 m out, r·α of a quick quarter turn raises a wave
    slosh = SloshModel.from_vessel(vessel, dt=0.002, gravity=G)
    _, traj = time_path([(0.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2)], RIDGEBACK, slosh.dt)
    _, on_axis = wave_along(slosh, traj, (0.0, 0.0), G)
    _, off_axis = wave_along(slosh, traj, (0.3, 0.0), G)
    assert on_axis < 1e-6 and off_axis > 2e-3


def test_a_drive_that_would_spill_is_slowed_until_it_keeps_the_margin(vessel):
    # 5 mm freeboard at the Ridgeback's own 1 m/s²: the wave passes the threshold; slowed, the same path keeps 1 mm
    slosh = SloshModel.from_vessel(_fuller(vessel, 0.005), dt=0.002, gravity=G)
    path = [(0.0, 0.0, 0.0), (1.0, 0.5, 0.3)]
    _, fast = time_path(path, RIDGEBACK, slosh.dt)
    assert wave_along(slosh, fast, (0.3, 0.0), G)[0] < 0.0
    out, traj, lim = slowed_until_safe(path, RIDGEBACK, slosh, (0.3, 0.0), margin=0.001, gravity=G)
    assert out.success and out.metrics["slowed"] > 0 and lim.a_lin < RIDGEBACK.a_lin
    assert wave_along(slosh, traj, (0.3, 0.0), G)[0] >= 0.001
    np.testing.assert_allclose(traj.pose[-1], path[-1], atol=1e-9)  # slowed, not shortened
    failed, none, _ = slowed_until_safe(path, RIDGEBACK, slosh, (0.3, 0.0), margin=0.001, gravity=G, tries=0)
    assert failed.reason is Reason.SPILL_RISK and none is None
