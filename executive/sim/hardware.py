"""The simulated robot's ports: :class:`executive.interface.RobotInterface` on the PyBullet cell.

Everything here is what the real hardware would report, with the real hardware's errors:
the encoders through the plant's noise (:class:`~executive.sim.plant.Plant`), the wrist F/T
sensor (:mod:`executive.sim.ft`), the wrist camera (:mod:`executive.sim.camera`) and the
Hand-E's position register, which counts 255 steps over its 50 mm stroke (0.1 mm of finger
travel a count; Robotiq Hand-E manual, ``gPO``). Nothing the world knows and the robot could
not measure leaves this class.
"""

from __future__ import annotations

import numpy as np

from executive.robot import FINGER_OPEN
from executive.sim.camera import WristCamera
from executive.sim.ft import WristFTSensor
from executive.sim.plant import Plant
from executive.sim.world import World

__all__ = ["SimGripper", "SimBase", "SimRobot", "GRIPPER_COUNT"]

GRIPPER_COUNT = FINGER_OPEN / 255  #: m of each finger's travel per count of the Hand-E's position register


class SimGripper:
    """The Hand-E on the simulated cell."""

    def __init__(self, world: World) -> None:
        self._world = world

    def command(self, opening: float, force: float | None = None) -> None:
        self._world.set_gripper(opening, force)

    def position(self) -> float:
        d = float(self._world.finger_state()[0][0])
        return round(d / GRIPPER_COUNT) * GRIPPER_COUNT


class SimBase:
    """The base's port (:class:`executive.interface.Base`): the wheel controller's command and the odometry."""

    def __init__(self, drive) -> None:
        self._drive = drive

    def command(self, twist: np.ndarray) -> None:
        self._drive.command(twist)

    def odometry(self) -> np.ndarray:
        return self._drive.odometry()


class SimRobot:
    """The robot's sensors and actuators on one simulated cell (:class:`executive.interface.RobotInterface`).

    Args:
        world: the cell. plant: its mismatch (the encoders' noise). ft, camera: the sensors.
    """

    def __init__(self, world: World, plant: Plant, ft: WristFTSensor, camera: WristCamera) -> None:
        self._world = world
        self._plant = plant
        self.dt = world.dt
        self.ft = ft
        self.camera = camera
        self.gripper = SimGripper(world)
        #: the wheels' controller and odometry (:class:`executive.sim.base.WheelDrive`: its command and odometry
        #: are the robot's; its true state is the world's), or None
        self.base = None if world.base is None else SimBase(world.base)

    def time(self) -> float:
        return self._world.time

    def encoders(self) -> tuple[np.ndarray, np.ndarray]:
        q, qd = self._world.arm_state()
        return self._plant.measure(q, qd)

    def joint_torques(self) -> np.ndarray:
        """The torques the joints' drives applied over the last cycle (N·m, (6,)), as their motor currents give
        them: after the command's delay and the drives' saturation. What a current measurement cannot give —
        the joints' own friction and gear losses — stays out, as the plant's friction models it."""
        return self._world.last_tau
