"""Inverse kinematics by damped least squares on Pinocchio's Jacobians.

One DLS iteration (Pinocchio's form): with the pose error ``e = log6(X_WT⁻¹ X_goal)``
(TCP frame, (v, ω)) and the TCP Jacobian ``J`` in the same frame,
``dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e``. The damping grows as the manipulability
``w = √det(J Jᵀ)`` falls below a threshold (Nakamura's rule), so steps stay bounded near
singularities and the solver keeps the exact Newton step elsewhere; the damping fades
with the error (×min(1, ‖e‖/1 cm), Levenberg–Marquardt) so the last steps converge
quadratically even next to a singularity. Joints are clamped to
their limits after each step (the UR5e's ±2π, elbow ±π).

Seeds: the current configuration first (a solution there is the continuous one), then
random configurations from a seeded generator. Each solution is wrapped by multiples of 2π
to the equivalent nearest the current configuration; among solutions the one nearest it,
with the same elbow and wrist signs, wins.

Failures are outcomes: ``ik_unreachable`` (the smallest remaining distance in the detail),
``joint_limits`` (reachable only beyond a limit), ``in_collision`` (every solution collides).
"""

from __future__ import annotations

import math
import weakref
from functools import lru_cache

import numpy as np
import pinocchio as pin

from executive.outcome import Outcome, Reason
from executive.sim.model import ArmModel
from executive.task.motion import IKConfig

__all__ = ["solve_ik", "cartesian_path", "line_starts", "pose", "track_pose"]

_TWO_PI = 2 * math.pi


def pose(p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Homogeneous transform (4, 4) from a position (3,) and a rotation (3, 3)."""
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, p
    return X


class _DLS:
    """Scratch state for repeated DLS solves on one model (Pinocchio's Model/Data split)."""

    def __init__(self, arm: ArmModel, cfg: IKConfig) -> None:
        self.m, self.d, self.fid = arm.model, arm.model.createData(), arm.tcp_frame
        self.lo, self.hi = arm.model.lowerPositionLimit.copy(), arm.model.upperPositionLimit.copy()
        self.cfg = cfg
        self.eye6 = np.eye(6)

    def error(self, q: np.ndarray, oMg: pin.SE3) -> tuple[float, float]:
        pin.framesForwardKinematics(self.m, self.d, q)
        e = pin.log6(self.d.oMf[self.fid].actInv(oMg)).vector
        return float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))

    def run(self, q0: np.ndarray, oMg: pin.SE3, *, clamp: bool = True, iters: int | None = None) -> tuple[np.ndarray, float, float, bool]:
        """Iterate from ``q0``. Returns (q, position error m, orientation error rad, converged)."""
        c = self.cfg
        m, d, fid, eye6 = self.m, self.d, self.fid, self.eye6
        q = q0.copy()
        ep = eo = math.inf
        for _ in range(iters or c.max_iterations):
            pin.computeJointJacobians(m, d, q)  # also the joint placements d.oMi
            e = pin.log6(pin.updateFramePlacement(m, d, fid).actInv(oMg)).vector
            J = pin.getFrameJacobian(m, d, fid, pin.LOCAL)
            ep, eo = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2), math.sqrt(e[3] ** 2 + e[4] ** 2 + e[5] ** 2)
            if ep < c.position_tol and eo < c.orientation_tol:
                return q, ep, eo, True
            JJt = J @ J.T
            w = math.sqrt(max(np.linalg.det(JJt), 0.0))
            lam2 = c.damping
            if w < c.manipulability_threshold:
                lam2 += c.damping_max * (1.0 - w / c.manipulability_threshold) ** 2  # grows as w → 0
            # fades as the error vanishes (Levenberg–Marquardt): the last steps are Newton steps
            lam2 *= min(1.0, (ep + eo) / 0.01)
            lam2 += 1e-9
            dq = J.T @ np.linalg.solve(JJt + lam2 * eye6, e)
            n = float(np.max(np.abs(dq)))
            if n > c.max_step:
                dq *= c.max_step / n
            q = q + dq
            if clamp:
                np.clip(q, self.lo, self.hi, out=q)
        ep, eo = self.error(q, oMg)
        return q, ep, eo, ep < c.position_tol and eo < c.orientation_tol

    def wrap_near(self, q: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """The 2π-equivalent of ``q`` nearest ``ref`` that stays within the limits."""
        out = q.copy()
        for i in range(q.size):
            best = out[i]
            for k in (-2, -1, 0, 1, 2):
                v = q[i] + k * _TWO_PI
                if self.lo[i] - 1e-12 <= v <= self.hi[i] + 1e-12 and abs(v - ref[i]) < abs(best - ref[i]):
                    best = v
            out[i] = best
        return out


#: Scratch solvers per arm model and IK settings. Weakly keyed: a solver lives exactly as long as
#: its ArmModel (an id()-keyed dict kept every episode's solver and model alive, ≈ 0.7 MB each).
#: Its Data is overwritten by every solve, so nothing carries over from one episode to the next.
_SOLVERS: "weakref.WeakKeyDictionary[ArmModel, dict[IKConfig, _DLS]]" = weakref.WeakKeyDictionary()


def _solver(arm: ArmModel, cfg: IKConfig) -> _DLS:
    per_arm = _SOLVERS.setdefault(arm, {})
    s = per_arm.get(cfg)
    if s is None or s.m is not arm.model:
        s = per_arm[cfg] = _DLS(arm, cfg)
    return s


def _posture_cost(q: np.ndarray, ref: np.ndarray) -> float:
    """Distance to ``ref`` (rad), plus π for each flip of the elbow or the wrist's sign."""
    flips = (np.sign(q[2]) != np.sign(ref[2])) + (np.sign(math.sin(q[4])) != np.sign(math.sin(ref[4])))
    return float(np.linalg.norm(q - ref)) + math.pi * int(flips)


def solve_ik(arm: ArmModel, X_target: np.ndarray, q_current: np.ndarray, *, checker=None,
             cfg: IKConfig = IKConfig(), seed: int = 0) -> tuple[Outcome, np.ndarray | None]:
    """Joint configuration placing the TCP at ``X_target``.

    Args:
        arm: the kinematic model.
        X_target: desired TCP pose in the world, (4, 4).
        q_current: the configuration now (rad, (6,)); the first seed and the reference for
            "nearest".
        checker: a :class:`~executive.motion.collision.CollisionChecker`; solutions that
            collide are rejected (``None``: no collision check).
        cfg: tolerances, iterations, seeds.
        seed: seeds the random restarts (keyword-only: all randomness from one seed).

    Returns:
        ``(Outcome, q (6,))`` on success, ``(Outcome, None)`` on failure. Metrics:
        ``position_error_m``, ``orientation_error_rad``, ``seeds_tried``.
    """
    s = _solver(arm, cfg)
    oMg = pin.SE3(np.asarray(X_target, dtype=float))
    q_ref = np.asarray(q_current, dtype=float)
    rng: np.random.Generator | None = None
    best_err, best_q = (math.inf, math.inf), q_ref
    found: list[np.ndarray] = []
    collided: str | None = None
    tried = 0
    for k in range(cfg.seeds):
        if k == 0:
            q0 = q_ref
        else:
            rng = rng or np.random.default_rng(seed)
            q0 = rng.uniform(np.maximum(s.lo, -math.pi), np.minimum(s.hi, math.pi))
        tried += 1
        q, ep, eo, ok = s.run(q0, oMg)
        if not ok:
            if ep + eo < sum(best_err):
                best_err, best_q = (ep, eo), q
            continue
        q = s.wrap_near(q, q_ref)
        if checker is not None:
            hit = checker.first_collision(q)
            if hit is not None:
                collided = collided or hit
                continue
        found.append(q)
        if k == 0 or len(found) >= 3:  # the continuous solution, or enough to choose from
            break
    if found:
        q = min(found, key=lambda x: _posture_cost(x, q_ref))
        ep, eo = s.error(q, oMg)
        return Outcome.ok(f"solved in {tried} seed(s)", position_error_m=ep, orientation_error_rad=eo, seeds_tried=tried), q
    if collided is not None:
        return Outcome.fail(Reason.IN_COLLISION, f"every IK solution collides ({collided})", seeds_tried=tried), None
    # reachable only beyond a joint limit? (only the elbow's ±π can exclude a pose)
    q, ep, eo, ok = s.run(best_q, oMg, clamp=False)
    if ok:
        qw = s.wrap_near(q, q_ref)
        bad = [i for i in range(qw.size) if not s.lo[i] - 1e-9 <= qw[i] <= s.hi[i] + 1e-9]
        if bad:
            return Outcome.fail(Reason.JOINT_LIMITS, f"solution needs joint {bad[0]} at {qw[bad[0]]:.3f} rad, "
                                f"beyond ±{s.hi[bad[0]]:.3f} rad", seeds_tried=tried), None
    ep, eo = best_err
    return Outcome.fail(Reason.IK_UNREACHABLE, f"pose unreachable: {ep * 1000:.1f} mm and {math.degrees(eo):.2f}° remain "
                        f"after {tried} seeds", position_error_m=ep, orientation_error_rad=eo, seeds_tried=tried), None


def cartesian_path(arm: ArmModel, q_start: np.ndarray, X_goal: np.ndarray, *, checker=None,
                   cfg: IKConfig = IKConfig()) -> tuple[Outcome, np.ndarray | None]:
    """Joint path moving the TCP along the straight line from its pose at ``q_start`` to ``X_goal``.

    The position moves linearly and the orientation by the geodesic (slerp), waypoints
    every ``cfg.cartesian_step`` metres (at least every 2°). Each waypoint is solved from
    the previous one only (no restarts: a jump would leave the line). Between waypoints
    the joint-linear motion is checked to stay within ``cfg.cartesian_deviation`` of the
    line and, with a checker, free of collision.

    Returns:
        ``(Outcome, path (K, 6))`` starting at ``q_start``; on failure ``None`` and a reason:
        ``ik_unreachable`` (the line leaves the workspace or flips the arm), ``joint_limits``,
        ``in_collision`` (detail: the pair and how far along the line, m).
    """
    s = _solver(arm, cfg)
    q = np.asarray(q_start, dtype=float).copy()
    pin.framesForwardKinematics(s.m, s.d, q)
    X0 = s.d.oMf[s.fid].copy()
    X1 = pin.SE3(np.asarray(X_goal, dtype=float))
    p0, p1 = X0.translation.copy(), X1.translation.copy()
    L = float(np.linalg.norm(p1 - p0))
    w = pin.log3(X0.rotation.T @ X1.rotation)
    n = max(1, math.ceil(L / cfg.cartesian_step), math.ceil(np.linalg.norm(w) / math.radians(2.0)))
    u = (p1 - p0) / L if L > 1e-12 else np.zeros(3)

    def off_line(qm: np.ndarray) -> float:
        pin.framesForwardKinematics(s.m, s.d, qm)
        d = s.d.oMf[s.fid].translation - p0
        return float(np.linalg.norm(d - (d @ u) * u))

    path = [q.copy()]
    if checker is not None:
        hit = checker.first_collision(q)
        if hit is not None:
            return Outcome.fail(Reason.IN_COLLISION, f"line start collides ({hit})", along_m=0.0), None
    for k in range(1, n + 1):
        a = k / n
        Xk = pin.SE3(X0.rotation @ pin.exp3(a * w), p0 + a * (p1 - p0))
        qn, ep, eo, ok = s.run(q, Xk, iters=50)
        if not ok:
            qu, _, _, oku = s.run(q, Xk, clamp=False, iters=50)
            if oku:
                j = int(np.argmax(np.abs(qu) - s.hi))
                return Outcome.fail(Reason.JOINT_LIMITS, f"line needs joint {j} beyond ±{s.hi[j]:.3f} rad at "
                                    f"{a * L * 1000:.0f} mm of {L * 1000:.0f} mm", along_m=a * L), None
            return Outcome.fail(Reason.IK_UNREACHABLE, f"line leaves the workspace at {a * L * 1000:.0f} mm of "
                                f"{L * 1000:.0f} mm ({ep * 1000:.1f} mm remain)", along_m=a * L), None
        jump = float(np.max(np.abs(qn - q)))
        if jump > cfg.cartesian_max_joint_step:
            return Outcome.fail(Reason.IK_UNREACHABLE, f"line passes a singularity at {a * L * 1000:.0f} mm "
                                f"(joint step {jump:.2f} rad)", along_m=a * L), None
        for qm in (0.5 * (q + qn), qn):
            dev = off_line(qm)
            if dev > cfg.cartesian_deviation:
                return Outcome.fail(Reason.IK_UNREACHABLE, f"TCP leaves the line by {dev * 1000:.2f} mm at "
                                    f"{a * L * 1000:.0f} mm", along_m=a * L), None
            if checker is not None:
                hit = checker.first_collision(qm)
                if hit is not None:
                    return Outcome.fail(Reason.IN_COLLISION, f"line collides at {a * L * 1000:.0f} mm of "
                                        f"{L * 1000:.0f} mm ({hit})", along_m=a * L), None
        q = qn
        path.append(q.copy())
    return Outcome.ok(f"{L * 1000:.0f} mm line in {n} steps", length_m=L, waypoints=n + 1), np.array(path)


def line_starts(arm: ArmModel, X_start: np.ndarray, X_next: np.ndarray, *, near: np.ndarray, checker,
                cfg: IKConfig = IKConfig(), seed: int = 0, restarts: int = 24, wanted: int = 2) -> list[np.ndarray]:
    """Joint solutions of ``X_start`` from which the straight line to ``X_next`` is clear, nearest ``near`` first.

    A pose has up to eight (shoulder, elbow, wrist branches), and a line is clear from some only: from the wrong
    one a short line into an enclosure can swing the upper arm through the bench. ``restarts`` random IK restarts
    (from ``seed``) find the reachable branches; each distinct collision-free one is tried with
    :func:`cartesian_path`; at most ``wanted`` are returned.
    """
    s = _solver(arm, cfg)
    oMg = pin.SE3(np.asarray(X_start, dtype=float))
    rng = np.random.default_rng(seed)
    ref = np.asarray(near, dtype=float)
    found: list[np.ndarray] = []
    for _ in range(restarts):
        q, _, _, ok = s.run(rng.uniform(np.maximum(s.lo, -math.pi), np.minimum(s.hi, math.pi)), oMg)
        if not ok:
            continue
        q = s.wrap_near(q, ref)
        if any(float(np.max(np.abs(q - f))) < 1e-2 for f in found) or checker.first_collision(q) is not None:
            continue
        found.append(q)
    found.sort(key=lambda q: float(np.linalg.norm(q - ref)))
    return [q for q in found if cartesian_path(arm, q, X_next, checker=checker, cfg=cfg)[0].success][:wanted]


@lru_cache(maxsize=8)
def _fine(cfg: IKConfig) -> IKConfig:
    return cfg.model_copy(update={"position_tol": 1e-8, "orientation_tol": 1e-6})


def track_pose(arm: ArmModel, q_previous: np.ndarray, X_target: np.ndarray, *, iterations: int = 3,
               cfg: IKConfig = IKConfig()) -> np.ndarray:
    """The configuration for a TCP pose that moved a little since ``q_previous`` (rad, (6,)).

    A few damped Newton steps from the previous solution: a reference that moves by micrometres
    per cycle (a force-guided move) converges in one or two, and stays on the same branch. The
    tolerance is far below the IK's (10 nm, 1 µrad): at 0.1 mm the reference would advance in
    0.1 mm jumps, which the arm follows as jerks.
    """
    q, _, _, _ = _solver(arm, _fine(cfg)).run(np.asarray(q_previous, float), pin.SE3(np.asarray(X_target, float)),
                                        iters=iterations)
    return q
