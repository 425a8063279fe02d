"""One run of a task: the simulated cell, the chosen controller, and the primitives steps use.

An :class:`Episode` is the context the state machine's leaves receive. It owns the world,
the plant mismatch, the controller and its model, the safety monitor and the per-cycle log,
and offers the motions a step is built from — each returns an
:class:`~executive.outcome.Outcome`, never raises for an expected failure:

* :meth:`transit` — IK for a goal pose → RRT* in the joint space → Ruckig → track;
* :meth:`line` — a straight TCP line (approach, retreat, lift, lower) → track;
* :meth:`gripper` — close on / open from an object while the arm holds still;
* :meth:`hold` — stay at the last reference.

Every control cycle of every motion runs the safety monitors (and the motion's own check,
such as the handle force while the sash is lifted); a trip ends the motion with its reason.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from executive.control import from_spec
from executive.control.base import Controller
from executive.model import ArmModel
from executive.monitors import Sample, SafetyMonitor
from executive.motion import CollisionChecker, Planner, cartesian_path, smooth, solve_ik
from executive.motion.collision import Attached
from executive.motion.linear import line_trajectory
from executive.motion.smoothing import Trajectory
from executive.outcome import Outcome, Reason
from executive.plant import Plant
from executive.poses import GraspGeometry
from executive.scene import SceneLayout, build_scene
from executive.task import TaskSpec
from executive.world import World

__all__ = ["Episode", "CycleCheck", "Log"]

#: A motion's own per-cycle check: given the monitor's sample, an outcome ends the motion.
CycleCheck = Callable[["Episode", Sample], Outcome | None]


@dataclass
class Log:
    """Per-cycle record of the whole run (lists while running; arrays via :meth:`arrays`)."""

    t: list[float] = field(default_factory=list)
    q: list[np.ndarray] = field(default_factory=list)
    qd: list[np.ndarray] = field(default_factory=list)
    q_ref: list[np.ndarray] = field(default_factory=list)
    qd_ref: list[np.ndarray] = field(default_factory=list)
    tau: list[np.ndarray] = field(default_factory=list)
    vessel_axis: list[np.ndarray] = field(default_factory=list)
    vessel_acc: list[np.ndarray] = field(default_factory=list)
    glass_force: list[float] = field(default_factory=list)
    grip_force: list[float] = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.__dict__.items()}

    def __len__(self) -> int:
        return len(self.t)


class Episode:
    """The context of one task run.

    Args:
        task: the validated task.
        controller_name: overrides the task's controller (the CLI flag).
        gui: open PyBullet's GUI.
        connect_direct: keep DIRECT even with ``gui`` (tests of the GUI code path).
    """

    def __init__(self, task: TaskSpec, *, controller_name: str | None = None, gui: bool = False,
                 connect_direct: bool = False) -> None:
        self.task = task
        self.rng = np.random.default_rng(task.seed)  # the one generator every random draw comes from
        self.layout: SceneLayout = build_scene(task.scene)
        self.world = World(self.layout, task.sim, gui=gui, connect_direct=connect_direct)
        self.plant = Plant(task.plant, self.world, rng=self.rng)
        self.arm = ArmModel(base_xyz=self.layout.bodies["robot"].xyz, base_yaw=self.layout.bodies["robot"].yaw)
        spec = task.controller if controller_name is None else task.controller.model_copy(
            update={"name": controller_name, "gains": {} if controller_name != task.controller.name else task.controller.gains})
        self.controller_spec = spec
        self.controller: Controller = from_spec(spec, self.arm)
        self.kin = ArmModel(base_xyz=self.layout.bodies["robot"].xyz, base_yaw=self.layout.bodies["robot"].yaw)
        self.geometry = GraspGeometry(self.layout)
        self.monitor = SafetyMonitor(task.safety, self.world, task.sim.gravity)
        self.log = Log()
        self.q_hold = np.array(task.scene.robot.home, dtype=float)
        self.vessel_in_hand = False
        self.plan_time = 0.0  #: planning wall time accumulated by the current step (s)
        self.step_deadline = math.inf  #: simulated time the current step must end by (s)
        self.step_name = ""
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
        key = (opening, vessel, attached is not None, allowed, fingers)
        if key not in self._checkers:
            self._checkers[key] = CollisionChecker(
                self.layout, sash_opening=opening, vessel_W=None if vessel is None else np.array(vessel),
                attached=attached, finger_opening=fingers, padding=self.task.planning.padding, allowed=allowed)
        return self._checkers[key]

    def _attached(self) -> Attached:
        """The held vessel as the planner sees it: measured in the TCP frame now."""
        p_t, R_t = self.world.tcp_pose()
        p_v, _ = self.world.body_pose("vessel")
        X = np.eye(4)
        X[:3, :3] = self.geometry.R_vessel.T  # upright in the nominal grasp orientation
        X[:3, 3] = np.round(R_t.T @ (p_v - p_t), 3)  # where the fingers really hold it (mm)
        v = self.task.scene.vessel
        return Attached(v.radius, v.height, X)

    # ------------------------------------------------------------------ motions
    def reach(self, X_goal: np.ndarray) -> Outcome:
        """Is there a joint solution for ``X_goal`` (kinematics and joint limits; obstacles are the planner's)?"""
        t0 = time.perf_counter()
        out, _ = solve_ik(self.kin, X_goal, self.q_hold, cfg=self.task.planning.ik, seed=int(self.rng.integers(2**31)))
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
                                   seed=int(self.rng.integers(2**31)))
            if not out.success:
                self.plan_time += time.perf_counter() - t0
                return out
        planner = Planner(checker, self.task.planning, seed=int(self.rng.integers(2**31)))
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
             speed: float | None = None, collision_check: bool = True) -> Outcome:
        """Move the TCP along a straight line to ``X_goal`` (orientation by slerp)."""
        c = self.task.cartesian
        t0 = time.perf_counter()
        checker = self.checker(allowed=allowed) if collision_check else None
        out, path = cartesian_path(self.kin, self.q_hold, X_goal, checker=checker, cfg=self.task.planning.ik)
        if not out.success:
            self.plan_time += time.perf_counter() - t0
            return out
        traj = line_trajectory(self.kin, path, X_goal, speed=speed or c.speed, acceleration=c.acceleration,
                               jerk=c.jerk, dt=self.dt, settle=c.settle)
        self.plan_time += time.perf_counter() - t0
        return self.execute(traj, check=check)

    def carry(self, X_goal: np.ndarray, *, check: CycleCheck | None = None) -> Outcome:
        """Move the held, open vessel to ``X_goal`` keeping it upright all the way.

        A joint-space RRT* path turns the wrist between its ends, and the tool's orientation
        with it: with an open beaker of liquid that is a spill. So a carry is made of
        straight TCP lines at the goal's (upright) orientation: directly, or over a raised
        midpoint when the direct line collides or leaves the workspace.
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
        return self._carry_failure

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
            trajs.append(line_trajectory(self.kin, path, X, speed=c.carry_speed, acceleration=c.carry_acceleration,
                                         jerk=c.carry_jerk, dt=self.dt, settle=0.0))
            q = path[-1]
        self.plan_time += time.perf_counter() - t0
        for traj in trajs:
            out = self.execute(traj, check=check)
            if not out.success:
                return out
        return self.hold(c.settle, check=check)

    def hold(self, seconds: float, *, check: CycleCheck | None = None,
             until: Callable[["Episode"], bool] | None = None, monitored: bool = True) -> Outcome:
        """Stay at the last reference for ``seconds`` (or until ``until`` holds)."""
        n = max(1, int(round(seconds / self.dt)))
        q = np.tile(self.q_hold, (n, 1))
        z = np.zeros((n, 6))
        return self.execute(Trajectory(np.arange(n) * self.dt, q, z, z.copy(), z.copy()), check=check, until=until,
                            monitored=monitored)

    def gripper(self, opening: float, *, check: CycleCheck | None = None, timeout: float = 1.5) -> Outcome:
        """Command the fingers (m per finger; 0 closes with the grip force) and wait until they stop."""
        self.world.set_gripper(opening)
        hist: list[float] = []

        def stopped(ep: "Episode") -> bool:
            d = float(ep.world.finger_state()[0][0])
            hist.append(d)
            return len(hist) > 60 and abs(hist[-1] - hist[-50]) < 5e-5

        out = self.hold(timeout, check=check, until=stopped)
        if not out.success:
            return out
        return self.hold(0.15, check=check)  # let the squeeze (or the release) settle

    def execute(self, traj: Trajectory, *, check: CycleCheck | None = None,
                until: Callable[["Episode"], bool] | None = None, monitored: bool = True) -> Outcome:
        """Track a sampled joint trajectory; every cycle runs the monitors and ``check``.

        ``monitored=False`` still samples and logs the vessel but lets no limit end the
        motion: the hold after an abort, which must go on whatever tripped.
        """
        world, plant, ctrl, mon, log = self.world, self.plant, self.controller, self.monitor, self.log
        q_r, qd_r, qdd_r = traj.q, traj.qd, traj.qdd
        dt = self.dt
        mon.reset_motion()
        n = len(q_r)
        for k in range(n):
            q, qd = world.arm_state()
            s = mon.sample()
            qm, qdm = plant.measure(q, qd)
            tau = ctrl.torque(qm, qdm, q_r[k], qd_r[k], qdd_r[k], dt)
            log.t.append(world.time)
            log.q.append(q)
            log.qd.append(qd)
            log.q_ref.append(q_r[k])
            log.qd_ref.append(qd_r[k])
            log.tau.append(tau)
            log.vessel_axis.append(s.axis)
            log.vessel_acc.append(s.acceleration)
            log.glass_force.append(s.glass_force)
            log.grip_force.append(s.grip_force)
            trip = mon.check(s, q, q_r[k], bool(ctrl.saturated.any()), self.vessel_in_hand) if monitored else None
            if trip is None and check is not None:
                trip = check(self, s)
            if trip is None and world.time > self.step_deadline:
                trip = Outcome.fail(Reason.TIMEOUT, f"step {self.step_name} exceeded its time limit at t = {world.time:.2f} s")
            if trip is not None:
                self.q_hold = q.copy()  # hold where the arm is, under control
                return trip
            plant.actuate(tau)
            if until is not None and until(self):
                self.q_hold = q_r[k].copy()
                return Outcome.ok()
        self.q_hold = q_r[-1].copy()
        return Outcome.ok()
