"""Straight-line TCP trajectories: a jerk-limited profile along the line, exact joint derivatives.

:func:`~executive.motion.ik.cartesian_path` validates the line (reachable, ≤ 1 mm off,
collision-free) as joint waypoints. This module times it:

1. the joint path as a function of the line parameter s ∈ [0, 1] is a piecewise cubic
   Hermite curve through IK solutions of the exact line poses at knots ``knot_spacing``
   apart, with the analytic tangents ``dq/ds = J⁻¹ · V`` (V: the line's constant twist per
   unit s, world-aligned) — so the TCP stays on the line to far below a micrometre;
2. a 1-D Ruckig profile ``s(t)`` (rest to rest, within the line's speed / acceleration /
   jerk) gives, per control sample, ``q = H(s)``, ``q̇ = H'(s)·ṡ``, ``q̈ = H''(s)·ṡ² + H'(s)·s̈``.

The IK work scales with the line's length, not its duration.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from executive.motion.smoothing import profile
from executive.motion.trajectory import Trajectory
from executive.outcome import Outcome, Reason
from executive.robot import VELOCITY_LIMITS
from executive.sim.model import ArmModel

__all__ = ["line_trajectory"]

ROTATION_AS_TRAVEL = 0.2  #: m of travel counted per rad of TCP rotation when a line also turns


#: a line whose joints would outrun their rated speed is slowed by at most this factor; beyond, it is refused
MAX_SLOWDOWN = 4.0
#: rad; a knot's analytic tangent that misses its neighbours' slope by more than this over one knot interval is
#: ill-posed (beside a singularity) and replaced by that slope: 20 times the most seen on lines clear of one (5e-4)
TANGENT_TOL = 0.01
#: rad; a refined knot farther than this from its seed on the validated path (millimetres off the line) is not
#: taken: beside a singularity Newton runs along J's null direction (episode 56's knot at wrist 2's zero swung
#: wrists 1 and 3 by 0.4 rad and back), and the validated path's point is the better knot
REFINE_STEP = 0.05


def line_trajectory(arm: ArmModel, path: np.ndarray, X_goal: np.ndarray, *, speed: float, acceleration: float,
                    jerk: float, dt: float, settle: float = 0.0,
                    knot_spacing: float = 0.004, _slowest: float | None = None) -> tuple[Outcome, Trajectory | None]:
    """Time a validated straight-line joint path.

    Args:
        arm: the kinematic model.
        path: joint waypoints along the line from :func:`cartesian_path`, (K, 6), first = start.
        X_goal: the line's end pose (4, 4).
        speed, acceleration, jerk: limits along the line (m/s, m/s², m/s³).
        dt: control period (s).
        settle: rest at the end (s).
        knot_spacing: distance between exact IK knots (m).

    Returns:
        ``(ok, trajectory)``, or ``(trajectory_invalid, None)`` when the profile cannot be timed, or when
        a joint would outrun its rated speed (:data:`~executive.robot.VELOCITY_LIMITS`) by more than
        :data:`MAX_SLOWDOWN` (a line that outruns it by less is slowed until it fits). The rates
        are those of the line's exact knots: beside a singularity the analytic tangent J⁻¹·V is
        ill-posed, and where it misses the knots it is replaced by their slope
        (:func:`_knot_slopes_near_singularities`).
    """
    P = np.asarray(path, float)
    p0, R0 = arm.fk(P[0])
    p1, R1 = np.asarray(X_goal[:3, 3], float), np.asarray(X_goal[:3, :3], float)
    w_local = pin.log3(R0.T @ R1)
    length = max(float(np.linalg.norm(p1 - p0)), ROTATION_AS_TRAVEL * float(np.linalg.norm(w_local)), 1e-9)
    # --- q(s): knots, exact poses, analytic tangents
    m = max(2, int(math.ceil(length / knot_spacing)) + 1)
    s_k = np.linspace(0.0, 1.0, m)
    V = np.r_[p1 - p0, R0 @ w_local]  # twist per unit s, world-aligned (v of the TCP, ω)
    Q, D = np.empty((m, 6)), np.empty((m, 6))
    K = len(P) - 1
    q = P[0].copy()
    for i, s in enumerate(s_k):
        u = s * K
        j = min(int(u), K - 1) if K > 0 else 0
        guess = P[j] + (u - j) * (P[j + 1] - P[j]) if K > 0 else P[0]
        q = _refine(arm, guess if i == 0 or np.max(np.abs(guess - q)) > 0.05 else q, pin.SE3(R0 @ pin.exp3(s * w_local), p0 + s * (p1 - p0)))
        if float(np.max(np.abs(q - guess))) > REFINE_STEP:  # Newton ran along J's null direction
            q = guess.copy()
        Q[i] = q
        J = arm.tcp_jacobian(q)
        D[i] = np.linalg.solve(J, V)
    _knot_slopes_near_singularities(Q, D, s_k)
    # --- s(t)
    out, prof = profile([0.0], [0.0], [length], [0.0], v_max=[speed], a_max=[acceleration], j_max=[jerk])
    if prof is None:
        return Outcome.fail(out.reason, f"straight line of {length * 1e3:.0f} mm: {out.detail}"), None
    n = int(math.ceil(prof.duration / dt)) + 1 + int(round(settle / dt))
    t = np.arange(n) * dt
    sv = np.empty((n, 3))
    for k in range(n):
        pos, vel, acc = prof.at_time(min(t[k], prof.duration))
        sv[k] = (pos[0] / length, vel[0] / length, acc[0] / length)
    sv[t >= prof.duration] = (1.0, 0.0, 0.0)
    s, sd, sdd = np.clip(sv[:, 0], 0.0, 1.0), sv[:, 1], sv[:, 2]
    # --- evaluate the Hermite curve
    h = 1.0 / (m - 1)
    i = np.minimum((s / h).astype(int), m - 2)
    x = (s - s_k[i]) / h
    x2, x3 = x * x, x * x * x
    h00, h10, h01, h11 = 2 * x3 - 3 * x2 + 1, x3 - 2 * x2 + x, -2 * x3 + 3 * x2, x3 - x2
    d00, d10, d01, d11 = (6 * x2 - 6 * x) / h, 3 * x2 - 4 * x + 1, (-6 * x2 + 6 * x) / h, 3 * x2 - 2 * x
    e00, e10, e01, e11 = (12 * x - 6) / h**2, (6 * x - 4) / h, (-12 * x + 6) / h**2, (6 * x - 2) / h
    q0, q1, m0, m1 = Q[i], Q[i + 1], D[i], D[i + 1]
    qs = h00[:, None] * q0 + (h * h10)[:, None] * m0 + h01[:, None] * q1 + (h * h11)[:, None] * m1
    dq = d00[:, None] * q0 + d10[:, None] * m0 + d01[:, None] * q1 + d11[:, None] * m1
    ddq = e00[:, None] * q0 + e10[:, None] * m0 + e01[:, None] * q1 + e11[:, None] * m1
    qd = dq * sd[:, None]
    qdd = ddq * (sd * sd)[:, None] + dq * sdd[:, None]
    qs[-1], qd[-1], qdd[-1] = Q[-1], 0.0, 0.0
    over = np.max(np.abs(qd), axis=0) / np.asarray(VELOCITY_LIMITS)
    if float(over.max()) > 1.0:
        j = int(np.argmax(over))
        # the joints' rates scale with the line's speed: slow its top speed as timed (a short line never reaches
        # ``speed``) to fit, each time by more than 2 %, never below the original speed / MAX_SLOWDOWN
        slowest = speed / MAX_SLOWDOWN if _slowest is None else _slowest
        slower = float(np.max(np.abs(sd))) * length / (1.02 * float(over.max()))
        if slower >= slowest:
            return line_trajectory(arm, path, X_goal, speed=slower, acceleration=acceleration, jerk=jerk, dt=dt,
                                   settle=settle, knot_spacing=knot_spacing, _slowest=slowest)
        return Outcome.fail(Reason.TRAJECTORY_INVALID, f"straight line of {length * 1e3:.0f} mm: joint {j} would "
                            f"reach {over[j] * VELOCITY_LIMITS[j]:.2f} rad/s (rated {VELOCITY_LIMITS[j]:.2f}) near a "
                            f"singularity"), None
    return Outcome.ok(), Trajectory(dt, qs, qd, qdd)


def _knot_slopes_near_singularities(Q: np.ndarray, D: np.ndarray, s_k: np.ndarray) -> None:
    """Replace, in place, the tangents ``D`` (dq/ds) that disagree with their exact knots ``Q`` by the knots' slope.

    A line may pass a singularity smoothly: ECMS episode 56's retreat from the sash handle crossed wrist 2's zero
    with joint steps under 0.02 rad per 5 mm, yet at the knot beside the crossing J⁻¹·V, well defined only where J
    is, asked wrist 1 for 428 rad/s. Where the analytic tangent and the knots' central slope differ by more than
    :data:`TANGENT_TOL` over one knot interval, the slope is taken: on a line clear of singularities they agree to
    within 5e-4 rad, so the Hermite curve is the analytic one there; through a real branch flip the knots
    themselves jump, and the rated-speed check still refuses the line.
    """
    slope = np.gradient(Q, s_k, axis=0, edge_order=2 if len(s_k) > 2 else 1)
    h = float(s_k[1] - s_k[0])
    bad = np.max(np.abs(D - slope), axis=1) * h > TANGENT_TOL
    D[bad] = slope[bad]


def _refine(arm: ArmModel, q: np.ndarray, target: pin.SE3, iters: int = 8, tol: float = 1e-10) -> np.ndarray:
    """Newton steps (DLS with a vanishing λ) onto ``target``; the seed is already within millimetres."""
    m, d, f = arm.model, arm.data, arm.tcp_frame
    q = q.copy()
    for _ in range(iters):
        pin.framesForwardKinematics(m, d, q)
        e = pin.log6(d.oMf[f].actInv(target)).vector
        if float(e @ e) < tol * tol:
            break
        J = pin.computeFrameJacobian(m, d, q, f, pin.LOCAL)
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-12 * np.eye(6), e)
    return q
