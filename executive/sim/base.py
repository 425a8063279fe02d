"""The Ridgeback's wheels and their odometry, for a scene whose base drives.

The mobile robot (:data:`executive.robot.MOBILE_URDF`) stands on three planar joints from the
floor: x and y along the floor's axes, then the yaw. A mecanum base is holonomic, so these
three are what its four wheels move; how it moves them is its wheel controller's business:

* **The wheel controller** (``mecanum_drive_controller``, ridgeback/ridgeback,
  ``ridgeback_control/config/control.yaml``) takes a body-frame twist (``cmd_vel``: v_x, v_y,
  ω) and ramps to it within its velocity and acceleration limits — linear 1.0 m/s and
  1.0 m/s² on each of x and y, angular 4.0 rad/s and 25 rad/s². Here each planar joint is a
  velocity servo (the wheels' velocity loops), targeted every physics step at the ramped
  twist turned into floor axes by the base's true heading (the wheels push in the body frame),
  its force capped by the wheels' traction: 1000 N per axis and 400 N·m about the vertical
  [chosen: μ ≈ 0.45 of the ≈ 230 kg robot on four wheels, 0.4 m from the centre]. The arm's
  reaction on the base and the base's acceleration are then real forces on each other.
* **The odometry** integrates the wheels' measured motion in the base's own frame, with the
  errors a mecanum base has: its travel off by ``scale_error`` (rollers slip) and its turn by
  ``yaw_error``, both fractions (``plant.odometry_scale_error``, ``odometry_yaw_error``). It
  starts at zero when the drive is made: the robot composes it with where it believed the
  base stood. Where the base ends after a drive therefore differs from where the robot thinks
  it is by exactly what these errors did on the way — the docking error only a look at a
  fixture removes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["WheelDrive", "RIDGEBACK_V", "RIDGEBACK_A", "TRACTION"]

RIDGEBACK_V = (1.0, 1.0, 4.0)  #: m/s, m/s, rad/s: the wheel controller's velocity limits (x, y, yaw)
RIDGEBACK_A = (1.0, 1.0, 25.0)  #: m/s², m/s², rad/s²: its acceleration limits
TRACTION = (1000.0, 1000.0, 400.0)  #: N, N, N·m: what the wheels can push with (module docstring)


class WheelDrive:
    """The base's wheel controller and its odometry (module docstring).

    Args:
        read: the world's read of the three planar joints (x, y, yaw): PyBullet's joint states.
        drive: the world's command to them: ``drive(target velocities, force caps)``, floor axes.
        dt: the physics step (s).
        scale_error, yaw_error: the odometry's errors (fractions of the true travel and turn).
    """

    def __init__(self, read: Callable[[], Sequence], drive: Callable[[list[float], list[float]], None], dt: float,
                 *, scale_error: float = 0.0, yaw_error: float = 0.0) -> None:
        self._read, self._drive, self.dt = read, drive, dt
        self._target = np.zeros(3)  # body-frame twist asked for
        self._ramped = np.zeros(3)  # body-frame twist the controller has ramped to
        self._v_max, self._a_max = np.array(RIDGEBACK_V), np.array(RIDGEBACK_A)
        self.scale_error, self.yaw_error = float(scale_error), float(yaw_error)
        self._odom = np.zeros(3)
        self._last: np.ndarray | None = None  # the true pose at the last update
        self._send()

    def command(self, twist_body: np.ndarray) -> None:
        """Ask for a body-frame twist (v_x, v_y m/s, ω rad/s), clipped to the controller's velocity limits."""
        self._target = np.clip(np.asarray(twist_body, float).reshape(3), -self._v_max, self._v_max)

    def update(self) -> None:
        """One physics step of the wheel controller (before the step) and of the odometry (the last step's motion:
        wheel encoders count travel, so the odometry integrates the step's displacement, not a velocity)."""
        pose, _ = self.state()
        if self._last is not None:
            (x0, y0, yaw0), (x, y, yaw) = self._last, pose
            mid = 0.5 * (yaw0 + yaw)
            c, s = math.cos(mid), math.sin(mid)
            dx, dy = x - x0, y - y0
            bx, by = c * dx + s * dy, -s * dx + c * dy  # the step's travel in the base's frame
            o = self._odom
            dyaw = (1.0 + self.yaw_error) * (yaw - yaw0)
            om = o[2] + 0.5 * dyaw
            co, so = math.cos(om), math.sin(om)
            k = 1.0 + self.scale_error
            o[0] += k * (co * bx - so * by)
            o[1] += k * (so * bx + co * by)
            o[2] += dyaw
        self._last = pose
        yaw = float(pose[2])
        step = self._a_max * self.dt
        self._ramped = self._ramped + np.clip(self._target - self._ramped, -step, step)
        self._send(yaw)

    def _send(self, yaw: float | None = None) -> None:
        if yaw is None:
            yaw = self.state()[0][2]
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy, w = self._ramped
        self._drive([c * vx - s * vy, s * vx + c * vy, float(w)], list(TRACTION))

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The base's true pose (x, y, yaw) and velocity (ẋ, ẏ, ω), floor frame (the judges' and the world's)."""
        a, b, c = self._read()
        return np.array((a[0], b[0], c[0])), np.array((a[1], b[1], c[1]))

    def odometry(self) -> np.ndarray:
        """(x, y, yaw) the odometry has integrated since the drive was made, in its own start frame (a copy)."""
        return self._odom.copy()

    @property
    def ramped(self) -> np.ndarray:
        """The twist the wheel controller is driving now (body frame; its ramp toward the command), a copy."""
        return self._ramped.copy()
