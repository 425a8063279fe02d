"""What the executive may read from and command to the robot: its encoders, wrist F/T sensor, camera and gripper.

Drake's manipulation station is the model: the simulated station and the hardware interface
expose the same ports, and a controller wired to those ports cannot read the plant's true
state. Here :class:`RobotInterface` is that set of ports. :class:`executive.sim.hardware.SimRobot`
implements it on the simulated cell; a real-robot backend (``ur_rtde`` for the arm and its F/T
sensor, the RealSense SDK, the Hand-E's Modbus) could implement it later. The executive's
decisions — planning, grasping, placement, recovery — use only these and the belief built from
them (:mod:`executive.execution.belief`); the judges (:mod:`executive.execution.judges`) read
the simulated world beside it, to say what really happened, and never feed a decision.

Joint torques are commanded through the control loop (:class:`executive.control.loop.ControlLoop`),
the 1 kHz path of the robot's own controller.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = ["ForceTorqueSensor", "Camera", "Gripper", "Base", "RobotInterface", "Image"]


class ForceTorqueSensor(Protocol):
    """The wrist F/T sensor as the arm's controller reports it: payload-compensated, tared on request."""

    samples: int  #: samples taken so far (a new one every 2 ms)

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """External force (N) and moment (N·m) on the tool, in the sensor's frame, after the tare."""

    def read_raw_compensated(self) -> np.ndarray:
        """The wrench (6,) after payload compensation, before the tare."""

    def force_world(self) -> np.ndarray:
        """The external force on the tool in world axes (N), (3,), after the tare."""

    def tare(self, reading: np.ndarray | None = None) -> None:
        """Zero the sensor on ``reading`` (default: the current sample)."""

    def set_payload(self, mass: float, com_flange: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """The held object the controller compensates (kg; centre of mass in the sensor frame, m)."""


class Image(Protocol):
    """One capture: colour (H, W, 3) uint8, depth (H, W) float32 m (0: none), the time it was taken (s)."""

    rgb: np.ndarray
    depth: np.ndarray
    t: float


class Camera(Protocol):
    """The wrist camera (calibrated: its intrinsics, and its mount as the robot's kinematics holds it)."""

    captures: int  #: images taken so far
    render_seconds: float  #: wall time its images took to make (zero on a real camera)

    @property
    def intrinsics(self):
        """Width, height, focal lengths, principal point (px) and depth range (m); ``.K`` the (3, 3) matrix."""

    def capture(self) -> Image:
        """Take one colour and depth image."""

    def in_hand(self) -> np.ndarray:
        """Where the held vessel's bottom centre sits in the TCP frame (m, (3,)), from the camera's look at it."""


class Gripper(Protocol):
    """The Hand-E: a force-limited position servo on both fingers."""

    def command(self, opening: float, force: float | None = None) -> None:
        """Move each finger to ``opening`` (m, 0 closed … 0.025 open), squeezing with at most ``force`` (N)."""

    def position(self) -> float:
        """Each finger's travel as the gripper reports it (m)."""


class Base(Protocol):
    """The Ridgeback's wheel controller and its odometry (a driving base only)."""

    def command(self, twist: np.ndarray) -> None:
        """Drive with the body-frame twist (v_x, v_y m/s, ω rad/s); the controller ramps to it within its limits."""

    def odometry(self) -> np.ndarray:
        """(x, y, yaw) the wheel odometry has integrated since the robot started, in its own start frame."""


class RobotInterface(Protocol):
    """The robot as the executive sees it."""

    dt: float  #: control period (s)
    ft: ForceTorqueSensor
    camera: Camera
    gripper: Gripper
    base: Base | None  #: None: a base that does not drive

    def time(self) -> float:
        """The controller's clock (s)."""

    def encoders(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured joint angles (rad) and velocities (rad/s), each (6,)."""

    def joint_torques(self) -> np.ndarray:
        """The torques the joints' drives applied over the last control cycle (N·m, (6,)), from their currents."""
