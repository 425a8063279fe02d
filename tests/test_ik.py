"""Damped-least-squares IK reaches reachable poses and reports unreachable ones."""

import numpy as np
import pytest

from executive.sim.model import ArmModel
from executive.motion import CollisionChecker, solve_ik, pose
from executive.sim.scene import build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec


@pytest.fixture(scope="module")
def setup():
    doc, _ = load_yaml("tasks/electrolyte_transfer.yaml")
    spec = validate(SceneSpec, doc["scene"], "electrolyte_transfer.yaml")
    return spec, CollisionChecker(build_scene(spec)), ArmModel()


def test_fk_of_ik_returns_the_pose_for_at_least_99_percent_of_500_random_reachable_poses(setup):
    # poses are FK of collision-free configurations, so a solution exists for each of them
    spec, checker, arm = setup
    rng = np.random.default_rng(42)
    home = np.array(spec.robot.home)
    ok = 0
    n = 0
    while n < 500:
        q = rng.uniform(-np.pi, np.pi, 6)
        if not checker.is_valid(q):
            continue
        n += 1
        p, R = arm.fk(q)
        out, qs = solve_ik(arm, pose(p, R), home, seed=n)
        if out.success:
            p2, R2 = arm.fk(qs)
            ang = np.arccos(np.clip((np.trace(R2.T @ R) - 1) / 2, -1, 1))
            assert np.linalg.norm(p2 - p) <= 1e-4 and ang <= 1e-3
            assert np.all(np.abs(qs) <= arm.model.upperPositionLimit + 1e-12)
            ok += 1
    assert ok / n >= 0.99


def test_a_pose_two_metres_away_is_unreachable_and_the_detail_says_how_far(setup):
    # the UR5e reaches ≈ 0.85 m: 2 m from the shoulder leaves > 1 m of error
    spec, _, arm = setup
    out, q = solve_ik(arm, pose(np.array([2.2, 0.0, 1.0]), np.eye(3)), np.array(spec.robot.home))
    assert q is None and out.reason == "ik_unreachable"
    assert out.metrics["position_error_m"] > 1.0 and "mm" in out.detail


def test_the_solution_nearest_the_current_configuration_is_preferred(setup):
    # a pose 1 cm from home is solved from home itself: the continuous solution, not another branch
    spec, _, arm = setup
    home = np.array(spec.robot.home)
    p, R = arm.fk(home)
    out, q = solve_ik(arm, pose(p + [0.0, 0.0, 0.01], R), home)
    assert out.success and np.max(np.abs(q - home)) < 0.1


def test_a_pose_only_reachable_through_the_sash_glass_is_in_collision(setup):
    # the handle height with the fingers 2 cm inside the closed glass plane
    spec, checker, arm = setup
    lay = checker.layout
    R = np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]]).astype(float)
    target = np.array([lay.X_WS[0, 3] - 0.0, lay.handle_W(0.0)[1], 0.90])
    out, q = solve_ik(arm, pose(target, R), np.array(spec.robot.home), checker=checker)
    assert q is None and out.reason == "in_collision"
