"""Navigation of the holonomic (mecanum) Ridgeback on the lab floor: path, timing, carry limits (pure planning).

* Geometry: obstacles are rectangles on the floor (:class:`Rect`); what moves (:class:`Shape`) is the base's
  rectangle plus discs in its frame covering the arm's transport envelope. :func:`pose_clear` is the exact
  signed distance: separated rectangles by their closest vertex (disjoint convex polygons always have a vertex
  in their closest pair; a point's distance from a rectangle is closed-form), overlapping ones by the
  separating-axis theorem (for convex polygons the least overlap over both polygons' edge normals *is* the
  penetration depth), a disc by its centre's box distance − r.
* Segments: straight in (x, y, yaw), the yaw along the shortest angle; sampled every 1 cm of translation and 1°
  of yaw, ends included, then *certified* between the samples: clearance is 1-Lipschitz in the largest
  displacement of any point of the shape, at most δ = Δ + r_max·Δψ between neighbouring samples (r_max:
  :attr:`Shape.reach`), so min(c_i, c_k, (c_i + c_k − δ)/2) bounds it on the interval; an interval whose bound
  is negative is halved (down to δ = 0.1 mm) until it certifies or a sample collides. A valid segment is clear
  everywhere, not only at its samples (the shortcuts otherwise graze corners between them).
* Search: the straight segment first; else RRTConnect in ``SE2StateSpace``, the same segment check as motion
  validator, an iteration budget (not the clock: a seeded run is reproducible under any load; ``max_time`` is
  only a safety net, reported as ``no_plan``), ``EXACT_SOLUTION`` only; then OMPL's vertex reduction and
  partial shortcuts, a greedy pass of ours (fewer stops), and every segment re-checked.
* Timing: stop-to-stop, each segment one 1-D rest-to-rest Ruckig profile (:func:`~.smoothing.profile`) of its
  path parameter within the tighter of the linear and the yaw limits: the base stays on the checked lines.
* What a held vessel allows of these limits: :mod:`executive.motion.drive_limits`.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from executive.motion.planner import seed_ompl
from executive.motion.smoothing import profile
from executive.outcome import Outcome, Reason

__all__ = ["BaseLimits", "RIDGEBACK", "Rect", "Shape", "Pose", "pose_clear", "plan_path", "BaseTrajectory", "time_path",
           "STEP_TRANSLATION", "STEP_YAW"]

ou.setLogLevel(ou.LOG_WARN)

STEP_TRANSLATION = 0.01  #: m, the segment check's sample spacing in translation
STEP_YAW = math.radians(1.0)  #: rad, and in yaw
_CERTIFY_FLOOR = 1e-4  #: m, the finest δ an interval is halved to before it is declared in collision

Pose = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class BaseLimits:
    """Velocity, acceleration and jerk limits of the base along its path (SI: m, rad, s)."""

    v_lin: float  #: m/s, translation speed in any direction
    a_lin: float  #: m/s²
    j_lin: float  #: m/s³
    v_yaw: float  #: rad/s
    a_yaw: float  #: rad/s²
    j_yaw: float  #: rad/s³

    def __post_init__(self) -> None:
        if not all(getattr(self, k) > 0 for k in self.__slots__):
            raise ValueError(f"BaseLimits: every limit must be > 0, got {self}")

    def scaled(self, k: float) -> BaseLimits:
        """Accelerations and jerks × ``k`` (velocities unchanged): the same profile shapes, harder or softer."""
        return replace(self, a_lin=self.a_lin * k, j_lin=self.j_lin * k, a_yaw=self.a_yaw * k, j_yaw=self.j_yaw * k)


#: The Ridgeback's own limits: ridgeback/ridgeback, ridgeback_control/config/control.yaml
#: (mecanum_drive_controller): linear x and y max_velocity 1.0 m/s, max_acceleration 1.0 m/s²;
#: angular z max_velocity 4.0 rad/s, max_acceleration 25.0 rad/s². The controller sets no jerk
#: limit; 5 m/s³ and 100 rad/s³ are [chosen] (0.2 s and 0.25 s to full acceleration) since Ruckig needs one.
RIDGEBACK = BaseLimits(v_lin=1.0, a_lin=1.0, j_lin=5.0, v_yaw=4.0, a_yaw=25.0, j_yaw=100.0)


@dataclass(frozen=True, slots=True)
class Rect:
    """An obstacle's footprint on the floor: centre (m, world), half sizes (m, > 0), yaw (rad), and the heights it
    spans (m above the floor; by default all: a wall)."""

    cx: float
    cy: float
    hx: float
    hy: float
    yaw: float = 0.0
    z0: float = -math.inf
    z1: float = math.inf

    def __post_init__(self) -> None:
        if not (self.hx > 0 and self.hy > 0):
            raise ValueError(f"Rect: half sizes must be > 0, got {self.hx}, {self.hy}")


@dataclass(frozen=True, slots=True)
class Shape:
    """What moves: the base's rectangle (half sizes hx, hy (m) about the base centre, in its frame, spanning the
    heights z0 … z1) plus discs (x, y, r) or (x, y, r, z0, z1) (m, base frame) that cover the arm's transport
    envelope and anything beyond the footprint. Two things collide only where their heights overlap: an arm held
    above a bench top may reach over it, the base's body may not."""

    hx: float
    hy: float
    discs: tuple[tuple[float, ...], ...] = ()
    z0: float = -math.inf
    z1: float = math.inf

    def __post_init__(self) -> None:
        if not (self.hx > 0 and self.hy > 0) or any(len(d) not in (3, 5) or not d[2] >= 0 for d in self.discs):
            raise ValueError(f"Shape: needs hx, hy > 0 and discs (x, y, r ≥ 0[, z0, z1]), got {self.hx}, {self.hy}, "
                             f"{self.discs}")

    @property
    def reach(self) -> float:
        """m: the farthest point of the shape from the base centre (how far a turn can move a point per rad)."""
        return max([math.hypot(self.hx, self.hy)] + [math.hypot(d[0], d[1]) + d[2] for d in self.discs])

    def disc_spans(self) -> list[tuple[float, float, float, float, float]]:
        """The discs as (x, y, r, z0, z1), a 3-tuple's heights all of them."""
        return [tuple(d) if len(d) == 5 else (*d, -math.inf, math.inf) for d in self.discs]


def _box(x: np.ndarray, y: np.ndarray, hx, hy) -> np.ndarray:
    """Signed distance (m) of points (x, y), in a rectangle's frame, from it (half sizes hx, hy): negative inside."""
    ex, ey = np.abs(x) - hx, np.abs(y) - hy
    return np.hypot(np.maximum(ex, 0.0), np.maximum(ey, 0.0)) + np.minimum(np.maximum(ex, ey), 0.0)


_SIGNS = ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))  # a rectangle's corners, ± half sizes


class _Floor:
    """The problem: the shape against the obstacles, vectorised over poses (the only geometry the planner sees)."""

    def __init__(self, shape: Shape, obstacles: Sequence[Rect], padding: float) -> None:
        self.shape, self.padding, self.reach = shape, float(padding), shape.reach
        o = np.array([[r.cx, r.cy, r.hx, r.hy, r.yaw, r.z0, r.z1] for r in obstacles], float).reshape(-1, 7)
        self.ox, self.oy, self.hx, self.hy, self.oyaw, z0, z1 = o.T
        z0, z1 = z0 - self.padding, z1 + self.padding  # the padding holds vertically too

        def apart(a0: float, a1: float) -> np.ndarray:  # per obstacle: the heights do not meet
            return (a1 < z0) | (a0 > z1)
        self._base_apart = apart(shape.z0, shape.z1)
        self._discs = [(px, py, r, apart(d0, d1)) for px, py, r, d0, d1 in shape.disc_spans()]

    def clearance(self, poses: np.ndarray) -> np.ndarray:
        """:func:`pose_clear` of poses (n, 3) → (n,), m. A is the shape's rectangle, B an obstacle; (n, m) arrays."""
        p = np.asarray(poses, float).reshape(-1, 3)
        if len(self.ox) == 0:
            return np.full(len(p), math.inf)
        x, y, th = p[:, :1], p[:, 1:2], p[:, 2:3]
        ha, hb, ka, kb = self.shape.hx, self.shape.hy, self.hx, self.hy  # A's and B's half sizes
        c, s = np.cos(th), np.sin(th)
        oc, os = np.cos(self.oyaw), np.sin(self.oyaw)
        cd, sd = c * oc + s * os, s * oc - c * os  # cos, sin of A's yaw − B's: every axis-to-axis product
        acd, asd = np.abs(cd), np.abs(sd)
        dx, dy = self.ox - x, self.oy - y
        ax, ay = dx * c + dy * s, dy * c - dx * s  # B's centre in A's frame
        bx, by = -(dx * oc + dy * os), dx * os - dy * oc  # A's centre in B's frame
        # separating axes, A's then B's: |centre distance on the axis| − both radii on it (Σ h_k |e_k·u|)
        sat = np.maximum(np.maximum(np.abs(ax) - ha - ka * acd - kb * asd, np.abs(ay) - hb - ka * asd - kb * acd),
                         np.maximum(np.abs(bx) - ka - ha * acd - hb * asd, np.abs(by) - kb - ha * asd - hb * acd))
        vert = np.full(sat.shape, math.inf)
        for sx, sy in _SIGNS:  # A's corners against B, B's against A
            vert = np.minimum(vert, _box(bx + sx * ha * cd - sy * hb * sd, by + sx * ha * sd + sy * hb * cd, ka, kb))
            vert = np.minimum(vert, _box(ax + sx * ka * cd + sy * kb * sd, ay - sx * ka * sd + sy * kb * cd, ha, hb))
        d = np.where(self._base_apart, math.inf, np.where(sat > 0.0, vert, sat))
        for px, py, r, apart in self._discs:
            d = np.minimum(d, np.where(apart, math.inf, _box(bx + px * cd - py * sd, by + px * sd + py * cd, ka, kb) - r))
        return d.min(-1) - self.padding

    def segment_ok(self, a: np.ndarray, b: np.ndarray) -> bool:
        """True when every pose of the segment a → b is clear (sampled, then certified: see the module notes)."""
        d = np.array([b[0] - a[0], b[1] - a[1], _wrap(b[2] - a[2])])
        length, turn = math.hypot(d[0], d[1]), abs(d[2])
        n = max(1, math.ceil(length / STEP_TRANSLATION - 1e-9), math.ceil(turn / STEP_YAW - 1e-9))
        s = np.linspace(0.0, 1.0, n + 1)
        c = self.clearance(a + s[:, None] * d)
        lo, hi, c_lo, c_hi = s[:-1], s[1:], c[:-1], c[1:]
        span = length + self.reach * turn  # the most a point moves over the whole segment, m
        while len(lo):
            if np.any(c_lo < 0.0) or np.any(c_hi < 0.0):
                return False
            delta = (hi - lo) * span
            bad = c_lo + c_hi < delta  # both ends clear: the bound (c_lo + c_hi − δ)/2 decides
            if np.any(bad & (delta < _CERTIFY_FLOOR)):
                return False
            lo, hi, c_lo, c_hi = lo[bad], hi[bad], c_lo[bad], c_hi[bad]
            mid = 0.5 * (lo + hi)
            c_mid = self.clearance(a + mid[:, None] * d)
            lo, hi, c_lo, c_hi = np.r_[lo, mid], np.r_[mid, hi], np.r_[c_lo, c_mid], np.r_[c_mid, c_hi]
        return True


def _wrap(a: float) -> float:
    """An angle in [−π, π) (rad)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def pose_clear(pose: Pose, shape: Shape, obstacles: Sequence[Rect], padding: float) -> float:
    """Signed clearance (m) of the shape at ``pose`` (x, y (m), yaw (rad)) from the nearest obstacle, minus
    ``padding`` (m); negative = collision (or closer than padding). Exact rectangle–rectangle (separating axis /
    closest vertex) and disc–rectangle distances, no sampling; +inf without obstacles."""
    return float(_Floor(shape, obstacles, padding).clearance(np.asarray(pose, float))[0])


class _SegmentValidator(ob.MotionValidator):
    """OMPL motion validator: :meth:`_Floor.segment_ok` on the SE(2) states' straight segment."""

    def __init__(self, si: ob.SpaceInformation, floor: _Floor) -> None:
        super().__init__(si)
        self.floor, self.checks = floor, 0

    def checkMotion(self, s1, s2, *last_valid) -> bool:  # noqa: N802 - OMPL's name
        self.checks += 1
        return self.floor.segment_ok(np.array([s1.getX(), s1.getY(), s1.getYaw()]),
                                     np.array([s2.getX(), s2.getY(), s2.getYaw()]))


def plan_path(start: Pose, goal: Pose, shape: Shape, obstacles: Sequence[Rect], *, padding: float,
              bounds: tuple[float, float, float, float], seed: int, max_time: float = 2.0,
              max_iterations: int = 20000) -> tuple[Outcome, list[Pose]]:
    """A collision-free SE(2) path from ``start`` to ``goal`` (each (x, y, yaw), m and rad, world): waypoints
    joined by straight segments in (x, y, yaw), yaw along the shortest angle, the exact start and goal its ends;
    the straight segment when it is clear, else RRTConnect (module notes). ``bounds`` = (xmin, xmax, ymin, ymax)
    (m) of the floor, for the base centre (walls are obstacles).

    Returns:
        ``(ok, waypoints)``, or ``(no_plan, [])`` when the start or the goal is in collision or off the floor
        (detail: which, the clearance in mm) or no exact path is found within ``max_iterations`` (or, as a safety
        net, ``max_time`` s). Metrics: ``straight`` (1: the direct segment), ``iterations``, ``checks`` (segments
        checked), ``waypoints``, ``length_m``, ``plan_time_s``.
    """
    t0 = time.perf_counter()
    floor = _Floor(shape, obstacles, padding)
    xs, xg = np.array(start, float), np.array(goal, float)
    xmin, xmax, ymin, ymax = map(float, bounds)
    for name, x in (("start", xs), ("goal", xg)):
        if not (xmin <= x[0] <= xmax and ymin <= x[1] <= ymax):
            return Outcome.fail(Reason.NO_PLAN, f"{name} ({x[0]:.3f}, {x[1]:.3f}) m is off the floor "
                                f"[{xmin}, {xmax}] × [{ymin}, {ymax}] m"), []
        c = float(floor.clearance(x)[0])
        if c < 0.0:
            return Outcome.fail(Reason.NO_PLAN, f"{name} in collision: clearance {c * 1e3:.1f} mm with "
                                f"{padding * 1e3:.0f} mm padding", clearance_m=c), []
    ends = [tuple(map(float, xs)), tuple(map(float, xg))]
    if floor.segment_ok(xs, xg):
        return Outcome.ok(f"straight, {_length(ends):.2f} m", straight=1, iterations=0, checks=1, waypoints=2,
                          length_m=_length(ends), plan_time_s=time.perf_counter() - t0), ends
    seed_ompl(seed)
    space = ob.SE2StateSpace()
    rb = ob.RealVectorBounds(2)
    rb.setLow(0, xmin), rb.setHigh(0, xmax), rb.setLow(1, ymin), rb.setHigh(1, ymax)
    space.setBounds(rb)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: float(floor.clearance(np.array([s.getX(), s.getY(), s.getYaw()]))[0]) >= 0)
    mv = _SegmentValidator(si, floor)
    si.setMotionValidator(mv)
    si.setup()
    s_start, s_goal = space.allocState(), space.allocState()
    for st, x in ((s_start, xs), (s_goal, xg)):
        st.setXY(float(x[0]), float(x[1])), st.setYaw(_wrap(float(x[2])))
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(s_start, s_goal, 1e-9)
    rrt = og.RRTConnect(si)
    rrt.setProblemDefinition(pdef)
    rrt.setup()
    count, deadline = itertools.count(1), t0 + max_time
    # evaluated once per RRTConnect iteration, in this thread: the budget counts iterations, not seconds
    status = rrt.solve(ob.PlannerTerminationCondition(lambda: next(count) > max_iterations or
                                                      time.perf_counter() > deadline))
    iterations = next(count) - 1
    figures = dict(straight=0, iterations=iterations, checks=mv.checks, plan_time_s=time.perf_counter() - t0)
    if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
        why = (f"the wall-clock safety limit of {max_time:.1f} s" if time.perf_counter() > deadline else
               f"the budget of {max_iterations} iterations")
        return Outcome.fail(Reason.NO_PLAN, f"no exact path within {why} ({iterations} iterations, planner: "
                            f"{status.getStatus().name.lower()})", **figures), []
    path = pdef.getSolutionPath()
    simplifier = og.PathSimplifier(si)
    for _ in range(5):  # shortcut until a round gains < 1 mm (each round's draws are seeded: deterministic)
        before = path.length()
        simplifier.reduceVertices(path)
        simplifier.partialShortcutPath(path)
        if path.length() > before - 1e-3:
            break
    simplifier.reduceVertices(path)
    raw = [xs] + [np.array([s.getX(), s.getY(), s.getYaw()]) for s in path.getStates()[1:-1]] + [xg]
    pts, i = [xs], 0
    while i < len(raw) - 1:  # fewer stops: from each kept waypoint, on to the farthest one it reaches clear
        i = next(j for j in range(len(raw) - 1, i, -1) if j == i + 1 or floor.segment_ok(raw[i], raw[j]))
        pts.append(raw[i])
    bad = next((i for i in range(len(pts) - 1) if not floor.segment_ok(pts[i], pts[i + 1])), None)
    figures.update(checks=mv.checks, plan_time_s=time.perf_counter() - t0)
    if bad is not None:  # pragma: no cover - the validator passed every segment the simplifier made
        return Outcome.fail(Reason.NO_PLAN, f"segment {bad + 1} of the simplified path failed re-validation",
                            **figures), []
    out = [tuple(map(float, p)) for p in pts]
    return Outcome.ok(f"{len(out)} waypoints, {_length(out):.2f} m after {iterations} iterations", waypoints=len(out),
                      length_m=_length(out), **figures), out


def _length(pts: Sequence[Pose]) -> float:
    """m: the path's translation length."""
    return float(sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts[:-1], pts[1:])))


@dataclass(frozen=True, eq=False)
class BaseTrajectory:
    """The base's reference every ``dt`` (s) from t = 0, read-only, world axes: pose (n, 3) (x, y (m), yaw (rad),
    the yaw continuous, not wrapped), velocity (n, 3) (m/s, rad/s), acceleration (n, 3) (m/s², rad/s²)."""

    dt: float
    pose: np.ndarray
    vel: np.ndarray
    acc: np.ndarray

    def __post_init__(self) -> None:
        for name in ("pose", "vel", "acc"):
            a = np.array(getattr(self, name), dtype=float)
            if a.ndim != 2 or a.shape[1] != 3 or len(a) != len(self.pose):
                raise ValueError(f"BaseTrajectory.{name}: expected shape (n, 3) like pose, got {a.shape}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def duration(self) -> float:
        """s: the time of the last sample."""
        return (len(self) - 1) * self.dt

    def __len__(self) -> int:
        return self.pose.shape[0]


def time_path(waypoints: Sequence[Pose], limits: BaseLimits, dt: float) -> tuple[Outcome, BaseTrajectory | None]:
    """Time a waypoint path stop-to-stop per segment, sampled at ``dt`` (s) from t = 0 to the last sample, at rest
    at the goal. Each segment is one rest-to-rest Ruckig profile of its parameter: the translation length L (the
    yaw following, Θ/L rad per m) or, when the turn takes longer at its limits (a turn in place), the yaw angle Θ;
    within the tighter of the linear and the yaw limits mapped onto it, so |v| ≤ v_lin, |a| ≤ a_lin for the
    translation in any direction (hence on each of the mecanum base's body axes) and |ω| ≤ v_yaw, |α| ≤ a_yaw.

    Returns:
        ``(ok, trajectory)`` — metrics ``duration_s``, ``segments`` and ``waypoint_times_s`` (when the base
        stands at each waypoint) — or ``(trajectory_invalid, None)`` when Ruckig rejects a segment.
    """
    wp = np.array(waypoints, float).reshape(-1, 3)
    if len(wp) == 0 or not np.all(np.isfinite(wp)):
        return Outcome.fail(Reason.TRAJECTORY_INVALID, f"no finite waypoints to time: {wp.tolist()}"), None
    L = limits
    segs, T, yaw = [], [0.0], wp[0, 2]  # (start pose, direction per unit of parameter, profile)
    for k in range(1, len(wp)):
        d = np.array([*(wp[k, :2] - wp[k - 1, :2]), _wrap(wp[k, 2] - wp[k - 1, 2])])
        length, turn = math.hypot(d[0], d[1]), abs(d[2])
        if length < 1e-12 and turn < 1e-12:
            T.append(T[-1])
            continue
        own, other = (L.v_lin, L.a_lin, L.j_lin), (L.v_yaw, L.a_yaw, L.j_yaw)
        if length / L.v_lin >= turn / L.v_yaw:  # parameter: translation (m), turn / length rad per m
            p, r = length, turn / length
        else:  # parameter: yaw (rad), length / turn m per rad
            p, r, own, other = turn, length / turn, other, own
        lim = [min(m, o / r) if r > 0 else m for m, o in zip(own, other)]
        out, tr = profile([0.0], [0.0], [p], [0.0], v_max=lim[:1], a_max=lim[1:2], j_max=lim[2:])
        if tr is None:
            return Outcome.fail(out.reason, f"segment {k} of {len(wp) - 1}: {out.detail}"), None
        start = np.array([wp[k - 1, 0], wp[k - 1, 1], yaw])
        yaw += d[2]
        segs.append((T[-1], start, d / p, tr))
        T.append(T[-1] + tr.duration)
    t = np.arange(int(math.ceil(T[-1] / dt - 1e-9)) + 1) * dt
    n = len(t)
    pose, vel, acc = np.tile([wp[-1, 0], wp[-1, 1], yaw], (n, 1)), np.zeros((n, 3)), np.zeros((n, 3))
    which = np.searchsorted([s[0] for s in segs], t[:-1], side="right") - 1  # the final sample stays the goal
    for j, (t0, p0, u, tr) in enumerate(segs):
        idx = np.nonzero(which == j)[0]
        sva = np.array([[x[0] for x in tr.at_time(min(float(tl), tr.duration))] for tl in t[idx] - t0]).reshape(-1, 3)
        pose[idx], vel[idx], acc[idx] = p0 + sva[:, :1] * u, sva[:, 1:2] * u, sva[:, 2:3] * u
    return Outcome.ok(f"{T[-1]:.2f} s over {len(segs)} segment(s)", duration_s=T[-1], segments=len(segs),
                      waypoint_times_s=tuple(T)), BaseTrajectory(dt, pose, vel, acc)
