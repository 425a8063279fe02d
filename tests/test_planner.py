"""RRT* plans collision-free joint paths in the lab and refuses what it cannot do exactly."""

import numpy as np
import pytest

from executive.sim.model import ArmModel
from executive.motion import CollisionChecker, Planner, solve_ik, pose
from executive.task.motion import PlanningConfig
from executive.sim.scene import build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec

R_HANDLE = np.column_stack([[0, 0, 1], [0, -1, 0], [1, 0, 0]]).astype(float)  # fingers close vertically


@pytest.fixture(scope="module")
def lab():
    doc, _ = load_yaml("tasks/electrolyte_transfer.yaml")
    spec = validate(SceneSpec, doc["scene"], "electrolyte_transfer.yaml")
    lay = build_scene(spec)
    return spec, lay, CollisionChecker(lay), ArmModel()


def _dense_valid(checker, path, step=0.002):
    for a, b in zip(path[:-1], path[1:]):
        n = max(2, int(np.ceil(np.max(np.abs(b - a)) / step)))
        for s in np.linspace(0, 1, n):
            if not checker.is_valid(a + s * (b - a)):
                return False
    return True


def test_home_to_the_pre_handle_pose_gives_a_collision_free_path(lab):
    # 10 cm in front of the handle bar: the gripper must come round without touching the frame
    spec, lay, checker, arm = lab
    home = np.array(spec.robot.home)
    out, q_goal = solve_ik(arm, pose(lay.handle_W(0.0) - 0.10 * lay.approach_W, R_HANDLE), home, checker=checker)
    assert out.success, out.detail
    res, path = Planner(checker, seed=3).plan(home, q_goal)
    assert res.success, res.detail
    assert np.allclose(path[0], home) and np.allclose(path[-1], q_goal)
    assert _dense_valid(checker, path)


def test_a_goal_inside_the_bench_is_an_invalid_goal_naming_what_collides(lab):
    spec, _, checker, _ = lab
    res, path = Planner(checker).plan(np.array(spec.robot.home), np.array([0.0, 1.2, 0.0, 0.0, 0.0, 0.0]))
    assert path is None and res.reason == "invalid_goal" and "–" in res.detail


def test_a_start_in_collision_is_an_invalid_start(lab):
    spec, _, checker, _ = lab
    res, _ = Planner(checker).plan(np.array([0.0, 1.2, 0.0, 0.0, 0.0, 0.0]), np.array(spec.robot.home))
    assert res.reason == "invalid_start"


def test_an_approximate_solution_is_never_accepted(lab):
    # pre-handle → above the holder needs a detour round the station; in 20 iterations RRT* only
    # gets near the goal (OMPL's status is then truthy, "approximate"): the outcome must be no_plan
    spec, lay, checker, arm = lab
    home = np.array(spec.robot.home)
    R_V = np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]]).astype(float)
    _, q_a = solve_ik(arm, pose(lay.handle_W(0.0) - 0.10 * lay.approach_W, R_HANDLE), home, checker=checker)
    _, q_b = solve_ik(arm, pose(lay.holder_seat_W + [0, 0, 0.20], R_V), home, checker=checker)
    res, path = Planner(checker, PlanningConfig(max_iterations=20, refine_iterations=0)).plan(q_a, q_b)
    assert res.reason == "no_plan" and path is None
    assert "approximate" in res.detail


@pytest.mark.slow
def test_pre_handle_to_above_the_holder_goes_around_the_station(lab):
    spec, lay, checker, arm = lab
    home = np.array(spec.robot.home)
    R_V = np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]]).astype(float)
    _, q_a = solve_ik(arm, pose(lay.handle_W(0.0) - 0.10 * lay.approach_W, R_HANDLE), home, checker=checker)
    _, q_b = solve_ik(arm, pose(lay.holder_seat_W + [0, 0, 0.20], R_V), home, checker=checker)
    res, path = Planner(checker, seed=1).plan(q_a, q_b)
    assert res.success, res.detail
    assert _dense_valid(checker, path)


def test_reaching_the_wall_clock_safety_limit_is_no_plan_with_the_figure(lab):
    """Iterations bound the search; the clock is only a safety net, and hitting it is a failure, never a plan."""
    spec, lay, checker, arm = lab
    home = np.array(spec.robot.home)
    R_V = np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]]).astype(float)
    _, q_a = solve_ik(arm, pose(lay.handle_W(0.0) - 0.10 * lay.approach_W, R_HANDLE), home, checker=checker)
    _, q_b = solve_ik(arm, pose(lay.holder_seat_W + [0, 0, 0.20], R_V), home, checker=checker)
    res, path = Planner(checker, PlanningConfig(time_limit=1e-4), seed=1).plan(q_a, q_b)
    assert path is None and res.reason == "no_plan"
    assert "safety limit of 0.0 s" in res.detail and "iterations" in res.detail
