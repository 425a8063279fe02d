"""The planner's collision model: Pinocchio geometry + coal, built from the scene's URDFs.

Never the physics client (a query there would disturb the simulation). The robot's
collision shapes come from :data:`executive.robot.ROBOT_URDF` (fingers locked at an
opening), the scene's from the URDFs :func:`executive.sim.scene.build_scene` generated, placed
at their world poses, with the station's ``sash`` link raised by the given opening. A held
vessel is a cylinder fixed in the TCP frame.

Pairs checked: robot × scene (every robot shape that moves), and robot × robot for links
that are not adjacent in the kinematic tree and do not touch at every configuration
(sampled once, see :func:`_always_touching`). Pairs whose contact is intended — fingers and
held vessel, fingers and gripped handle — are removed with ``allowed``.

Padding: robot shapes (boxes and cylinders) are grown by ``padding`` metres, a held vessel's
radius by ``padding`` + :data:`HELD_MARGIN` (what the in-hand look and a tilt in the fingers
leave); the scene is exact unless a ``cell_margin`` widens it: where the robot is not yet sure
where the cell stands (after a drive, before a look), each scene shape grows by that much
horizontally (its height is known: the floor is level). A configuration is valid if no padded
robot shape touches the scene or another robot shape. A broad phase (coal's dynamic AABB tree)
prunes the pairs before the narrow phase; the first collision ends the query.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import coal
import numpy as np
import pinocchio as pin

from executive.robot import FINGER_LINKS, FINGER_OPEN, PAD_OFFSET, ROBOT_URDF, TCP_FRAME
from executive.sim.model import finger_lock, full_model, place_root
from executive.sim.scene import SceneLayout, rotz

__all__ = ["Attached", "CollisionChecker", "CollisionModels", "FINGERS", "HANDLE_GRIP", "LearnedBox", "VESSEL_HELD",
           "HELD_MARGIN"]

#: Robot links whose contact with a gripped object is intended.
FINGERS = FINGER_LINKS
#: Allowed pairs while the handle bar is between the fingers (robot link prefix, scene prefix).
HANDLE_GRIP: frozenset[tuple[str, str]] = frozenset((f, "station.handle") for f in FINGERS)
#: Allowed pairs while the vessel is held: the pads squeeze the glass by design. The palm is not
#: allowed: with 70 mm fingers and the TCP 160 mm from the flange, a vessel centred between the
#: pads keeps 12 mm from the padded palm (tested), so a palm contact means a wrong grasp.
VESSEL_HELD: frozenset[tuple[str, str]] = frozenset((f, "held") for f in FINGERS)

#: m; the held vessel's radius is grown by this beyond the robot's padding: where it sits in the fingers is known
#: to the in-hand look's 3 σ (3 × 0.5 mm, plant.in_hand_error's nominal) and it may tilt in the fingers by up to
#: 1° over its 95 mm (1.7 mm at its rim) — what execution leaves that the arm's tracking does not. Its height
#: is not grown: a lift leaves its support straight up, and a carry runs 30 mm above it.
HELD_MARGIN = 0.0032
_SAMPLES_ALWAYS = 400  # random configurations to find self-pairs that touch everywhere
#: Memo of self pairs in contact at every sampled configuration, by the robot's shapes (a pure function of
#: them, from a fixed-seed sample): a checker is built per scene state, its robot rarely changes.
_ALWAYS_TOUCHING: dict[tuple, frozenset[int]] = {}


@dataclass(frozen=True, slots=True)
class LearnedBox:
    """An axis-aligned box the planner learned about from an unplanned contact (world frame, m)."""

    center: tuple[float, float, float]
    half_size: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Attached:
    """A cylinder held by the gripper (the vessel).

    Attributes:
        radius, height: m.
        X_TB: pose of the cylinder's bottom centre in the TCP frame, (4, 4); its axis is z.
    """

    radius: float
    height: float
    X_TB: np.ndarray

    @classmethod
    def vessel_in_grasp(cls, radius: float, height: float, grasp_height: float) -> Attached:
        """The vessel as :class:`~executive.poses.GraspGeometry` grips it (``R_vessel``): the
        pads at ``grasp_height`` (m) above its bottom, its axis along the TCP's +y (world up),
        so its bottom centre is at (0, −grasp_height, 0) in the TCP frame."""
        X_TB = np.eye(4)
        X_TB[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # B's z = T's y
        X_TB[:3, 3] = (0.0, -grasp_height, 0.0)
        return cls(float(radius), float(height), X_TB)


def _se3(xyz: Iterable[float], yaw: float) -> pin.SE3:
    return pin.SE3(rotz(yaw), np.asarray(tuple(xyz), dtype=float))


def _inflate(geom: coal.CollisionGeometry, p: float) -> coal.CollisionGeometry:
    """The shape grown by ``p`` metres in every direction (boxes and cylinders)."""
    if p <= 0:
        return geom
    if isinstance(geom, coal.Box):
        return coal.Box(*(2 * (geom.halfSide + p)))
    if isinstance(geom, coal.Cylinder):
        return coal.Cylinder(geom.radius + p, 2 * (geom.halfLength + p))
    if isinstance(geom, coal.Sphere):
        return coal.Sphere(geom.radius + p)
    raise TypeError(f"cannot pad a {type(geom).__name__}")


def _widen(geom: coal.CollisionGeometry, R: np.ndarray, p: float) -> coal.CollisionGeometry:
    """The shape (placed with rotation ``R``) grown by ``p`` metres horizontally: each of its axes by ``p`` times
    its horizontal share, so an upright box keeps its height (boxes and cylinders; a cylinder's radius by ``p``)."""
    if p <= 0:
        return geom
    horizontal = np.sqrt(np.clip(1.0 - np.square(np.asarray(R)[2, :]), 0.0, 1.0))  # per local axis
    if isinstance(geom, coal.Box):
        return coal.Box(*(2 * (geom.halfSide + p * horizontal)))
    if isinstance(geom, coal.Cylinder):
        return coal.Cylinder(geom.radius + p, 2 * (geom.halfLength + p * horizontal[2]))
    raise TypeError(f"cannot widen a {type(geom).__name__}")


class CollisionChecker:
    """Is a joint configuration free of collision, in a fixed scene state?

    Args:
        layout: the scene (bodies, URDFs, world poses).
        sash_opening: how far the sash is raised (m).
        vessel_W: where the free vessel's bottom centre stands, (3,); ``None`` removes it
            (it is held, or elsewhere). Default: its home in the station, unless ``attached``.
        attached: the held vessel, fixed to the TCP; its geometry is named ``held``.
        finger_opening: where the fingers are locked (m per finger).
        padding: robot shapes grown by this (m).
        allowed: extra (robot-name prefix, other-name prefix) pairs never checked;
            ``VESSEL_HELD`` is added when ``attached`` is given.
        learned: boxes added to the scene (an obstacle unknown to the task, found by a contact).
        cell_margin: every scene shape (learned boxes included) grown by this horizontally (m): how far the cell
            may stand from where the robot believes it.
    """

    def __init__(self, layout: SceneLayout, *, sash_opening: float = 0.0, vessel_W: np.ndarray | None | str = "default",
                 attached: Attached | None = None, finger_opening: float = FINGER_OPEN, padding: float = 0.003,
                 allowed: Iterable[tuple[str, str]] = (), learned: Iterable[LearnedBox] = (),
                 cell_margin: float = 0.0) -> None:
        self.layout = layout
        self.cell_margin = float(cell_margin)
        self.sash_opening = float(sash_opening)
        self.padding = float(padding)
        full = full_model()
        geom_full = pin.buildGeomFromUrdf(full, str(ROBOT_URDF), pin.GeometryType.COLLISION)
        model, gm = pin.buildReducedModel(full, geom_full, *finger_lock(full, finger_opening))
        rb = layout.bodies["robot"]
        X = place_root(model, rb.xyz, rb.yaw)  # the same base placement as executive.sim.model.ArmModel
        geom = pin.GeometryModel()
        robot_ids: list[int] = []
        for go in gm.geometryObjects:
            place = X * go.placement if go.parentJoint == 0 else go.placement
            g = pin.GeometryObject(go.name, go.parentJoint, go.parentFrame, place, _inflate(go.geometry, self.padding))
            robot_ids.append(geom.addGeometryObject(g))
        self._robot_link = {i: gm.geometryObjects[i].name.rsplit("_", 1)[0] for i in robot_ids}
        # --- the scene, as fixed objects of the universe joint
        scene_ids: list[int] = []
        if isinstance(vessel_W, str):
            vessel_W = None if attached is not None else layout.vessel_home_W
        for name, body in layout.bodies.items():
            if name == "robot" or not body.known:
                continue  # the robot is the moving part; an unknown obstacle is the physics' alone
            X_WB = _se3(body.xyz, body.yaw)
            if name == "vessel":
                if vessel_W is None:
                    continue
                X_WB = _se3(vessel_W, 0.0)
            m = pin.buildModelFromUrdf(str(body.urdf))
            g = pin.buildGeomFromUrdf(m, str(body.urdf), pin.GeometryType.COLLISION)
            d, gd = m.createData(), pin.GeometryData(g)
            q = pin.neutral(m)
            if m.existJointName(layout.sash_joint):
                q[m.joints[m.getJointId(layout.sash_joint)].idx_q] = self.sash_opening
            pin.updateGeometryPlacements(m, d, g, gd, q)
            for k, go in enumerate(g.geometryObjects):
                link = go.name.rsplit("_", 1)[0]
                nm = f"{name}.{link}#{k}"
                M = X_WB * gd.oMg[k]
                scene_ids.append(geom.addGeometryObject(pin.GeometryObject(
                    nm, 0, 0, M, _widen(go.geometry, M.rotation, self.cell_margin))))
        for k, box in enumerate(learned):  # what unplanned contacts revealed (scene objects named learned.box#k)
            scene_ids.append(geom.addGeometryObject(pin.GeometryObject(
                f"learned.box#{k}", 0, 0, pin.SE3(np.eye(3), np.asarray(box.center, float)),
                _widen(coal.Box(*(2.0 * np.asarray(box.half_size, float))), np.eye(3), self.cell_margin))))
        if attached is not None:
            tcp = model.getFrameId(TCP_FRAME)
            f = model.frames[tcp]
            X_TC = pin.SE3(attached.X_TB) * pin.SE3(np.eye(3), np.array([0.0, 0.0, attached.height / 2]))
            held = pin.GeometryObject("held", f.parentJoint, tcp, f.placement * X_TC,
                                      coal.Cylinder(attached.radius + self.padding + HELD_MARGIN, attached.height))
            held_id = geom.addGeometryObject(held)
            self._robot_link[held_id] = "held"
            robot_ids.append(held_id)
        self.allowed = frozenset(allowed) | (VESSEL_HELD if attached is not None else frozenset())
        self.model, self.geom = model, geom
        self.data = model.createData()
        self._names = [go.name for go in geom.geometryObjects]

        def is_allowed(a: str, b: str) -> bool:
            return any((a.startswith(x) and b.startswith(y)) or (b.startswith(x) and a.startswith(y)) for x, y in self.allowed)

        pairs: list[tuple[int, int]] = []
        moving = [i for i in robot_ids if geom.geometryObjects[i].parentJoint != 0]
        self._moving = tuple(moving)
        for i in moving:
            for j in scene_ids:
                if not is_allowed(self._names[i], self._names[j]):
                    pairs.append((i, j))
        self._n_scene_pairs = len(pairs)  # the first pairs added below: robot × scene
        self_pairs = []
        for a, i in enumerate(robot_ids):
            for j in robot_ids[a + 1:]:
                ji, jj = geom.geometryObjects[i].parentJoint, geom.geometryObjects[j].parentJoint
                if ji == jj or model.parents[ji] == jj or model.parents[jj] == ji:
                    continue  # same or adjacent link: touch at the joint by construction
                if is_allowed(self._names[i], self._names[j]):
                    continue
                self_pairs.append((i, j))
        # which self pairs touch at every configuration depends only on the robot's shapes (their names,
        # the finger opening, the padding, a held cylinder): found once per process, then reused
        held = None if attached is None else (attached.radius, attached.height, attached.X_TB.round(6).tobytes())
        key = (tuple((self._names[i], self._names[j]) for i, j in self_pairs), round(float(finger_opening), 6),
               self.padding, held)
        always = _ALWAYS_TOUCHING.get(key)
        if always is None:
            for i, j in self_pairs:
                geom.addCollisionPair(pin.CollisionPair(i, j))
            self.gdata = pin.GeometryData(geom)
            always = _ALWAYS_TOUCHING[key] = frozenset(self._always_touching(len(self_pairs)))
            if len(_ALWAYS_TOUCHING) > 64:  # bounded: a run uses a handful of keys
                _ALWAYS_TOUCHING.pop(next(iter(_ALWAYS_TOUCHING)))
            geom.removeAllCollisionPairs()
        self.self_pairs = tuple(p for k, p in enumerate(self_pairs) if k not in always)
        self.excluded_always = tuple(self_pairs[k] for k in sorted(always))
        for i, j in (*pairs, *self.self_pairs):
            geom.addCollisionPair(pin.CollisionPair(i, j))
        self.gdata = pin.GeometryData(geom)
        self.n_pairs = len(geom.collisionPairs)
        # SSaP tree manager: fastest here and identical to the exhaustive pair loop (tested); the
        # DynamicAABBTreeArray tree variant disagreed with it on ≈ 7 % of random configurations.
        self._bp = pin.TreeBroadPhaseManager_SSaPCollisionManager(model, geom, self.gdata)
        self._tcp = model.getFrameId(TCP_FRAME)

    def _always_touching(self, n_self: int) -> set[int]:
        """Indices of self pairs in contact at every sampled configuration (never informative).

        A pair seen apart once is out, so each sample checks only the pairs still in: after a few samples
        that is the always-touching ones, and the search costs a fifth of checking every pair every time."""
        rng = np.random.default_rng(0)
        left = list(range(n_self))
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        for _ in range(_SAMPLES_ALWAYS):
            q = rng.uniform(lo, hi)
            pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, q)
            left = [k for k in left if pin.computeCollision(self.geom, self.gdata, k)]
        return set(left)

    # ------------------------------------------------------------------ queries
    def is_valid(self, q: np.ndarray) -> bool:
        """True when no checked pair is in contact at ``q`` (rad, (6,))."""
        return not pin.computeCollisions(self.model, self.data, self._bp, q, True)

    def first_collision(self, q: np.ndarray) -> str | None:
        """``"a – b"`` naming one colliding pair at ``q``, or ``None`` when ``q`` is free.

        The broad phase answers first (:meth:`is_valid`, a seventh of the exhaustive pair loop's cost, the same
        verdict): most configurations asked about are free, and only a collision needs every pair's result."""
        if self.is_valid(q) or not pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, True):
            return None
        for k, cp in enumerate(self.geom.collisionPairs):
            if self.gdata.collisionResults[k].isCollision():
                return f"{self._names[cp.first]} – {self._names[cp.second]}"
        return "unknown pair"  # pragma: no cover - computeCollisions said yes

    def penetration(self, q: np.ndarray) -> tuple[float, str]:
        """How deep (m) the padded model is in contact at ``q``, and the deepest pair (``a – b``); (0, "") when free.

        The planner kept every checked state out of the padded model, so a depth here is how far a configuration
        the arm really reached went into the padding it was planned with (coal's signed distance on the
        inflated convex shapes)."""
        if self.is_valid(q):
            return 0.0, ""
        pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, False)
        depth, pair = 0.0, ""
        for k, cp in enumerate(self.geom.collisionPairs):
            if self.gdata.collisionResults[k].isCollision():
                d = -pin.computeDistance(self.geom, self.gdata, k).min_distance
                if d > depth:
                    depth, pair = d, f"{self.link_name(cp.first)} – {self.link_name(cp.second)}"
        return depth, pair

    def clearance(self, q: np.ndarray) -> float:
        """How far (m) the robot's padded shapes (the held vessel's included) stand from the scene at ``q``: the
        smallest distance over the robot × scene pairs checked (negative in contact; self pairs do not count)."""
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, q)
        return min((pin.computeDistance(self.geom, self.gdata, k).min_distance for k in range(self._n_scene_pairs)),
                   default=float("inf"))

    def colliding_pairs(self, q: np.ndarray) -> list[tuple[str, str]]:
        """Every colliding pair at ``q``, link by link (the robot's link or ``held``, the other's ``body.link``):
        the names the judges' monitor gives the same contacts, usable as ``allowed`` and as expected pairs."""
        pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, False)
        out = {(self.link_name(cp.first), self.link_name(cp.second))
               for k, cp in enumerate(self.geom.collisionPairs) if self.gdata.collisionResults[k].isCollision()}
        return sorted(out)

    def link_name(self, geometry: int) -> str:
        """The link a geometry belongs to: ``upper_arm_link``, ``held``, ``station.handle``."""
        return self._robot_link.get(geometry) or self._names[geometry].split("#", 1)[0]

    def collisions(self, q: np.ndarray) -> list[str]:
        """Every colliding pair at ``q`` (for diagnostics)."""
        pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, False)
        return [f"{self._names[cp.first]} – {self._names[cp.second]}"
                for k, cp in enumerate(self.geom.collisionPairs) if self.gdata.collisionResults[k].isCollision()]

    def occupying(self, q: np.ndarray, box: LearnedBox) -> list[str]:
        """The robot's shapes (padded, the held vessel's included) that overlap ``box`` at ``q``: where the robot
        stands is known to be free, so a box assumed behind a contact must not take its place."""
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, q)
        shape = coal.Box(*(2.0 * np.asarray(box.half_size, float)))
        at = coal.Transform3s(np.eye(3), np.asarray(box.center, float))
        out = []
        for i in self._moving:
            M = self.gdata.oMg[i]
            res = coal.CollisionResult()
            if coal.collide(self.geom.geometryObjects[i].geometry, coal.Transform3s(M.rotation, M.translation), shape, at,
                            coal.CollisionRequest(), res):
                out.append(self._names[i])
        return out

    def tcp(self, q: np.ndarray) -> pin.SE3:
        """TCP pose in the world at ``q`` (same model as the checks)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self._tcp].copy()

    def lever_arms(self) -> np.ndarray:
        """r (m/rad), (6,): no robot point is farther than ``r_j`` from joint j's axis.

        ``r_j`` is the chain's length beyond joint j (joint offsets, the TCP offset and 0.12 m
        for the finger tips or a held vessel's far side). A point's speed is at most
        ``Σ_j r_j |q̇_j|``, so along a straight joint-space edge Δq no point moves more than
        ``r · |Δq|``.
        """
        offs = [float(np.linalg.norm(self.model.jointPlacements[j].translation)) for j in range(2, self.model.njoints)]
        tool = float(np.linalg.norm(self.model.frames[self._tcp].placement.translation)) + 0.12
        return np.array([sum(offs[j:]) + tool for j in range(self.model.njoints - 1)])

    def point_bound(self) -> float:
        """‖r‖ (m/rad): no robot point moves more than ‖r‖·‖Δq‖ for a joint-space step Δq.

        ``r_j`` bounds the distance of any robot point from joint j's axis by the chain's
        length beyond the joint (joint offsets, the TCP offset and 0.12 m for the finger tips
        or a held vessel's far side); by Cauchy–Schwarz Σ r_j |Δq_j| ≤ ‖r‖ ‖Δq‖.
        """
        return float(np.linalg.norm(self.lever_arms()))


MODELS_KEPT = 8  #: collision models a run keeps for its grasps (≈ 4 MB each)


class CollisionModels:
    """The cell's collision models in the states grasps pass through, each built once and kept.

    A :class:`~executive.motion.collision.CollisionChecker` takes ≈ 0.1 s to build, and a run's
    grasps need the same states again (the vessel held at one height, the sash at its two
    positions); models the episode built for the state it is in are adopted. Keys are rounded
    to the millimetre, like the episode's.
    """

    def __init__(self, layout: SceneLayout, *, padding: float, learned: Iterable[LearnedBox] = ()) -> None:
        self.layout, self.padding = layout, float(padding)
        self.learned: tuple[LearnedBox, ...] = tuple(learned)  #: what contacts revealed: every model holds it
        self._cache: dict[tuple, CollisionChecker] = {}

    def learn(self, learned: Iterable[LearnedBox]) -> None:
        """The obstacles contacts revealed so far (the belief's): every model built from now on holds them."""
        learned = tuple(learned)
        if learned != self.learned:
            self.learned = learned
            self._cache.clear()

    @staticmethod
    def _key(sash_opening: float, vessel_W: np.ndarray | None, held_height: float | None, finger_opening: float,
             allowed: tuple[tuple[str, str], ...]) -> tuple:
        v = None if vessel_W is None else tuple(float(x) for x in np.round(np.asarray(vessel_W, float), 3))
        h = None if held_height is None else round(float(held_height), 4)
        return round(float(sash_opening), 3), v, h, round(float(finger_opening), 3), tuple(allowed)

    def get(self, *, sash_opening: float, vessel_W: np.ndarray | None = None, held_height: float | None = None,
            finger_opening: float = FINGER_OPEN, allowed: tuple[tuple[str, str], ...] = ()) -> CollisionChecker:
        """The sash at ``sash_opening`` (m); the free vessel's bottom at ``vessel_W`` (``None``: none) or
        the vessel held, centred and upright, at ``held_height`` (m); fingers at ``finger_opening`` (m)."""
        key = self._key(sash_opening, vessel_W, held_height, finger_opening, allowed)
        if key in self._cache:
            self._cache[key] = self._cache.pop(key)  # most recently used last; the oldest go beyond MODELS_KEPT
        else:
            for old in list(self._cache)[: max(0, len(self._cache) - MODELS_KEPT + 1)]:
                del self._cache[old]
            v = self.layout.spec.vessel
            attached = None if held_height is None else Attached.vessel_in_grasp(v.radius, v.height, held_height)
            self._cache[key] = CollisionChecker(
                self.layout, sash_opening=key[0], vessel_W=None if key[1] is None else np.array(key[1]),
                attached=attached, finger_opening=key[3], padding=self.padding, allowed=allowed, learned=self.learned)
        return self._cache[key]

    def held(self, sash_opening: float, height: float, *, leaving: str | None = None) -> CollisionChecker:
        """The vessel held at ``height`` with the pads on its diameter; ``leaving``: the support (a scene name
        prefix) it is lifted straight out of, not checked against the held vessel — its padding is the carry's,
        and a socket holds the vessel closer than that."""
        return self.get(sash_opening=sash_opening, held_height=height,
                        finger_opening=self.layout.spec.vessel.radius - PAD_OFFSET,
                        allowed=(("held", leaving),) if leaving else ())

    def adopt(self, checker: CollisionChecker, *, sash_opening: float, vessel_W: np.ndarray | None,
              finger_opening: float, allowed: tuple[tuple[str, str], ...] = ()) -> CollisionChecker:
        """Keep a model of a free-vessel state built elsewhere (the episode's, for the state it is in)."""
        self._cache.setdefault(self._key(sash_opening, vessel_W, None, finger_opening, allowed), checker)
        return checker
