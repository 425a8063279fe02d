"""Ruckig-smoothed trajectories are at rest at both ends, within limits, continuous and collision-free."""

import numpy as np
import pytest

from executive.sim.model import ArmModel
from executive.motion import CollisionChecker, Planner, pose, smooth, solve_ik
from executive.task.motion import SmoothingConfig
from executive.sim.scene import build_scene
from executive.task.loader import load_yaml, validate
from executive.task.scene import SceneSpec

CFG = SmoothingConfig()


@pytest.fixture(scope="module")
def planned():
    doc, _ = load_yaml("tasks/electrolyte_transfer.yaml")
    spec = validate(SceneSpec, doc["scene"], "electrolyte_transfer.yaml")
    lay = build_scene(spec)
    checker, arm = CollisionChecker(lay), ArmModel()
    home = np.array(spec.robot.home)
    R = np.column_stack([[0, 0, 1], [0, -1, 0], [1, 0, 0]]).astype(float)
    _, q_goal = solve_ik(arm, pose(lay.handle_W(0.0) - 0.10 * lay.approach_W, R), home, checker=checker)
    _, path = Planner(checker, seed=3).plan(home, q_goal)
    # a three-waypoint detour through a mid configuration exercises blending at a waypoint
    mid = 0.5 * (home + q_goal) + np.array([0.0, 0.0, 0.0, 0.0, 0.3, 0.0])
    assert checker.is_valid(mid)
    return checker, np.vstack([path[0], mid, path[-1]])


def test_the_trajectory_starts_and_ends_at_rest_on_the_path_ends(planned):
    checker, path = planned
    out, tr = smooth(path, CFG, checker=checker)
    assert out.success, out.detail
    assert np.allclose(tr.q[0], path[0]) and np.allclose(tr.q[-1], path[-1], atol=1e-9)
    for a in (tr.qd, tr.qdd):
        assert np.max(np.abs(a[0])) < 1e-9 and np.max(np.abs(a[-1])) < 1e-9


def test_every_sample_is_within_the_velocity_acceleration_and_jerk_limits(planned):
    checker, path = planned
    _, tr = smooth(path, CFG, checker=checker)
    v, a, j = (np.array(x) for x in CFG.limits())
    assert np.all(np.abs(tr.qd) <= v + 1e-6)
    assert np.all(np.abs(tr.qdd) <= a + 1e-6)
    assert np.all(np.abs(tr.jerk) <= j + 1e-6)


def test_samples_are_continuous_at_the_control_rate(planned):
    # one period at the velocity limit moves a joint at most v·dt; speeds change at most a·dt
    checker, path = planned
    _, tr = smooth(path, CFG, checker=checker)
    v, a, _ = (np.array(x) for x in CFG.limits())
    dt = 1.0 / CFG.control_rate
    assert np.allclose(np.diff(tr.t), dt)
    assert np.all(np.abs(np.diff(tr.q, axis=0)) <= v * dt + 1e-9)
    assert np.all(np.abs(np.diff(tr.qd, axis=0)) <= a * dt + 1e-9)


def test_every_sample_is_collision_free(planned):
    checker, path = planned
    _, tr = smooth(path, CFG, checker=checker)
    assert all(checker.is_valid(q) for q in tr.q)


def test_passing_through_waypoints_is_faster_than_stopping_at_each(planned):
    checker, path = planned
    _, blended = smooth(path, CFG, checker=checker)
    _, stopped = smooth(path, CFG.model_copy(update={"blend": False}), checker=checker)
    assert blended.duration < stopped.duration


def test_the_same_path_and_config_give_an_identical_trajectory(planned):
    checker, path = planned
    _, a = smooth(path, CFG, checker=checker)
    _, b = smooth(path, CFG, checker=checker)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.qd, b.qd)
