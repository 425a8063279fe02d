"""One run of a task: the simulated cell, the chosen controller, and the primitives steps use.

An :class:`Episode` is the context the state machine's leaves receive. It owns the world,
the plant mismatch, the controller and its model, the safety monitor and the one control
loop (:class:`~executive.control.loop.ControlLoop`) with its log, and offers the motions a
step is built from — each returns an :class:`~executive.outcome.Outcome`, never raises for
an expected failure:

* :meth:`transit` — IK for a goal pose → RRT* in the joint space → Ruckig → track;
* :meth:`line` — a straight TCP line (approach, retreat, lift, lower) → track;
* :meth:`carry` — the held, open vessel along upright straight lines → track;
* :meth:`gripper` — close on / open from an object while the arm holds still;
* :meth:`hold` — stay at the last reference.

Every control cycle of every motion runs the safety monitors (and the motion's own check,
such as the handle force while the sash is lifted); a trip ends the motion with its reason.

Randomness: one seed, from which independent streams are spawned
(:class:`Streams`, ``numpy.random.SeedSequence.spawn``), one per consumer — IK restarts,
the planner, the encoders' noise — so that changing a planning setting never changes the
noise sequence, and each consumer stays reproducible on its own.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from executive.evaluation.vessel import slosh_frequency
from executive.control import from_spec
from executive.control.base import Controller
from executive.control.loop import ControlLoop, Log
from executive.motion import CollisionChecker, Planner, cartesian_path, smooth, solve_ik
from executive.motion.carry import UprightPlanner
from executive.motion.collision import Attached, LearnedBox
from executive.motion.grasps import Grasps
from executive.motion.linear import line_trajectory
from executive.motion.poses import GraspGeometry
from executive.motion.trajectory import Trajectory
from executive.outcome import Outcome, Reason
from executive.robot import FINGER_LINKS
from executive.execution.monitors import Expected, Sample, SafetyMonitor
from executive.sim.ft import WristFTSensor
from executive.sim.model import ArmModel
from executive.sim.plant import Plant
from executive.sim.scene import SceneLayout, build_scene
from executive.sim.world import World
from executive.task.spec import TaskSpec

__all__ = ["Episode", "CycleCheck", "Streams"]

#: A motion's own per-cycle check: given the monitor's sample, an outcome ends the motion.
CycleCheck = Callable[["Episode", Sample], Outcome | None]
CHECKERS_KEPT = 6  #: collision models of recent cell states the episode keeps (≈ 4 MB each)
LEARN_RADIUS = 0.25  #: m; how far around an unplanned contact the touched object is taken in: a wrist camera
#: turned to the contact sees about this far at 0.3 m
LEARN_PADDING = 0.01  #: m; added around what a contact revealed, on top of the planner's own padding
#: Opening or closing, with the arm still, the fingers touch what they grip or release (the handle, the
#: vessel) and a vessel in them touches what it stands on: expected.
_FINGERS_ON_ANYTHING: Expected = (*((f, "") for f in FINGER_LINKS), ("held", ""))


@dataclass(frozen=True, slots=True)
class Streams:
    """Independent random streams spawned from one seed, one per consumer.

    Attributes:
        ik: IK restart seeds. planner: OMPL seeds, one per plan. noise: the encoders' noise.
        ft: the wrist force/torque sensor's noise, bias and drift. camera: the wrist camera's error.
    """

    ik: np.random.Generator
    planner: np.random.Generator
    noise: np.random.Generator
    ft: np.random.Generator
    camera: np.random.Generator

    @classmethod
    def from_seed(cls, seed: int) -> "Streams":
        children = np.random.SeedSequence(seed).spawn(5)  # a child's stream depends only on (seed, its index)
        return cls(*(np.random.default_rng(c) for c in children))


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(2**31))


class Episode:
    """The context of one task run.

    Args:
        task: the validated task; its controller section says which law runs (see
            :meth:`~executive.task.spec.TaskSpec.with_controller`).
        gui: open PyBullet's GUI.
        connect_direct: keep DIRECT even with ``gui`` (tests of the GUI code path).
    """

    def __init__(self, task: TaskSpec, *, gui: bool = False, connect_direct: bool = False) -> None:
        self.task = task
        self.streams = Streams.from_seed(task.seed)
        self.layout: SceneLayout = build_scene(task.scene)
        self.world = World(self.layout, task.sim, gui=gui, connect_direct=connect_direct)
        self.plant = Plant(task.plant, self.world, rng=self.streams.noise)
        base = self.layout.bodies["robot"]
        self.arm = ArmModel(base_xyz=base.xyz, base_yaw=base.yaw)  #: the controller's model (payload belief)
        self.kin = ArmModel(base_xyz=base.xyz, base_yaw=base.yaw)  #: kinematics for IK and metrics (never a payload)
        self.controller_spec = task.controller
        self.controller: Controller = from_spec(task.controller, self.arm)
        self.geometry = GraspGeometry(self.layout)
        v = task.scene.vessel
        self.monitor = SafetyMonitor(task.safety, self.world, task.sim.gravity,
                                     slosh_hz=slosh_frequency(v.radius - v.wall_thickness, v.fill_height, task.sim.gravity))
        tool_mass, tool_com = self.world.tool_mass_and_com()  # the gripper beyond the sensor, from its description
        self.ft = WristFTSensor(self.world, rng=self.streams.ft, tool_mass=tool_mass, tool_com=tool_com)
        self.log = Log()
        self.loop = ControlLoop(self.plant, self.controller, self.log)
        self.q_hold = np.array(task.scene.robot.home, dtype=float)
        self.vessel_in_hand = False
        self.plan_time = 0.0  #: planning wall time accumulated by the current step (s)
        self.step_deadline = math.inf  #: simulated time the current step must end by (s)
        self.step_name = ""
        self.substate_name = ""  #: the sub-state running now (set by the runner as it enters one)
        self.peak_handle_force = 0.0  #: largest hand force on the sash handle in the current step (N)
        #: called as ``frame(episode)`` every ``frame_every`` control cycles (a video recorder), or None
        self.frame: Callable[["Episode"], None] | None = None
        self.frame_every = 100
        self.learned: list[LearnedBox] = []  #: obstacles unplanned contacts revealed (the planner avoids them)
        self._in_hand: np.ndarray | None = None  # the camera's last look at the vessel in the fingers
        self.grasps: Grasps | None = None  #: the run's chosen grasps (made by the first grasp sub-state)
        self._checkers: dict[tuple, CollisionChecker] = {}
        self._carry_failure = Outcome.fail(Reason.NO_PLAN, "no upright carry path")
        self.controller.reset()

    def close(self) -> None:
        self.world.close()

    @property
    def dt(self) -> float:
        return self.world.dt

    # ------------------------------------------------------------------ collision models
    def checker(self, *, allowed: tuple[tuple[str, str], ...] = ()) -> CollisionChecker:
        """The planner's collision model of the cell as it is now (sash, vessel, what is held)."""
        opening = round(self.world.sash_state()[0], 3)
        if self.vessel_in_hand:
            vessel, attached = None, self._attached()
        else:
            vessel, attached = tuple(np.round(self.world.body_pose("vessel")[0], 3)), None
        fingers = round(float(self.world.finger_state()[0][0]), 3)
        key = (opening, vessel, attached is not None, allowed, fingers, len(self.learned))
        if key in self._checkers:
            self._checkers[key] = self._checkers.pop(key)  # most recently used last
        else:
            while len(self._checkers) >= CHECKERS_KEPT:  # ≈ 4 MB each; the task moves on from old states
                self._checkers.pop(next(iter(self._checkers)))
            self._checkers[key] = CollisionChecker(
                self.layout, sash_opening=opening, vessel_W=None if vessel is None else np.array(vessel),
                attached=attached, finger_opening=fingers, padding=self.task.planning.padding, allowed=allowed,
                learned=tuple(self.learned))
        return self._checkers[key]

    def learn(self, failure: Outcome) -> LearnedBox | None:
        """After an unplanned contact, add the region it revealed to the planner's model.

        The region is the touched object's extent within ``LEARN_RADIUS`` of the contact point
        — what a wrist camera turned to the contact would see — padded by ``LEARN_PADDING``.
        The next plans (a retry) go around it. Other failures teach nothing (returns None).
        """
        m = failure.metrics
        if failure.reason is not Reason.COLLISION or "contact_b" not in m or m["contact_b"] in ("held", "vessel"):
            return None
        lo, hi = self.world.aabb(m["contact_b"])
        p = np.asarray(m["contact_point"], float)
        lo = np.maximum(lo, p - LEARN_RADIUS) - LEARN_PADDING
        hi = np.minimum(hi, p + LEARN_RADIUS) + LEARN_PADDING
        box = LearnedBox(tuple(0.5 * (lo + hi)), tuple(0.5 * (hi - lo)))
        self.learned.append(box)
        return box

    def in_hand(self) -> np.ndarray:
        """Where the held vessel's bottom centre sits in the TCP frame (m, (3,)), as the wrist camera sees it.

        Looked at once per grasp (and again before a retry, :meth:`look_again`), with the camera's
        error (``plant.in_hand_error`` per axis, from its own stream): the fingers centre the
        vessel across the pads but not along them, so every placement is aimed by this.
        """
        if self._in_hand is None:
            p_t, R_t = self.world.tcp_pose()
            r = R_t.T @ (self.world.body_pose("vessel")[0] - p_t)
            self._in_hand = r + self.streams.camera.normal(0.0, self.task.plant.in_hand_error, 3)
        return self._in_hand

    def look_again(self) -> None:
        """Forget the camera's look at the held vessel (a new grasp, or a retry): the next use measures anew."""
        self._in_hand = None

    def _attached(self) -> Attached:
        """The held vessel as the planner sees it: where the camera saw it in the fingers."""
        X = np.eye(4)
        X[:3, :3] = self.geometry.R_vessel.T  # upright in the nominal grasp orientation
        X[:3, 3] = np.round(self.in_hand(), 3)  # to the millimetre: nearby looks share a collision model
        v = self.task.scene.vessel
        return Attached(v.radius, v.height, X)

    # ------------------------------------------------------------------ motions
    def reach(self, X_goal: np.ndarray) -> Outcome:
        """Is there a joint solution for ``X_goal`` (kinematics and joint limits; obstacles are the planner's)?"""
        t0 = time.perf_counter()
        out, _ = solve_ik(self.kin, X_goal, self.q_hold, cfg=self.task.planning.ik, seed=_seed(self.streams.ik))
        self.plan_time += time.perf_counter() - t0
        return out

    def transit(self, X_goal: np.ndarray | None = None, *, q_goal: np.ndarray | None = None,
                check: CycleCheck | None = None) -> Outcome:
        """Move to a goal pose (or joint goal) through free space: IK → RRT* → Ruckig → track."""
        q0 = self.q_hold.copy()
        checker = self.checker()
        t0 = time.perf_counter()
        if q_goal is None:
            out, q_goal = solve_ik(self.kin, X_goal, q0, checker=checker, cfg=self.task.planning.ik,
                                   seed=_seed(self.streams.ik))
            if not out.success:
                self.plan_time += time.perf_counter() - t0
                return out
        planner = Planner(checker, self.task.planning, seed=_seed(self.streams.planner))
        out, path = planner.plan(q0, q_goal)
        if not out.success:
            self.plan_time += time.perf_counter() - t0
            return out
        out_s, traj = smooth(path, self.task.smoothing, checker=checker, dt=self.dt)
        if not out_s.success and self.task.smoothing.blend:
            # blending left the validated chords somewhere: stop at every waypoint instead
            out_s, traj = smooth(path, self.task.smoothing.model_copy(update={"blend": False}), checker=checker, dt=self.dt)
        self.plan_time += time.perf_counter() - t0
        if not out_s.success:
            return out_s
        return self.execute(traj, check=check)

    def line(self, X_goal: np.ndarray, *, allowed: tuple[tuple[str, str], ...] = (), check: CycleCheck | None = None,
             speed: float | None = None, collision_check: bool = True, expect: Expected = ()) -> Outcome:
        """Move the TCP along a straight line to ``X_goal`` (orientation by slerp).

        A held vessel standing on its support at the start (the lift off the station floor or
        out of the socket) may leave that contact: the pairs of the held vessel the planner's
        model finds in contact at the start are allowed, and the monitors expect the vessel on
        what it physically stands on at the start; every other pair is checked. ``expect`` adds contacts the motion may
        make (the held vessel on its support at the end of a set-down).
        """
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
        return self.execute(traj, check=check, expect=allowed + expect + self._resting_contacts())

    def _resting_contacts(self) -> Expected:
        """What the held vessel stands on now, in the world (``("held", body)`` pairs): a motion may leave it."""
        return tuple(pair for pair in self._contacts_now() if pair[0] == "held")

    def _contacts_now(self) -> Expected:
        """Every contact the robot and the held vessel are in now, in the world, as expected pairs."""
        out = set()
        held, q = self.vessel_in_hand, self.world.qualified
        for ua, la, ub, lb, _, _ in self.world.touching_ids():
            a, b = q(ua, la), q(ub, lb)
            for mine, other in ((a, b), (b, a)):
                if mine.startswith("robot.") and not other.startswith("robot."):
                    out.add((mine[6:], "held" if held and other == "vessel.vessel" else other.split(".")[0]))
                elif held and mine == "vessel.vessel" and not other.startswith("robot."):
                    out.add(("held", other.split(".")[0]))
        return tuple(sorted(out))

    def back_off(self, X_goal: np.ndarray) -> Outcome:
        """A straight line out of wherever a failed attempt left the arm.

        Collision-checked like any line, except for the pairs the planner's model finds in
        contact at the start (fingers on the handle, around the vessel, against the glass):
        the back-off may leave the contacts it starts in, never make a new one. Physically the
        contacts the robot is in at the start (read from the world) are expected while it leaves them.
        """
        touching = tuple(self.checker().colliding_pairs(self.q_hold))
        return self.line(X_goal, allowed=touching, expect=self._contacts_now())

    def carry(self, X_goal: np.ndarray, *, check: CycleCheck | None = None) -> Outcome:
        """Move the held, open vessel to ``X_goal`` keeping it upright all the way.

        A plain joint-space RRT* path turns the wrist between its ends, and the tool's
        orientation with it: with an open beaker of liquid that is a spill. So a carry is first
        tried as straight TCP lines at the goal's (upright) orientation — directly, or over a
        raised midpoint — and when both are blocked, planned by RRT* inside the arm's upright
        slice of the joint space (:mod:`executive.motion.carry`: every edge keeps the vessel
        upright, yaw free), timed chord by chord.
        """
        c = self.task.cartesian
        out = self._carry_lines([X_goal], check)
        if out is not None:
            return out
        p0 = self.kin.fk(self.q_hold)[0]
        X_up0, X_up1 = X_goal.copy(), X_goal.copy()
        z = max(p0[2], X_goal[2, 3]) + c.carry_clearance
        X_up0[:3, 3] = (p0[0], p0[1], z)
        X_up1[2, 3] = z
        out = self._carry_lines([X_up0, X_up1, X_goal], check)
        if out is not None:
            return out
        lines = self._carry_failure
        t0 = time.perf_counter()
        planner = UprightPlanner(self.checker(), self.kin, planning=self.task.planning, smoothing=self.task.smoothing,
                                 cartesian=c, seed=_seed(self.streams.planner))
        out, traj = planner.plan(self.q_hold, X_goal, dt=self.dt)
        self.plan_time += time.perf_counter() - t0
        if traj is None:
            return Outcome.fail(out.reason, f"straight carry: {lines.detail}; upright RRT*: {out.detail}", **out.metrics)
        done = self.execute(traj, check=check)
        if done.success:
            done = self.hold(c.settle, check=check)
        return Outcome.ok(out.detail, **out.metrics) if done.success else done

    def _carry_lines(self, goals: list[np.ndarray], check: CycleCheck | None) -> Outcome | None:
        """Validate every line first (nothing moves unless all are feasible), then run them."""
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
            if traj is None:
                self.plan_time += time.perf_counter() - t0
                return out
            trajs.append(traj)
            q = path[-1]
        self.plan_time += time.perf_counter() - t0
        for traj in trajs:
            out = self.execute(traj, check=check)
            if not out.success:
                return out
        return self.hold(c.settle, check=check)

    def hold(self, seconds: float, *, check: CycleCheck | None = None,
             until: Callable[[], bool] | None = None, monitored: bool = True, expect: Expected = ()) -> Outcome:
        """Stay at the last reference for ``seconds`` (or until ``until`` holds)."""
        return self.execute(Trajectory.hold(self.q_hold, seconds, self.dt), check=check, until=until,
                            monitored=monitored, expect=expect)

    def gripper(self, opening: float, *, check: CycleCheck | None = None, timeout: float = 1.5) -> Outcome:
        """Command the fingers (m per finger; 0 closes with the grip force) and wait until they stop."""
        self.world.set_gripper(opening)
        hist: list[float] = []

        def stopped() -> bool:
            d = float(self.world.finger_state()[0][0])
            hist.append(d)
            return len(hist) > 60 and abs(hist[-1] - hist[-50]) < 5e-5

        out = self.hold(timeout, check=check, until=stopped, expect=_FINGERS_ON_ANYTHING)
        if not out.success:
            return out
        return self.hold(0.15, check=check, expect=_FINGERS_ON_ANYTHING)  # let the squeeze (or the release) settle

    def execute(self, traj: Trajectory, *, check: CycleCheck | None = None,
                until: Callable[[], bool] | None = None, monitored: bool = True, expect: Expected = ()) -> Outcome:
        """Track a sampled joint trajectory on the one control loop; every cycle runs the monitors and ``check``.

        ``expect`` names the contacts this motion may make (besides the pads on a held vessel);
        any other contact of the robot or the held vessel is a ``collision``. ``monitored=False``
        still samples and logs the vessel but lets no limit end the motion: the hold after an
        abort, which must go on whatever tripped.
        """
        world, mon, log = self.world, self.monitor, self.log
        log.reserve(len(traj))  # before binding the arrays below: reserving may reallocate them
        mon.reset_motion()
        mon.expect(expect, holding=self.vessel_in_hand)
        ctrl = self.controller
        sample, limits, holding, deadline = mon.sample, mon.check, self.vessel_in_hand, self.step_deadline
        axes, accs, glass, grip = log.vessel_axis, log.vessel_acc, log.glass_force, log.grip_force
        frame, every = self.frame, self.frame_every

        def cycle(q: np.ndarray, q_ref: np.ndarray) -> Outcome | None:
            if frame is not None and world.steps % every == 0:
                frame(self)
            s = sample()
            i = log.row  # the row the loop just recorded
            axes[i], accs[i], glass[i], grip[i] = s.axis, s.acceleration, s.glass_force, s.grip_force
            trip = limits(s, q, q_ref, ctrl.clipped, holding) if monitored else None
            if trip is None and check is not None:
                trip = check(self, s)
            if trip is None and s.t > deadline:
                trip = Outcome.fail(Reason.TIMEOUT, f"step {self.step_name} exceeded its time limit at t = {s.t:.2f} s")
            return trip

        ended = self.loop.run(traj, check=cycle, until=until)
        self.q_hold = ended.q_hold
        return ended.outcome
