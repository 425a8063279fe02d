"""The driving Ridgeback in the physics: its wheel controller's limits, its odometry's errors, its traction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from executive.sim.base import RIDGEBACK_A, RIDGEBACK_V
from executive.sim.model import ArmModel
from executive.sim.scene import build_scene
from executive.sim.world import World

from conftest import scene_spec, sim_spec

ASIDE = {"aisle": {"xy": [-1.2, 0.3], "yaw": 0.4}}


def _world(**robot) -> World:
    spec = scene_spec(docks=ASIDE, robot=robot) if robot else scene_spec(docks=ASIDE)
    return World(build_scene(spec), sim_spec())


class _Hold:
    """The arm held where it stands by a stiff PD with the model's gravity (a stand-in for a controller)."""

    def __init__(self, world: World) -> None:
        self.world, self.model = world, ArmModel()
        self.q0, _ = world.arm_state()

    def __call__(self) -> np.ndarray:
        q, qd = self.world.arm_state()
        return self.model.gravity(q) + 400.0 * (self.q0 - q) - 40.0 * qd


def _run(world: World, seconds: float, twist=None, *, arm=None) -> tuple[np.ndarray, np.ndarray]:
    """Step ``seconds`` with the base asked for ``twist``; the base's true poses and velocities, one row a step."""
    hold = arm or _Hold(world)
    poses, vels = [], []
    for _ in range(int(round(seconds / world.dt))):
        if twist is not None:
            world.base.command(np.asarray(twist, float))
        world.step(hold())
        p, v = world.base.state()
        poses.append(p)
        vels.append(v)
    return np.array(poses), np.array(vels)


def test_a_scene_with_docks_has_a_driving_base_and_one_without_a_base_on_the_floor(layout):
    # the paper's cell has no docks: its robot stays welded to the floor, as every figure of it was measured
    with World(layout, sim_spec()) as fixed:
        assert fixed.base is None
    with _world(base_xy=[0.05, -0.02], base_yaw=0.1) as w:
        pose, vel = w.base.state()
        np.testing.assert_allclose(pose, [0.05, -0.02, 0.1], atol=1e-12)  # stood at its pose before the clock
        np.testing.assert_allclose(w.link_pose("robot", "ridgeback_base_link")[0][:2], [0.05, -0.02], atol=1e-12)


def test_the_wheel_controller_ramps_to_a_command_within_the_ridgebacks_limits():
    # asked for 2 m/s forward and 6 rad/s at once, the base may reach only 1 m/s and 4 rad/s, at ≤ 1 m/s² and
    # ≤ 25 rad/s² (ridgeback_control's control.yaml)
    with _world() as w:
        _, v = _run(w, 1.5, [2.0, 0.0, 6.0])
    speed, k = np.hypot(v[:, 0], v[:, 1]), 10  # accelerations over 10 ms: the solver's velocity rows jitter ±0.1 mm/s
    acc = (speed[k:] - speed[:-k]) / (k * w.dt)
    assert speed.max() <= RIDGEBACK_V[0] + 1e-3 and speed[-1] == pytest.approx(RIDGEBACK_V[0], abs=1e-3)
    assert acc.max() <= RIDGEBACK_A[0] * 1.01 and acc.max() > 0.95 * RIDGEBACK_A[0]
    assert np.abs(v[:, 2]).max() == pytest.approx(RIDGEBACK_V[2], abs=1e-3)
    assert np.abs((v[k:, 2] - v[:-k, 2]) / (k * w.dt)).max() <= RIDGEBACK_A[2] * 1.01


def test_a_body_frame_command_drives_along_the_bases_own_heading():
    # mecanum wheels push in the base's frame: turned a quarter, v_x forward moves the base along the floor's +y
    with _world() as w:
        p, _ = _run(w, 3.0, [0.0, 0.0, math.pi / 4])  # ramps in 31 ms: ≈ 135° in 3 s
        p, _ = _run(w, 1.0, [0.0, 0.0, 0.0])
        yaw = p[-1, 2]
        p, _ = _run(w, 2.0, [0.3, 0.0, 0.0])
    heading = math.atan2(p[-1, 1] - p[0, 1], p[-1, 0] - p[0, 0])
    assert abs(math.remainder(heading - yaw, math.tau)) < 1e-3 and abs(yaw) > 1.0


@pytest.mark.parametrize("scale, yaw", [(0.0, 0.0), (0.02, 0.0), (-0.015, 0.03)])
def test_the_odometry_reads_the_true_motion_scaled_by_its_errors(scale, yaw):
    # wheel odometry with rollers that slip: its travel is (1 + e)·the true travel, its turn (1 + e_yaw)·the turn
    with _world() as w:
        w.base.scale_error, w.base.yaw_error = scale, yaw
        p0, _ = w.base.state()
        _run(w, 1.5, [0.4, 0.0, 0.0])
        p1 = _run(w, 1.5, [0.0, 0.0, 0.0])[0][-1]
        _run(w, 1.5, [0.0, 0.0, 0.5])
        p3, _ = _run(w, 1.0, [0.0, 0.0, 0.0])
    odo = w.base.odometry()
    turned = p3[-1, 2] - p0[2]
    travelled = math.hypot(*(p3[-1, :2] - p0[:2]))  # the turn in place drifts the base by ≈ 0.1 mm, counted too
    assert odo[2] == pytest.approx((1 + yaw) * turned, rel=1e-9, abs=1e-12)
    assert math.hypot(odo[0], odo[1]) == pytest.approx((1 + scale) * travelled, rel=2e-4)
    if scale == yaw == 0.0:  # without errors the odometry is where the base is
        np.testing.assert_allclose(odo, p3[-1] - p0, atol=1e-9)


def test_the_wheels_traction_holds_the_base_still_while_the_arm_swings():
    # the arm's reaction on the base (a swing of the shoulder) must not move a base whose wheels hold zero velocity
    with _world() as w:
        hold = _Hold(w)
        target = hold.q0.copy()
        poses = []
        for k in range(1500):
            hold.q0 = target + np.array([0.6 * math.sin(k * w.dt * 4.0), 0, 0, 0, 0, 0])
            w.step(hold())
            poses.append(w.base.state()[0])
    drift = np.abs(np.array(poses) - poses[0]).max(axis=0)
    assert drift[0] < 1e-4 and drift[1] < 1e-4 and drift[2] < 1e-4
