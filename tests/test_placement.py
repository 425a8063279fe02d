"""The force-guided set-down's easing-in (``placement.Comply``), on a stub sensor: where the TCP goes for a given
sensed force. The end-to-end set-downs (guarded, search) are in test_robustness."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from executive.execution.placement import Comply, PlacementTuning, ForceWindow
from executive.sim.model import ArmModel
from executive.task.spec import load_task

from conftest import DEFAULT_TASK


class _Sensor:
    """A wrist sensor reading a fixed world force, a new sample at every read (N)."""

    def __init__(self, force) -> None:
        self.force, self.samples = np.asarray(force, float), 0

    def read(self) -> np.ndarray:
        self.samples += 1
        return self.force


def _easing(force, seconds: float, tuning: PlacementTuning = PlacementTuning()) -> np.ndarray:
    """The TCP target's displacement (m, (3,)) after easing in for ``seconds`` under a constant sensed ``force``."""
    sensor = _Sensor(force)
    arm = ArmModel()
    ep = SimpleNamespace(dt=0.001, q_hold=np.array(load_task(DEFAULT_TASK).scene.robot.home), kin=arm,
                         robot=SimpleNamespace(ft=sensor), ft_force_world=sensor.read)
    ref = Comply(ep, ForceWindow(ep, tuning.window), tuning, seconds)
    X = None
    for k in range(int(round(seconds / ep.dt))):
        X = ref.target(k)
    return X[:3, 3] - ref.X0[:3, 3]


def test_the_tcp_slides_where_the_socket_wall_pushes_the_vessel_at_the_admittance_rate():
    # the wall's push on a vessel in at the socket's edge points at the axis: the TCP follows it, less the deadband
    t = PlacementTuning()
    moved = _easing([3.0, 0.0, t.push_force], 0.5)
    expected = t.lateral_admittance * (3.0 - t.lateral_deadband) * 0.5
    assert moved[0] == pytest.approx(expected, rel=0.02) and abs(moved[1]) < 1e-9
    assert abs(moved[2]) < 1e-9  # pressed with exactly the push force: the height holds


def test_sensor_noise_below_the_deadband_does_not_move_the_tcp_sideways():
    # 0.8 N is within twice the 10-sample window's noise (σ ≈ 0.55 N): no slide on noise
    moved = _easing([0.8, 0.0, PlacementTuning().push_force], 0.5)
    assert np.all(np.abs(moved[:2]) < 1e-12)


def test_a_vessel_carried_by_the_floor_below_the_push_force_is_pressed_down_and_the_slide_stays_bounded():
    # under the push force the TCP sinks (admittance); a steady sideways force cannot drag it beyond the search radius
    t = PlacementTuning()
    moved = _easing([10.0, 10.0, t.push_force - 1.0], 2.0)
    assert moved[2] == pytest.approx(-t.admittance * 1.0 * 2.0, rel=0.02)
    assert np.hypot(moved[0], moved[1]) == pytest.approx(t.spiral_radius, rel=1e-6)
