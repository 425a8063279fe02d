"""The open vessel is carried upright round a box on the straight line: RRT* in the upright slice.

No physics: the scene is the default task's plus a box on the bench between the station and
the holder (12 × 6 cm, up to 1.05 m: taller than the carry height), known to the collision
model, which blocks the straight carry line in both directions.
"""

import math
from itertools import pairwise

import numpy as np
import pinocchio as pin
import pytest

from conftest import scene_spec
from executive.motion import Attached, CollisionChecker, cartesian_path, solve_ik
from executive.motion.ik import line_starts
from executive.motion.linear import line_trajectory
from executive.motion.carry import UprightPlanner, slice_invariants
from executive.motion.poses import GraspGeometry
from executive.sim.model import ArmModel
from executive.sim.scene import build_scene
from executive.task.motion import CartesianSpec, IKConfig, PlanningConfig, SmoothingConfig

WALL = {"xyz": [0.76, -0.145, 0.90], "size": [0.12, 0.06, 0.30]}  #: on the carry line, top at 1.05 m


@pytest.fixture(scope="module")
def cell():
    spec = scene_spec(obstacles={"wall": WALL})
    lay = build_scene(spec)
    base = lay.bodies["robot"]
    arm = ArmModel(base_xyz=base.xyz, base_yaw=base.yaw)
    v = spec.vessel
    held = Attached.vessel_in_grasp(v.radius, v.height, v.grasp_height)
    checker = CollisionChecker(lay, sash_opening=0.25, attached=held)
    G = GraspGeometry(lay)
    X_station, X_holder = G.pre_vessel(lifted=True), G.above_holder()
    tight = IKConfig(position_tol=1e-6, orientation_tol=1e-6)  # the carry starts where a refined line ended
    _, q_station = solve_ik(arm, X_station, np.array(spec.robot.home), checker=checker, cfg=tight)
    _, q_holder = solve_ik(arm, X_holder, q_station, checker=checker, cfg=tight)
    assert q_station is not None and q_holder is not None
    return {"arm": arm, "checker": checker, "held": held, "X_station": X_station, "X_holder": X_holder,
            "q_station": q_station, "q_holder": q_holder}


@pytest.fixture(scope="module")
def carry(cell):
    """The carry to the holder, planned and timed once (seed 0)."""
    up = UprightPlanner(cell["checker"], cell["arm"], seed=0)
    out, traj = up.plan(cell["q_station"], cell["X_holder"], dt=0.001)
    print(f"\nupright carry to the holder: {out.detail}")
    return up, out, traj


def _tilt(arm, axis_T, q) -> float:
    return math.acos(min(1.0, float((arm.fk(q)[1] @ axis_T)[2])))


def _dense(path, step=0.002):
    """Every configuration along the joint-linear path, ≤ ``step`` rad apart (max-norm)."""
    for a, b in pairwise(path):
        n = max(2, int(np.ceil(np.max(np.abs(b - a)) / step)))
        yield from (a + s * (b - a) for s in np.linspace(0, 1, n))


def test_the_straight_carry_line_runs_into_the_box(cell):
    """The executive's first try today: the upright TCP line meets the box about 220 mm along, both ways."""
    for q, X in ((cell["q_station"], cell["X_holder"]), (cell["q_holder"], cell["X_station"])):
        out, path = cartesian_path(cell["arm"], q, X, checker=cell["checker"])
        assert path is None and out.reason == "in_collision" and "obstacle_wall" in out.detail


def test_rrt_star_in_the_upright_slice_finds_an_exact_collision_free_path_round_the_box(cell, carry):
    """Every state of the path, checked densely, is free, keeps (q1 + q2 + q3, q5) and so the vessel upright."""
    up, out, _ = carry
    assert out.success, out.detail
    out_p, path = up.plan_path(cell["q_station"], cell["X_holder"])
    assert out_p.success and out_p.metrics["straight_edge"] == 0
    assert np.array_equal(path[0], cell["q_station"])
    assert np.linalg.norm(cell["arm"].fk(path[-1])[0] - cell["X_holder"][:3, 3]) < 1e-6
    c = slice_invariants(cell["q_station"])
    assert all(np.max(np.abs(slice_invariants(q) - c)) < 1e-12 for q in path)
    checker, axis = cell["checker"], cell["held"].X_TB[:3, 2]
    for q in _dense(path):
        assert checker.is_valid(q)
        assert _tilt(cell["arm"], axis, q) < 1e-6
    print(f"\nplanning: {out_p.metrics['plan_time_s'] * 1e3:.0f} ms, {out_p.metrics['iterations']} iterations")


def test_the_timed_carry_keeps_the_vessel_upright_within_the_joint_and_carry_limits(cell, carry):
    """Per-chord rest-to-rest profiles stay on the validated chords: FK tilt ≈ 0, TCP within the carry's limits."""
    up, out, traj = carry
    assert traj is not None, out.detail
    arm, axis, cart = cell["arm"], cell["held"].X_TB[:3, 2], CartesianSpec()
    peak = max(_tilt(arm, axis, q) for q in traj.q)
    assert peak <= up.tilt_bound and peak < math.radians(1e-3)
    assert np.allclose(traj.q[0], cell["q_station"]) and not np.any(traj.qd[-1])
    speed = max(float(np.linalg.norm(arm.tcp_jacobian(q)[:3] @ qd)) for q, qd in zip(traj.q[::10], traj.qd[::10]))
    assert speed <= cart.carry_speed * (1 + 1e-6)
    assert out.metrics["peak_tcp_acceleration"] <= cart.carry_acceleration
    assert out.metrics["peak_tcp_jerk"] <= cart.carry_jerk
    vmax = np.array(SmoothingConfig().limits()[0])
    assert np.all(np.abs(traj.qd) <= vmax * (1 + 1e-6))
    assert all(cell["checker"].is_valid(q) for q in traj.q[::4])
    print(f"\ncarry: {traj.duration:.2f} s, planned in {out.metrics['plan_time_s'] * 1e3:.0f} ms "
          f"({out.metrics['total_time_s'] * 1e3:.0f} ms with the snap and the timing)")


def test_the_return_carry_is_planned_round_the_box_the_same_way(cell):
    """Holder → station: the slice through the lifted-from-holder posture holds the station's pose too."""
    up = UprightPlanner(cell["checker"], cell["arm"], seed=1)
    out, traj = up.plan(cell["q_holder"], cell["X_station"], dt=0.001)
    assert traj is not None, out.detail
    assert out.metrics["peak_tilt_rad"] < math.radians(1e-3)
    assert np.linalg.norm(cell["arm"].fk(traj.q[-1])[0] - cell["X_station"][:3, 3]) < 1e-6
    print(f"\nreturn carry: {out.detail}")


def test_the_same_seed_gives_the_same_path_whatever_ran_before(cell):
    """OMPL is re-seeded per plan: an unrelated plan in between changes nothing."""
    up = UprightPlanner(cell["checker"], cell["arm"], seed=4)
    _, p1 = up.plan_path(cell["q_station"], cell["X_holder"])
    UprightPlanner(cell["checker"], cell["arm"], seed=9).plan_path(cell["q_holder"], cell["X_station"])
    _, p2 = up.plan_path(cell["q_station"], cell["X_holder"])
    assert p1 is not None and np.array_equal(p1, p2)


@pytest.mark.parametrize("joint, turn", [(5, 0.1), (3, 0.1)], ids=["wrist 3 tilts the vessel", "wrist 1 tilts wrist 2"])
def test_a_start_posture_off_every_upright_slice_is_no_plan_with_the_figures(cell, joint, turn):
    """Turning wrist 3 tilts the glass; turning wrist 1 tilts the wrist-2 axis too: no upright slice passes there."""
    q = cell["q_station"].copy()
    q[joint] += turn
    out, traj = UprightPlanner(cell["checker"], cell["arm"]).plan(q, cell["X_holder"])
    assert traj is None and out.reason == "no_plan"
    assert out.detail.startswith("start posture is not in an upright slice: vessel tilt 5.73°")


def test_a_tilted_goal_pose_cannot_be_reached_in_the_slice(cell):
    """The slice holds only upright poses: a goal tilted by 5° leaves that much orientation error."""
    X = cell["X_holder"].copy()
    c, s = math.cos(math.radians(5)), math.sin(math.radians(5))
    X[:3, :3] = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ X[:3, :3]
    out, path = UprightPlanner(cell["checker"], cell["arm"]).plan_path(cell["q_station"], X)
    assert path is None and out.reason == "ik_unreachable" and "5.00° remain" in out.detail


def test_a_goal_configuration_off_the_slice_is_snapped_onto_it(cell):
    """The executive's IK stops within 1e-3 rad; the snap moves the goal onto the start's slice, same pose."""
    _, q_ik = solve_ik(cell["arm"], cell["X_holder"], cell["q_station"], checker=cell["checker"])
    assert np.max(np.abs(slice_invariants(q_ik) - slice_invariants(cell["q_station"]))) > 1e-9
    out, path = UprightPlanner(cell["checker"], cell["arm"], seed=2).plan_path(cell["q_station"], q_goal=q_ik)
    assert path is not None, out.detail
    assert np.max(np.abs(slice_invariants(path[-1]) - slice_invariants(cell["q_station"]))) < 1e-12
    assert np.linalg.norm(cell["arm"].fk(path[-1])[0] - cell["arm"].fk(q_ik)[0]) < 1e-6


def test_an_approximate_upright_solution_is_never_accepted(cell):
    """Twenty RRT* iterations only get near the goal; OMPL's truthy approximate status must stay no_plan."""
    cfg = PlanningConfig(max_iterations=20, refine_iterations=0)
    out, path = UprightPlanner(cell["checker"], cell["arm"], planning=cfg).plan_path(cell["q_station"], cell["X_holder"])
    assert path is None and out.reason == "no_plan" and "approximate" in out.detail


def test_reaching_the_wall_clock_safety_limit_is_no_plan(cell):
    """As for joint-space plans, the clock is only a safety net: hitting it is a failure, never a plan."""
    cfg = PlanningConfig(time_limit=1e-4)
    out, path = UprightPlanner(cell["checker"], cell["arm"], planning=cfg).plan_path(cell["q_station"], cell["X_holder"])
    assert path is None and out.reason == "no_plan" and "safety limit" in out.detail


def test_an_upright_goal_is_met_to_the_slice_own_tilt(cell):
    """A start whose wrist-2 axis leans w and whose vessel leans b from it (as a grasp under load leaves it) yaws
    about that leaning axis on its slice: the vessel's tilt there spans [|w − b|, w + b], within the bound t + 2·w;
    and an upright goal a turn of the base away is accepted to that tilt, which no upright carry could remove."""
    q = cell["q_station"].copy()
    q[1] += math.radians(0.14)  # the wrist-2 axis leans 0.14°
    q[5] += math.radians(0.14)  # the vessel leans 0.14° from it
    up = UprightPlanner(cell["checker"], cell["arm"])
    out, chart = up.slice_through(q)
    assert chart is not None, out.detail
    arm = cell["arm"]
    w_axis = pin.computeJointJacobians(arm.model, arm.model.createData(), q)[3:, 4]
    b = math.acos(min(1.0, abs(float(w_axis @ (arm.fk(q)[1] @ up.axis_T))) / float(np.linalg.norm(w_axis))))
    w = up.wrist_tilt(q)
    tilts = [_tilt(arm, up.axis_T, chart.to_q(np.array([a, 0.0, 0.0, c])))
             for a in np.linspace(-1.0, 1.0, 5) for c in np.linspace(-math.pi, math.pi, 73)]
    assert max(tilts) <= up.slice_tilt(q) + 1e-9
    assert max(tilts) == pytest.approx(w + b, abs=math.radians(0.005))
    assert min(tilts) == pytest.approx(abs(w - b), abs=math.radians(0.005))
    out, qg = up.snap(chart, cell["X_holder"], q_hint=cell["q_holder"])
    assert qg is not None, out.detail
    assert out.metrics["goal_orientation_error_rad"] > IKConfig().orientation_tol  # the IK's tolerance alone refuses it


def test_a_timed_carry_beyond_the_tilt_bound_is_trajectory_invalid(cell):
    """A start 0.3° off upright is still a slice (tolerance 0.5°), but its chords tilt 0.3°: above a 0.1° bound."""
    q = cell["q_station"].copy()
    q[5] += math.radians(0.3)
    up = UprightPlanner(cell["checker"], cell["arm"], tilt_bound=math.radians(0.1))
    out, chart = up.slice_through(q)
    assert chart is not None, out.detail
    out, traj = up.time_path(np.array([q, chart.to_q(np.array([-0.1, 0.0, 0.0, 0.1]))]), dt=0.001)
    assert traj is None and out.reason == "trajectory_invalid" and "vessel tilt 0.30°" in out.detail


def test_the_vessel_axis_is_read_from_the_held_cylinder(cell):
    """The checker's ``held`` geometry stands along the TCP's +y in the nominal grasp: the axis the tilt is measured on."""
    up = UprightPlanner(cell["checker"], cell["arm"])
    assert np.allclose(up.axis_T, cell["held"].X_TB[:3, 2], atol=1e-12)


def _off_line(arm: ArmModel, q0: np.ndarray, X_goal: np.ndarray, qs: np.ndarray) -> float:
    """The largest distance (m) of the TCP at ``qs`` from the straight line fk(q0) → X_goal."""
    p0 = arm.fk(q0)[0]
    u = (X_goal[:3, 3] - p0) / np.linalg.norm(X_goal[:3, 3] - p0)
    return max(float(np.linalg.norm((d := arm.fk(q)[0] - p0) - (d @ u) * u)) for q in qs)


#: ECMS episode 56's retreat from the closed sash's handle, in the base's frame: wrist 2 crosses 0 on the way
RETREAT_Q0 = np.array([-1.685258, -1.385717, -1.693542, 3.08012, -0.117888, 1.569951])
RETREAT_MOVE, RETREAT_TURN = np.array([-0.099943, -0.000313, -0.001]), np.array([0.000919, -0.000101, -0.00001])


@pytest.mark.parametrize("case", ["wrist_crossing", "episode_56_retreat"])
def test_a_line_that_crosses_the_wrist_singularity_smoothly_is_timed_at_the_rates_its_knots_show(case):
    """With wrist 2 at 0 the wrist-1 and wrist-3 axes align and J is singular, yet a line whose twist stays in J's
    range crosses it with small joint steps (the validated path's). There J⁻¹·V is ill-posed: the analytic tangent
    asked for 25 551 rad/s here and 428 rad/s in episode 56, which refused the retreat. The line is timed at the
    rates its exact knots show (well under the rated π rad/s) and keeps the TCP on the line."""
    arm = ArmModel()
    if case == "wrist_crossing":
        qa, X = np.array([0.0, -1.2, 1.4, -1.77, 0.01, 0.0]), np.eye(4)
        X[:3, 3], X[:3, :3] = arm.fk(np.array([0.0, -1.2, 1.4, -1.77, -0.01, 0.0]))
        speed, limit = 0.15, 0.5
    else:
        qa, X = RETREAT_Q0, np.eye(4)
        p, R = arm.fk(qa)
        X[:3, 3], X[:3, :3] = p + RETREAT_MOVE, R @ pin.exp3(RETREAT_TURN)
        speed, limit = 0.05, 1.0
    out, path = cartesian_path(arm, qa, X, cfg=IKConfig())
    assert path is not None and np.min(path[:, 4]) < 0.0 < np.max(path[:, 4]), out.detail  # it crosses wrist 2's zero
    out, traj = line_trajectory(arm, path, X, speed=speed, acceleration=0.5, jerk=5.0, dt=0.001)
    assert traj is not None, out.detail
    assert np.max(np.abs(traj.qd)) < limit
    assert _off_line(arm, qa, X, traj.q) < 1e-4


def test_a_line_faster_than_a_quarter_of_what_the_joints_allow_is_refused_and_one_that_spins_the_wrist_is_not_a_line():
    """The rated-speed check stands: a line asked of the joints at more than four times their rated speed is refused
    (it is slowed up to 4×, not further). A line that turns the tool about the axis the aligned wrist has lost needs
    the wrist to spin: its path is refused before it is timed."""
    arm = ArmModel()
    qa = np.array([0.0, -1.2, 1.4, -1.77, 0.5, 0.0])
    X = np.eye(4)
    X[:3, 3], X[:3, :3] = arm.fk(qa)
    X[2, 3] += 0.1
    out, path = cartesian_path(arm, qa, X, cfg=IKConfig())
    assert path is not None, out.detail
    out, traj = line_trajectory(arm, path, X, speed=20.0, acceleration=200.0, jerk=5e4, dt=0.001)
    assert traj is None and out.reason == "trajectory_invalid" and "rated 3.14" in out.detail
    q = np.array([0.0, -1.2, 1.4, -1.77, 0.05, 0.0])
    pin.forwardKinematics(arm.model, arm.data, q)
    lost = np.cross(arm.data.oMi[4].rotation[:, 2], arm.data.oMi[5].rotation[:, 2])  # ⟂ wrist 2 and the aligned axes
    X[:3, 3], X[:3, :3] = arm.fk(q)
    X[2, 3] += 0.02
    X[:3, :3] = pin.exp3(0.05 * lost / np.linalg.norm(lost)) @ X[:3, :3]
    out, path = cartesian_path(arm, q, X, cfg=IKConfig())
    assert path is None and "singularity" in out.detail, out.detail


def test_a_wrist_leaning_past_the_tolerance_still_gives_a_slice_within_the_tilt_bound(cell):
    """A wrist-2 axis 0.6° off (past the 0.5° tolerance) with the vessel upright: the slice tilts the vessel at most
    w + b ≈ 1.2°, within the 2° bound, so it is planned on; past the bound (a 0.1° bound) it is refused."""
    q = cell["q_station"].copy()
    q[1] += math.radians(0.6)
    axis_T = cell["arm"].fk(q)[1].T @ np.array([0.0, 0.0, 1.0])  # a vessel held upright, 0.6° from the wrist axis
    up = UprightPlanner(cell["checker"], cell["arm"], vessel_axis_T=axis_T)
    assert up.wrist_tilt(q) > up.slice_tolerance and up.tilt(q) < 1e-6
    out, chart = up.slice_through(q)
    assert chart is not None, out.detail
    assert up.slice_tilt(q) == pytest.approx(math.radians(1.2), abs=1e-6)
    out, chart = UprightPlanner(cell["checker"], cell["arm"], vessel_axis_T=axis_T,
                                tilt_bound=math.radians(0.1)).slice_through(q)
    assert chart is None and out.reason == "no_plan" and "largest tilt" in out.detail


def test_the_line_into_the_station_is_clear_from_some_branches_of_its_start_and_those_are_found():
    """The insertion's start pose (outside the opening, vessel in hand) has branches whose 205 mm line swings the
    upper arm through the bench (ECMS episode 8's carry ended on one); line_starts returns only branches from which
    the line is clear, so a carry can be aimed at one."""
    spec = scene_spec()
    lay = build_scene(spec)
    base = lay.bodies["robot"]
    arm = ArmModel(base_xyz=base.xyz, base_yaw=base.yaw)
    v = spec.vessel
    checker = CollisionChecker(lay, sash_opening=0.25, attached=Attached.vessel_in_grasp(v.radius, v.height,
                                                                                         v.grasp_height))
    G = GraspGeometry(lay)
    X_start, X_next = G.pre_vessel(lifted=True), G.vessel_lifted()
    # a branch that reaches the start collision-free, shoulder back: its line hits the bench about half-way in
    blocked = np.array([-1.71, -2.77, 1.81, 0.96, -0.14, 0.0])
    _, q_blocked = solve_ik(arm, X_start, blocked, checker=checker, cfg=IKConfig(seeds=1))
    assert q_blocked is not None and np.max(np.abs(q_blocked - blocked)) < 0.05
    out, _ = cartesian_path(arm, q_blocked, X_next, checker=checker)
    assert not out.success and "bench" in out.detail, out.detail
    starts = line_starts(arm, X_start, X_next, near=q_blocked, checker=checker, seed=0)
    assert starts, "no branch with a clear line"
    for q in starts:
        p, R = arm.fk(q)
        assert np.allclose(p, X_start[:3, 3], atol=1e-4) and np.allclose(R, X_start[:3, :3], atol=1e-3)
        assert cartesian_path(arm, q, X_next, checker=checker)[0].success
        assert np.max(np.abs(q - q_blocked)) > 0.5  # another branch, not the blocked one nudged


def test_a_carry_end_on_another_ik_branch_of_the_same_pose_is_told_from_one_a_millimetre_away():
    # the place's lowering and retreat are checked from one branch; the carry must end there, not on another
    # solution of the same TCP pose (a base joint 2.6 rad away, as in the robust ECMS campaign's episode 50)
    from executive.execution.motions import off_branch

    arm = ArmModel()
    home = np.array(scene_spec().robot.home)
    p, R = arm.fk(home)
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, p
    near = X.copy()
    near[0, 3] += 0.001
    out, q_near = solve_ik(arm, near, home)
    assert out.success
    assert off_branch(q_near, home) is None
    turned = home.copy()
    turned[5] += 2 * math.pi  # wrist 3 a turn round: the same placement of every link
    assert off_branch(turned, home) is None
    rng = np.random.default_rng(0)
    others = []
    for _ in range(40):
        out, q = solve_ik(arm, X, rng.uniform(-math.pi, math.pi, 6))
        if out.success:
            others.append(q)
    far = max(others, key=lambda q: float(np.max(np.abs(np.remainder(q - home + math.pi, 2 * math.pi) - math.pi))))
    assert np.linalg.norm(arm.fk(far)[0] - p) < 1e-4  # the same TCP pose …
    d = np.abs(np.remainder(far - home + math.pi, 2 * math.pi) - math.pi)
    assert d.max() > 1.0 and off_branch(far, home) is not None  # … on another branch, a radian or more away
