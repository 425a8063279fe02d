"""The motions a step is built from, on the one control loop: each returns an :class:`~executive.outcome.Outcome`.

A mixin of :class:`~executive.execution.episode.Episode` (which holds the world, the robot, the
belief, the judges and the loop these use):

* :meth:`Motions.transit` — IK for a goal pose → RRT* in the joint space → Ruckig → track;
* :meth:`Motions.line` — a straight TCP line (approach, retreat, lift, lower) → track;
* :meth:`Motions.carry` — the held, open vessel along upright straight lines → track;
* :meth:`Motions.gripper` — close on / open from an object while the arm holds still;
* :meth:`Motions.hold` — stay at the last reference;
* :meth:`Motions.execute` — track a trajectory: every cycle runs the judges' monitors, the motion's
  own check and, in a free motion, the robot's own contact stop;
* :meth:`Motions.resuming` — a free motion the robot stopped on a contact that then went away runs again.

Never raises for an expected failure; plans from the belief (``self.kin``, ``self.checker()``).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from executive.execution.contact import FT_THRESHOLD
from executive.execution.monitor import Expected, Sample
from executive.motion import Planner, cartesian_path, smooth, solve_ik
from executive.motion.carry import UprightPlanner
from executive.motion.collision import CollisionChecker
from executive.motion.ik import line_starts
from executive.motion.linear import line_trajectory
from executive.motion.trajectory import Trajectory
from executive.outcome import Outcome, Reason

__all__ = ["Motions", "CycleCheck", "BRANCH_TOL", "off_branch"]

#: A motion's own per-cycle check: given the episode and the monitors' sample, an outcome ends the motion.
CycleCheck = Callable[[Any, Sample], Outcome | None]
#: control cycles between the executed configurations checked against the planned clearance: 4 ms, in which the
#: TCP moves at most ≈ 3 mm (the 0.8 rad/s joint limit on the arm's ≈ 0.9 m reach), the default padding
CLEARANCE_EVERY = 4
#: RRT* runs for a transit whose timed path met the padded model between the planner's checked states
PLANS = 2
#: a retried transit's edges are checked this many times finer (``planning.max_point_step`` divided by it): a sliver
#: of padded contact the first plan's checks straddled (0.13 mm deep, 0.75 ‰ of the edge in one return home) is seen
RETRY_REFINE = 2
#: s; the robot's own stop on a contact brakes to rest in this time, at a constant deceleration: half a period of
#: the liquid's first slosh mode (≈ 3.7 Hz), which an instant stop would excite fully (a UR's protective stop is a
#: controlled category-2 stop of this order); 11 mm of travel at the 15 cm/s carry, 4 mm at 5 cm/s
STOP_TIME = 0.15
#: how often a motion resumes after the robot's own stop on a contact that went away (:meth:`Motions.resuming`)
RESUMES = 2
#: s; the robot waits this long at such a stop, listening, before it resumes: past a brush's 0.05–0.2 s
RESUME_WAIT = 0.5
#: rad; a carry's end on the branch of ``on`` (:meth:`Motions.carry`) stands within this of it in every joint (turns
#: aside): goals millimetres apart on one branch are milliradians apart, and two branches differ by a radian or more
BRANCH_TOL = 0.5


def off_branch(q: np.ndarray, on: np.ndarray | None) -> str | None:
    """Why ``q`` is not on the IK branch of ``on`` (``None``: it is, or no branch is asked for)."""
    if on is None:
        return None
    d = np.abs(np.remainder(np.asarray(q) - on + np.pi, 2 * np.pi) - np.pi)
    j = int(np.argmax(d))
    return None if d[j] < BRANCH_TOL else f"joint {j} {d[j]:.2f} rad from the branch the next lines were checked on"


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(2**31))


class Motions:
    """The motion primitives (module docstring); mixed into :class:`~executive.execution.episode.Episode`."""

    def reach(self, X_goal: np.ndarray) -> Outcome:
        """Is there a joint solution for ``X_goal`` (kinematics and joint limits; obstacles are the planner's)?"""
        t0 = time.perf_counter()
        out, _ = solve_ik(self.kin, X_goal, self.q_hold, cfg=self.task.planning.ik, seed=_seed(self.streams.ik))
        self.plan_time += time.perf_counter() - t0
        return out

    def move(self, X_goal: np.ndarray, *, check: CycleCheck | None = None) -> Outcome:
        """To a goal pose through free space: an upright :meth:`carry` with the vessel in hand, else a :meth:`transit`."""
        return self.carry(X_goal, check=check) if self.vessel_in_hand else self.transit(X_goal, check=check)

    def transit(self, X_goal: np.ndarray | None = None, *, q_goal: np.ndarray | None = None,
                check: CycleCheck | None = None) -> Outcome:
        """Move to a goal pose (or joint goal) through free space: IK → RRT* → Ruckig → track (:meth:`resuming`)."""
        return self.resuming(lambda: self._transit(X_goal, q_goal, check))

    def _transit(self, X_goal: np.ndarray | None, q_goal: np.ndarray | None, check: CycleCheck | None) -> Outcome:
        q0 = self.q_hold.copy()
        checker = self.checker()
        t0 = time.perf_counter()
        if q_goal is None:
            out, q_goal = solve_ik(self.kin, X_goal, q0, checker=checker, cfg=self.task.planning.ik,
                                   seed=_seed(self.streams.ik))
            if not out.success:
                self.plan_time += time.perf_counter() - t0
                return out
        planning = self.task.planning
        for attempt in range(PLANS):
            if attempt:  # the last path's chords met the padded model between its checked states: check them finer
                planning = planning.model_copy(update={"max_point_step": planning.max_point_step / RETRY_REFINE})
            planner = Planner(checker, planning, seed=_seed(self.streams.planner))
            out, path = planner.plan(q0, q_goal)
            if not out.success:
                self.plan_time += time.perf_counter() - t0
                return out
            out_s, traj = smooth(path, self.task.smoothing, checker=checker, dt=self.dt)
            if not out_s.success and self.task.smoothing.blend:
                # blending left the validated chords somewhere: stop at every waypoint instead
                out_s, traj = smooth(path, self.task.smoothing.model_copy(update={"blend": False}), checker=checker,
                                     dt=self.dt)
            if out_s.success:
                break
            # the planner checks states a few millimetres apart, the timed samples are denser: a sample it never saw
            # touched the padded model; another path, from another seed and with the edges checked RETRY_REFINE times
            # finer (the straight edge start → goal, tried first, does not depend on the seed: it would come back)
        self.plan_time += time.perf_counter() - t0
        if not out_s.success:
            return out_s
        return self.execute(traj, check=check, planned=checker)

    def line(self, X_goal: np.ndarray, *, allowed: tuple[tuple[str, str], ...] = (), check: CycleCheck | None = None,
             speed: float | None = None, collision_check: bool = True, expect: Expected = ()) -> Outcome:
        """Move the TCP along a straight line to ``X_goal`` (orientation by slerp).

        A held vessel standing on its support at the start (the lift off the station floor or
        out of the socket) may leave that contact: the pairs of the held vessel the planner's
        model finds in contact at the start are allowed, and the monitors expect the vessel on
        what it physically stands on at the start; every other pair is checked. ``expect`` adds contacts the motion may
        make (the held vessel on its support at the end of a set-down). A free line resumes after a
        contact that went away (:meth:`resuming`).
        """
        return self.resuming(lambda: self._line(X_goal, allowed, check, speed, collision_check, expect))

    def _line(self, X_goal: np.ndarray, allowed: tuple[tuple[str, str], ...], check: CycleCheck | None,
              speed: float | None, collision_check: bool, expect: Expected) -> Outcome:
        c = self.task.cartesian
        t0 = time.perf_counter()
        checker, resting = None, ()
        if self.vessel_in_hand:  # what the held vessel stands on at the start (a lift leaves it)
            resting = tuple(p for p in self.checker(allowed=allowed).colliding_pairs(self.q_hold) if "held" in p)
        if collision_check:
            checker = self.checker(allowed=allowed + resting)
        out, path = cartesian_path(self.kin, self.q_hold, X_goal, checker=checker, cfg=self.task.planning.ik)
        if not out.success:
            self.plan_time += time.perf_counter() - t0
            return out
        out, traj = line_trajectory(self.kin, path, X_goal, speed=speed or c.speed, acceleration=c.acceleration,
                                    jerk=c.jerk, dt=self.dt, settle=c.settle)
        self.plan_time += time.perf_counter() - t0
        if traj is None:
            return out
        return self.execute(traj, check=check, expect=allowed + expect + self.judge.resting_contacts(self.vessel_in_hand),
                            planned=checker)

    def back_off(self, X_goal: np.ndarray) -> Outcome:
        """A straight line out of wherever a failed attempt left the arm.

        Collision-checked like any line, except for the pairs the planner's model finds in
        contact at the start (fingers on the handle, around the vessel, against the glass):
        the back-off may leave the contacts it starts in, never make a new one. The judges expect
        the contacts the robot is really in at the start while it leaves them.
        """
        touching = tuple(self.checker().colliding_pairs(self.q_hold))
        return self.line(X_goal, allowed=touching, expect=self.judge.contacts_now(self.vessel_in_hand))

    def carry(self, X_goal: np.ndarray, *, check: CycleCheck | None = None, then: np.ndarray | None = None,
              on: np.ndarray | None = None) -> Outcome:
        """Move the held, open vessel to ``X_goal`` keeping it upright all the way.

        ``then``: the goal of the straight line that starts where the carry ends (the insertion into
        the station). A pose has several joint solutions (shoulder, elbow, wrist branches) and the
        line that follows is clear from some only: a way of carrying is taken only if that line is
        clear from the configuration it ends in (:meth:`_line_clear`); the upright RRT* is aimed at a
        branch the line is clear from (:func:`~executive.motion.ik.line_starts`). ``on``: a
        configuration (rad, (6,)) on the branch the motions after the carry were checked from (the
        place's lowering and retreat): a way of carrying is taken only if it ends on that branch
        (:data:`BRANCH_TOL`), and the upright RRT* is aimed at it.

        A plain joint-space RRT* path turns the wrist between its ends, and the tool's
        orientation with it: with an open beaker of liquid that is a spill. So a carry is first
        tried as straight TCP lines at the goal's (upright) orientation — directly, or over a
        raised midpoint — and when both are blocked, planned by RRT* inside the arm's upright
        slice of the joint space (:mod:`executive.motion.carry`: every edge keeps the vessel
        upright, yaw free), timed chord by chord. It resumes after a contact that went away
        (:meth:`resuming`).
        """
        return self.resuming(lambda: self._carry(X_goal, check, then, on))

    def _carry(self, X_goal: np.ndarray, check: CycleCheck | None, then: np.ndarray | None = None,
               on: np.ndarray | None = None) -> Outcome:
        c = self.task.cartesian
        out = self._carry_lines([X_goal], check, then, on)
        if out is not None:
            return out
        p0 = self.kin.fk(self.q_hold)[0]
        X_up0, X_up1 = X_goal.copy(), X_goal.copy()
        z = max(p0[2], X_goal[2, 3]) + c.carry_clearance
        X_up0[:3, 3] = (p0[0], p0[1], z)
        X_up1[2, 3] = z
        out = self._carry_lines([X_up0, X_up1, X_goal], check, then, on)
        if out is not None:
            return out
        lines = self._carry_failure
        t0 = time.perf_counter()
        planner = UprightPlanner(self.checker(), self.kin, planning=self.task.planning, smoothing=self.task.smoothing,
                                 cartesian=c, seed=_seed(self.streams.planner))
        out, traj = planner.plan(self.q_hold, X_goal, q_hint=on, dt=self.dt)
        if traj is not None and (why := off_branch(traj.q[-1], on)) is not None:
            out, traj = Outcome.fail(Reason.NO_PLAN, f"upright carry ends off the branch asked for: {why}"), None
        if traj is not None and then is not None and (why := self._line_clear(traj.q[-1], then)) is not None:
            # the slice's goal nearest the start is on a branch the next line is blocked from: aim at one it is clear from
            first = f"upright carry ends on a branch the next line is blocked from ({why})"
            out, traj = Outcome.fail(Reason.IN_COLLISION, first), None
            starts = line_starts(self.kin, X_goal, then, near=self.q_hold, checker=self.checker(),
                                 cfg=self.task.planning.ik, seed=_seed(self.streams.ik))
            for q_hint in starts:
                out, traj = planner.plan(self.q_hold, X_goal, q_hint=q_hint, dt=self.dt)
                if traj is not None and (why := self._line_clear(traj.q[-1], then)) is None:
                    break
                out, traj = (Outcome.fail(Reason.IN_COLLISION, f"{first}; hinted: {why}") if traj is not None
                             else out), None
        self.plan_time += time.perf_counter() - t0
        if traj is None:
            return Outcome.fail(out.reason, f"straight carry: {lines.detail}; upright RRT*: {out.detail}", **out.metrics)
        done = self.execute(traj, check=check, planned=planner.checker)
        if done.success:
            kept = _clearance(done)
            done = self.hold(c.settle, check=check)
            return Outcome.ok(out.detail, **{**out.metrics, **kept}) if done.success else done
        return done

    def resuming(self, move: Callable[[], Outcome]) -> Outcome:
        """Run ``move``; after the robot's own stop on a contact that then goes away, run it again from where the
        arm stands (at most :data:`RESUMES` times), as a cobot resumes after a protective stop.

        The robot waits :data:`RESUME_WAIT` at the stop and listens (:meth:`~executive.execution.episode.Episode.feel`):
        a contact that still presses (the F/T's change above half its stop threshold, or a joint's torque
        change above its own, which allows for the joints' friction sticking at rest) is something standing
        there, and the stop stands. A contact the judges
        saw (the robot touched the world) has ended the step already; what the robot could only feel — a
        person's brush against the arm — is gone once the wait is over, and the motion is planned anew.
        """
        out = move()
        stops: list[str] = []
        while (out.reason is Reason.COLLISION and "sensed_by" in out.metrics and "contact_a" not in out.metrics
               and len(stops) < RESUMES):
            listened, wrench, _, held = self.feel(RESUME_WAIT, monitored=True)
            if not listened.success:  # the judges' verdict while the arm stood (what the push did to the cell)
                return listened
            thr = self.contact.detector.thresholds
            if (wrench is not None and float(np.linalg.norm(wrench[:3])) > 0.5 * FT_THRESHOLD) or bool(
                    np.any(np.abs(held) > thr)):
                return out
            stops.append(out.detail.removeprefix("the robot "))
            out = move()
        if stops and out.success:
            return Outcome.ok(f"{out.detail}; resumed after {len(stops)} stop(s) on a contact that went away "
                              f"({'; '.join(stops)})".lstrip("; "), **{**out.metrics, "resumed": len(stops)})
        return out

    def _line_clear(self, q: np.ndarray, X_next: np.ndarray) -> str | None:
        """Why the straight line to ``X_next`` is blocked from the configuration ``q`` (``None``: it is clear), in
        the model the line will be checked in (the cell as it is now, the held vessel's)."""
        out, _ = cartesian_path(self.kin, q, X_next, checker=self.checker(), cfg=self.task.planning.ik)
        return None if out.success else out.detail

    def _carry_lines(self, goals: list[np.ndarray], check: CycleCheck | None, then: np.ndarray | None = None,
                     on: np.ndarray | None = None) -> Outcome | None:
        """Validate every line first (nothing moves unless all are feasible), then run them; with ``then``,
        also the line that follows from where they end; with ``on``, that they end on its branch."""
        c = self.task.cartesian
        t0 = time.perf_counter()
        checker = self.checker()
        q, trajs = self.q_hold, []
        for X in goals:
            out, path = cartesian_path(self.kin, q, X, checker=checker, cfg=self.task.planning.ik)
            if not out.success:
                self.plan_time += time.perf_counter() - t0
                self._carry_failure = out
                return None
            out, traj = line_trajectory(self.kin, path, X, speed=c.carry_speed, acceleration=c.carry_acceleration,
                                        jerk=c.carry_jerk, dt=self.dt, settle=0.0)
            if traj is None:  # e.g. too near a singularity to time within the joints' speeds: the next way is tried
                self.plan_time += time.perf_counter() - t0
                self._carry_failure = out
                return None
            trajs.append(traj)
            q = path[-1]
        if then is not None and (why := self._line_clear(q, then)) is not None:
            self.plan_time += time.perf_counter() - t0
            self._carry_failure = Outcome.fail(Reason.IN_COLLISION, f"the next line from where they end: {why}")
            return None
        if (why := off_branch(q, on)) is not None:
            self.plan_time += time.perf_counter() - t0
            self._carry_failure = Outcome.fail(Reason.NO_PLAN, f"the lines end off the branch asked for: {why}")
            return None
        self.plan_time += time.perf_counter() - t0
        worst: dict[str, Any] = {}
        for traj in trajs:
            out = self.execute(traj, check=check, planned=checker)
            if not out.success:
                return out
            if out.metrics["clearance_shortfall_mm"] >= worst.get("clearance_shortfall_mm", 0.0):
                worst = _clearance(out)
        out = self.hold(c.settle, check=check)
        return Outcome.ok(out.detail, **{**out.metrics, **worst}) if out.success else out

    def hold(self, seconds: float, *, check: CycleCheck | None = None, until: Callable[[], bool] | None = None,
             monitored: bool = True, expect: Expected = (), sense: bool = True) -> Outcome:
        """Stay at the last reference for ``seconds`` (or until ``until`` holds)."""
        return self.execute(Trajectory.hold(self.q_hold, seconds, self.dt), check=check, until=until,
                            monitored=monitored, expect=expect, sense=sense)

    def gripper(self, opening: float, *, expect: Expected, check: CycleCheck | None = None,
                timeout: float = 1.5) -> Outcome:
        """Command the fingers (m per finger; 0 closes with the grip force) and wait until they stop
        (the gripper's position register has not changed for 50 ms). ``expect``: what the fingers may
        touch meanwhile (the object they close on, what they let go of), link by link."""
        g = self.robot.gripper
        g.command(opening)
        hist: list[float] = []

        def stopped() -> bool:
            hist.append(g.position())
            return len(hist) > 60 and abs(hist[-1] - hist[-50]) < 5e-5

        out = self.hold(timeout, check=check, until=stopped, expect=expect)
        if not out.success:
            return out
        return self.hold(0.15, check=check, expect=expect)  # let the squeeze (or the release) settle

    def execute(self, traj: Trajectory, *, check: CycleCheck | None = None, until: Callable[[], bool] | None = None,
                monitored: bool = True, expect: Expected = (), sense: bool = True,
                planned: CollisionChecker | None = None) -> Outcome:
        """Track a sampled joint trajectory on the one control loop; every cycle runs the monitors and ``check``.

        ``planned``: the padded model the trajectory was planned in; afterwards the configurations the arm
        really passed through are checked against it (:func:`_shortfall`), and the outcome's metrics say
        how far execution went into the padding (``clearance_shortfall_mm``, 0 when the padding covered it).

        ``expect`` names the contacts this motion may make (besides the pads on a held vessel);
        any other contact of the robot or the held vessel is a ``collision`` (the judges'). A motion
        that expects no contact at all is a free motion: the robot's own contact stop is armed
        (:class:`~executive.execution.contact.ContactSense`). ``monitored=False`` still samples and
        logs the vessel but lets no limit end the motion: the hold after an abort, which must go on
        whatever tripped. ``sense=False`` leaves the robot's contact stop off (it is listening to a
        contact it already stopped on).
        """
        log, loop = self.log, self.loop
        log.reserve(len(traj))  # before binding the arrays below: reserving may reallocate them
        first = log.row + 1  # this motion's first row in the block just reserved
        sample, limits, frame = self.judging(expect)
        stopped = self.robot_stopped
        ctrl = self.controller
        holding, deadline = self.vessel_in_hand, self.step_deadline
        axes, accs, glass, grip = log.vessel_axis, log.vessel_acc, log.glass_force, log.grip_force
        contact = self.contact
        if sense and monitored and not expect and until is None:
            contact.arm(*self.robot.encoders())
        else:
            contact.disarm()
        felt = contact.update if contact.armed else None
        applied = self.robot.joint_torques
        robot_stop = [False]

        def cycle(q: np.ndarray, q_ref: np.ndarray) -> Outcome | None:
            if frame is not None:
                frame()
            s = sample()
            i = log.row  # the row the loop just recorded
            axes[i], accs[i], glass[i], grip[i] = s.axis, s.acceleration, s.glass_force, s.grip_force
            trip = limits(s, q, q_ref, ctrl.clipped, holding) if monitored else None
            if trip is None and felt is not None:
                qm, qdm = loop.measured
                trip = felt(s.t, qm, qdm, applied(), loop.qdd_ref)
                if trip is not None:  # the robot stopped itself: on the contact the judges saw, if they saw one
                    trip, robot_stop[0] = stopped(trip), True
            if trip is None and check is not None:
                trip = check(self, s)
            if trip is None and s.t > deadline:
                trip = Outcome.fail(Reason.TIMEOUT, f"step {self.step_name} exceeded its time limit at t = {s.t:.2f} s")
            return trip

        ended = loop.run(traj, check=cycle, until=until)
        self.q_hold = ended.q_hold
        if planned is not None:
            ended = dataclasses.replace(ended, outcome=_shortfall(ended.outcome, planned, log.q[first:log.row + 1]))
        if not robot_stop[0]:
            return ended.outcome
        # the robot's own stop is a controlled one: it brakes along its path from the reference it was at
        k = ended.cycles - 1
        brake = Trajectory.brake(traj.q[k], traj.qd[k], STOP_TIME, self.dt)
        log.reserve(len(brake))
        axes, accs, glass, grip = log.vessel_axis, log.vessel_acc, log.glass_force, log.grip_force

        def braking(q: np.ndarray, q_ref: np.ndarray) -> Outcome | None:
            s = sample()
            i = log.row
            axes[i], accs[i], glass[i], grip[i] = s.axis, s.acceleration, s.glass_force, s.grip_force
            return limits(s, q, q_ref, ctrl.clipped, holding)

        stop = loop.run(brake, check=braking)
        self.q_hold = stop.q_hold
        out = ended.outcome
        if stop.outcome.success or stop.outcome.detail.startswith(out.detail):
            return out
        judged = stop.outcome  # what the world suffered while the arm braked is the step's verdict
        return Outcome.fail(judged.reason, f"{judged.detail}, braking after {out.detail.removeprefix('the robot ')}",
                            **{**out.metrics, **judged.metrics})


def _shortfall(out: Outcome, planned: CollisionChecker, q_rows: np.ndarray) -> Outcome:
    """``out`` with how far the executed configurations ``q_rows`` (the log's, every :data:`CLEARANCE_EVERY`-th)
    went into the padded model they were planned in: the clearance the plan promised and execution did not keep.

    The log holds the true joint angles, so this is a report on what tracking left, for the metrics only: no
    decision reads it (the robot's own encoders differ from them by their noise)."""
    depth, pair = 0.0, ""
    for q in q_rows[::CLEARANCE_EVERY]:
        d, p = planned.penetration(q)
        if d > depth:
            depth, pair = d, p
    extra = {"clearance_shortfall_mm": depth * 1e3, "clearance_padding_mm": planned.padding * 1e3}
    if pair:
        extra["clearance_shortfall_pair"] = pair
    if planned.cell_margin > 0:  # planned before a look after a drive (Episode.cell_margin)
        extra["clearance_cell_margin_mm"] = planned.cell_margin * 1e3
    return dataclasses.replace(out, metrics={**out.metrics, **extra})


def _clearance(out: Outcome) -> dict[str, Any]:
    """The executed-clearance metrics of a motion's outcome (:func:`_shortfall`), to carry past a settling hold."""
    return {k: v for k, v in out.metrics.items() if k.startswith("clearance_")}
