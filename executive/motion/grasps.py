"""Grasp selection: each candidate checked by IK and the straight lines it needs, the feasible ones ranked.

MoveIt Task Constructor's ``GenerateGraspPose`` → ``ComputeIK`` → approach/lift stages are the
model; the candidates are :mod:`executive.motion.candidates`'. A failure is data: every
rejected candidate is counted under the check that rejected it, and no feasible candidate is
the outcome ``no_grasp`` with those counts.

Checks, cheapest first; the first that fails is the candidate's :class:`Cause`: 1 ``geometry``
(:func:`~executive.motion.candidates.geometric_rejection`: no IK spent on an approach through a
wall); 2 ``ik`` (the grasp pose from the current configuration, with
:func:`~executive.motion.ik.solve_ik`'s elbow and wrist preference, few restarts); 3
``grasp_collision`` (there, with the fingers open, fingers–object allowed); 4 ``pre_pose`` (the
stand-off, the transit's goal, solved as the transit will); 5 ``approach`` (stand-off → grasp,
open fingers); 6 ``lift`` (the object held; its first :data:`~executive.motion.poses.SET_DOWN`
unchecked, a standing vessel touches its support; the handle's lift moves the sash with the
hand: kinematics only, as it runs); 7 ``carry_start`` (the carry's first line out of the
station, or the retreat from the moved handle).

Placing (:attr:`Mode.PLACE`, into the holder) checks a candidate in the order the place runs:
the carry's end above the holder (``pre_pose``, held), the lowering (``lower``, kinematics, as
it runs) and the open fingers' retreat (``retreat``). Lines are checked at twice the executed
waypoint spacing (:data:`LINE_STEP`): a filter; the executed line is checked again.

Search, coarse to fine and bounded: the first candidate (the nominal, or the caller's) is
checked fully and taken at once when it is feasible — the task then runs exactly as with one
fixed grasp (the padded checks keep it clear; the designed grasps of the default cell pass the
bench and the holder's plate with 6–9 mm, so a clearance threshold would replace them for no
gain). Otherwise every other candidate passes checks 1–3, and the survivors are checked fully,
best preliminary score first, until one reaches :data:`GOOD_CLEARANCE` or :data:`FULL_CHECKS`
have been; the best feasible one wins.

Ranking (:class:`GraspScore`; each term scaled to [0, 1], weights :data:`WEIGHTS`):

* clearance — the least distance from the gripper (coupler, body, fingers) to the scene, the
  gripped object excluded, along the approach (placing: the retreat), real shapes (m); beyond
  :data:`CLEARANCE_FULL` no more credit; on the handle also the fingers' room to the bar's
  end supports;
* joint margin — the grasp configuration's least distance to a joint limit, full at π/2;
* manipulability — ``√det(J Jᵀ)`` there, full at :data:`MANIPULABILITY_FULL`;
* expected carry tilt — the carry's accelerations act at the vessel's centre of mass and turn
  it about the pads' contact line: the moment arm ``|height − z_CoM|`` over the vessel's height.

Ties go to the smaller change from the nominal.
"""

from __future__ import annotations

import enum
import math
import time
import weakref
from collections import Counter
from collections.abc import Callable, Sequence
import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from executive.motion.candidates import (GraspCandidate, Kind, geometric_rejection, handle_candidates,
                                         height_band, holder_candidates, station_candidates)
from executive.motion.collision import CollisionChecker, CollisionModels
from executive.motion.ik import cartesian_path, solve_ik
from executive.motion.poses import SET_DOWN, GraspGeometry
from executive.outcome import Outcome, Reason
from executive.robot import POSITION_LIMITS
from executive.sim.model import ArmModel
from executive.sim.scene import vessel_inertia
from executive.task.motion import IKConfig

__all__ = [
    "Kind", "Mode", "Cause", "GraspCandidate", "GraspScore", "GraspChoice", "GraspChecks", "CollisionModels",
    "Grasps", "Model", "fixed", "select", "station_candidates", "holder_candidates", "handle_candidates",
    "height_band", "GOOD_CLEARANCE", "FULL_CHECKS",
]

GOOD_CLEARANCE = 0.010  #: a feasible candidate this clear of the scene ends the search (m)
CLEARANCE_FULL = 0.020  #: clearance beyond this scores no more (m)
MANIPULABILITY_FULL = 0.05  #: √det(J Jᵀ) that scores full (the nominal vessel grasp: ≈ 0.06)
FULL_CHECKS = 6  #: candidates checked fully after the first, at most (each ≈ 30–80 ms of lines)
WEIGHTS = {"clearance": 0.4, "joint_margin": 0.2, "manipulability": 0.2, "tilt": 0.2}  #: ranking weights (sum 1)
LINE_STEP = 0.010  #: waypoint spacing of the candidates' line checks (m): twice the executed lines'
LINE_JOINT_STEP = 0.2  #: largest joint step between those waypoints (rad): the executed 0.1 at twice the spacing
CANDIDATE_SEEDS = 3  #: IK restarts for the cheap grasp-pose check (the current configuration first)
CANDIDATE_ITERATIONS = 100  #: DLS iterations per restart for that check
_GRIPPER = "hande_"  # the gripper's collision shapes: coupler, body, fingers
_OBJECT = {Kind.STATION: ("vessel",), Kind.HOLDER: ("vessel",), Kind.HANDLE: ("station.handle",)}


class Mode(enum.StrEnum):
    """Which way a candidate's lines run."""

    PICK = "pick"  #: stand-off → grasp (open), close, lift (held), carry start (held)
    PLACE = "place"  #: carry ends above (held), lower, release, retreat (open)


class Cause(enum.StrEnum):
    """Why a candidate was rejected: the first check it failed, in check order."""

    GEOMETRY = "geometry"  #: the approach misses the opening (or comes from behind the holder): no IK spent
    IK = "ik"  #: no joint solution of the grasp pose within the limits
    GRASP_COLLISION = "grasp_collision"  #: the arm or the open fingers collide at the grasp pose
    PRE_POSE = "pre_pose"  #: the stand-off (placing: the carry's end) has no collision-free solution
    APPROACH = "approach"  #: the approach line collides, leaves the workspace or a joint limit
    LIFT = "lift"  #: the lift line (with the object held) fails
    CARRY_START = "carry_start"  #: the carry's first line (or the retreat from the moved handle) fails
    LOWER = "lower"  #: placing: the lowering line fails
    RETREAT = "retreat"  #: placing: the open fingers' retreat fails


@dataclass(frozen=True, slots=True)
class GraspScore:
    """A feasible candidate's ranking terms (SI units) and their weighted total in [0, 1]."""

    clearance_m: float
    joint_margin_rad: float
    manipulability: float
    tilt_arm_m: float
    total: float


@dataclass(frozen=True, slots=True, eq=False)
class GraspChoice:
    """The chosen candidate, its score, and the grasp configuration its checked lines reach (rad, (6,))."""

    candidate: GraspCandidate
    score: GraspScore
    q_grasp: np.ndarray


#: A collision model for one candidate (``None``: check kinematics only).
Model = Callable[[GraspCandidate], CollisionChecker | None]


def fixed(checker: CollisionChecker | None) -> Model:
    """The same model for every candidate."""
    return lambda _c: checker


@dataclass(frozen=True, slots=True, eq=False)
class GraspChecks:
    """What candidates are checked against.

    Attributes:
        geometry: the scene's poses and frames.
        arm: the kinematic model (no payload).
        q_current: where the arm is now (rad, (6,)): the IK's first seed and its posture reference.
        free: the object on its support, the fingers open, fingers–object pairs allowed (picking:
            the grasp pose, stand-off and approach; placing: the grasp pose and the retreat).
        held: the object in the fingers at the candidate's height (picking: the lift; placing:
            the carry's end); ``None`` on the handle, whose sash moves with the hand.
        moved: the cell after the lift, for the carry start (the vessel held; the sash at its target).
        ik: the task's IK settings (the stand-off is solved with them, as the transit will).
        seed: the IK restarts' seed, the same for every candidate.
    """

    geometry: GraspGeometry
    arm: ArmModel
    q_current: np.ndarray
    free: Model
    held: Model
    moved: Model
    ik: IKConfig
    seed: int


@dataclass(eq=False)
class Grasps:
    """One run's grasp choices and the collision models their checks use."""

    models: CollisionModels
    station: GraspCandidate | None = None  #: how the vessel was taken from (and is put back into) the station
    holder: GraspCandidate | None = None  #: how the vessel was placed in (and taken from) the holder
    handle: GraspCandidate | None = None  #: where the current sash step grips the handle bar
    #: per role, the configuration the chosen candidate's checked lines reach where the fingers close (placing: open)
    configurations: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)


# ---------------------------------------------------------------------------- checks
@dataclass(frozen=True, slots=True)
class _Rejected:
    cause: Cause
    detail: str


@dataclass(slots=True)
class _Survivor:
    candidate: GraspCandidate
    q: np.ndarray
    prelim: float


def _coarse(cfg: IKConfig) -> IKConfig:
    return cfg.model_copy(update={"cartesian_step": max(cfg.cartesian_step, LINE_STEP),
                                  "cartesian_max_joint_step": max(cfg.cartesian_max_joint_step, LINE_JOINT_STEP)})


def _cheap_ik(cfg: IKConfig) -> IKConfig:
    return cfg.model_copy(update={"seeds": min(cfg.seeds, CANDIDATE_SEEDS),
                                  "max_iterations": min(cfg.max_iterations, CANDIDATE_ITERATIONS)})


_PAIRS: "weakref.WeakKeyDictionary[CollisionChecker, dict[tuple[str, ...], list[int]]]" = weakref.WeakKeyDictionary()


def _clearance_pairs(checker: CollisionChecker, exclude: tuple[str, ...]) -> list[int]:
    """Indices of the checked pairs gripper shape × scene shape, the gripped object excluded."""
    per = _PAIRS.setdefault(checker, {})
    if exclude not in per:
        names = [g.name for g in checker.geom.geometryObjects]
        out = []
        for k, cp in enumerate(checker.geom.collisionPairs):
            a, b = names[cp.first], names[cp.second]
            if b.startswith(_GRIPPER):
                a, b = b, a
            if a.startswith(_GRIPPER) and "." in b and not b.startswith(exclude):
                out.append(k)
        per[exclude] = out
    return per[exclude]


def _clearance(checker: CollisionChecker, qs: Sequence[np.ndarray], exclude: tuple[str, ...]) -> float:
    """Least distance (m) from the real (unpadded) gripper to the scene over the configurations ``qs``."""
    pairs = _clearance_pairs(checker, exclude)
    if not pairs:
        return math.inf
    best = math.inf
    for q in qs:
        pin.updateGeometryPlacements(checker.model, checker.data, checker.geom, checker.gdata, q)
        for k in pairs:
            best = min(best, pin.computeDistance(checker.geom, checker.gdata, k).min_distance)
    return best + checker.padding


def _samples(path: np.ndarray, n: int = 12) -> np.ndarray:
    """At most ``n`` configurations spread along a path, its end included."""
    idx = np.unique(np.linspace(0, len(path) - 1, min(n, len(path))).round().astype(int))
    return path[idx]


def _score(c: GraspCandidate, checks: GraspChecks, q: np.ndarray, clearance: float) -> GraspScore:
    G = checks.geometry
    if c.kind is Kind.HANDLE:  # the fingers' room to the bar's nearer end support counts as clearance too
        clearance, tilt, span = min(clearance, G.handle_reach - abs(c.offset)), 0.0, 1.0
    else:
        tilt, span = abs(c.height - vessel_inertia(G.layout.spec)[1]), G.layout.spec.vessel.height
    margin = float(np.min(np.asarray(POSITION_LIMITS) - np.abs(q)))
    J = checks.arm.tcp_jacobian(q)
    w = math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))
    terms = {"clearance": min(max(clearance, 0.0) / CLEARANCE_FULL, 1.0),
             "joint_margin": min(margin / (math.pi / 2), 1.0),
             "manipulability": min(w / MANIPULABILITY_FULL, 1.0), "tilt": 1.0 - min(tilt / span, 1.0)}
    total = sum(WEIGHTS[k] * v for k, v in terms.items())
    return GraspScore(clearance_m=float(clearance), joint_margin_rad=margin, manipulability=w, tilt_arm_m=tilt,
                      total=float(total))


def _set_pose(c: GraspCandidate) -> np.ndarray:
    """Placing: where the lowering ends and the fingers open (the vessel ``SET_DOWN`` above its support)."""
    X = c.X_grasp.copy()
    X[2, 3] += SET_DOWN
    return X


def _cheap(c: GraspCandidate, checks: GraspChecks, mode: Mode) -> _Rejected | _Survivor:
    """Checks 1–3 and a preliminary score at the grasp pose."""
    why = geometric_rejection(c, checks.geometry)
    if why is not None:
        return _Rejected(Cause.GEOMETRY, why)
    X = _set_pose(c) if mode is Mode.PLACE else c.X_grasp
    out, q = solve_ik(checks.arm, X, checks.q_current, cfg=_cheap_ik(checks.ik), seed=checks.seed)
    if q is None:
        return _Rejected(Cause.IK, f"{out.reason.value}: {out.detail}")
    free = checks.free(c)
    if free is not None:
        hit = free.first_collision(q)
        if hit is not None:
            return _Rejected(Cause.GRASP_COLLISION, f"at the grasp pose: {hit}")
    clear = _clearance(free, [q], _OBJECT[c.kind]) if free is not None else math.inf
    return _Survivor(c, q, _score(c, checks, q, clear).total)


def _full(c: GraspCandidate, checks: GraspChecks, mode: Mode, *,
          cheap: _Survivor | None = None) -> _Rejected | GraspChoice:
    """Every check of one candidate (1–3 skipped when ``cheap`` passed them); a :class:`GraspChoice` when all pass."""
    if cheap is None:
        first = _cheap(c, checks, mode)
        if isinstance(first, _Rejected):
            return first
    free, held = checks.free(c), checks.held(c)
    if mode is Mode.PICK:  # stand-off, approach, (the lift's first mm,) lift, carry start
        start, at = c.X_pre, free
        legs = [(Cause.APPROACH, c.X_grasp, free), (Cause.LIFT, c.X_lift, held),
                (Cause.CARRY_START, c.X_carry, checks.moved(c))]
        if c.kind is not Kind.HANDLE:  # a standing vessel touches its support: the first SET_DOWN is not checked
            legs.insert(1, (Cause.LIFT, _set_pose(c), None))
    else:  # the carry's end above the support, lowering, retreat of the open fingers
        start, at = c.X_lift, held
        legs = [(Cause.LOWER, _set_pose(c), None), (Cause.RETREAT, c.X_pre, free)]
    out, q = solve_ik(checks.arm, start, checks.q_current, checker=at, cfg=checks.ik, seed=checks.seed)
    if q is None:
        return _Rejected(Cause.PRE_POSE, f"{out.reason.value}: {out.detail}")
    paths = []
    for cause, X, model in legs:
        out, path = cartesian_path(checks.arm, q, X, checker=model, cfg=_coarse(checks.ik))
        if path is None:
            return _Rejected(cause, f"{out.reason.value}: {out.detail}")
        paths.append(path)
        q = path[-1]
    # clearance where the open fingers pass the scene: the approach (placing: the retreat)
    near = paths[0] if mode is Mode.PICK else paths[-1]
    clear = _clearance(free, _samples(near), _OBJECT[c.kind]) if free is not None else math.inf
    q_grasp = paths[0][-1]  # where the fingers close (placing: open)
    return GraspChoice(c, _score(c, checks, q_grasp, clear), q_grasp)


def _metrics(n: int, tally: Counter, not_evaluated: int, seconds: float, choice: GraspChoice | None) -> dict:
    m: dict = {"candidates": n, "evaluated": n - not_evaluated, "not_evaluated": not_evaluated,
               **{f"rejected_{cause.value}": tally.get(cause, 0) for cause in Cause}, "grasp_plan_s": seconds}
    if choice is not None:
        c, s = choice.candidate, choice.score
        m.update(grasp=c.label, grasp_nominal=c.nominal, grasp_yaw_deg=math.degrees(c.yaw), grasp_height_m=c.height,
                 grasp_offset_m=c.offset, clearance_m=s.clearance_m, joint_margin_rad=s.joint_margin_rad,
                 manipulability=s.manipulability, tilt_arm_m=s.tilt_arm_m, score=s.total)
    return m


def _counts(tally: Counter) -> str:
    return ", ".join(f"{k} {v.value}" for v, k in sorted(((c, n) for c, n in tally.items()), key=lambda x: -x[1]))


def select(candidates: Sequence[GraspCandidate], checks: GraspChecks, *,
           mode: Mode = Mode.PICK) -> tuple[Outcome, GraspChoice | None]:
    """Check the candidates (the first one first), rank the feasible ones, choose the best.

    Returns:
        ``(Outcome, GraspChoice)``, or ``(Outcome, None)`` with the reason ``no_grasp`` and the
        rejections counted by cause in the detail — except when every candidate the geometry
        allows failed IK: the object is then out of reach whichever way it is gripped, and the
        reason is the first candidate's IK reason (``ik_unreachable``: the distance left). Metrics: the
        chosen candidate (``grasp``, ``grasp_yaw_deg``, ``grasp_height_m``, ``grasp_offset_m``,
        ``grasp_nominal``), its score terms (``clearance_m``, ``joint_margin_rad``,
        ``manipulability``, ``tilt_arm_m``, ``score``), ``candidates``, ``evaluated``,
        ``not_evaluated``, ``rejected_<cause>`` for every :class:`Cause`, ``grasp_plan_s``.
    """
    if not candidates:
        raise ValueError("select needs at least one candidate")
    t0 = time.perf_counter()
    tally: Counter = Counter()
    details: dict[Cause, str] = {}
    feasible: list[GraspChoice] = []

    def reject(r: _Rejected) -> None:
        tally[r.cause] += 1
        details.setdefault(r.cause, r.detail)

    head = _full(candidates[0], checks, mode)
    n = len(candidates)
    not_evaluated = n - 1
    if isinstance(head, _Rejected):
        reject(head)
    else:
        feasible.append(head)
    if not feasible:  # the first candidate, when feasible, is taken as it is: the task as designed
        survivors: list[_Survivor] = []
        for c in candidates[1:]:
            r = _cheap(c, checks, mode)
            if isinstance(r, _Rejected):
                reject(r)
            else:
                survivors.append(r)
        survivors.sort(key=lambda s: (-s.prelim, abs(s.candidate.yaw), abs(s.candidate.offset)))
        checked = 0
        for s in survivors:
            if checked >= FULL_CHECKS:
                break
            checked += 1
            r = _full(s.candidate, checks, mode, cheap=s)
            if isinstance(r, _Rejected):
                reject(r)
                continue
            feasible.append(r)
            if r.score.clearance_m >= GOOD_CLEARANCE:
                break
        not_evaluated = len(survivors) - checked
    seconds = time.perf_counter() - t0
    if not feasible:
        m = _metrics(n, tally, not_evaluated, seconds, None)
        kind = candidates[0].kind.value
        if set(tally) - {Cause.GEOMETRY} == {Cause.IK}:  # out of reach whichever way it could be gripped
            out, _ = solve_ik(checks.arm, candidates[0].X_grasp, checks.q_current, cfg=checks.ik, seed=checks.seed)
            if not out.success:
                return Outcome.fail(out.reason, f"no {kind} grasp within reach ({tally[Cause.IK]} candidates fail IK, "
                                                f"{tally[Cause.GEOMETRY]} geometry): {out.detail}", **m), None
        worst = max(tally, key=lambda k: tally[k])
        return Outcome.fail(Reason.NO_GRASP, f"no feasible {kind} grasp among {n} candidates: {_counts(tally)}"
                                             f"{f', {not_evaluated} not evaluated' if not_evaluated else ''} "
                                             f"(e.g. {worst.value}: {details[worst]})", **m), None
    h0 = checks.geometry.layout.spec.vessel.grasp_height
    best = max(feasible, key=lambda ch: (ch.score.total, -abs(ch.candidate.yaw), -abs(ch.candidate.offset),
                                         -abs(ch.candidate.height - h0)))
    m = _metrics(n, tally, not_evaluated, seconds, best)
    rejected = sum(tally.values())
    why = f"; {rejected} rejected: {_counts(tally)}" if rejected else ""
    skipped = f", {not_evaluated} not evaluated" if not_evaluated else ""
    return Outcome.ok(f"{best.candidate.label}, clearance {best.score.clearance_m * 1e3:.1f} mm, score "
                      f"{best.score.total:.2f} ({len(feasible)} feasible of {n}{why}{skipped})", **m), best
