"""What the robot believes about the cell: the map, corrected by what its own sensors told it.

Three kinds of knowledge stay apart. The **world** is what the physics holds (only
:mod:`executive.sim` and the judges read it). The **map** is the task file's ``scene`` as
written. The **belief**, kept here, starts as the map and changes only by the robot's own
measurements:

* **the dock** — localising the station (its AprilTags, :mod:`executive.execution.localise`)
  tells the robot where its base really stands relative to the station: the belief keeps the
  station where the map has it and moves the base (``scene.robot.base_xy`` / ``base_yaw``),
  since the base is what docked with an error. After a drive the robot also knows how well it
  knows its pose (``base_cov``: the last look's, grown by the odometry's error on the way), and
  the first fixture it sees is weighed against that (:meth:`Belief.locate_base`): a holder's
  tags 5 cm apart fix its turn to ≈ 1°, while the odometry kept the heading the station's
  tags gave to ≈ 0.3°; taken alone, that turn would put the base 60 mm off 3.5 m later;
* **the holder** — its own tags give its place (``scene.holder.xy`` / ``yaw``);
* **the vessel** — found in a depth image before it is picked, then wherever the robot's
  kinematics and its in-hand look put it down (``vessel_W``);
* **the sash** — where the hand left it (``sash_opening``);
* **obstacles** a contact revealed (``learned``), as padded boxes around the sensed contact.

What the robot measured relative to itself (the holder, the vessel, the learned boxes) moves
with its base when a later localisation corrects the base: relative to the robot it is where it
was seen. The believed scene is a validated :class:`~executive.task.scene.SceneSpec`, so the
planner, the grasp candidates and the goal poses are built from it exactly as they were built
from the map (:attr:`Belief.layout`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from executive.motion.collision import LearnedBox
from executive.perception.fiducials import PlanarFit, apply_about, planar, planar_delta
from executive.sim.scene import SceneLayout, build_scene
from executive.task.scene import SceneSpec

__all__ = ["Belief", "Localised", "MAP_SIGMA", "fixture_jacobian"]

#: (m, m, rad); how far (1 σ) a fixture stands from where the map has it, relative to the rest of the map: benches
#: and instruments placed by hand and squared by eye, within a few millimetres and a few tenths of a degree [chosen].
#: A look that locates the base on a fixture knows the base relative to that fixture; relative to the rest of the
#: map, the fixture's own place adds this
MAP_SIGMA = (0.003, 0.003, math.radians(0.3))
UNKNOWN_VAR = math.pi ** 2  #: the variance of what nothing measured (a heading: anything within a half turn)


@dataclass(frozen=True, slots=True)
class Localised:
    """A fixture's last localisation: when (s), and the correction it applied (dx, dy m; dyaw rad)."""

    t: float
    correction: tuple[float, float, float]


def _yaw_of(R: np.ndarray) -> float:
    return math.atan2(R[1, 0], R[0, 0])


def fixture_jacobian(r: np.ndarray) -> np.ndarray:
    """(3, 3): how an error (dx, dy, dyaw) of the base's pose (world axes, turning about the base) moves a point
    ``r`` (m, (2,): from the base to it, world axes) and its heading: the turn swings it by dyaw × r."""
    return np.array([[1.0, 0.0, -float(r[1])], [0.0, 1.0, float(r[0])], [0.0, 0.0, 1.0]])


@dataclass(eq=False)
class Belief:
    """The robot's belief of the cell (module docstring).

    Attributes:
        map: the task's scene as written.
        scene: the believed scene (the map corrected).
        sash_opening: where the robot believes the sash stands (m above closed).
        vessel_W: where the free vessel's bottom centre stands, (3,); ``None`` while it is held.
        learned: obstacles unplanned contacts revealed.
        localised: by fixture (``station``, ``holder``), the last localisation at this dock.
        base_cov: (3, 3), how well the robot knows its base pose (x m, y m, yaw rad; world axes, turning about
            the base); ``None`` before the first look: where it docked by its LiDAR map alone is no prior.
        version: increases with every change (caches of models built from the belief key on it).
    """

    map: SceneSpec
    scene: SceneSpec = field(init=False)
    sash_opening: float = field(init=False)
    vessel_W: np.ndarray | None = field(init=False)
    learned: list[LearnedBox] = field(default_factory=list)
    localised: dict[str, Localised] = field(default_factory=dict)
    base_cov: np.ndarray | None = None
    version: int = 0
    files: Path | None = None  #: where its scene files go (:func:`~executive.sim.scene.build_scene`'s ``root``)
    _layout: SceneLayout | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self.scene = self.map
        self.sash_opening = self.map.station.sash.initial_opening
        self.vessel_W = None
        self.vessel_W = np.array(self.layout.vessel_home_W, dtype=float)

    @property
    def layout(self) -> SceneLayout:
        """The believed cell's geometry and frames (built once per belief change)."""
        if self._layout is None:
            self._layout = build_scene(self.scene, root=self.files)
        return self._layout

    def _update(self, changes: dict) -> None:
        self.scene = self.scene.model_copy(update=changes) if changes else self.scene
        self._layout = None
        self.version += 1

    def _with(self, section: str, **values) -> dict:
        return {section: getattr(self.scene, section).model_copy(update=values)}

    # -------------------------------------------------------------- corrections
    def correct_base(self, correction: tuple[float, float, float], t: float, *, seen: str = "station") -> None:
        """The fixture ``seen`` (the station, or the first fixture seen at a dock) was seen moved by
        ``correction`` (dx, dy, dyaw: a planar motion of the world, ``X_WS seen = planar(·) · X_WS
        believed``): the base, not the fixture, is what moved, by the inverse.

        Everything the robot located relative to itself moves with it.
        """
        T_inv = np.linalg.inv(planar(*correction))
        r = self.scene.robot
        X = np.eye(4)
        c, s = math.cos(r.base_yaw), math.sin(r.base_yaw)
        X[:2, :2], X[:2, 3] = ((c, -s), (s, c)), r.base_xy
        X = T_inv @ X
        robot = r.model_copy(update={"base_xy": (float(X[0, 3]), float(X[1, 3])), "base_yaw": _yaw_of(X[:3, :3])})
        changes: dict = {"robot": robot}
        for name in ("holder",):
            if name in self.localised:  # seen relative to the robot: it moves with the base
                h = self.scene.holder
                p = T_inv @ np.array([*h.xy, 0.0, 1.0])
                changes["holder"] = h.model_copy(update={"xy": (float(p[0]), float(p[1])),
                                                         "yaw": h.yaw + _yaw_of(T_inv[:3, :3])})
        if self.vessel_W is not None and "vessel" in self.localised:
            self.vessel_W = (T_inv @ np.array([*self.vessel_W, 1.0]))[:3]
        self.learned = [LearnedBox(tuple((T_inv @ np.array([*b.center, 1.0]))[:3]), b.half_size) for b in self.learned]
        self._update(changes)
        self.localised[seen] = Localised(t, correction)

    def locate_base(self, fit: PlanarFit, X_WO: np.ndarray, t: float, *, seen: str) -> tuple[float, float, float]:
        """The fixture ``seen``, believed at ``X_WO`` (4, 4), was fitted (``fit``): correct the base
        (:meth:`correct_base`) by the fit weighed against what the robot knew of its pose
        (:attr:`base_cov`; before the first look, the fit alone), and return the correction applied.

        Both are estimates of the fixture's offset about its own origin: the prior's covariance is
        the base's, carried to the fixture (:func:`fixture_jacobian`) plus where the map may have the
        fixture wrong (:data:`MAP_SIGMA`), the fit's its own (:attr:`PlanarFit.covariance`); the
        weighted mean (a Kalman update) is applied. Afterwards the base is known relative to this
        fixture as well as both together tell, and relative to the map that much plus :data:`MAP_SIGMA`.
        """
        A = fixture_jacobian(X_WO[:2, 3] - np.array(self.scene.robot.base_xy))
        M = np.diag(np.square(MAP_SIGMA))
        m = np.isfinite(np.diag(fit.covariance))  # what the fit measured (a turn it was not asked for it did not)
        R = fit.covariance[np.ix_(m, m)]
        if self.base_cov is None:
            correction, C = fit.correction, np.diag(np.where(m, 0.0, UNKNOWN_VAR))
            C[np.ix_(m, m)] = R
        else:
            C_prior = A @ self.base_cov @ A.T + M
            gain = C_prior[:, m] @ np.linalg.inv(C_prior[np.ix_(m, m)] + R)
            offset = gain @ np.array(fit.offset)[m]
            C = C_prior - gain @ C_prior[m, :]
            correction = planar_delta(X_WO, apply_about(X_WO, offset))
        self.correct_base(correction, t, seen=seen)
        A_inv = np.linalg.inv(A)
        self.base_cov = A_inv @ (C + M) @ A_inv.T
        return correction

    def drove(self, pose: tuple[float, float, float], *, travel: float = 0.0, turn: float = 0.0,
              drift: float = 0.0) -> None:
        """The base drove and its odometry puts it at ``pose`` (x, y, yaw, map frame), after ``travel`` m and
        ``turn`` rad of turning, each measured to ``drift`` (1 σ, a fraction of itself).

        What the robot located is kept where it was located, in the map's frame, but nothing counts
        as localised any more: the odometry's error lies between this dock and the last, so the next
        step looks again. How well it knows its pose grows by the odometry's error, and by its heading's
        error swinging the way it drove.
        """
        r = self.scene.robot
        if self.base_cov is not None:
            F = fixture_jacobian(np.array(pose[:2]) - np.array(r.base_xy))
            Q = np.diag([(drift * travel) ** 2, (drift * travel) ** 2, (drift * turn) ** 2])
            self.base_cov = F @ self.base_cov @ F.T + Q
        self._update({"robot": r.model_copy(update={"base_xy": (float(pose[0]), float(pose[1])),
                                                    "base_yaw": float(pose[2])})})
        self.localised.clear()

    def unseen_spread(self, reach: float) -> float:
        """How far (m, 1 σ, bounded above) a point of the cell within ``reach`` of the base may stand from where
        the robot believes it, while nothing has been seen since a drive: the position's spread along its worst
        direction plus the heading's swing at ``reach``. 0 before the first look (docked by the LiDAR map alone:
        the map is the only prior) and once a fixture here was seen (the arm then works relative to it)."""
        if self.base_cov is None or self.localised:
            return 0.0
        C = self.base_cov
        return float(math.sqrt(max(np.linalg.eigvalsh(C[:2, :2])[-1], 0.0)) + reach * math.sqrt(max(C[2, 2], 0.0)))

    def place_holder(self, X_WH: np.ndarray, correction: tuple[float, float, float], t: float) -> None:
        """The holder was seen at ``X_WH`` (its frame, (4, 4), in the believed world)."""
        self._update(self._with("holder", xy=(float(X_WH[0, 3]), float(X_WH[1, 3])), yaw=_yaw_of(X_WH[:3, :3])))
        self.localised["holder"] = Localised(t, correction)

    def see_vessel(self, bottom_W: np.ndarray, t: float, *, correction: tuple[float, float, float]) -> None:
        """The free vessel was found standing with its bottom centre at ``bottom_W`` (3,)."""
        self.vessel_W = np.array(bottom_W, dtype=float)
        self._update(self._with("vessel", xy=(float(bottom_W[0]), float(bottom_W[1]))))
        self.localised["vessel"] = Localised(t, correction)

    def vessel_put_down(self, bottom_W: np.ndarray | None) -> None:
        """The robot let go of the vessel with its bottom at ``bottom_W`` (or took it: ``None``)."""
        self.vessel_W = None if bottom_W is None else np.array(bottom_W, dtype=float)
        self.version += 1

    def sash_at(self, opening: float) -> None:
        """Where the hand left the sash (m above closed)."""
        self.sash_opening = float(opening)
        self.version += 1

    def learn(self, box: LearnedBox) -> None:
        self.learned.append(box)
        self.version += 1

