"""The robot's geometry for the static layout check: no simulator, no model library, plain numpy.

The robot URDF (:data:`executive.robot.ROBOT_URDF`) is read once with ``xml.etree``: its
joints (origin, axis) and its links' collision primitives (boxes, cylinders, spheres). A
forward kinematics over that tree places every shape in the world at a configuration. Each
shape is then *under*-approximated by balls that lie wholly inside it, so "a ball penetrates
an obstacle" means the robot surely touches it: the layout check rejects only sure collisions.

The reach bound is exact for the UR5e's DH table (``shared/reference/hardware.md``): the
shoulder (the ``shoulder_lift`` axis on the base axis, ``d1`` above the arm's base) to the TCP
is at most ``√((|a2| + |a3|)² + d4²) + √(d5² + (d6 + TCP)²)`` — the upper arm and forearm stay
in the plane normal to the parallel axes 2–4 with ``d4`` along them; ``d5`` and ``d6`` + the
TCP offset are orthogonal. A point farther than that is unreachable in any orientation.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from executive.robot import ARM_JOINTS, ROBOT_URDF, TCP_FRAME

__all__ = ["Ball", "RobotGeometry", "robot_geometry", "REACH", "TCP_OFFSET", "rotz"]

#: UR5e DH lengths (m), shared/reference/hardware.md: |a2|, |a3|, d4, d5, d6.
_A2, _A3, _D4, _D5, _D6 = 0.425, 0.3922, 0.1333, 0.0997, 0.0996
TCP_OFFSET = 0.160  #: m, flange (tool0) to the TCP between the pads (executive.robot.TCP_FRAME)
#: m; the farthest the TCP can be from the shoulder, in any configuration (module docstring): 1.106 m.
REACH = math.hypot(_A2 + _A3, _D4) + math.hypot(_D5, _D6 + TCP_OFFSET)


@dataclass(frozen=True, slots=True)
class Ball:
    """A ball inside one of the robot's collision shapes (world frame, m)."""

    link: str
    centre: np.ndarray  #: (3,)
    radius: float


def rotz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    return rotz(y) @ Ry @ Rx


def _origin(el: ET.Element | None) -> np.ndarray:
    T = np.eye(4)
    if el is not None:
        T[:3, :3] = _rpy(*(float(v) for v in el.get("rpy", "0 0 0").split()))
        T[:3, 3] = [float(v) for v in el.get("xyz", "0 0 0").split()]
    return T


def _axis_angle(axis: np.ndarray, q: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K


def _balls(geom: ET.Element) -> list[tuple[np.ndarray, float]]:
    """Balls (centre in the shape's frame, radius) that lie inside one collision primitive."""
    if (c := geom.find("cylinder")) is not None:  # axis along z
        r, L = float(c.get("radius")), float(c.get("length"))
        if L >= 2 * r:
            n = max(1, math.ceil((L - 2 * r) / r)) + 1
            return [(np.array([0.0, 0.0, z]), r) for z in np.linspace(-(L / 2 - r), L / 2 - r, n)]
        rho = r - L / 2  # a short disc: balls of its half-thickness on a ring and at the centre
        ring = [(np.array([rho * math.cos(a), rho * math.sin(a), 0.0]), L / 2) for a in np.linspace(0, 2 * math.pi, 12, False)]
        return [(np.zeros(3), L / 2), *ring]
    if (b := geom.find("box")) is not None:
        h = np.array([float(v) for v in b.get("size").split()]) / 2
        r = float(h.min())
        axes = [np.linspace(-(hk - r), hk - r, max(1, math.ceil((hk - r) / (0.5 * r)) + 1)) for hk in h]
        return [(np.array([x, y, z]), r) for x in axes[0] for y in axes[1] for z in axes[2]]
    if (s := geom.find("sphere")) is not None:
        return [(np.zeros(3), float(s.get("radius")))]
    return []  # a mesh: not under-approximated, so never the cause of a rejection


@dataclass(frozen=True)
class RobotGeometry:
    """The URDF's kinematic tree and its links' collision balls, in their link frames."""

    root: str
    joints: tuple[tuple[str, str, str, str, np.ndarray, np.ndarray], ...]  #: (name, type, parent, child, T, axis), tree order
    shapes: dict[str, tuple[tuple[np.ndarray, float], ...]]  #: link → (centre in the link frame, radius)
    base_box: tuple[np.ndarray, np.ndarray]  #: the root link's collision box: (centre, half extents) in the root frame

    def link_poses(self, q: tuple[float, ...], base_xy: tuple[float, float] = (0.0, 0.0), base_yaw: float = 0.0,
                   ) -> dict[str, np.ndarray]:
        """World pose (4, 4) of every link reached through fixed and arm joints at arm configuration ``q`` (rad).

        Links behind a prismatic joint (the fingers, whose opening the layout does not know)
        are left out: leaving a shape out can only make the check more lenient.
        """
        values = dict(zip(ARM_JOINTS, q))
        X = np.eye(4)
        X[:3, :3], X[:2, 3] = rotz(base_yaw), base_xy
        poses = {self.root: X}
        for name, kind, parent, child, T, axis in self.joints:
            if parent not in poses or kind == "prismatic":
                continue
            M = np.eye(4)
            if kind in ("revolute", "continuous"):
                M[:3, :3] = _axis_angle(axis, values.get(name, 0.0))
            poses[child] = poses[parent] @ T @ M
        return poses

    def balls(self, q: tuple[float, ...], base_xy: tuple[float, float] = (0.0, 0.0), base_yaw: float = 0.0,
              *, skip_root: bool = True) -> list[Ball]:
        """Balls inside the robot's collision shapes at ``q``, world frame (the Ridgeback's own left out by default)."""
        out = []
        for link, X in self.link_poses(q, base_xy, base_yaw).items():
            if skip_root and link == self.root:
                continue
            for c, r in self.shapes.get(link, ()):
                out.append(Ball(link, X[:3, :3] @ c + X[:3, 3], r))
        return out

    def shoulder(self, base_xy: tuple[float, float] = (0.0, 0.0), base_yaw: float = 0.0) -> np.ndarray:
        """The shoulder (the ``shoulder_lift`` joint's origin, on the base axis: the same at every q), world, (3,)."""
        poses = self.link_poses((0.0,) * 6, base_xy, base_yaw)
        return poses["upper_arm_link"][:3, 3]

    def tcp(self, q: tuple[float, ...]) -> np.ndarray:
        """The TCP in the root frame at ``q`` (for tests of the reach bound), (3,)."""
        return self.link_poses(q)[TCP_FRAME][:3, 3]


def _parse(path: Path) -> RobotGeometry:
    tree = ET.parse(path).getroot()
    shapes: dict[str, tuple[tuple[np.ndarray, float], ...]] = {}
    boxes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for link in tree.findall("link"):
        balls = []
        for col in link.findall("collision"):
            T = _origin(col.find("origin"))
            geom = col.find("geometry")
            if geom is None:
                continue
            balls += [(T[:3, :3] @ c + T[:3, 3], r) for c, r in _balls(geom)]
            if (b := geom.find("box")) is not None:
                boxes[link.get("name")] = (T[:3, 3], np.array([float(v) for v in b.get("size").split()]) / 2)
        shapes[link.get("name")] = tuple(balls)
    raw = []
    for j in tree.findall("joint"):
        axis = j.find("axis")
        raw.append((j.get("name"), j.get("type"), j.find("parent").get("link"), j.find("child").get("link"),
                    _origin(j.find("origin")),
                    np.array([float(v) for v in (axis.get("xyz") if axis is not None else "1 0 0").split()])))
    children = {r[3] for r in raw}
    root = next(name for name in shapes if name not in children)
    order: list[int] = []
    known = {root}
    while len(order) < len(raw):  # parents before children
        ready = [i for i, r in enumerate(raw) if i not in order and r[2] in known]
        if not ready:
            break
        order += ready
        known |= {raw[i][3] for i in ready}
    return RobotGeometry(root, tuple(raw[i] for i in order), shapes, boxes[root])


@lru_cache(maxsize=1)
def robot_geometry() -> RobotGeometry:
    """The robot URDF's geometry, read once."""
    return _parse(ROBOT_URDF)
