"""The task file's physical sections: ``sim`` (physics settings) and ``scene`` (the lab cell).

Frozen, strict specs (:class:`~executive.task.types.Frozen`); units SI (m, kg, s, N, rad).
The geometry they describe is built by :mod:`executive.sim.scene`; the layout rules that
need more than one object are checked in the scene's own validator (and, once loaded, by
the task's layout check).
"""

from __future__ import annotations

import math
from typing import Annotated, Self

from pydantic import Field, model_validator

from executive.robot import POSITION_LIMITS
from executive.task.types import Frozen, FrozenMap, NonNegFloat, PosFloat, ReadOnly, Vec2, Vec3

__all__ = [
    "BenchSpec",
    "StationSpec",
    "SashSpec",
    "VesselSpec",
    "HolderSpec",
    "BoxObstacleSpec",
    "RobotSpec",
    "GripperSpec",
    "SimSpec",
    "SceneSpec",
]


class BenchSpec(Frozen):
    """The lab bench the station, holder and ECMS machine stand on (world frame, m)."""

    center_xy: Vec2
    size_xy: tuple[PosFloat, PosFloat]
    height: PosFloat  #: top surface above the floor


class SashSpec(Frozen):
    """The station's vertical sliding glass sash (a prismatic joint, positive = up).

    Raising it at low speed takes ``friction + counterbalance_deficit`` newtons; lowering it
    takes ``friction − counterbalance_deficit``. With ``friction > counterbalance_deficit``
    it stays where it is left, as a counterbalanced sash does.
    """

    width: PosFloat = 0.58  #: glass width (m)
    height: PosFloat = 0.36  #: glass height (m)
    glass_thickness: PosFloat = 0.006  #: toughened glass (m)
    mass: PosFloat = 3.6  #: glass (≈ 15 kg/m² for 6 mm) + bottom rail + handle (kg)
    travel: PosFloat = 0.30  #: upper travel limit above closed (m)
    friction: NonNegFloat = 6.0  #: Coulomb friction / stiction of the guides (N)
    counterbalance_deficit: NonNegFloat = 2.0  #: weight the counterweight leaves unbalanced (N)
    damping: NonNegFloat = 4.0  #: viscous damping of the guides (N·s/m)
    max_operating_force: PosFloat = 22.2  #: design ceiling of the operating force (ADA §309.4) (N)
    handle_length: PosFloat = 0.16  #: handle bar along the sash width (m)
    handle_height: PosFloat = 0.040  #: bar extent gripped between the fingers (m)
    handle_depth: PosFloat = 0.025  #: bar extent away from the glass (m)
    handle_standoff: PosFloat = 0.030  #: gap between glass and bar (m)
    handle_z: PosFloat = 0.05  #: bar centre above the glass's bottom edge (m)
    initial_opening: NonNegFloat = 0.0  #: where the sash stands when the task starts (m)

    @model_validator(mode="after")
    def _handle_on_glass(self) -> Self:
        if self.handle_length >= self.width:
            raise ValueError(f"handle_length: must be < sash width {self.width} m, got {self.handle_length}")
        if self.initial_opening > self.travel:
            raise ValueError(f"initial_opening: must be ≤ travel {self.travel} m, got {self.initial_opening}")
        return self


class StationSpec(Frozen):
    """The electrolyte mixing station: an enclosure on the bench with a sash in front.

    ``front_xy`` is the centre of the front frame's plane at floor level; the enclosure
    extends ``depth`` behind it along the station's +x (its yaw), the opening faces −x.
    """

    front_xy: Vec2
    yaw: float = 0.0  #: rad, about world z
    width: PosFloat = 0.60
    depth: PosFloat = 0.45
    height: PosFloat = 0.60
    opening_height: PosFloat = 0.34  #: clear opening above the station floor (m)
    wall: PosFloat = 0.02  #: panel thickness (m)
    sash: SashSpec = SashSpec()


class VesselSpec(Frozen):
    """A 250 mL borosilicate beaker filled with electrolyte (dimensions chosen, see hardware.md).

    ``xy`` is where its bottom centre stands on the station floor (world frame); upright.
    """

    xy: Vec2
    radius: PosFloat = 0.035
    height: PosFloat = 0.095
    glass_mass: PosFloat = 0.12  #: empty beaker (kg)
    fill_mass: NonNegFloat = 0.24  #: 200 mL of electrolyte at ≈ 1.2 g/mL (kg)
    fill_height: NonNegFloat = 0.058  #: liquid column (m)
    wall_thickness: PosFloat = 0.0018
    friction: PosFloat = 0.9  #: lateral friction coefficient (PyBullet multiplies the pair's)
    grasp_height: PosFloat = 0.055  #: nominal grasp: pad centre above the bottom (pads clear a 30 mm socket rim) (m)

    @model_validator(mode="after")
    def _fits(self) -> Self:
        if self.fill_height >= self.height:
            raise ValueError(f"fill_height: must be < height {self.height} m, got {self.fill_height}")
        if not 0.0105 < self.grasp_height < self.height - 0.0105:
            raise ValueError(f"grasp_height: the 21 mm pads must fit on the vessel, got {self.grasp_height} m")
        return self

    @property
    def mass(self) -> float:
        return self.glass_mass + self.fill_mass


class HolderSpec(Frozen):
    """A socket that takes the vessel, standing on the bench at ``xy`` (world frame)."""

    xy: Vec2
    clearance: PosFloat = 0.003  #: radial clearance between vessel and socket wall (m)
    depth: PosFloat = 0.030  #: socket wall height above its floor (m)
    wall: PosFloat = 0.006  #: socket wall thickness (m)
    base_thickness: PosFloat = 0.010  #: plate under the socket floor (m)
    segments: Annotated[int, Field(ge=8, le=64)] = 24  #: boxes that make the ring


class BoxObstacleSpec(Frozen):
    """A static box (the ECMS machine, a shelf …); ``xyz`` is its centre."""

    xyz: Vec3
    size: tuple[PosFloat, PosFloat, PosFloat]
    yaw: float = 0.0


class RobotSpec(Frozen):
    """Where the Ridgeback stands and the arm's home configuration."""

    base_xy: Vec2 = (0.0, 0.0)
    base_yaw: float = 0.0
    home: tuple[float, float, float, float, float, float]  #: UR5e joints, rad

    @model_validator(mode="after")
    def _home_in_limits(self) -> Self:
        for i, (v, lim) in enumerate(zip(self.home, POSITION_LIMITS)):
            if abs(v) > lim:
                raise ValueError(f"home[{i}]: must be within ±{lim:.4f} rad, got {v}")
        return self


class GripperSpec(Frozen):
    """Robotiq Hand-E as a force-limited position servo.

    The default grip force, 40 N, is near the low end of the Hand-E's 20–185 N range: it
    holds the 0.36 kg vessel with a friction margin > 8 at μ = 0.9 while staying far below
    what thin borosilicate tolerates at a line contact.
    """

    grip_force: Annotated[float, Field(ge=20.0, le=185.0)] = 40.0  #: N per finger
    speed: Annotated[float, Field(ge=0.020, le=0.150)] = 0.05  #: finger speed (m/s)


class SimSpec(Frozen):
    """Physics settings."""

    time_step: Annotated[float, Field(gt=0, le=0.01)] = 0.001  #: s (1 kHz)
    gravity: PosFloat = 9.81  #: m/s²
    solver_iterations: Annotated[int, Field(ge=10, le=1000)] = 100
    sleeping: bool = True  #: let resting free bodies sleep (speeds up the step)


class SceneSpec(Frozen):
    """Everything physical in the lab cell."""

    bench: BenchSpec
    station: StationSpec
    vessel: VesselSpec
    holder: HolderSpec
    obstacles: ReadOnly[dict[str, BoxObstacleSpec]] = FrozenMap()
    robot: RobotSpec
    gripper: GripperSpec = GripperSpec()

    @model_validator(mode="after")
    def _layout(self) -> Self:
        st = self.station
        c, s = math.cos(st.yaw), math.sin(st.yaw)
        dx, dy = self.vessel.xy[0] - st.front_xy[0], self.vessel.xy[1] - st.front_xy[1]
        lx, ly = c * dx + s * dy, -s * dx + c * dy  # vessel in the station frame
        r = self.vessel.radius
        if not (st.wall + r < lx < st.depth - st.wall - r and abs(ly) < st.width / 2 - st.wall - r):
            raise ValueError(
                f"vessel.xy: must stand inside the station (station-frame x {lx:.3f} m, y {ly:.3f} m)"
            )
        for name, xy in (("vessel.xy", self.vessel.xy), ("holder.xy", self.holder.xy)):
            bx, by = self.bench.center_xy
            sx, sy = self.bench.size_xy
            if abs(xy[0] - bx) > sx / 2 or abs(xy[1] - by) > sy / 2:
                raise ValueError(f"{name}: must lie on the bench, got ({xy[0]}, {xy[1]}) m")
        return self


