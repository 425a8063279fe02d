"""Time parameterisation with Ruckig (jerk-limited, state to state only): the one Ruckig wrapper.

Community Ruckig solves one state-to-state problem at a time; its ``intermediate_positions``
sends waypoint problems to a cloud server, so it is never used (no waypoint input is even
built). :func:`profile` is the only place Ruckig is called: the joint-path smoother
(:func:`smooth`), rest-to-rest waypoint references (:func:`rest_to_rest`) and the 1-D
profile along a straight TCP line (:mod:`executive.motion.linear`) all go through it, with
one error convention: Ruckig's Python binding raises ``RuckigError`` on invalid input, and
any such input — or a result other than ``Working``/``Finished`` — becomes an
:class:`~executive.outcome.Outcome` with :attr:`~executive.outcome.Reason.TRAJECTORY_INVALID`
and a one-line detail, never an exception.

Joint paths: the waypoints are chained as segments. At an intermediate waypoint the arm
passes through with a heuristic velocity (the mean of the two adjacent chords' speeds, zero
in joints that reverse, scaled to ``blend_velocity_fraction`` of the limit); a segment whose
samples collide, break a limit or leave the straight chord by more than ``max_deviation``
is recomputed stopping at that waypoint (rest-to-rest with phase synchronisation moves
exactly along the chord, which the planner validated).

Samples on the control grid ``t_k = k·dt``; after the last segment the goal is held at rest
up to the next grid point.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
import ruckig

from executive.motion.trajectory import Trajectory
from executive.outcome import Outcome, Reason
from executive.task.motion import SmoothingConfig

__all__ = ["profile", "smooth", "rest_to_rest", "excursion"]

_OK_RESULTS = (ruckig.Result.Working, ruckig.Result.Finished)


def profile(p0: Sequence[float], v0: Sequence[float], p1: Sequence[float], v1: Sequence[float], *,
            v_max: Sequence[float], a_max: Sequence[float], j_max: Sequence[float],
            phase: bool = True) -> tuple[Outcome, ruckig.Trajectory | None]:
    """The time-optimal jerk-limited profile from (p0, v0) to (p1, v1), at rest in acceleration at both ends.

    Args:
        p0, v0, p1, v1: positions and velocities, one entry per degree of freedom.
        v_max, a_max, j_max: limits per degree of freedom (> 0).
        phase: phase synchronisation (a rest-to-rest move then follows the straight line).

    Returns:
        ``(ok, trajectory)``, or ``(trajectory_invalid, None)`` with Ruckig's reason as the detail.
    """
    n = len(p0)
    inp = ruckig.InputParameter(n)
    inp.current_position, inp.current_velocity, inp.current_acceleration = list(p0), list(v0), [0.0] * n
    inp.target_position, inp.target_velocity, inp.target_acceleration = list(p1), list(v1), [0.0] * n
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(v_max), list(a_max), list(j_max)
    if phase:
        inp.synchronization = ruckig.Synchronization.Phase
    traj = ruckig.Trajectory(n)
    try:
        result = ruckig.Ruckig(n).calculate(inp, traj)
    except ruckig.RuckigError as exc:  # invalid input: Ruckig's message, first line, as the detail
        reason = next((ln.strip() for ln in str(exc).splitlines() if ln.strip()), "invalid input")
        return Outcome.fail(Reason.TRAJECTORY_INVALID, f"Ruckig rejected the input: {reason.removeprefix('[ruckig] ')}"), None
    if result not in _OK_RESULTS:
        return Outcome.fail(Reason.TRAJECTORY_INVALID, f"Ruckig could not time the motion ({result.name})"), None
    return Outcome.ok(), traj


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
        ``(Outcome, Trajectory)``; on failure ``(trajectory_invalid, None)`` when Ruckig rejects
        a segment, a sample breaks a limit or collides. Metrics: ``duration_s``, ``stops``
        (waypoints where the arm stops), ``smooth_time_s``.
    """
    t0 = time.perf_counter()
    dt = dt or 1.0 / cfg.control_rate
    P = np.asarray(path, dtype=float)
    vmax, amax, jmax = (np.array(x) for x in cfg.limits())
    K = len(P)
    if K < 2 or float(np.max(np.abs(P[-1] - P[0]))) < 1e-12 and K == 2:
        return Outcome.ok("already there", duration_s=0.0, stops=0), Trajectory.hold(P[0], 0.0, dt)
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
            return Outcome.fail(Reason.TRAJECTORY_INVALID, f"no valid blend after {guard} segment attempts"), None
        out, tr = profile(P[i], V[i], P[i + 1], V[i + 1], v_max=vmax, a_max=amax, j_max=jmax)
        if tr is None:
            return Outcome.fail(out.reason, f"segment {i + 1} of {K - 1}: {out.detail}"), None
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
    q, qd, qdd = _sample_chain(segs, P[-1], dt)
    traj = Trajectory(dt, q, qd, qdd)
    stops = int(sum(1 for j in range(1, K - 1) if not np.any(V[j])))
    # --- re-check the samples: limits (with a float tolerance) and collisions
    t = traj.t
    tol = 1e-6
    for name, arr, m in (("velocity", qd, vmax), ("acceleration", qdd, amax), ("jerk", traj.jerk, jmax)):
        over = np.abs(arr) - m * (1 + tol) - tol
        if np.any(over > 0):
            k, j = np.unravel_index(int(np.argmax(over)), over.shape)
            return Outcome.fail(Reason.TRAJECTORY_INVALID, f"joint {j + 1} {name} {arr[k, j]:.3f} beyond {m[j]:.3f} "
                                f"at t = {t[k]:.3f} s", duration_s=traj.duration), None
    if checker is not None:
        lo, hi = checker.model.lowerPositionLimit, checker.model.upperPositionLimit
        bad = np.any((q < lo) | (q > hi), axis=1)
        if np.any(bad):
            k = int(np.argmax(bad))
            return Outcome.fail(Reason.TRAJECTORY_INVALID, f"position limit at t = {t[k]:.3f} s",
                                duration_s=traj.duration), None
        for k in range(0, len(traj), cfg.check_every):
            hit = checker.first_collision(q[k])
            if hit:
                return Outcome.fail(Reason.TRAJECTORY_INVALID, f"collision at t = {t[k]:.3f} s ({hit})",
                                    duration_s=traj.duration), None
    return Outcome.ok(f"{traj.duration:.2f} s, {stops} stop(s) at waypoints", duration_s=traj.duration, stops=stops,
                      smooth_time_s=time.perf_counter() - t0), traj


def _sample_chain(segs: Sequence[ruckig.Trajectory], goal: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Chained segments sampled on the global grid ``k·dt``; the goal held at rest after the last."""
    T = np.cumsum([0.0] + [s.duration for s in segs])
    n = int(math.ceil(T[-1] / dt - 1e-9)) + 1
    t = np.arange(n) * dt
    q, qd, qdd = np.empty((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    idx = np.clip(np.searchsorted(T, t, side="right") - 1, 0, len(segs) - 1)
    for k in range(n):
        s = segs[idx[k]]
        tl = t[k] - T[idx[k]]
        if tl >= s.duration:  # past the last segment: hold the goal at rest
            q[k] = goal
            continue
        q[k], qd[k], qdd[k] = s.at_time(float(tl))
    q[-1], qd[-1], qdd[-1] = goal, 0.0, 0.0
    return q, qd, qdd


def rest_to_rest(waypoints: np.ndarray, *, dt: float, v_max: float | np.ndarray, a_max: float | np.ndarray,
                 j_max: float | np.ndarray, dwell: float = 0.0,
                 duration: float | None = None) -> tuple[Outcome, Trajectory | None]:
    """Rest-to-rest jerk-limited segments through ``waypoints`` (K, 6), all joints synchronised.

    The tuning and benchmark references (:func:`excursion`) are made this way, with Ruckig's
    default time synchronisation (every joint arrives together; the path need not be the
    straight chord): the published PSO gains were tuned on exactly these references.

    Args:
        dt: sample period (s).
        v_max, a_max, j_max: per-joint kinematic limits (rad/s, rad/s², rad/s³).
        dwell: rest at each intermediate waypoint (s).
        duration: pad with a final rest to ``round(duration / dt)`` samples; must not cut the motion.
    """
    wp = np.asarray(waypoints, float)
    lim = [np.broadcast_to(np.asarray(x, float), 6).tolist() for x in (v_max, a_max, j_max)]
    z = [0.0] * 6
    qs, vs, accs = [], [], []
    for k in range(len(wp) - 1):
        out, traj = profile(wp[k], z, wp[k + 1], z, v_max=lim[0], a_max=lim[1], j_max=lim[2], phase=False)
        if traj is None:
            return Outcome.fail(out.reason, f"segment {k + 1}: {out.detail}"), None
        for i in range(int(np.ceil(traj.duration / dt))):
            p, v, a = traj.at_time(i * dt)
            qs.append(p), vs.append(v), accs.append(a)
        for _ in range(int(round(dwell / dt)) if k < len(wp) - 2 else 0):
            qs.append(wp[k + 1]), vs.append(z), accs.append(z)
    qs.append(wp[-1]), vs.append(z), accs.append(z)
    q, qd, qdd = np.array(qs, float), np.array(vs, float), np.array(accs, float)
    if duration is not None:
        n = int(round(duration / dt))
        if n < q.shape[0]:
            return Outcome.fail(Reason.TRAJECTORY_INVALID, f"duration {duration} s is shorter than the motion "
                                f"{q.shape[0] * dt:.3f} s"), None
        pad = n - q.shape[0]
        q = np.vstack([q, np.tile(wp[-1], (pad, 1))])
        qd, qdd = np.vstack([qd, np.zeros((pad, 6))]), np.vstack([qdd, np.zeros((pad, 6))])
    return Outcome.ok(), Trajectory(dt, q, qd, qdd)


def excursion(home: np.ndarray, *, dt: float, duration: float | None = 10.0, scale: float = 1.0) -> Trajectory:
    """The standard multi-joint test move: home → A → B → home, every joint moving, then rest.

    Excursions of 0.1–0.6 rad (× ``scale``) around ``home``, limits 0.8 rad/s, 2 rad/s²,
    10 rad/s³; at the default task's home the TCP stays above z = 0.94 m and below
    x = 0.66 m, clear of the bench and the station (no robot contacts in PyBullet).
    Motion ends at ≈ 6.8 s for ``scale`` 1; the rest to ``duration`` is the settling window.

    Raises:
        ValueError: the waypoints cannot be timed (a fault of the caller's arguments).
    """
    h = np.asarray(home, float)
    d = scale * np.array([[0.35, 0.15, -0.25, 0.3, -0.35, 0.6], [-0.3, -0.1, 0.2, -0.3, 0.3, -0.6]])
    out, traj = rest_to_rest([h, h + d[0], h + d[1], h], dt=dt, v_max=0.8, a_max=2.0, j_max=10.0, dwell=1.0,
                             duration=duration)
    if traj is None:
        raise ValueError(f"excursion: {out.detail}")
    return traj
