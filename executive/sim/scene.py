"""The lab cell's geometry: URDFs and named frames, derived from the scene spec.

Pure geometry, no simulator: the same URDF files are loaded by the physics world
(:mod:`executive.sim.world`) and by the planner's collision model (Pinocchio + coal), so the two
can never disagree about where a wall is. Frames follow Drake's monogram style: ``X_WS`` is
the pose of the station frame S in the world W.

Station frame S: origin on the bench top at the centre of the front frame's plane, +x into
the enclosure, +z up; the opening faces −x (towards the robot). The sash slides along +z in
front of the front frame (at −x), its handle further out towards the robot.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from executive.errors import AssetError
from executive.robot import ROBOT_URDF
from executive.sim.tags import Tag, holder_plate, holder_tags, marker_image, station_tags
from executive.task.layout import PLATE_MARGIN
from executive.task.scene import SceneSpec

__all__ = [
    "ROBOT_URDF",
    "STATION_FLOOR",
    "SASH_GAP",
    "SASH_OVERLAP",
    "HANDLE_SUPPORT",
    "Body",
    "SceneLayout",
    "build_scene",
    "rotz",
    "vessel_inertia",
]

STATION_FLOOR = 0.010  #: station floor plate thickness (m): the vessel stands this far above the bench
SASH_GAP = 0.003  #: clearance between the sash glass and the front frame (m)
SASH_OVERLAP = 0.02  #: the sash overlaps each post of the front frame by this (m)
HANDLE_SUPPORT = 0.02  #: each end of the handle bar stands on a square support this wide (m)
HANDLE_MASS = 0.3  #: kg of the sash's mass in its handle (a steel bar on two supports), its own link


def rotz(yaw: float) -> np.ndarray:
    """Rotation matrix about z, shape (3, 3)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, slots=True)
class Body:
    """One body of the scene: its URDF and where its base frame sits in the world."""

    name: str
    urdf: Path
    xyz: tuple[float, float, float]
    yaw: float
    fixed: bool
    known: bool = True  #: in the planner's collision model (an unknown obstacle is in the physics only)
    mobile: bool = False  #: the robot only: its base drives (planar joints, :data:`executive.robot.MOBILE_URDF`)


@dataclass(frozen=True, slots=True)
class SceneLayout:
    """The scene's bodies and the frames the executive needs, all in the world frame.

    Attributes:
        bodies: every body, robot first, by name.
        X_WS: station frame pose, (4, 4).
        sash_joint: name of the sash's prismatic joint in the station URDF.
        handle_closed_W: handle bar centre with the sash closed, (3,), m.
        handle_axis_W: unit vector along the handle bar, (3,).
        vessel_home_W: vessel bottom centre at its place in the station, (3,), m.
        holder_seat_W: socket floor centre of the holder, (3,), m.
        X_WH: holder frame pose (its socket's axis on the bench, x towards its tag plate), (4, 4).
        tags: every printed tag with its pose in the world, (4, 4), and the body that carries it.
        tag_textures: the tags' texture images (PNG files) by tag id.
    """

    bodies: dict[str, Body]
    X_WS: np.ndarray
    X_WH: np.ndarray
    sash_joint: str
    handle_closed_W: np.ndarray
    handle_axis_W: np.ndarray
    vessel_home_W: np.ndarray
    holder_seat_W: np.ndarray
    spec: SceneSpec
    tags: tuple[tuple[Tag, str, np.ndarray], ...] = ()
    tag_textures: dict[int, Path] | None = None

    def tag_pose(self, tag_id: int) -> np.ndarray:
        """A tag's pose in the world, (4, 4)."""
        for tag, _, X in self.tags:
            if tag.id == tag_id:
                return X
        raise KeyError(f"no tag {tag_id} in the scene")

    @property
    def approach_W(self) -> np.ndarray:
        """Unit vector pointing from the robot side into the station (station +x), (3,)."""
        return self.X_WS[:3, 0].copy()

    def handle_W(self, opening: float) -> np.ndarray:
        """Handle bar centre with the sash raised by ``opening`` metres, (3,)."""
        return self.handle_closed_W + np.array([0.0, 0.0, opening])


# ----------------------------------------------------------------------------------------
# URDF writing


def _f(v: float) -> str:
    return f"{v:.9g}"


def _box(size, xyz, rpy=(0.0, 0.0, 0.0), rgba="0.8 0.8 0.8 1", visual=True, collision=True) -> str:
    g = f'<box size="{_f(size[0])} {_f(size[1])} {_f(size[2])}"/>'
    return _shape(g, xyz, rpy, rgba, visual, collision)


def _cyl(radius, length, xyz, rgba="0.8 0.8 0.8 1", visual=True, collision=True) -> str:
    g = f'<cylinder radius="{_f(radius)}" length="{_f(length)}"/>'
    return _shape(g, xyz, (0.0, 0.0, 0.0), rgba, visual, collision)


def _shape(geom, xyz, rpy, rgba, visual, collision) -> str:
    o = f'<origin xyz="{_f(xyz[0])} {_f(xyz[1])} {_f(xyz[2])}" rpy="{_f(rpy[0])} {_f(rpy[1])} {_f(rpy[2])}"/>'
    out, mat = "", rgba.replace(" ", "_")
    if visual:
        out += f'    <visual>{o}<geometry>{geom}</geometry><material name="c{mat}"><color rgba="{rgba}"/></material></visual>\n'
    if collision:
        out += f"    <collision>{o}<geometry>{geom}</geometry></collision>\n"
    return out


def _inertial(mass: float, com=(0.0, 0.0, 0.0), diag=(0.0, 0.0, 0.0)) -> str:
    return (
        f'    <inertial><origin xyz="{_f(com[0])} {_f(com[1])} {_f(com[2])}" rpy="0 0 0"/>'
        f'<mass value="{_f(mass)}"/><inertia ixx="{_f(diag[0])}" ixy="0" ixz="0" '
        f'iyy="{_f(diag[1])}" iyz="0" izz="{_f(diag[2])}"/></inertial>\n'
    )


def _contact(friction: float) -> str:
    return (
        f'    <contact><lateral_friction value="{_f(friction)}"/><spinning_friction value="0.002"/>'
        f"<rolling_friction value=\"0\"/><friction_anchor/></contact>\n"
    )


def _robot_doc(name: str, links: str) -> str:
    return f'<?xml version="1.0"?>\n<!-- generated by executive/scene.py from the task\'s scene section -->\n<robot name="{name}">\n{links}</robot>\n'


def _static(name: str, shapes: str, friction: float = 0.6) -> str:
    return _robot_doc(name, f'  <link name="{name}">\n{_inertial(0.0)}{shapes}{_contact(friction)}  </link>\n')


GLASS = "0.75 0.88 0.95 0.35"
PANEL = "0.90 0.90 0.86 1"
STEEL = "0.55 0.57 0.60 1"


def _station_urdf(spec: SceneSpec) -> str:
    st, sh = spec.station, spec.station.sash
    w, d, h, t = st.width, st.depth, st.height, st.wall
    top_open = STATION_FLOOR + st.opening_height
    post = (w - sh.width) / 2 + SASH_OVERLAP
    if top_open >= h - t:
        raise AssetError("station.opening_height leaves no header above the opening")
    s = ""
    s += _box((d, w, STATION_FLOOR), (d / 2, 0, STATION_FLOOR / 2), rgba=STEEL)
    s += _box((t, w, h), (d - t / 2, 0, h / 2), rgba=PANEL)  # back wall
    for sgn in (1, -1):
        s += _box((d, t, h), (d / 2, sgn * (w / 2 - t / 2), h / 2), rgba=PANEL)  # side walls
        s += _box((t, post, top_open), (t / 2, sgn * (w / 2 - post / 2), top_open / 2), rgba=STEEL)  # posts
    s += _box((d, w, t), (d / 2, 0, h - t / 2), rgba=PANEL)  # roof
    s += _box((t, w, h - top_open), (t / 2, 0, (h + top_open) / 2), rgba=STEEL)  # header
    base = f'  <link name="station_frame">\n{_inertial(0.0)}{s}{_contact(0.6)}  </link>\n'

    g = sh.glass_thickness
    xg = -SASH_GAP - g / 2  # glass centre plane
    z0 = STATION_FLOOR  # closed: the glass's bottom edge rests on the sill's height
    sash = ""
    sash += _box((g, sh.width, sh.height), (xg, 0, z0 + sh.height / 2), rgba=GLASS)
    rail_h, rail_t = 0.02, 0.012
    sash += _box((rail_t, sh.width, rail_h), (-SASH_GAP - rail_t / 2, 0, z0 + rail_h / 2), rgba=STEEL)
    x_glass_front = -SASH_GAP - max(g, rail_t)
    xb = x_glass_front - sh.handle_standoff - sh.handle_depth / 2
    zb = z0 + sh.handle_z
    handle = _box((sh.handle_depth, sh.handle_length, sh.handle_height), (xb, 0, zb), rgba=STEEL)
    for sgn in (1, -1):
        ys = sgn * (sh.handle_length / 2 - HANDLE_SUPPORT / 2)
        handle += _box((sh.handle_standoff, HANDLE_SUPPORT, HANDLE_SUPPORT), (x_glass_front - sh.handle_standoff / 2, ys, zb),
                       rgba=STEEL)
    # the pane with its rail, and the handle (bar and supports) as a link of its own, fixed to it: the judges tell a
    # finger on the handle (the grip) from one on the glass (a collision); the sash's mass is split between them
    mh = min(HANDLE_MASS, 0.5 * sh.mass)
    m = sh.mass - mh
    Ixx = m * (sh.width**2 + sh.height**2) / 12
    Iyy = m * (g**2 + sh.height**2) / 12
    Izz = m * (g**2 + sh.width**2) / 12
    Lh, dh = sh.handle_length, sh.handle_depth
    sash_link = (
        f'  <link name="sash">\n{_inertial(m, (xg, 0, z0 + sh.height / 2), (Ixx, Iyy, Izz))}{sash}{_contact(0.6)}  </link>\n'
        f'  <link name="handle">\n{_inertial(mh, (xb, 0, zb), (mh * Lh**2 / 12, mh * dh**2 / 12, mh * Lh**2 / 12))}'
        f'{handle}{_contact(0.6)}  </link>\n'
        '  <joint name="sash_handle" type="fixed"><parent link="sash"/><child link="handle"/>'
        '<origin xyz="0 0 0" rpy="0 0 0"/></joint>\n'
    )
    joint = (
        '  <joint name="sash_joint" type="prismatic"><parent link="station_frame"/><child link="sash"/>'
        '<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>'
        f'<limit lower="0" upper="{_f(sh.travel)}" effort="1000" velocity="1.0"/>'
        f'<dynamics damping="{_f(sh.damping)}" friction="0"/></joint>\n'
    )
    return _robot_doc("mixing_station", base + sash_link + joint)


def vessel_inertia(spec: SceneSpec) -> tuple[float, float, tuple[float, float, float]]:
    """Mass (kg), CoM height above the bottom (m) and principal inertia about the CoM (kg·m²).

    Glass: a thin-walled cylinder of the beaker's radius and height plus a bottom disc of
    the same wall thickness, the mass split by area. Liquid: a solid cylinder of the inner
    radius and the fill height, resting on the bottom. Sloshing is not modelled: the liquid
    moves with the glass (the spill monitor uses the liquid surface's effective tilt).
    """
    v = spec.vessel
    r, h, tw = v.radius, v.height, v.wall_thickness
    a_side, a_bottom = 2 * math.pi * r * h, math.pi * r * r
    m_side = v.glass_mass * a_side / (a_side + a_bottom)
    m_bot = v.glass_mass - m_side
    ri = r - tw
    m_l = v.fill_mass
    parts = [  # (mass, z of own CoM, Ixx_own_about_own_com, Izz_own)
        (m_side, h / 2, m_side * (r * r / 2 + h * h / 12), m_side * r * r),
        (m_bot, tw / 2, m_bot * r * r / 4, m_bot * r * r / 2),
        (m_l, tw + v.fill_height / 2, m_l * (3 * ri * ri + v.fill_height**2) / 12, m_l * ri * ri / 2),
    ]
    m = sum(p[0] for p in parts)
    zc = sum(p[0] * p[1] for p in parts) / m
    ixx = sum(p[2] + p[0] * (p[1] - zc) ** 2 for p in parts)
    izz = sum(p[3] for p in parts)
    return m, zc, (ixx, ixx, izz)


VESSEL_FACETS = 96  #: sides of the vessel's rendered surface: within 0.02 mm of the true 35 mm circle (a
#: URDF <cylinder> renders as a 12-gon, whose flats and corners lie 0.65 mm either side of it)


def vessel_mesh(radius: float, height: float, n: int = VESSEL_FACETS) -> str:
    """The beaker's visual surface as an OBJ: an open tube (its side) and its bottom, ``n`` facets round, (m)."""
    a = [2 * math.pi * k / n for k in range(n)]
    lines = ["# the vessel's rendered surface (executive.sim.scene.vessel_mesh)"]
    lines += [f"v {_f(radius * math.cos(t))} {_f(radius * math.sin(t))} 0" for t in a]
    lines += [f"v {_f(radius * math.cos(t))} {_f(radius * math.sin(t))} {_f(height)}" for t in a]
    lines.append("v 0 0 0")
    for k in range(n):  # OBJ counts vertices from 1
        b0, b1, t0, t1 = k + 1, (k + 1) % n + 1, n + k + 1, n + (k + 1) % n + 1
        lines += [f"f {b0} {b1} {t1}", f"f {b0} {t1} {t0}", f"f {2 * n + 1} {b1} {b0}"]
    return "\n".join(lines) + "\n"


def _vessel_urdf(spec: SceneSpec) -> str:
    v = spec.vessel
    m, zc, inertia = vessel_inertia(spec)
    o = '<origin xyz="0 0 0" rpy="0 0 0"/>'
    shapes = (f'    <visual>{o}<geometry><mesh filename="vessel.obj"/></geometry><material name="glass">'
              f'<color rgba="{GLASS}"/></material></visual>\n')
    shapes += _cyl(v.radius, v.height, (0, 0, v.height / 2), visual=False)  # the physics' true cylinder
    if v.fill_height > 0:
        shapes += _cyl(v.radius - v.wall_thickness - 0.0005, v.fill_height, (0, 0, v.wall_thickness + v.fill_height / 2),
                       rgba="0.95 0.55 0.15 0.9", collision=False)
    return _robot_doc("vessel", f'  <link name="vessel">\n{_inertial(m, (0, 0, zc), inertia)}{shapes}{_contact(v.friction)}  </link>\n')


def _holder_urdf(spec: SceneSpec) -> str:
    ho, v = spec.holder, spec.vessel
    r_in = v.radius + ho.clearance
    r_mid = r_in + ho.wall / 2
    n = ho.segments
    tang = 2 * (r_in + ho.wall) * math.tan(math.pi / n)  # segments overlap at the outer radius: no gaps
    plate = 2 * (r_in + ho.wall + PLATE_MARGIN)
    s = _box((plate, plate, ho.base_thickness), (0, 0, ho.base_thickness / 2), rgba="0.30 0.32 0.35 1")
    zc = ho.base_thickness + ho.depth / 2
    for k in range(n):
        a = 2 * math.pi * k / n
        s += _box((ho.wall, tang, ho.depth), (r_mid * math.cos(a), r_mid * math.sin(a), zc), (0, 0, a), rgba="0.30 0.32 0.35 1")
    tp = holder_plate(spec)  # the plate behind the socket that carries the holder's tags
    h = tp.top - ho.base_thickness
    s += _box((tp.thickness, tp.width, h), (tp.x + tp.thickness / 2, 0, ho.base_thickness + h / 2), rgba=PANEL)
    return _static("holder", s, friction=0.6)


def _bench_urdf(b) -> str:
    return _static("bench", _box((b.size_xy[0], b.size_xy[1], b.height), (0, 0, -b.height / 2), rgba="0.55 0.42 0.30 1"))


def _floor_urdf() -> str:
    return _static("floor", _box((12.0, 12.0, 0.05), (0, 0, -0.025), rgba="0.82 0.82 0.80 1"), friction=0.8)


# ----------------------------------------------------------------------------------------


def _write_if_changed(p: Path, text: str) -> Path:
    """Write ``text`` to ``p`` atomically (a temporary file of this process, then a rename), if it differs.

    Concurrent builds of the same scene (campaign workers) each write their own temporary file,
    so none ever reads half a file or renames another's.
    """
    if not p.exists() or p.read_text() != text:
        tmp = p.with_name(f".{p.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
        tmp.write_text(text)
        tmp.replace(p)
    return p


def build_scene(spec: SceneSpec, out_dir: Path | None = None, *, root: Path | None = None) -> SceneLayout:
    """Write the scene's URDFs and compute its named frames.

    Args:
        spec: the scene section of a task.
        out_dir: where the generated URDFs go; by default ``executive-scene-<hash>`` (the spec's
            hash, so identical scenes share files) under ``root``.
        root: by default the system's temporary folder. An episode passes a directory of its own
            and removes it when it closes, so a campaign leaves no files behind.
    """
    if not ROBOT_URDF.is_file():
        raise AssetError(f"robot URDF missing: {ROBOT_URDF}")
    key = hashlib.sha256(spec.model_dump_json().encode()).hexdigest()[:16]
    out = out_dir or Path(root if root is not None else tempfile.gettempdir()) / f"executive-scene-{key}"
    out.mkdir(parents=True, exist_ok=True)
    docs = {
        "floor": _floor_urdf(),
        "bench": _bench_urdf(spec.bench),
        "station": _station_urdf(spec),
        "holder": _holder_urdf(spec),
        "vessel": _vessel_urdf(spec),
    }
    docs.update({f"obstacle_{n}": _static(n, _box(o.size, (0, 0, 0), rgba="0.35 0.40 0.48 1")) for n, o in spec.obstacles.items()})
    docs.update({f"bench_{n}": _bench_urdf(bb) for n, bb in spec.benches.items()})
    paths: dict[str, Path] = {}
    for name, text in docs.items():
        paths[name] = _write_if_changed(out / f"{name}.urdf", text)
    _write_if_changed(out / "vessel.obj", vessel_mesh(spec.vessel.radius, spec.vessel.height))

    st, b, r = spec.station, spec.bench, spec.robot
    top, h_top = b.height, spec.holder_bench().height
    bodies = {
        "robot": Body("robot", ROBOT_URDF, (r.base_xy[0], r.base_xy[1], 0.0), r.base_yaw, True, mobile=spec.mobile),
        "floor": Body("floor", paths["floor"], (0.0, 0.0, 0.0), 0.0, True),
        "bench": Body("bench", paths["bench"], (b.center_xy[0], b.center_xy[1], top), 0.0, True),
        "station": Body("station", paths["station"], (st.front_xy[0], st.front_xy[1], top), st.yaw, True),
        "holder": Body("holder", paths["holder"], (spec.holder.xy[0], spec.holder.xy[1], h_top), spec.holder.yaw, True),
        "vessel": Body("vessel", paths["vessel"], (spec.vessel.xy[0], spec.vessel.xy[1], top + STATION_FLOOR), 0.0, False),
    }
    for n, bb in spec.benches.items():
        bodies[f"bench_{n}"] = Body(f"bench_{n}", paths[f"bench_{n}"], (bb.center_xy[0], bb.center_xy[1], bb.height),
                                    0.0, True)
    for n, o in spec.obstacles.items():
        bodies[f"obstacle_{n}"] = Body(f"obstacle_{n}", paths[f"obstacle_{n}"], o.xyz, o.yaw, True, o.known)

    X_WS = np.eye(4)
    X_WS[:3, :3] = rotz(st.yaw)
    X_WS[:3, 3] = (st.front_xy[0], st.front_xy[1], top)
    sh = st.sash
    x_front = -SASH_GAP - max(sh.glass_thickness, 0.012)
    p_S = np.array([x_front - sh.handle_standoff - sh.handle_depth / 2, 0.0, STATION_FLOOR + sh.handle_z])
    X_WH = np.eye(4)
    X_WH[:3, :3] = rotz(spec.holder.yaw)
    X_WH[:3, 3] = (spec.holder.xy[0], spec.holder.xy[1], h_top)
    tags = tuple((t, "station", X_WS @ t.X_OT) for t in station_tags(spec)) + \
        tuple((t, "holder", X_WH @ t.X_OT) for t in holder_tags(spec))
    textures = {t.id: _tag_texture(out, t.id) for t, _, _ in tags}
    return SceneLayout(
        bodies=bodies,
        X_WS=X_WS,
        X_WH=X_WH,
        sash_joint="sash_joint",
        handle_closed_W=X_WS[:3, :3] @ p_S + X_WS[:3, 3],
        handle_axis_W=X_WS[:3, 1].copy(),
        vessel_home_W=np.array(bodies["vessel"].xyz),
        holder_seat_W=np.array((spec.holder.xy[0], spec.holder.xy[1], h_top + spec.holder.base_thickness)),
        spec=spec,
        tags=tags,
        tag_textures=textures,
    )


def _tag_texture(out: Path, tag_id: int) -> Path:
    """The tag's texture PNG in the scene's folder (written once: a tag's image never changes)."""
    p = out / f"tag36h11_{tag_id}.png"
    if not p.exists():
        import cv2  # the marker's own library (executive.sim.tags) writes its image

        tmp = p.with_name(f".{p.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp.png")
        cv2.imwrite(str(tmp), marker_image(tag_id))
        tmp.replace(p)
    return p
