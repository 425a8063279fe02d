"""Time parameterisation of a joint path with Ruckig (jerk-limited, state-to-state only).

Community Ruckig solves one state-to-state problem at a time; its ``intermediate_positions``
sends waypoint problems to a cloud server, so it is never used (no waypoint input is even
built). The path's waypoints are chained as segments. At an intermediate waypoint the
arm passes through with a heuristic velocity (the mean of the two adjacent chords' speeds,
zero in joints that reverse, scaled to ``blend_velocity_fraction`` of the limit); a
segment whose samples collide, break a limit or leave the straight chord by more than
``max_deviation`` is recomputed stopping at that waypoint (rest-to-rest with phase
synchronisation moves exactly along the chord, which the planner validated).

Samples on the control grid ``t_k = k·dt``; after the last segment the goal is held at rest
up to the next grid point. Jerk is the backward difference of the acceleration (the mean
jerk over each control period, hence within the limit too).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import ruckig

from executive.motion.config import SmoothingConfig
from executive.outcome import Outcome, Reason

__all__ = ["Trajectory", "smooth"]


@dataclass(frozen=True, slots=True)
class Trajectory:
    """A sampled joint trajectory (read-only arrays).

    Attributes:
        t: sample times (s), (N,), uniform at the control period, from 0.
        q, qd, qdd, jerk: position (rad), velocity (rad/s), acceleration (rad/s²),
            jerk (rad/s³), each (N, 6).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray

    def __post_init__(self) -> None:
        for a in (self.t, self.q, self.qd, self.qdd, self.jerk):
            a.setflags(write=False)

    @property
    def duration(self) -> float:
        """s."""
        return float(self.t[-1])


def _segment(p0, v0, p1, v1, lim) -> ruckig.Trajectory:
    vmax, amax, jmax = lim
    inp = ruckig.InputParameter(6)
    inp.current_position, inp.current_velocity, inp.current_acceleration = list(p0), list(v0), [0.0] * 6
    inp.target_position, inp.target_velocity, inp.target_acceleration = list(p1), list(v1), [0.0] * 6
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(vmax), list(amax), list(jmax)
    inp.synchronization = ruckig.Synchronization.Phase  # a straight line when possible (rest-to-rest always)
    traj = ruckig.Trajectory(6)
    ruckig.Ruckig(6).calculate(inp, traj)  # raises RuckigError on invalid input (one error channel)
    return traj


def _sample(traj: ruckig.Trajectory, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q, qd, qdd = (np.empty((len(times), 6)) for _ in range(3))
    for k, t in enumerate(times):
        p, v, a = traj.at_time(float(t))
        q[k], qd[k], qdd[k] = p, v, a
    return q, qd, qdd


def _chord_deviation(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    n2 = float(d @ d)
    if n2 < 1e-18:
        return float(np.max(np.linalg.norm(q - a, axis=1))) if len(q) else 0.0
    s = np.clip((q - a) @ d / n2, 0.0, 1.0)
    return float(np.max(np.linalg.norm(q - a - s[:, None] * d, axis=1))) if len(q) else 0.0


def _waypoint_velocities(path: np.ndarray, vmax: np.ndarray, frac: float) -> np.ndarray:
    v = np.zeros_like(path)
    for i in range(1, len(path) - 1):
        d0, d1 = path[i] - path[i - 1], path[i + 1] - path[i]
        c0 = d0 / max(float(np.max(np.abs(d0) / vmax)), 1e-9)  # chord at full synchronised speed
        c1 = d1 / max(float(np.max(np.abs(d1) / vmax)), 1e-9)
        vi = 0.5 * (c0 + c1)
        vi[np.sign(d0) != np.sign(d1)] = 0.0  # a reversing joint stops there
        v[i] = np.clip(frac * vi, -frac * vmax, frac * vmax)
    return v


def smooth(path: np.ndarray, cfg: SmoothingConfig = SmoothingConfig(), *, checker=None,
           dt: float | None = None) -> tuple[Outcome, Trajectory | None]:
    """Time-parameterise a (K, 6) joint path within the velocity, acceleration and jerk limits.

    Args:
        path: waypoints (rad), the first and last reached at rest.
        cfg: limits, control rate, blending.
        checker: collision model; every ``cfg.check_every``-th sample is checked (``None``: no check).
        dt: sample period (s); default ``1 / cfg.control_rate``.

    Returns:
        ``(Outcome, Trajectory)``; ``trajectory_invalid`` when a sample breaks a limit or
        collides. Metrics: ``duration_s``, ``stops`` (waypoints where the arm stops),
        ``smooth_time_s``.
    """
    t0 = time.perf_counter()
    dt = dt or 1.0 / cfg.control_rate
    P = np.asarray(path, dtype=float)
    lim = tuple(np.array(x) for x in cfg.limits())
    vmax, amax, jmax = lim
    K = len(P)
    if K < 2 or float(np.max(np.abs(P[-1] - P[0]))) < 1e-12 and K == 2:
        q = P[:1].copy()
        z = np.zeros((1, 6))
        return Outcome.ok("already there", duration_s=0.0, stops=0), Trajectory(np.zeros(1), q, z, z.copy(), z.copy())
    V = _waypoint_velocities(P, vmax, cfg.blend_velocity_fraction) if cfg.blend else np.zeros_like(P)

    def ok_segment(i: int, qs: np.ndarray) -> bool:
        if _chord_deviation(qs, P[i], P[i + 1]) > cfg.max_deviation:
            return False
        if checker is not None:
            for q in qs[:: cfg.check_every]:
                if not checker.is_valid(q):
                    return False
        return True

    segs: list[ruckig.Trajectory] = [None] * (K - 1)  # type: ignore[list-item]
    i, guard = 0, 0
    while i < K - 1:
        guard += 1
        if guard > 4 * K:  # pragma: no cover - each retry zeroes a velocity, so this is bounded
            break
        tr = _segment(P[i], V[i], P[i + 1], V[i + 1], lim)
        blended = bool(np.any(V[i]) or np.any(V[i + 1]))
        if blended:
            qs, _, _ = _sample(tr, np.arange(0.0, tr.duration, dt * cfg.check_every))
            if not ok_segment(i, qs):
                if np.any(V[i + 1]):
                    V[i + 1] = 0.0  # stop at the segment's end instead
                    continue
                V[i] = 0.0  # the entry speed is the problem: stop at the segment's start
                i = max(i - 1, 0)
                continue
        segs[i] = tr
        i += 1
    # --- sample on the global control grid
    T = np.cumsum([0.0] + [s.duration for s in segs])
    n = int(math.ceil(T[-1] / dt - 1e-9)) + 1
    t = np.arange(n) * dt
    q, qd, qdd = np.empty((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    idx = np.clip(np.searchsorted(T, t, side="right") - 1, 0, len(segs) - 1)
    for k in range(n):
        s = segs[idx[k]]
        tl = t[k] - T[idx[k]]
        if tl >= s.duration:  # past the last segment: hold the goal at rest
            q[k] = P[-1]
            continue
        p, v, a = s.at_time(float(tl))
        q[k], qd[k], qdd[k] = p, v, a
    q[-1], qd[-1], qdd[-1] = P[-1], 0.0, 0.0
    jerk = np.vstack([np.zeros((1, 6)), np.diff(qdd, axis=0) / dt])
    traj = Trajectory(t, q, qd, qdd, jerk)
    stops = int(sum(1 for j in range(1, K - 1) if not np.any(V[j])))
    # --- re-check the samples: limits (with a float tolerance) and collisions
    tol = 1e-6
    for name, arr, m in (("velocity", qd, vmax), ("acceleration", qdd, amax), ("jerk", jerk, jmax)):
        over = np.abs(arr) - m * (1 + tol) - tol
        if np.any(over > 0):
            k, j = np.unravel_index(int(np.argmax(over)), over.shape)
            return Outcome.fail(Reason.TRAJECTORY_INVALID, f"joint {j} {name} {arr[k, j]:.3f} beyond {m[j]:.3f} "
                                f"at t = {t[k]:.3f} s", duration_s=traj.duration), traj
    if checker is not None:
        lo, hi = checker.model.lowerPositionLimit, checker.model.upperPositionLimit
        bad = np.any((q < lo) | (q > hi), axis=1)
        if np.any(bad):
            k = int(np.argmax(bad))
            return Outcome.fail(Reason.TRAJECTORY_INVALID, f"position limit at t = {t[k]:.3f} s", duration_s=traj.duration), traj
        for k in range(0, n, cfg.check_every):
            hit = checker.first_collision(q[k]) if not checker.is_valid(q[k]) else None
            if hit:
                return Outcome.fail(Reason.TRAJECTORY_INVALID, f"collision at t = {t[k]:.3f} s ({hit})",
                                    duration_s=traj.duration), traj
    return Outcome.ok(f"{traj.duration:.2f} s, {stops} stop(s) at waypoints", duration_s=traj.duration, stops=stops,
                      smooth_time_s=time.perf_counter() - t0), traj
