"""The task file's physical sections: ``sim`` (physics settings) and ``scene`` (the lab cell).

Frozen, strict specs (:class:`~executive.task.types.Frozen`); units SI (m, kg, s, N, rad).
Every quantity carries a plausible range with its reason (:func:`~executive.task.types.span`).
The geometry they describe is built by :mod:`executive.sim.scene`; the rules that need more
than one object (nothing overlaps, the vessel and holder stand on their supports within the
arm's reach, obstacles clear the arm at home) are :mod:`executive.task.layout`'s, run by the
scene's own validator.
"""

from __future__ import annotations

from typing import Annotated, Self

from pydantic import Field, StringConstraints, model_validator

from executive.robot import FINGER_OPEN, POSITION_LIMITS, pad_gap
from executive.task.layout import STATION_FLOOR, check_scene
from executive.task.types import TWO_PI, XY, Frozen, FrozenMap, Invalid, ReadOnly, Yaw, span

__all__ = [
    "BenchSpec",
    "StationSpec",
    "SashSpec",
    "VesselSpec",
    "HolderSpec",
    "BoxObstacleSpec",
    "DockSpec",
    "BenchName",
    "DockName",
    "DOCK_PATTERN",
    "START_DOCK",
    "RobotSpec",
    "GripperSpec",
    "SimSpec",
    "SceneSpec",
    "MIN_CLEARANCE",
]

#: m; the smallest radial clearance a holder may have: turned or printed sockets hold ±0.1–0.2 mm
#: and a 70 mm glass beaker's own diameter varies by about as much, so a tighter fit is not machinable.
MIN_CLEARANCE = 0.0005
_GAP_MIN, _GAP_MAX = pad_gap(0.0), pad_gap(FINGER_OPEN)  # 30 … 80 mm between the Hand-E's pads
_GRIPPABLE = f"gripped between the pads, which span {_GAP_MIN * 1e3:.0f}–{_GAP_MAX * 1e3:.0f} mm"
_ROOM = "a lab room's scale; the simulated floor is 12 m × 12 m"


def _m(lo: float | None, hi: float | None, what: str, why: str, **kw: bool):
    return span(lo, hi, "m", what, why, **kw)


def _xy(what: str):
    return Field(description=f"{what} (m, world frame); each within ±5 m of the origin: {_ROOM}",
                 json_schema_extra={"unit": "m"})


class BenchSpec(Frozen):
    """The lab bench the station, holder and ECMS machine stand on (world frame, m)."""

    center_xy: Annotated[XY, _xy("centre of the bench top")]
    size_xy: Annotated[tuple[Annotated[float, Field(ge=0.5, le=5.0)], Annotated[float, Field(ge=0.5, le=5.0)]],
                       Field(description="bench top length along x and y (m); each 0.5–5 m: lab benches are "
                                         "0.6–0.9 m deep and up to a few metres long", json_schema_extra={"unit": "m"})]
    height: Annotated[float, _m(0.4, 1.5, "top surface above the floor",
                                "a low table to a tall wet-lab bench (standing benches are 0.9 m)")]


class SashSpec(Frozen):
    """The station's vertical sliding glass sash (a prismatic joint, positive = up).

    Raising it at low speed takes ``friction + counterbalance_deficit`` newtons; lowering it
    takes ``friction − counterbalance_deficit``. With ``friction > counterbalance_deficit``
    it stays where it is left, as a counterbalanced sash does.
    """

    width: Annotated[float, _m(0.1, 3.0, "glass width", "a glove-box window to a walk-in hood")] = 0.58
    height: Annotated[float, _m(0.05, 2.0, "glass height", "a small enclosure to a full-height hood")] = 0.36
    glass_thickness: Annotated[float, _m(0.002, 0.02, "glass thickness", "toughened sash glass is 3–12 mm")] = 0.006
    mass: Annotated[float, span(0.5, 30.0, "kg", "glass + bottom rail + handle",
                                "6 mm glass is ≈ 15 kg/m²: a 0.2 m² window to a 2 m² hood sash")] = 3.6
    travel: Annotated[float, _m(0.05, 1.5, "upper travel limit above closed", "a hatch to a full-height hood")] = 0.30
    friction: Annotated[float, span(0, 500, "N", "Coulomb friction / stiction of the guides",
                                    "0 (ideal) to far beyond anything the arm may push (35 N)")] = 6.0
    counterbalance_deficit: Annotated[float, span(0, 300, "N", "weight the counterweight leaves unbalanced",
                                                  "at most the whole weight of a 30 kg sash")] = 2.0
    damping: Annotated[float, span(0, 1000, "N·s/m", "viscous damping of the guides",
                                   "0 to a guide that barely moves at 0.1 m/s under the arm's force")] = 4.0
    max_operating_force: Annotated[float, span(0, 500, "N", "design ceiling of the operating force (ADA §309.4: 22.2 N)",
                                               "500 N is no sash a person could operate", lo_open=True)] = 22.2
    handle_length: Annotated[float, _m(0.02, 3.0, "handle bar along the sash width",
                                       "a knob to a full-width bar (and < the sash width)")] = 0.16
    handle_height: Annotated[float, _m(_GAP_MIN, _GAP_MAX, f"bar extent {_GRIPPABLE}",
                                       "the fingers close across it", lo_open=True, hi_open=True)] = 0.040
    handle_depth: Annotated[float, _m(0.005, 0.1, "bar extent away from the glass", "a rod to a deep pull")] = 0.025
    handle_standoff: Annotated[float, _m(0.005, 0.2, "gap between glass and bar",
                                         "room for the fingers behind the bar")] = 0.030
    handle_z: Annotated[float, _m(0.0, 2.0, "bar centre above the glass's bottom edge", "on the glass (< its height)",
                                  lo_open=True)] = 0.05
    initial_opening: Annotated[float, _m(0.0, 1.5, "where the sash stands when the task starts",
                                         "closed (0) up to its travel")] = 0.0

    @model_validator(mode="after")
    def _handle_on_glass(self) -> Self:
        if self.handle_length >= self.width:
            raise Invalid("handle_length", f"must be < the sash width {self.width} m, got {self.handle_length}")
        if self.handle_z >= self.height:
            raise Invalid("handle_z", f"must be < the sash height {self.height} m (the bar is on the glass), "
                                      f"got {self.handle_z}")
        if self.initial_opening > self.travel:
            raise Invalid("initial_opening", f"must be ≤ the sash travel {self.travel} m, got {self.initial_opening}")
        return self


class StationSpec(Frozen):
    """The electrolyte mixing station: an enclosure on the bench with a sash in front.

    ``front_xy`` is the centre of the front frame's plane on the bench top; the enclosure
    extends ``depth`` behind it along the station's +x (its yaw), the opening faces −x.
    """

    front_xy: Annotated[XY, _xy("centre of the front frame's plane on the bench top")]
    yaw: Yaw = 0.0
    width: Annotated[float, _m(0.2, 3.0, "outer width", "a benchtop box to a walk-in hood")] = 0.60
    depth: Annotated[float, _m(0.1, 3.0, "outer depth behind the front frame", "a benchtop box to a walk-in hood")] = 0.45
    height: Annotated[float, _m(0.1, 3.0, "outer height above the bench top", "a benchtop box to a walk-in hood")] = 0.60
    opening_height: Annotated[float, _m(0.02, 2.5, "clear opening above the station floor",
                                        "below the roof, above anything the arm reaches in for")] = 0.34
    wall: Annotated[float, _m(0.002, 0.1, "panel thickness", "sheet metal to a thick polymer panel")] = 0.02
    sash: SashSpec = SashSpec()

    @model_validator(mode="after")
    def _frame(self) -> Self:
        if STATION_FLOOR + self.opening_height >= self.height - self.wall:
            raise Invalid("opening_height", f"must leave a header below the roof: floor {STATION_FLOOR} m + "
                                            f"opening < height {self.height} m − wall {self.wall} m, "
                                            f"got {self.opening_height}")
        if self.sash.width > self.width:
            raise Invalid("sash.width", f"must be ≤ the station width {self.width} m, got {self.sash.width}")
        if 2 * self.wall >= min(self.width, self.depth):
            raise Invalid("wall", f"must leave room inside ({self.width} × {self.depth} m), got {self.wall}")
        return self


class VesselSpec(Frozen):
    """A 250 mL borosilicate beaker filled with electrolyte (dimensions chosen, see hardware.md).

    ``xy`` is where its bottom centre stands on the station floor (world frame); upright.
    """

    xy: Annotated[XY, _xy("bottom centre on the station floor")]
    radius: Annotated[float, _m(_GAP_MIN / 2, _GAP_MAX / 2, f"outer radius; the diameter is {_GRIPPABLE}",
                                "the fingers close across it", lo_open=True, hi_open=True)] = 0.035
    height: Annotated[float, _m(0.03, 0.3, "outer height", "a 25 mL to a 2 L beaker")] = 0.095
    glass_mass: Annotated[float, span(0.01, 2.0, "kg", "empty beaker", "a 25 mL to a thick-walled 2 L beaker")] = 0.12
    fill_mass: Annotated[float, span(0.0, 3.0, "kg", "liquid in it (200 mL at ≈ 1.2 g/mL is 0.24 kg)",
                                     "empty up to what the UR5e's 5 kg payload carries with the 1.1 kg Hand-E")] = 0.24
    fill_height: Annotated[float, _m(0.0, 0.3, "liquid column", "empty up to the rim (< the height)")] = 0.058
    wall_thickness: Annotated[float, _m(0.0005, 0.01, "glass wall", "thin laboratory glass to heavy-wall ware")] = 0.0018
    friction: Annotated[float, span(0.05, 2.0, "", "lateral friction coefficient (PyBullet multiplies the pair's)",
                                    "wet glass (≈ 0.1) to rubber pads on dry glass (≈ 1–1.5)")] = 0.9
    grasp_height: Annotated[float, _m(0.0, 0.3, "pad centre above the bottom", "the 21 mm pads on the vessel, "
                                      "above a 30 mm socket rim", lo_open=True)] = 0.055

    @model_validator(mode="after")
    def _fits(self) -> Self:
        if self.fill_height >= self.height:
            raise Invalid("fill_height", f"must be < the vessel height {self.height} m, got {self.fill_height}")
        if self.wall_thickness >= self.radius:
            raise Invalid("wall_thickness", f"must be < the vessel radius {self.radius} m, got {self.wall_thickness}")
        if not 0.0105 < self.grasp_height < self.height - 0.0105:
            raise Invalid("grasp_height", f"the 21 mm pads must fit on the {self.height} m vessel "
                                          f"(0.0105 < h < {self.height - 0.0105:.4f} m), got {self.grasp_height}")
        return self

    @property
    def mass(self) -> float:
        return self.glass_mass + self.fill_mass


#: A further bench's name: a plain identifier (it becomes a body, ``bench_<name>``).
BenchName = Annotated[str, StringConstraints(pattern=r"^[A-Za-z][A-Za-z0-9_-]{0,63}$")]


class HolderSpec(Frozen):
    """A socket that takes the vessel, standing on the bench at ``xy`` (world frame).

    Behind the socket (on the holder's +x side) a plate carries its two AprilTags, facing −x:
    the side a robot approaching along +x comes from (:mod:`executive.sim.tags`).
    """

    xy: Annotated[XY, _xy("socket centre on the bench")]
    bench: BenchName | None = Field(None, description="the bench it stands on: a name in scene.benches; unset: "
                                                      "scene.bench, the station's")
    yaw: Annotated[float, span(-TWO_PI, TWO_PI, "rad", "the holder's turn about the vertical: its tag plate stands "
                               "on its +x side, facing −x", "one turn either way covers every orientation")] = 0.0
    clearance: Annotated[float, _m(MIN_CLEARANCE, 0.02, "radial clearance between vessel and socket wall",
                                   "0.5 mm is the machinable minimum (±0.1–0.2 mm socket and beaker tolerances); "
                                   "beyond 20 mm the socket no longer keeps the vessel upright")] = 0.003
    depth: Annotated[float, _m(0.005, 0.2, "socket wall height above its floor",
                               "a locating ring to a deep well (below the pads)")] = 0.030
    wall: Annotated[float, _m(0.001, 0.05, "socket wall thickness", "a printed shell to a turned block")] = 0.006
    base_thickness: Annotated[float, _m(0.001, 0.1, "plate under the socket floor", "a sheet to a block")] = 0.010
    segments: Annotated[int, Field(ge=8, le=64, description="boxes that make the ring; 8–64: a visible polygon "
                                                            "to a smooth circle")] = 24


#: An obstacle's name: it becomes a file and a body name (``obstacle_<name>.urdf``), so a plain identifier.
ObstacleName = Annotated[str, StringConstraints(pattern=r"^[A-Za-z][A-Za-z0-9_-]{0,63}$")]


class BoxObstacleSpec(Frozen):
    """A static box (the ECMS machine, a shelf …); ``xyz`` is its centre."""

    xyz: Annotated[tuple[Annotated[float, Field(ge=-5.0, le=5.0)], Annotated[float, Field(ge=-5.0, le=5.0)],
                         Annotated[float, Field(ge=0.0, le=3.0)]],
                   Field(description="centre (m, world frame): x, y within ±5 m (the floor), z 0–3 m (a room's "
                                     "height)", json_schema_extra={"unit": "m"})]
    size: Annotated[tuple[Annotated[float, Field(ge=0.005, le=5.0)], Annotated[float, Field(ge=0.005, le=5.0)],
                          Annotated[float, Field(ge=0.005, le=5.0)]],
                    Field(description="extent along its x, y, z (m); each 5 mm – 5 m: a panel to a cabinet",
                          json_schema_extra={"unit": "m"})]
    yaw: Yaw = 0.0
    known: bool = Field(True, description="whether the planner's collision model knows the box; false: it is "
                        "in the physics only, as a bottle someone left on the bench (the unplanned-contact "
                        "monitor finds it; a retry then plans around what the contact revealed)")


_HOME = tuple(Annotated[float, Field(ge=-lim, le=lim)] for lim in POSITION_LIMITS)


class RobotSpec(Frozen):
    """Where the Ridgeback stands and the arm's home configuration."""

    base_xy: Annotated[XY, _xy("Ridgeback centre on the floor")] = (0.0, 0.0)
    base_yaw: Yaw = 0.0
    home: Annotated[tuple[_HOME[0], _HOME[1], _HOME[2], _HOME[3], _HOME[4], _HOME[5]],  # type: ignore[valid-type]
                    Field(description="UR5e joints θ1…θ6 at the start (rad); within the joint limits: ±2π, the "
                                      "elbow ±π", json_schema_extra={"unit": "rad"})]


#: A dock's name: a plain identifier (it names a step instance in the report, ``drive[<name>]``).
DOCK_PATTERN = r"^[A-Za-z][A-Za-z0-9_-]{0,63}$"
DockName = Annotated[str, StringConstraints(pattern=DOCK_PATTERN)]
#: The dock every task has: where the Ridgeback stands when the task starts (``robot.base_xy``, ``base_yaw``).
START_DOCK = "start"


class DockSpec(Frozen):
    """A named base pose on the lab floor the Ridgeback can drive to (map frame: where the map says it is).

    Where the base really stops differs from it by what its odometry got wrong on the way there
    (``plant.odometry_scale_error``, ``odometry_yaw_error``): only a look at a fixture corrects that.
    """

    xy: Annotated[XY, _xy("Ridgeback centre at the dock")]
    yaw: Yaw = 0.0


class GripperSpec(Frozen):
    """Robotiq Hand-E as a force-limited position servo.

    The default grip force, 40 N, is near the low end of the Hand-E's 20–185 N range: it
    holds the 0.36 kg vessel with a friction margin > 8 at μ = 0.9 while staying far below
    what thin borosilicate tolerates at a line contact.
    """

    grip_force: Annotated[float, span(20.0, 185.0, "N", "squeeze per finger", "the Hand-E's rated range")] = 40.0
    speed: Annotated[float, span(0.020, 0.150, "m/s", "finger speed", "the Hand-E's rated range")] = 0.05


class SimSpec(Frozen):
    """Physics settings."""

    time_step: Annotated[float, span(1e-4, 0.01, "s", "physics and control period",
                                     "10 kHz (10× the cost, no gain) to 100 Hz (the 6 mm glass tunnels beyond)")] = 0.001
    gravity: Annotated[float, span(9.7, 9.9, "m/s²", "gravitational acceleration (down)",
                                   "Earth's surface: 9.78 at the equator to 9.83 at the poles")] = 9.81
    solver_iterations: Annotated[int, Field(ge=10, le=1000, description="PyBullet's constraint solver iterations; "
                                                                        "10–1000: below 10 contacts go soft")] = 100
    solver_residual: Annotated[float, span(1e-9, 1e-3, "m/s", "the contact solver stops once its velocity "
                                           "residual is below this",
                                           "1e-4 m/s lets the pads' friction creep (the held vessel pivots ≈ 2° in "
                                           "the fingers over a 15 s carry); 1e-6 holds it within 0.1° for ≈ 8 % "
                                           "more physics time; Bullet's 1e-7 buys nothing more")] = 1e-6
    sleeping: bool = Field(True, description="let resting free bodies sleep (speeds up the step)")
    friction_anchor: bool = Field(True, description="Bullet's friction anchors on every body: a sticking contact "
                                                    "holds its point (with them the pads hold 17 N beyond the "
                                                    "vessel's weight before it slips 2 mm, without them 13 N; "
                                                    "Coulomb's μ·N is 40-72 N: bench/anchor.py)")


def _obstacles_schema(schema: dict) -> None:
    """JSON Schema's own words for the obstacle mapping: at most 64 entries, names only of the pattern."""
    schema.pop("maxLength", None)
    schema["maxProperties"] = 64
    schema["additionalProperties"] = False


def _benches_schema(schema: dict) -> None:
    schema.pop("maxLength", None)
    schema["maxProperties"] = 8
    schema["additionalProperties"] = False


def _docks_schema(schema: dict) -> None:
    schema.pop("maxLength", None)
    schema["maxProperties"] = 16
    schema["additionalProperties"] = False


class SceneSpec(Frozen):
    """Everything physical in the lab cell."""

    bench: BenchSpec
    benches: Annotated[ReadOnly[dict[BenchName, BenchSpec]],
                       Field(default_factory=FrozenMap, max_length=8,
                             description="further benches by name (at most 8): another instrument's, across the lab; "
                                         "the holder may stand on one (holder.bench)",
                             json_schema_extra=_benches_schema)]
    station: StationSpec
    vessel: VesselSpec
    holder: HolderSpec
    obstacles: Annotated[ReadOnly[dict[ObstacleName, BoxObstacleSpec]],
                         Field(default_factory=FrozenMap, max_length=64, description="static boxes by name (at most 64)",
                               json_schema_extra=_obstacles_schema)]
    robot: RobotSpec
    gripper: GripperSpec = GripperSpec()
    docks: Annotated[ReadOnly[dict[DockName, DockSpec]],
                     Field(default_factory=FrozenMap, max_length=16,
                           description="named base poses the Ridgeback can drive to (at most 16); 'start' is "
                                       "reserved: the pose it starts at (robot.base_xy, base_yaw). A scene with "
                                       "docks has a driving base: its three planar joints are held by the wheel "
                                       "servos, not welded to the floor", json_schema_extra=_docks_schema)]

    @property
    def mobile(self) -> bool:
        """Whether the base drives (a scene with docks): the simulator then gives it planar joints."""
        return bool(self.docks)

    def holder_bench(self) -> BenchSpec:
        """The bench the holder stands on."""
        return self.bench if self.holder.bench is None else self.benches[self.holder.bench]

    def dock_pose(self, name: str) -> tuple[float, float, float]:
        """(x, y, yaw) of dock ``name`` in the map (``start``: the robot's starting pose)."""
        if name == START_DOCK:
            return (*self.robot.base_xy, self.robot.base_yaw)
        d = self.docks[name]
        return (*d.xy, d.yaw)

    @model_validator(mode="after")
    def _layout(self) -> Self:
        check_scene(self)  # raises Invalid("vessel.xy", …) naming both objects
        return self
