"""Tracking a sampled joint reference with a controller on the plant, and the log it leaves.

:class:`Reference` is a joint trajectory sampled at the control period (q, q̇, q̈, each
(N, 6)); :meth:`Reference.through` builds one from rest-to-rest, jerk-limited Ruckig
segments (state to state only: Ruckig's waypoint mode calls a cloud server).
:func:`track` runs the 1 kHz loop — measure, control law, actuate through the plant — and
returns a :class:`TrackingLog` of the true state, the commanded (saturated) torque and
which joints saturated. Cycle ``k`` measures at t_k = k·dt and holds its torque over
[t_k, t_k+1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from executive.control.base import Controller
from executive.plant import Plant
from executive.world import World

__all__ = ["Reference", "TrackingLog", "track", "chattering"]


@dataclass(frozen=True, slots=True, eq=False)
class Reference:
    """A joint reference sampled every ``dt``: ``q`` (rad), ``qd`` (rad/s), ``qdd`` (rad/s²), each (N, 6)."""

    dt: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @property
    def t(self) -> np.ndarray:
        """Sample times (s), (N,)."""
        return np.arange(self.q.shape[0]) * self.dt

    @property
    def duration(self) -> float:
        return self.q.shape[0] * self.dt

    @classmethod
    def hold(cls, q: np.ndarray, duration: float, dt: float) -> "Reference":
        """Stand still at ``q`` for ``duration`` seconds."""
        n = int(round(duration / dt))
        z = np.zeros((n, 6))
        return cls(dt, np.tile(np.asarray(q, float), (n, 1)), z, z.copy())

    @classmethod
    def excursion(cls, home: np.ndarray, *, dt: float, duration: float = 10.0, scale: float = 1.0) -> "Reference":
        """The standard multi-joint test move: home → A → B → home, every joint moving, then rest.

        Excursions of 0.1–0.6 rad (× ``scale``) around ``home``, limits 0.8 rad/s, 2 rad/s²,
        10 rad/s³; at the default task's home the TCP stays above z = 0.94 m and below
        x = 0.66 m, clear of the bench and the station (no robot contacts in PyBullet).
        Motion ends at ≈ 6.8 s for ``scale`` 1; the rest to ``duration`` is the settling window.
        """
        h = np.asarray(home, float)
        d = scale * np.array([[0.35, 0.15, -0.25, 0.3, -0.35, 0.6], [-0.3, -0.1, 0.2, -0.3, 0.3, -0.6]])
        return cls.through([h, h + d[0], h + d[1], h], dt=dt, v_max=0.8, a_max=2.0, j_max=10.0, dwell=1.0,
                           duration=duration)

    @classmethod
    def through(cls, waypoints: np.ndarray, *, dt: float, v_max: float | np.ndarray, a_max: float | np.ndarray,
                j_max: float | np.ndarray, dwell: float = 0.0, duration: float | None = None) -> "Reference":
        """Rest-to-rest jerk-limited segments through ``waypoints`` (K, 6), all joints synchronised.

        Args:
            dt: sample period (s).
            v_max, a_max, j_max: per-joint kinematic limits (rad/s, rad/s², rad/s³).
            dwell: rest at each intermediate waypoint (s).
            duration: pad with a final rest to this total length (s); must not cut the motion.
        """
        wp = np.asarray(waypoints, float)
        otg = Ruckig(6)
        qs, vs, accs = [], [], []
        for k in range(len(wp) - 1):
            inp = InputParameter(6)
            inp.current_position, inp.target_position = wp[k].tolist(), wp[k + 1].tolist()
            inp.current_velocity = inp.current_acceleration = [0.0] * 6
            inp.target_velocity = inp.target_acceleration = [0.0] * 6
            inp.max_velocity = np.broadcast_to(v_max, 6).tolist()
            inp.max_acceleration = np.broadcast_to(a_max, 6).tolist()
            inp.max_jerk = np.broadcast_to(j_max, 6).tolist()
            traj = Trajectory(6)
            res = otg.calculate(inp, traj)
            if res not in (Result.Working, Result.Finished):
                raise ValueError(f"ruckig could not plan segment {k}: {res}")
            n = int(np.ceil(traj.duration / dt))
            for i in range(n):
                p, v, a = traj.at_time(i * dt)
                qs.append(p), vs.append(v), accs.append(a)
            m = int(round(dwell / dt)) if k < len(wp) - 2 else 0
            for _ in range(m):
                qs.append(wp[k + 1]), vs.append([0.0] * 6), accs.append([0.0] * 6)
        qs.append(wp[-1]), vs.append([0.0] * 6), accs.append([0.0] * 6)
        q, qd, qdd = np.array(qs, float), np.array(vs, float), np.array(accs, float)
        if duration is not None:
            n = int(round(duration / dt))
            if n < q.shape[0]:
                raise ValueError(f"duration {duration} s is shorter than the motion {q.shape[0] * dt:.3f} s")
            pad = n - q.shape[0]
            q = np.vstack([q, np.tile(wp[-1], (pad, 1))])
            qd = np.vstack([qd, np.zeros((pad, 6))])
            qdd = np.vstack([qdd, np.zeros((pad, 6))])
        return cls(dt, q, qd, qdd)


def chattering(tau: np.ndarray) -> np.ndarray:
    """Chattering index per joint: mean |Δ²τ| over the samples (N·m per sample²), (6,).

    The second difference removes what a smooth torque does (|Δ²τ| ≈ |τ̈|·dt², tiny at
    1 kHz) and keeps sample-to-sample switching, which is what chattering is.
    """
    return np.mean(np.abs(np.diff(np.asarray(tau, float), 2, axis=0)), axis=0)


@dataclass(frozen=True, slots=True, eq=False)
class TrackingLog:
    """What a tracking run did, sampled per cycle (N = cycles run).

    Attributes:
        t: (N,) s. q, qd: (N, 6) true joint state (rad, rad/s), before the cycle's torque.
        tau: (N, 6) commanded torque after the controller's saturation (N·m).
        saturated: (N, 6) bool, joints whose command the controller clipped.
        reference: the reference, cut to N samples.
        aborted: the run stopped early because |e| exceeded ``abort_error``.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    saturated: np.ndarray
    reference: Reference
    aborted: bool

    @property
    def error(self) -> np.ndarray:
        """e = q − q_d (rad), (N, 6)."""
        return self.q - self.reference.q

    def joint_rmse(self) -> np.ndarray:
        """RMSE of e per joint (rad), (6,)."""
        return np.sqrt(np.mean(self.error**2, axis=0))

    def effort(self) -> np.ndarray:
        """∫τ² dt per joint (N²·m²·s), rectangle rule over cycles (τ is held for a cycle), (6,)."""
        return np.sum(self.tau**2, axis=0) * self.reference.dt

    def chattering(self) -> np.ndarray:
        """:func:`chattering` of the commanded torque, (6,)."""
        return chattering(self.tau)

    def saturation_fraction(self) -> float:
        """Fraction of cycles in which any joint's command was clipped."""
        return float(np.mean(np.any(self.saturated, axis=1))) if self.t.size else 0.0


def track(world: World, controller: Controller, reference: Reference, plant: Plant, *,
          abort_error: float | None = None) -> TrackingLog:
    """Run ``controller`` on ``world`` through ``plant`` along ``reference``, one cycle per world step.

    Args:
        abort_error: stop early once any |e| exceeds this (rad); ``None``: run to the end.
    """
    if abs(reference.dt - world.dt) > 1e-12:
        raise ValueError(f"reference dt {reference.dt} s differs from the world's {world.dt} s")
    n = reference.q.shape[0]
    Q, QD, TAU = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    SAT = np.empty((n, 6), dtype=bool)
    rq, rqd, rqdd = reference.q, reference.qd, reference.qdd
    dt = reference.dt
    controller.reset()
    law, sense, act, state = controller.torque, plant.measure, plant.actuate, world.arm_state
    aborted = False
    k = 0
    while k < n:
        q, qd = state()
        Q[k], QD[k] = q, qd
        if abort_error is not None and np.max(np.abs(q - rq[k])) > abort_error:
            aborted = True
            break
        qm, qdm = sense(q, qd)
        tau = law(qm, qdm, rq[k], rqd[k], rqdd[k], dt)
        TAU[k] = tau
        SAT[k] = controller.saturated
        act(tau)
        k += 1
    m = k
    ref = reference if m == n else Reference(dt, rq[:m], rqd[:m], rqdd[:m])
    return TrackingLog(np.arange(m) * dt, Q[:m], QD[:m], TAU[:m], SAT[:m], ref, aborted)
