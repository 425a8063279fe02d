"""Carrying the open vessel upright around obstacles: RRT* in the arm's upright slice.

The slice. The UR5e's shoulder-lift, elbow and wrist-1 axes are parallel and horizontal
(the base axis is vertical), so the wrist-2 axis turns with ``q1 + q2 + q3`` alone; where it
is vertical, the base (q0) and wrist 2 (q4) only yaw the tool, and wrist 3 (q5), about the
horizontal flange axis, tilts the vessel. Hence, in the posture of a carry,

    the vessel is upright  ⇔  q1 + q2 + q3 = c  and  q5 = c5          (0-based joints)

a flat 4-D slice of the joint space through the start, ``q = q_start + B·u`` with ``B`` an
orthonormal basis (6, 4) of the null space of ``[[0,1,1,1,0,0], [0,0,0,0,0,1]]``. Its four
coordinates move the TCP in x, y, z and yaw; a straight joint edge between two of its
configurations stays in it, upright at every point. So the project's joint-space RRT*
(:func:`~executive.motion.planner.rrt_star`: lever-arm edge checks, iteration budget,
wall-clock safety net, per-plan seeding, ``EXACT_SOLUTION`` only, ``simplifyMax``)
plans the carry unchanged on a 4-D chart of the slice, with no IK and no projection while
planning, and its paths are the shortest joint paths that keep the vessel upright.

Why this, of the constrained formulations measured on the carry that a box blocks
(``tests/test_carry.py``'s scene, 10 seeds each): OMPL's ``ProjectedStateSpace`` with a tilt
constraint (exact too) took 5.0 s median, 11 s at worst; RRT* over (x, y, z, yaw) with
IK-walked edges 1.1 s, with IK in every edge check and joint paths three times as long;
the slice 0.5 s median, 1.0 s at worst, and no IK at all. Yaw is free in the slice; the
vessel's tilt is not merely bounded but zero (to the start's own), so the bound
(``tilt_bound``) is a check, on the timed trajectory, by forward kinematics.

The goal is snapped onto the slice: Gauss–Newton in u on the TCP's position and yaw error
(four equations, four unknowns), from the caller's IK solution (its branch) and from the
start, then the whole pose error is checked against the IK tolerances.

Timing: every chord ``q = a + s·(b − a)`` is run rest to rest on a 1-D profile s(t) from
:func:`~executive.motion.smoothing.profile`, so the samples lie on the validated chords and
in the slice exactly (a blend through the waypoints, timed joint by joint, leaves the slice:
0.2–0.6° of tilt measured). The profile's limits keep the joints within ``SmoothingConfig``
and the TCP within the carry's speed, acceleration and jerk (``CartesianSpec``), from the
chord's largest |p'|, |p''|, |p'''| (p(s): the TCP position, sampled exactly with
Pinocchio). In the slice the tool only yaws about a vertical axis, and the vessel's axis
passes through the TCP, so every point of that axis moves as the TCP does: the TCP's
limits are the liquid's. The timed samples are re-checked (joint and TCP limits, tilt).
"""

from __future__ import annotations

import math
import time
from itertools import pairwise

import numpy as np
import pinocchio as pin

from executive.motion.collision import CollisionChecker
from executive.motion.planner import AffineChart, Planner, rrt_star
from executive.motion.smoothing import profile
from executive.motion.trajectory import Trajectory
from executive.outcome import Outcome, Reason
from executive.robot import TCP_FRAME
from executive.sim.model import ArmModel
from executive.task.motion import CartesianSpec, PlanningConfig, SmoothingConfig

__all__ = ["SLICE_TOLERANCE", "TILT_BOUND", "UprightPlanner", "slice_invariants"]

TILT_BOUND = math.radians(2.0)  #: default bound on the vessel's tilt along a carry (rad); the spill limit is 20°
SLICE_TOLERANCE = math.radians(0.5)  #: default: how far from vertical the start's vessel and wrist-2 axes may be (rad)
_MARGIN = 1.05  #: the chord's sampled |p'|, |p''|, |p'''| grown by this (their maxima between samples)
_CHORD_SAMPLE = 0.01  #: rad of joint motion (max-norm) between samples of a chord's TCP derivatives
_TOL = 1e-6  #: relative float tolerance of the limit re-checks

#: (q1 + q2 + q3, q5) = _A @ q: constant on an upright slice
_A = np.array([[0.0, 1.0, 1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
#: the slice's directions: base, shoulder against elbow, (shoulder, elbow) against wrist 1, wrist 2
_B = np.column_stack([[1.0, 0, 0, 0, 0, 0], np.array([0, 1.0, -1.0, 0, 0, 0]) / math.sqrt(2.0),
                      np.array([0, 1.0, 1.0, -2.0, 0, 0]) / math.sqrt(6.0), [0, 0, 0, 0, 1.0, 0]])
_B.setflags(write=False)


def slice_invariants(q: np.ndarray) -> np.ndarray:
    """(q1 + q2 + q3, q5) (rad, (2,)): constant along an upright slice."""
    return _A @ np.asarray(q, dtype=float)


class UprightPlanner:
    """Upright carries of the held vessel: RRT* in the upright slice through the start, then timed.

    Args:
        checker: the collision model with the vessel attached (its geometry ``held``).
        arm: the kinematic model (forward kinematics and Jacobians only).
        planning: RRT*'s budget, range, bounds and resolution; ``planning.ik``'s tolerances
            accept the snapped goal.
        smoothing: the joint limits (velocity, acceleration, jerk) and the control rate.
        cartesian: the carry's TCP limits (``carry_speed``, ``carry_acceleration``, ``carry_jerk``).
        seed: OMPL's seed, re-applied at every plan (keyword-only, like every tunable below).
        tilt_bound: the largest vessel tilt a timed carry may reach (rad).
        slice_tolerance: how far from vertical the start's vessel axis may be, and its wrist-2 axis
            unless the slice stays within ``tilt_bound`` (rad).
        vessel_axis_T: the vessel's axis in the TCP frame, (3,); default: the z axis of the
            checker's ``held`` cylinder.

    Raises:
        ValueError: no axis is given and the checker holds nothing, or the arm is not
            UR-like (the slice needs a vertical base axis and three parallel axes after it).
    """

    def __init__(self, checker: CollisionChecker, arm: ArmModel, *, planning: PlanningConfig = PlanningConfig(),
                 smoothing: SmoothingConfig = SmoothingConfig(), cartesian: CartesianSpec = CartesianSpec(),
                 seed: int = 0, tilt_bound: float = TILT_BOUND, slice_tolerance: float = SLICE_TOLERANCE,
                 vessel_axis_T: np.ndarray | None = None) -> None:
        self.checker, self.arm, self.planning, self.smoothing, self.cartesian = checker, arm, planning, smoothing, cartesian
        self.seed, self.tilt_bound, self.slice_tolerance = int(seed), float(tilt_bound), float(slice_tolerance)
        self.joint = Planner(checker, planning, seed=seed)  # end checks and the sampling box
        self._m, self._d, self._f = arm.model, arm.model.createData(), arm.tcp_frame
        if vessel_axis_T is None:
            gid = checker.geom.getGeometryId("held")
            if gid >= len(checker.geom.geometryObjects):
                raise ValueError("UprightPlanner: the checker holds no vessel and no vessel_axis_T was given")
            go = checker.geom.geometryObjects[gid]
            X_JT = checker.model.frames[checker.model.getFrameId(TCP_FRAME)].placement  # TCP in wrist 3's frame
            vessel_axis_T = X_JT.rotation.T @ go.placement.rotation[:, 2]
        a = np.asarray(vessel_axis_T, dtype=float)
        self.axis_T = a / np.linalg.norm(a)
        J = pin.computeJointJacobians(self._m, self._d, pin.neutral(self._m))[3:]
        if abs(J[2, 0]) < 1 - 1e-9 or any(abs(J[:, 1] @ J[:, j]) < 1 - 1e-9 for j in (2, 3)):
            raise ValueError("UprightPlanner: the upright slice needs a vertical base axis and parallel joints 1–3")

    # ------------------------------------------------------------------ kinematics
    def _fk(self, q: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(self._m, self._d, q)
        return self._d.oMf[self._f]

    def tilt(self, q: np.ndarray) -> float:
        """Angle between the vessel's axis and world up at ``q`` (rad)."""
        return math.acos(max(-1.0, min(1.0, float((self._fk(q).rotation @ self.axis_T)[2]))))

    def wrist_tilt(self, q: np.ndarray) -> float:
        """Angle between the wrist-2 axis (either way up) and world up at ``q`` (rad)."""
        w = pin.computeJointJacobians(self._m, self._d, np.asarray(q, dtype=float))[3:, 4]
        return math.acos(min(1.0, abs(float(w[2])) / float(np.linalg.norm(w))))

    def slice_tilt(self, q: np.ndarray) -> float:
        """The largest vessel tilt anywhere on the upright slice through ``q`` (rad): w + b.

        On the slice the wrist-2 axis keeps its tilt w (it yaws with the base), and the vessel's
        axis keeps its angle b to it while wrist 2 turns it about that axis, so the vessel's tilt
        ranges over [|w − b|, w + b] (b ≤ t + w, t the tilt at ``q``). A goal asked for upright is
        met on the slice to this, and no better.
        """
        q = np.asarray(q, dtype=float)
        u = pin.computeJointJacobians(self._m, self._d, q)[3:, 4]
        a = self._fk(q).rotation @ self.axis_T
        b = math.acos(min(1.0, abs(float(a @ u)) / float(np.linalg.norm(u))))
        return self.wrist_tilt(q) + b

    def slice_through(self, q_start: np.ndarray) -> tuple[Outcome, AffineChart | None]:
        """The upright slice through ``q_start`` (rad, (6,)), as a 4-D chart with its origin there.

        Returns ``(no_plan, None)`` when the vessel's axis is more than ``slice_tolerance`` from
        vertical, or the wrist-2 axis (either way up) is and the slice then tilts the vessel beyond
        ``tilt_bound`` somewhere (:meth:`slice_tilt`): no upright slice passes there. (Straight
        carry lines keep the tool's orientation while the base joint turns, and so turn the
        wrist-2 axis in the plane normal to the flange: a return from a look left it 0.57° off.)
        """
        q = np.asarray(q_start, dtype=float)
        tilt, wrist = self.tilt(q), self.wrist_tilt(q)
        if tilt > self.slice_tolerance or (wrist > self.slice_tolerance and self.slice_tilt(q) > self.tilt_bound):
            return Outcome.fail(Reason.NO_PLAN, f"start posture is not in an upright slice: vessel tilt "
                                f"{math.degrees(tilt):.2f}°, wrist-2 axis {math.degrees(wrist):.2f}° from vertical "
                                f"(tolerance {math.degrees(self.slice_tolerance):.2f}°; the slice's largest tilt "
                                f"{math.degrees(self.slice_tilt(q)):.2f}°, bound {math.degrees(self.tilt_bound):.2f}°)",
                                start_tilt_rad=tilt, start_wrist_tilt_rad=wrist), None
        return Outcome.ok(f"vessel tilt {math.degrees(tilt):.1e}°", start_tilt_rad=tilt,
                          start_wrist_tilt_rad=wrist), AffineChart(q, _B)

    def snap(self, chart: AffineChart, X_goal: np.ndarray, *, q_hint: np.ndarray | None = None,
             iterations: int = 60) -> tuple[Outcome, np.ndarray | None]:
        """The configuration on ``chart``'s slice that puts the TCP at ``X_goal`` (4, 4).

        Gauss–Newton in the slice's coordinates on the position and yaw error, from ``q_hint``
        (e.g. an IK solution of ``X_goal``, to keep its branch; moved onto the slice first)
        and then from the slice's origin; the first solution that converges, lies within the
        joint limits and is free of collision wins. Accepted when the whole pose error is
        within ``planning.ik``'s tolerances, the orientation's grown by the slice's own tilt
        (:meth:`slice_tilt`: a start 0.14° off upright, as a grasp under load leaves it, makes
        upright goals a quarter turn of yaw away 0.2–0.4° off, which no upright carry can remove).

        Returns:
            ``(ok, q (6,))``, or ``ik_unreachable`` / ``invalid_goal`` with the figures.
            Metrics: ``goal_position_error_m``, ``goal_orientation_error_rad``.
        """
        ik = self.planning.ik
        target = pin.SE3(np.asarray(X_goal, dtype=float))
        c, c5 = slice_invariants(chart.origin)
        seeds = [chart.origin]
        if q_hint is not None:
            h = np.array(q_hint, dtype=float)
            # keep base, shoulder, elbow and wrist 2 (the hint's branch); wrist 1 and wrist 3 take the
            # slice's values, which are 2π-equivalents of the hint's when it is upright in the same family
            h[3], h[5] = c - h[1] - h[2], c5
            seeds.insert(0, h)
        tol_o = ik.orientation_tol + self.slice_tilt(chart.origin)
        best, why = (math.inf, math.inf), None
        for q0 in seeds:
            x = chart.to_x(q0)
            for _ in range(iterations):
                q = chart.to_q(x)
                X = self._fk(q)
                e = np.r_[target.translation - X.translation, pin.log3(target.rotation @ X.rotation.T)[2]]
                if float(np.max(np.abs(e))) < 1e-12:
                    break
                J = pin.computeFrameJacobian(self._m, self._d, q, self._f, pin.LOCAL_WORLD_ALIGNED)[[0, 1, 2, 5]] @ _B
                dx = np.linalg.solve(J.T @ J + 1e-12 * np.eye(4), J.T @ e)
                n = float(np.max(np.abs(dx)))
                x = x + (dx * (0.5 / n) if n > 0.5 else dx)  # bounded steps: DLS's linear region
            q = chart.to_q(x)
            X = self._fk(q)
            ep = float(np.linalg.norm(target.translation - X.translation))
            eo = float(np.linalg.norm(pin.log3(X.rotation.T @ target.rotation)))
            if ep > ik.position_tol or eo > tol_o:
                best = min(best, (ep, eo))
                continue
            why = self.joint.violations(q)
            if why is None:
                return Outcome.ok(f"goal on the slice within {ep * 1e3:.3f} mm, {math.degrees(eo):.3f}°",
                                  goal_position_error_m=ep, goal_orientation_error_rad=eo), q
        if why is not None:
            return Outcome.fail(Reason.INVALID_GOAL, f"the upright goal {why}"), None
        return Outcome.fail(Reason.IK_UNREACHABLE, f"goal pose not reachable in the start's upright slice: "
                            f"{best[0] * 1e3:.2f} mm and {math.degrees(best[1]):.2f}° remain (tolerance "
                            f"{ik.position_tol * 1e3:.2f} mm, {math.degrees(tol_o):.2f}°)",
                            goal_position_error_m=best[0], goal_orientation_error_rad=best[1]), None

    # ------------------------------------------------------------------ planning
    def plan_path(self, q_start: np.ndarray, X_goal: np.ndarray | None = None, *, q_goal: np.ndarray | None = None,
                  q_hint: np.ndarray | None = None) -> tuple[Outcome, np.ndarray | None]:
        """An upright, collision-free joint path (K, 6) from ``q_start`` to ``X_goal`` (or ``q_goal``).

        Exactly one of ``X_goal`` (TCP pose, (4, 4)) and ``q_goal`` (rad, (6,)) is given; a
        ``q_goal`` off the slice is snapped onto it (its TCP pose, itself as the hint).

        Returns:
            ``(Outcome, path)`` with the exact start and the snapped goal as its ends, or
            ``(Outcome, None)``: ``invalid_start``, ``no_plan`` (the start is in no upright
            slice, no exact solution, the safety net), ``ik_unreachable`` / ``invalid_goal``
            (the snap). Metrics: those of :meth:`Planner.plan`, the snap's, ``snap_time_s``.
        """
        if (X_goal is None) == (q_goal is None):
            raise ValueError("UprightPlanner.plan_path: give exactly one of X_goal and q_goal")
        qs = np.asarray(q_start, dtype=float)
        why = self.joint.violations(qs)
        if why:
            return Outcome.fail(Reason.INVALID_START, f"start {why}"), None
        out, chart = self.slice_through(qs)
        if chart is None:
            return out, None
        t0 = time.perf_counter()
        if q_goal is not None:
            qg = np.asarray(q_goal, dtype=float)
            if float(np.max(np.abs(slice_invariants(qg) - slice_invariants(qs)))) < 1e-12:
                why = self.joint.violations(qg)
                if why:
                    return Outcome.fail(Reason.INVALID_GOAL, f"goal {why}"), None
                snapped = Outcome.ok(goal_position_error_m=0.0, goal_orientation_error_rad=0.0)
            else:
                X_goal, q_hint = self._fk(qg).homogeneous, qg
        if X_goal is not None:
            snapped, qg = self.snap(chart, X_goal, q_hint=q_hint)
            if qg is None:
                return snapped, None
        t_snap = time.perf_counter() - t0
        lo6, hi6 = self.joint.sampling_box(qs, qg)
        # the joint box's image in the chart's coordinates (its support function): holds both ends
        mid, half = chart.to_x(0.5 * (lo6 + hi6)), np.abs(_B.T) @ (0.5 * (hi6 - lo6))
        out, path = rrt_star(self.checker, self.planning, qs, qg, mid - half, mid + half, seed=self.seed, chart=chart)
        metrics = {**out.metrics, **snapped.metrics, "snap_time_s": t_snap}
        return Outcome(out.reason, f"upright slice: {out.detail}", metrics), path

    def time_path(self, path: np.ndarray, *, dt: float | None = None) -> tuple[Outcome, Trajectory | None]:
        """Time an upright joint path (K, 6): every chord rest to rest, within the joint and TCP limits.

        Returns:
            ``(ok, trajectory)`` ending at rest at the last waypoint, or ``(trajectory_invalid,
            None)``: a profile Ruckig cannot time, or a sample beyond a joint or TCP limit or
            the tilt bound. Metrics: ``duration_s``, ``stops``, ``peak_tilt_rad``,
            ``peak_tcp_speed``, ``peak_tcp_acceleration``, ``peak_tcp_jerk`` (m/s, m/s², m/s³),
            ``timing_s`` (wall time of the timing and its checks).
        """
        t0 = time.perf_counter()
        dt = dt or 1.0 / self.smoothing.control_rate
        P = np.asarray(path, dtype=float)
        vj, aj, jj = (np.array(x) for x in self.smoothing.limits())
        c = self.cartesian
        V, A, Jk = c.carry_speed / _MARGIN, c.carry_acceleration / _MARGIN, c.carry_jerk / _MARGIN
        qs, qds, qdds = [], [], []
        for i, (a, b) in enumerate(pairwise(P)):
            d = b - a
            span = float(np.max(np.abs(d)))
            if span < 1e-12:
                continue
            p1, p2, p3 = (_MARGIN * x for x in self._chord_derivatives(a, d, max(8, math.ceil(span / _CHORD_SAMPLE))))
            nz = np.abs(d) > 1e-12
            v = float(np.min(vj[nz] / np.abs(d[nz])))
            acc = float(np.min(aj[nz] / np.abs(d[nz])))
            jerk = float(np.min(jj[nz] / np.abs(d[nz])))
            if p1 > 1e-9:
                # |p̈| ≤ p1·s̈ + p2·ṡ², |p⃛| ≤ p1·s⃛ + 3·p2·ṡ·s̈ + p3·ṡ³: keep each within the carry's limits
                v = min(v, V / p1, math.sqrt(0.5 * A / max(p2, 1e-12)))
                acc = min(acc, (A - p2 * v * v) / p1)
                while 3 * p2 * v * acc + p3 * v**3 > 0.5 * Jk:
                    v, acc = 0.8 * v, 0.8 * acc
                jerk = min(jerk, (Jk - 3 * p2 * v * acc - p3 * v**3) / p1)
            out, prof = profile([0.0], [0.0], [1.0], [0.0], v_max=[v], a_max=[acc], j_max=[jerk])
            if prof is None:
                return Outcome.fail(out.reason, f"upright chord {i + 1} of {len(P) - 1}: {out.detail}"), None
            for k in range(math.ceil(prof.duration / dt - 1e-9)):  # samples before the chord's end
                s, sd, sdd = (x[0] for x in prof.at_time(k * dt))
                qs.append(a + min(max(s, 0.0), 1.0) * d), qds.append(sd * d), qdds.append(sdd * d)
        qs.append(P[-1]), qds.append(np.zeros(6)), qdds.append(np.zeros(6))
        traj = Trajectory(dt, np.array(qs), np.array(qds), np.array(qdds))
        return self._check(traj, stops=max(0, len(P) - 2), t0=t0)

    def _chord_derivatives(self, a: np.ndarray, d: np.ndarray, n: int) -> tuple[float, float, float]:
        """max |p'|, |p''|, |p'''| (m) of the TCP position p(s) at q = a + s·d, s ∈ [0, 1], over n + 1 samples.

        p' and p'' are exact (the TCP's velocity and classical acceleration for q̇ = d, q̈ = 0);
        p''' is the difference quotient of p''.
        """
        m, dd, f, z = self._m, self._d, self._f, np.zeros(6)
        v1, v2 = np.empty(n + 1), np.empty((n + 1, 3))
        for k in range(n + 1):
            pin.forwardKinematics(m, dd, a + (k / n) * d, d, z)
            v1[k] = np.linalg.norm(pin.getFrameVelocity(m, dd, f, pin.LOCAL_WORLD_ALIGNED).linear)
            v2[k] = pin.getFrameClassicalAcceleration(m, dd, f, pin.LOCAL_WORLD_ALIGNED).linear
        p3 = float(np.max(np.linalg.norm(np.diff(v2, axis=0), axis=1))) * n
        return float(np.max(v1)), float(np.max(np.linalg.norm(v2, axis=1))), p3

    def _check(self, traj: Trajectory, *, stops: int, t0: float) -> tuple[Outcome, Trajectory | None]:
        """Re-check every sample: joint velocity, acceleration, jerk; the TCP's; the vessel's tilt."""
        t = traj.t
        for name, arr, lim in zip(("velocity", "acceleration", "jerk"), (traj.qd, traj.qdd, traj.jerk),
                                  (np.array(x) for x in self.smoothing.limits())):
            over = np.abs(arr) - lim * (1 + _TOL) - _TOL
            if np.any(over > 0):
                k, j = np.unravel_index(int(np.argmax(over)), over.shape)
                return Outcome.fail(Reason.TRAJECTORY_INVALID, f"upright carry: joint {j + 1} {name} "
                                    f"{arr[k, j]:.3f} beyond {lim[j]:.3f} at t = {t[k]:.3f} s"), None
        m, d, f = self._m, self._d, self._f
        n = len(traj)
        speed, acc, tilt = np.empty(n), np.empty((n, 3)), np.empty(n)
        for k in range(n):
            pin.forwardKinematics(m, d, traj.q[k], traj.qd[k], traj.qdd[k])
            speed[k] = np.linalg.norm(pin.getFrameVelocity(m, d, f, pin.LOCAL_WORLD_ALIGNED).linear)
            acc[k] = pin.getFrameClassicalAcceleration(m, d, f, pin.LOCAL_WORLD_ALIGNED).linear
            tilt[k] = float((pin.updateFramePlacement(m, d, f).rotation @ self.axis_T)[2])
        tilt = np.arccos(np.clip(tilt, -1.0, 1.0))
        a_norm = np.linalg.norm(acc, axis=1)
        jerk = np.r_[0.0, np.linalg.norm(np.diff(acc, axis=0), axis=1) / traj.dt]
        c = self.cartesian
        for name, arr, lim, unit in (("speed", speed, c.carry_speed, "m/s"), ("acceleration", a_norm,
                                     c.carry_acceleration, "m/s²"), ("jerk", jerk, c.carry_jerk, "m/s³")):
            k = int(np.argmax(arr))
            if arr[k] > lim * (1 + _TOL):
                return Outcome.fail(Reason.TRAJECTORY_INVALID, f"upright carry: TCP {name} {arr[k]:.4f} {unit} "
                                    f"beyond {lim:.4f} {unit} at t = {t[k]:.3f} s"), None
        k = int(np.argmax(tilt))
        if tilt[k] > self.tilt_bound:
            return Outcome.fail(Reason.TRAJECTORY_INVALID, f"upright carry: vessel tilt {math.degrees(tilt[k]):.2f}° "
                                f"beyond {math.degrees(self.tilt_bound):.2f}° at t = {t[k]:.3f} s",
                                peak_tilt_rad=float(tilt[k])), None
        return Outcome.ok(f"{traj.duration:.2f} s, {stops} stop(s), peak tilt {math.degrees(tilt[k]):.1e}°",
                          duration_s=traj.duration, stops=stops, peak_tilt_rad=float(tilt[k]),
                          peak_tcp_speed=float(speed.max()), peak_tcp_acceleration=float(a_norm.max()),
                          peak_tcp_jerk=float(jerk.max()), timing_s=time.perf_counter() - t0), traj

    def plan(self, q_start: np.ndarray, X_goal: np.ndarray | None = None, *, q_goal: np.ndarray | None = None,
             q_hint: np.ndarray | None = None, dt: float | None = None) -> tuple[Outcome, Trajectory | None]:
        """Plan (:meth:`plan_path`) and time (:meth:`time_path`) an upright carry.

        Returns:
            ``(ok, trajectory)`` from ``q_start`` to rest at the goal, or the failing stage's
            outcome and ``None``. The detail reports the planning time; the metrics are both
            stages' (``plan_time_s``: RRT*'s; ``total_time_s``: snap, RRT* and timing).
        """
        t0 = time.perf_counter()
        out, path = self.plan_path(q_start, X_goal, q_goal=q_goal, q_hint=q_hint)
        if path is None:
            return out, None
        out_t, traj = self.time_path(path, dt=dt)
        metrics = {**out.metrics, **out_t.metrics, "total_time_s": time.perf_counter() - t0}
        if traj is None:
            return Outcome(out_t.reason, out_t.detail, metrics), None
        return Outcome.ok(f"upright carry: {len(path)} waypoints, {out.metrics['path_length_rad']:.2f} rad, planned in "
                          f"{out.metrics['plan_time_s'] * 1e3:.0f} ms (RRT*), {metrics['total_time_s'] * 1e3:.0f} ms "
                          f"in all; {out_t.detail}", **metrics), traj
