"""The ``drive`` step: the Ridgeback drives to a dock, the arm in its transport pose, the vessel in hand or not.

Sub-states:

* ``stow``: the arm to its transport pose: where the last step left it, if the base can drive the
  route with it there (the next step then starts as it would have without the drive); else the
  task's home configuration (a pose the task file vouches the arm reaches at a dock), with a
  vessel in hand an upright carry to the home configuration's TCP pose.
* ``navigate``: the base backs straight out of its dock by :data:`UNDOCK`, drives a path on the
  floor in SE(2) (:func:`~executive.motion.navigation.plan_path`) to the point as far in front of
  the goal dock, and docks straight in. What is checked is the base's footprint and the arm's
  transport envelope (the robot's collision balls at the transport pose, grown by
  :data:`ENVELOPE_MARGIN`, and the held vessel), each with the heights it spans, against the
  believed cell with theirs (the bench, the station, the holder, the known obstacles and what
  contacts taught): an arm held over a bench top may reach over it, the base may not. The free
  path is padded by the task's ``planning.padding`` plus :data:`DOCK_PADDING`; the straight
  undocking and docking lines, which start or end where the arm works, by ``planning.padding``
  alone. The path is timed by Ruckig within the Ridgeback's limits — with a vessel in hand
  within what its liquid and the grip allow on straight drives
  (:func:`~executive.motion.drive_limits.carry_limits`), then the drive itself, turns included,
  checked on the robot's slosh model of its vessel and slowed until the wave keeps
  :data:`SLOSH_MARGIN` below the rim (:func:`~executive.motion.drive_limits.slowed_until_safe`: a
  drive that would spill is slowed, not run). The base follows it on its odometry
  (:class:`DriveReference`) while the controller holds the arm's joints. The base's
  acceleration is a real disturbance to the arm, the grip and the liquid: the judges watch
  every cycle (glass force, slosh, tilt, unplanned contact). The robot's own contact stop is
  off while the base moves: its momentum observer models a base at rest, and the base's
  acceleration would read as a contact.

The robot knows where it ended only from its odometry: the belief takes that pose and forgets
what it had localised (:meth:`~executive.execution.belief.Belief.drove`), so the next step's
``localise`` looks again and removes the docking error.

**Re-docking** (:func:`redocking`). The look tells the robot how far the drive left it from its
dock (up to 80 mm after a 4 m drive on ±2 % odometry), and a dock is where the cell's fixtures were
laid out to be worked at. When a sub-state after a drive finds no way to do its work from where the
base stands (a planning reason: nothing moved), and the localised base stands more than
:data:`REDOCK_OFF` or :data:`REDOCK_TURN` from its dock, the robot stows the arm and drives to the
dock again from what it now knows (out, across and in, as any drive), looks again, and tries the
sub-state once more.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from executive.control.loop import LiveReference
from executive.evaluation.slosh import SloshModel
from executive.execution.episode import Episode
from executive.execution.localise import localise
from executive.execution.machine import Leaf
from executive.execution.steps.common import Do, grasp_lost
from executive.motion.drive_limits import carry_limits, slowed_until_safe
from executive.motion.navigation import RIDGEBACK, BaseLimits, BaseTrajectory, Rect, Shape, plan_path, time_path
from executive.outcome import Outcome, Reason
from executive.task.arm import robot_geometry
from executive.task.layout import PLATE_MARGIN, SASH_GAP, SASH_RAIL, STATION_FLOOR, TAG_PLATE_RISE
from executive.task.spec import StepSpec, TaskSpec

__all__ = ["drive_to", "redocking", "DriveReference", "UNDOCK", "REDOCK_OFF", "REDOCK_TURN", "floor_obstacles",
           "transport_shape", "drive_limits"]

PULL_BACK = (0.05, 0.05, 0.05)  #: m; the arm is drawn back over the base in these steps until the route is clear
UNDOCK = 0.35  #: m; a drive backs straight out of its dock this far first, and docks straight in the same way [chosen]
ENVELOPE_MARGIN = 0.03  #: m; the collision balls lie inside the links' shapes: grown by this, they cover them
IN_HAND_MARGIN = 0.005  #: m; the held vessel's disc beyond its radius: the camera's in-hand estimate is good to ≈ 1 mm
#: 1 σ of the wheel odometry's error, as a share of the travel and of the turns: mecanum rollers slip by 1–2 % with
#: the floor and the load (the heading is the wheels' too: the Ridgeback's IMU is not fused here) [chosen]
ODOMETRY_DRIFT = 0.012
DOCK_PADDING = 0.05  #: m; beyond the planning padding: the odometry's drift over a few metres (1 % of 3 m) [chosen]
SLOSH_MARGIN = 0.002  #: m; the wave's predicted crest stays this far below the spill threshold (the rim less the
#: meniscus's 3 mm) [chosen: the model's crest includes its second-order rise; the robot's fill is the map's]
PAD_FRICTION = 0.5  #: the friction the robot counts on between its pads and glass (the physics has 1.0) [chosen]
GRIP_SAFETY = 2.0  #: the grip must hold twice the vessel's inertial and weight load while driving [chosen]
FOLLOW_GAIN = 2.0  #: 1/s; the base's position feedback on its reference (the odometry's estimate)
SETTLE = 0.5  #: s; the base comes to rest on its feedback after the reference ends
FLOOR = (-5.5, 5.5, -5.5, 5.5)  #: m; the floor the base may plan on (xmin, xmax, ymin, ymax)
#: m and rad; a base localised this near its dock is where the dock puts it (the first dock's own error is 1 cm, 1°
#: at 1 σ): re-docking could not give the arm another workspace [chosen]
REDOCK_OFF = 0.010
REDOCK_TURN = math.radians(0.5)
#: the reasons a sub-state ends with when it found no way from where the base stands, before anything moved
REDOCKABLE = frozenset({Reason.IN_COLLISION, Reason.NO_GRASP, Reason.IK_UNREACHABLE, Reason.JOINT_LIMITS,
                        Reason.INVALID_GOAL, Reason.NO_PLAN})


def _se2(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def _pose(T: np.ndarray) -> tuple[float, float, float]:
    return float(T[0, 2]), float(T[1, 2]), math.atan2(T[1, 0], T[0, 0])


def base_belief(ep: Episode) -> tuple[float, float, float]:
    """Where the robot believes its base stands (x, y, yaw, map frame)."""
    r = ep.belief.scene.robot
    return (*r.base_xy, r.base_yaw)


def floor_obstacles(ep: Episode) -> list[Rect]:
    """The believed cell on the floor, each with the heights it spans: the bench (to its top), the station on it (with
    its sash and handle in front, up to the raised sash), the holder's plate and socket, every known obstacle and
    every box contacts taught the robot."""
    sc = ep.belief.scene
    b, st, sh, ho, v = sc.bench, sc.station, sc.station.sash, sc.holder, sc.vessel
    top = b.height
    out = [Rect(*b.center_xy, b.size_xy[0] / 2, b.size_xy[1] / 2, 0.0, 0.0, top)]
    front = SASH_GAP + max(sh.glass_thickness, SASH_RAIL) + sh.handle_standoff + sh.handle_depth
    c, s = math.cos(st.yaw), math.sin(st.yaw)
    mid = (st.depth - front) / 2
    out.append(Rect(st.front_xy[0] + c * mid, st.front_xy[1] + s * mid, (st.depth + front) / 2, st.width / 2, st.yaw,
                    top, top + max(st.height, STATION_FLOOR + sh.height + sh.travel)))
    half = v.radius + ho.clearance + ho.wall + PLATE_MARGIN
    out.append(Rect(*ho.xy, half, half, ho.yaw, top, top + ho.base_thickness + ho.depth + TAG_PLATE_RISE))
    for o in sc.obstacles.values():
        if o.known:
            out.append(Rect(o.xyz[0], o.xyz[1], o.size[0] / 2, o.size[1] / 2, o.yaw, o.xyz[2] - o.size[2] / 2,
                            o.xyz[2] + o.size[2] / 2))
    for box in ep.belief.learned:
        (x, y, z), (hx, hy, hz) = box.center, box.half_size
        out.append(Rect(x, y, hx, hy, 0.0, z - hz, z + hz))
    return out


def held_in_base(ep: Episode) -> tuple[float, float, float]:
    """Where the held vessel's bottom centre is now in the base's frame (x, y, z m): the encoders' kinematics and the
    camera's look at it in the fingers."""
    bottom = ep.held_vessel_bottom()
    p = np.linalg.inv(_se2(*base_belief(ep))) @ np.array([bottom[0], bottom[1], 1.0])
    return float(p[0]), float(p[1]), float(bottom[2])


def transport_shape(ep: Episode, q: np.ndarray) -> Shape:
    """The base's footprint (its body's heights) and, as discs with their heights in its frame, the arm at ``q`` and
    the vessel it holds."""
    g = robot_geometry()
    centre, half = g.base_box
    if abs(centre[0]) > 1e-9 or abs(centre[1]) > 1e-9:  # pragma: no cover - the URDF's box is centred
        raise ValueError("the base's collision box is not centred on its frame")
    m = ENVELOPE_MARGIN
    discs = [(float(b.centre[0]), float(b.centre[1]), float(b.radius) + m, float(b.centre[2] - b.radius) - m,
              float(b.centre[2] + b.radius) + m) for b in g.balls(tuple(q))]
    if ep.vessel_in_hand:
        x, y, z = held_in_base(ep)
        v, e = ep.task.scene.vessel, IN_HAND_MARGIN  # the vessel is a cylinder: only where it sits is uncertain
        discs.append((x, y, v.radius + e, z - e, z + v.height + e))
    return Shape(float(half[0]), float(half[1]), tuple(discs), float(centre[2] - half[2]), float(centre[2] + half[2]))


def drive_limits(ep: Episode) -> tuple[BaseLimits, dict]:
    """The base's limits for this drive: the Ridgeback's own, or with a vessel in hand what its liquid and the grip
    allow on straight drives (:func:`~executive.motion.drive_limits.carry_limits`, on the robot's own model of the
    vessel it holds); :func:`navigate` then checks the drive itself, turns included."""
    if not ep.vessel_in_hand:
        return RIDGEBACK, {"binding": "base", "a_lin": RIDGEBACK.a_lin}
    v = ep.task.scene.vessel  # the map's vessel: what the robot knows of its glass and fill
    capacity = 2.0 * PAD_FRICTION * ep.task.scene.gripper.grip_force / GRIP_SAFETY
    return carry_limits(_slosh(ep), base=RIDGEBACK, grip_capacity=capacity, vessel_mass=v.glass_mass + v.fill_mass,
                        gravity=ep.task.sim.gravity, margin=SLOSH_MARGIN)


def _slosh(ep: Episode) -> SloshModel:
    return SloshModel.from_vessel(ep.task.scene.vessel, dt=ep.dt, gravity=ep.task.sim.gravity)


class DriveReference(LiveReference):
    """The arm held at ``q`` while the base follows ``traj`` (map frame) on its odometry.

    Each cycle the odometry's estimate of the base, ``start ⊕ (odometry now ⊖ odometry at the start)``, is
    compared with the reference; the command is the reference's velocity plus :data:`FOLLOW_GAIN` times the
    error, turned into the base's frame by the estimated heading, sent to the wheel controller.
    """

    def __init__(self, ep: Episode, q: np.ndarray, traj: BaseTrajectory, start: tuple[float, float, float]) -> None:
        n = len(traj) + int(round(SETTLE / ep.dt))
        super().__init__(ep.dt, n)
        self.q[:] = q
        self._traj, self._base = traj, ep.robot.base
        o = self._base.odometry()
        self._T_MO = _se2(*start) @ np.linalg.inv(_se2(*o))  # map ← odometry frame, fixed at the start
        self.estimate = start

    def advance(self, k: int) -> None:
        tr = self._traj
        i = min(k, len(tr) - 1)
        ref, v_ref = tr.pose[i], tr.vel[i] if k < len(tr) else np.zeros(3)
        x, y, yaw = self.estimate = _pose(self._T_MO @ _se2(*self._base.odometry()))
        e = np.array([ref[0] - x, ref[1] - y, math.remainder(ref[2] - yaw, math.tau)])
        v = v_ref + FOLLOW_GAIN * e
        c, s = math.cos(yaw), math.sin(yaw)
        self._base.command(np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]))


def _backed(pose: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, yaw = pose
    return x - UNDOCK * math.cos(yaw), y - UNDOCK * math.sin(yaw), yaw


def _route(ep: Episode, start, goal) -> tuple[Outcome, list[tuple[float, float, float]]]:
    """Out of the dock, the free path, into the dock (module docstring)."""
    shape, obstacles = transport_shape(ep, ep.q_hold), floor_obstacles(ep)
    near, free = ep.task.planning.padding, ep.task.planning.padding + DOCK_PADDING
    seed = int(ep.streams.planner.integers(2**31))
    a, b = _backed(start), _backed(goal)
    legs = []
    for what, p, q, pad in (("backing out of the dock", start, a, near), ("", a, b, free),
                            ("docking", b, goal, near)):
        out, leg = plan_path(p, q, shape, obstacles, padding=pad, bounds=FLOOR, seed=seed)
        if what and out.success and len(leg) != 2:
            out = Outcome.fail(Reason.NO_PLAN, f"the straight line is blocked ({len(leg) - 1} segments needed)")
        if not out.success:
            return Outcome.fail(out.reason, f"{what}: {out.detail}" if what else out.detail, **out.metrics), []
        legs.extend(leg if not legs else leg[1:])
    path = [legs[0]]
    for w in legs[1:]:  # a leg of length zero (a drive to where it stands) is no stop
        if max(abs(w[0] - path[-1][0]), abs(w[1] - path[-1][1]), abs(math.remainder(w[2] - path[-1][2], math.tau))) > 1e-9:
            path.append(w)
    return Outcome.ok(), path


def navigate(dock: str):
    """Plan, time and drive to ``dock`` (module docstring)."""
    def fn(ep: Episode) -> Outcome:
        if ep.robot.base is None:  # pragma: no cover - a task with a drive has docks, so a driving base
            return Outcome.fail(Reason.NO_PLAN, "this robot's base does not drive (the scene has no docks)")
        start, goal = base_belief(ep), ep.task.scene.dock_pose(dock)
        w0 = time.perf_counter()
        out, path = _route(ep, start, goal)
        if not out.success:
            ep.plan_time += time.perf_counter() - w0
            return Outcome.fail(out.reason, f"no path for the base to dock '{dock}': {out.detail}", **out.metrics)
        try:
            limits, why = drive_limits(ep)
        except ValueError as exc:  # the grip cannot hold the vessel, or its liquid tolerates no acceleration at all
            ep.plan_time += time.perf_counter() - w0
            return Outcome.fail(Reason.SPILL_RISK, f"not driven to dock '{dock}': {str(exc).removeprefix('carry_limits: ')}")
        if ep.vessel_in_hand:  # the drive itself, turns included, checked on the liquid; slowed if it would spill
            x, y, _ = held_in_base(ep)
            out, traj, limits = slowed_until_safe(path, limits, _slosh(ep), (x, y), margin=SLOSH_MARGIN,
                                                  gravity=ep.task.sim.gravity)
            why.update(slowed=out.metrics.get("slowed", 0), predicted_wave=out.metrics.get("peak_wave", math.nan))
        else:
            out, traj = time_path(path, limits, ep.dt)
        ep.plan_time += time.perf_counter() - w0
        if not out.success:
            return Outcome.fail(out.reason, f"timing the drive to dock '{dock}': {out.detail}", **out.metrics)
        length = float(sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(path, path[1:])))
        ref = DriveReference(ep, ep.q_hold, traj, start)
        check = grasp_lost if ep.vessel_in_hand else None
        moved = ep.execute(ref, check=check, sense=False)
        ep.robot.base.command(np.zeros(3))
        turn = float(sum(abs(math.remainder(b[2] - a[2], math.tau)) for a, b in zip(path, path[1:])))
        ep.belief.drove(ref.estimate, travel=length, turn=turn, drift=ODOMETRY_DRIFT)
        metrics = {"path_m": length, "waypoints": len(path), "drive_s": traj.duration, "limit": why.get("binding"),
                   "a_lin": limits.a_lin, **{f"limit_{k}": v for k, v in why.items() if k not in ("binding", "a_lin")}}
        (bx, by, _), byaw = ep.judge.base()  # for the report only: the docking error the odometry left
        metrics["docking_error_mm"] = math.hypot(bx - ref.estimate[0], by - ref.estimate[1]) * 1e3
        metrics["docking_error_deg"] = abs(math.degrees(math.remainder(byaw - ref.estimate[2], math.tau)))
        if not moved.success:
            return Outcome.fail(moved.reason, moved.detail, **{**moved.metrics, **metrics})
        ep.dock = dock
        return Outcome.ok(f"drove {length:.2f} m to dock '{dock}' in {traj.duration:.1f} s ({len(path) - 1} "
                          f"segment(s), acceleration ≤ {limits.a_lin:.2f} m/s², {why.get('binding')} limit)",
                          **metrics)
    return fn


def stow(dock: str):
    """The arm's transport pose for the drive to ``dock``: where the last step left it, if the base can drive the
    route with it there (the next step then starts as it would have without the drive); else the task's home
    configuration, or with a vessel in hand an upright carry to the home configuration's TCP pose."""
    def fn(ep: Episode) -> Outcome:
        w0 = time.perf_counter()
        out, _ = _route(ep, base_belief(ep), ep.task.scene.dock_pose(dock))
        ep.plan_time += time.perf_counter() - w0
        if out.success:
            return Outcome.ok("the arm rides where it is")
        first, drawn = out, 0.0
        for back in PULL_BACK:  # drawn straight back over the base, the arm stays in the branch the next step expects
            X = ep.fk_measured()
            X[:3, 3] = ep.kin.fk(ep.q_hold)[0]
            yaw = base_belief(ep)[2]
            X[:2, 3] -= back * np.array([math.cos(yaw), math.sin(yaw)])
            moved = ep.line(X, check=grasp_lost if ep.vessel_in_hand else None)
            if not moved.success:
                break
            drawn += back
            w0 = time.perf_counter()
            out, _ = _route(ep, base_belief(ep), ep.task.scene.dock_pose(dock))
            ep.plan_time += time.perf_counter() - w0
            if out.success:
                return Outcome.ok(f"drawn {drawn * 1e3:.0f} mm back over the base (where it was, {first.detail})",
                                  **moved.metrics)
        home = np.array(ep.task.scene.robot.home)
        if not ep.vessel_in_hand:
            moved = ep.transit(q_goal=home)
        else:
            X = np.eye(4)
            X[:3, 3], X[:3, :3] = ep.kin.fk(home)
            moved = ep.carry(X, check=grasp_lost)
        if not moved.success:
            return Outcome.fail(moved.reason, f"to the home pose (from where it was: {first.detail}): {moved.detail}",
                                **moved.metrics)
        return Outcome.ok(f"to the home pose: from where it was, {first.detail}", **moved.metrics)
    return fn


def redocking(move: Callable[[Episode], Outcome]) -> Callable[[Episode], Outcome]:
    """``move``, and when it finds no way from where a drive left the base, the base docked again and ``move`` once
    more (module docstring). The outcome's detail says why it re-docked; its metrics add ``redocked_from_mm`` and
    ``redocked_from_deg`` (how far the localised base stood from the dock) and ``redock_error_mm`` (the re-docking
    drive's own error, the judges' figure, for the report only)."""
    def fn(ep: Episode) -> Outcome:
        out = move(ep)
        dock = ep.dock
        if out.success or out.reason not in REDOCKABLE or dock is None or not ep.belief.localised:
            return out  # it moved, or no drive brought it here, or the robot does not yet know where it stands
        (x, y, yaw), (gx, gy, gyaw) = base_belief(ep), ep.task.scene.dock_pose(dock)
        off, turn = math.hypot(gx - x, gy - y), abs(math.remainder(gyaw - yaw, math.tau))
        if off < REDOCK_OFF and turn < REDOCK_TURN:
            return out
        why = f"the base stood {off * 1e3:.1f} mm, {math.degrees(turn):.2f}° off dock '{dock}' ({out.detail})"
        metrics = {"redocked_from_mm": off * 1e3, "redocked_from_deg": math.degrees(turn)}
        moved = stow(dock)(ep)
        if moved.success:
            moved = navigate(dock)(ep)
        if not moved.success:
            if moved.reason in REDOCKABLE:  # no way back into the dock either: the first failure stands
                return Outcome.fail(out.reason, f"{out.detail}; not re-docked: {moved.detail}", **out.metrics)
            return Outcome.fail(moved.reason, f"re-docking: {moved.detail}; {why}", **{**moved.metrics, **metrics})
        metrics["redock_error_mm"] = moved.metrics["docking_error_mm"]
        looked = localise(ep)
        if not looked.success:
            return Outcome.fail(looked.reason, f"re-docked, then: {looked.detail}; {why}", **{**looked.metrics, **metrics})
        again = move(ep)
        return Outcome(again.reason, f"re-docked: {why}; then {again.detail or again.reason.value}",
                       {**again.metrics, **metrics, **{f"relocalise.{k}": v for k, v in looked.metrics.items()}})
    return fn


def drive_to(task: TaskSpec, step: StepSpec) -> list[Leaf]:
    """The drive step's sub-states (module docstring)."""
    return [Do("stow", stow(step.to)), Do("navigate", navigate(step.to))]
