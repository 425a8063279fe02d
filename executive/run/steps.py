"""The task's steps, each a container of sub-states, and the physical checks that end them.

Every sub-state is a :class:`~executive.run.machine.Leaf` doing one thing on the
:class:`~executive.run.episode.Episode` (plan a transit, follow a line, close the gripper,
verify). A step is a :class:`~executive.run.machine.Sequence` of them; the task is a Sequence
of steps. Success is always read off the simulated state — contacts on both pads, where
the vessel is, how far the sash is open — never assumed from a command having run.

Sash: the handle bar is gripped from above and below and moved along the rail (up to open,
down to close). Vessel: gripped across its diameter, approached horizontally.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from executive.motion.collision import FINGERS, HANDLE_GRIP
from executive.motion.poses import VESSEL_LIFT
from executive.outcome import Outcome, Reason
from executive.robot import FINGER_OPEN, pad_gap
from executive.run.episode import Episode
from executive.run.machine import Abort, Leaf, Retry, Sequence
from executive.run.monitors import Sample
from executive.task.spec import STEP_NAMES, PolicySpec, TaskSpec

__all__ = ["build_task", "STEP_BUILDERS"]

VESSEL_NEAR = frozenset((f, "vessel") for f in FINGERS)  # the fingers straddle the free vessel by design
RETRY_BACK_OFF = 0.08  #: how far the TCP backs out along its approach axis before a retry (m)
SASH_TOL = 0.005  #: sash position tolerance for "open" / "closed" (m)
SASH_FOLLOW = 0.015  #: the sash may lag the hand by this much while moved (m)
SEAT_TOL = 0.003  #: vessel bottom within this of the socket floor counts as seated (m)
HOME_TOL = 0.005  #: vessel back within this of its place in the station (m)
UPRIGHT = math.radians(3.0)  #: seated / returned vessel tilt tolerance
SET_DOWN = 0.002  #: a vessel is lowered to this height above its support, then released (m): pressing it
#: onto the floor with the arm's stiffness would load the glass, the last 2 mm it drops gently


class Do(Leaf[Episode]):
    """A sub-state whose work is one call on the episode."""

    def __init__(self, name: str, fn: Callable[[Episode], Outcome]) -> None:
        super().__init__(name)
        self.fn = fn

    def run(self, ep: Episode) -> Outcome:
        return self.fn(ep)


# ---------------------------------------------------------------------------- sensing
def _pad_forces(ep: Episode, body: str, link: str | None = None) -> tuple[float, float]:
    out = []
    for pad in FINGERS:
        out.append(sum(c.normal_force for c in ep.world.contacts("robot", body, link_a=pad)
                       if link is None or c.link_b == link))
    return out[0], out[1]


def _vessel_bottom(ep: Episode) -> np.ndarray:
    return ep.world.body_pose("vessel")[0]


def _tilt(ep: Episode) -> float:
    R = ep.world.body_pose("vessel")[1]
    return math.acos(max(-1.0, min(1.0, float(R[2, 2]))))


def _in_hand(ep: Episode, X_nominal: np.ndarray) -> np.ndarray:
    """A goal for the TCP that puts the *held vessel* where the nominal grasp would.

    The fingers centre the vessel across the pads but not along them, and the approach
    leaves millimetres of error: the vessel's bottom is measured in the TCP frame (as the
    cell's camera would see it) and the TCP goal shifted by the difference from nominal.
    """
    p_t, R_t = ep.world.tcp_pose()
    r_meas = R_t.T @ (_vessel_bottom(ep) - p_t)
    r_nom = ep.geometry.R_vessel.T @ np.array([0.0, 0.0, -ep.task.scene.vessel.grasp_height])
    X = X_nominal.copy()
    X[:3, 3] += X[:3, :3] @ (r_nom - r_meas)
    return X


def _raised(X: np.ndarray) -> np.ndarray:
    X = X.copy()
    X[2, 3] += SET_DOWN
    return X


def _grasp_lost(ep: Episode, s: Sample) -> Outcome | None:
    """While carrying: the vessel must stay between both pads."""
    if s.pads_in_contact < 2:
        p = _vessel_bottom(ep)
        return Outcome.fail(Reason.GRASP_LOST, f"vessel left the fingers at t = {s.t:.2f} s "
                            f"({s.pads_in_contact} pad(s) in contact, bottom at z = {p[2]:.3f} m)")
    return None


def reachable(goal: Callable[[Episode], np.ndarray]) -> Callable[[Episode], Outcome]:
    """IK for the step's goal pose before anything moves: an unreachable goal fails here, not halfway."""
    def fn(ep: Episode) -> Outcome:
        return ep.reach(goal(ep))
    return fn


# ---------------------------------------------------------------------------- gripper
def close_on(body: str, link: str | None, min_force: float) -> Callable[[Episode], Outcome]:
    def fn(ep: Episode) -> Outcome:
        out = ep.gripper(0.0)
        if not out.success:
            return out
        left, right = _pad_forces(ep, body, link)
        d = float(ep.world.finger_state()[0][0])
        if left < min_force or right < min_force:
            return Outcome.fail(Reason.GRASP_MISSED, f"pads on the {link or body}: {left:.1f} N / {right:.1f} N "
                                f"(< {min_force:.0f} N) with the pads {pad_gap(d) * 1e3:.1f} mm apart",
                                left_n=left, right_n=right)
        return Outcome.ok(f"gripped with {left:.1f} N / {right:.1f} N", left_n=left, right_n=right)
    return fn


def release(ep: Episode) -> Outcome:
    return ep.gripper(FINGER_OPEN)


# ---------------------------------------------------------------------------- sash
def _sash_follows() -> Callable[[Episode, Sample], Outcome | None]:
    """While the hand moves the sash: the handle force stays within the limit and the sash follows."""
    def check(ep: Episode, s: Sample) -> Outcome | None:
        f = -ep.world.force_on("robot", "station", "sash")[2]  # the hand's force on the sash, vertical
        lim = ep.task.safety.handle_force
        opening = ep.world.sash_state()[0]
        if abs(f) > lim:
            return Outcome.fail(Reason.WINDOW_STUCK, f"handle force {abs(f):.1f} N > {lim:.1f} N with the sash at "
                                f"{opening * 1e3:.0f} mm at t = {s.t:.2f} s", handle_force_n=abs(f))
        hand = ep.world.tcp_position()[2] - ep.layout.handle_closed_W[2]
        if abs(hand - opening) > SASH_FOLLOW:
            return Outcome.fail(Reason.WINDOW_STUCK, f"sash at {opening * 1e3:.0f} mm lags the hand at {hand * 1e3:.0f} mm "
                                f"(> {SASH_FOLLOW * 1e3:.0f} mm) at t = {s.t:.2f} s")
        ep.peak_handle_force = max(ep.peak_handle_force, abs(f))
        return None
    return check


def verify_sash(target: float) -> Callable[[Episode], Outcome]:
    def fn(ep: Episode) -> Outcome:
        out = ep.hold(0.5)  # it must stay where it was left
        if not out.success:
            return out
        opening = ep.world.sash_state()[0]
        if abs(opening - target) > SASH_TOL:
            return Outcome.fail(Reason.WINDOW_STUCK, f"sash at {opening * 1e3:.1f} mm, {target * 1e3:.0f} ± "
                                f"{SASH_TOL * 1e3:.0f} mm required", opening_m=opening)
        return Outcome.ok(f"sash at {opening * 1e3:.1f} mm", opening_m=opening,
                          peak_handle_force_n=ep.peak_handle_force)
    return fn


def _open_window(task: TaskSpec) -> list[Leaf]:
    o = task.cartesian.window_opening
    return [
        Do("solve_handle_ik", reachable(lambda ep: ep.geometry.handle(o))),
        Do("plan_to_handle", lambda ep: ep.transit(ep.geometry.pre_handle(ep.world.sash_state()[0]))),
        Do("approach_handle", lambda ep: ep.line(ep.geometry.handle(ep.world.sash_state()[0]), allowed=tuple(HANDLE_GRIP))),
        Do("grip_handle", close_on("station", "sash", 5.0)),
        Do("lift_sash", lambda ep: ep.line(ep.geometry.handle(o), allowed=tuple(HANDLE_GRIP), check=_sash_follows(),
                                           collision_check=False)),
        Do("release_handle", release),
        Do("retreat_from_handle", lambda ep: ep.line(ep.geometry.pre_handle(o), allowed=tuple(HANDLE_GRIP))),
        Do("verify_open", verify_sash(o)),
    ]


def _close_window(task: TaskSpec) -> list[Leaf]:
    return [
        Do("plan_to_handle", lambda ep: ep.transit(ep.geometry.pre_handle(ep.world.sash_state()[0]))),
        Do("approach_handle", lambda ep: ep.line(ep.geometry.handle(ep.world.sash_state()[0]), allowed=tuple(HANDLE_GRIP))),
        Do("grip_handle", close_on("station", "sash", 5.0)),
        Do("lower_sash", lambda ep: ep.line(ep.geometry.handle(0.0), allowed=tuple(HANDLE_GRIP), check=_sash_follows(),
                                            collision_check=False)),
        Do("release_handle", release),
        Do("retreat_from_handle", lambda ep: ep.line(ep.geometry.pre_handle(0.0), allowed=tuple(HANDLE_GRIP))),
        Do("verify_closed", verify_sash(0.0)),
        Do("return_home", lambda ep: ep.transit(q_goal=np.array(ep.task.scene.robot.home))),
    ]


# ---------------------------------------------------------------------------- vessel
def _grip_vessel(ep: Episode) -> Outcome:
    out = close_on("vessel", None, 0.5 * ep.task.scene.gripper.grip_force)(ep)
    if out.success:
        ep.vessel_in_hand = True
        ep.arm.set_payload(ep.plant.model_payload())  # what the controller's model believes it now holds
    return out


def _release_vessel(ep: Episode) -> Outcome:
    """Open the fingers; the vessel counts as released only once neither pad touches it."""
    out = release(ep)
    if not out.success:
        return out  # still held: the monitors, the planner and the model keep carrying it
    left, right = _pad_forces(ep, "vessel")
    if left > 0.5 or right > 0.5:
        return Outcome.fail(Reason.GRASP_MISSED, f"the vessel is still pinched after opening ({left:.1f} N / {right:.1f} N)")
    ep.vessel_in_hand = False
    ep.arm.set_payload(None)
    return out


def verify_lifted(ep: Episode) -> Outcome:
    p = _vessel_bottom(ep)
    left, right = _pad_forces(ep, "vessel")
    rise = p[2] - ep.layout.vessel_home_W[2]
    if left < 0.5 or right < 0.5 or rise < 0.5 * VESSEL_LIFT:
        return Outcome.fail(Reason.GRASP_LOST, f"vessel bottom {rise * 1e3:.1f} mm above the floor, pads "
                            f"{left:.1f} N / {right:.1f} N", rise_m=rise)
    return Outcome.ok(f"vessel lifted {rise * 1e3:.1f} mm, pads {left:.1f} N / {right:.1f} N", rise_m=rise)


def _holder_rim(ep: Episode, s: Sample) -> Outcome | None:
    """Lowering into the socket: touching the holder while still above its floor means the rim was struck."""
    lost = _grasp_lost(ep, s)
    if lost is not None:
        return lost
    f = ep.world.contact_force("vessel", "holder")
    height = _vessel_bottom(ep)[2] - ep.layout.holder_seat_W[2]
    if f > 0.5 and height > 0.005:
        return Outcome.fail(Reason.HOLDER_COLLISION, f"vessel struck the holder rim with {f:.1f} N, "
                            f"{height * 1e3:.1f} mm above the socket floor, at t = {s.t:.2f} s", force_n=f)
    return None


def _placement(ep: Episode, target_W: np.ndarray) -> tuple[float, float, float]:
    """Where the vessel stands against ``target_W``: horizontal offset (m), height above it (m), tilt (rad)."""
    p = _vessel_bottom(ep)
    return float(np.linalg.norm(p[:2] - target_W[:2])), float(p[2] - target_W[2]), _tilt(ep)


def verify_seated(ep: Episode) -> Outcome:
    off, dz, tilt = _placement(ep, ep.layout.holder_seat_W)
    clear = ep.task.scene.holder.clearance
    if dz > SEAT_TOL or off > clear + 0.001 or tilt > UPRIGHT:
        return Outcome.fail(Reason.HOLDER_COLLISION, f"vessel not seated: {dz * 1e3:.1f} mm above the socket floor, "
                            f"{off * 1e3:.1f} mm off-centre, tilt {math.degrees(tilt):.1f}°", height_m=dz, offset_m=off)
    return Outcome.ok(f"seated {off * 1e3:.1f} mm off-centre, tilt {math.degrees(tilt):.2f}°", offset_m=off,
                      tilt_deg=math.degrees(tilt))


def verify_returned(ep: Episode) -> Outcome:
    off, dz, tilt = _placement(ep, ep.layout.vessel_home_W)
    if off > HOME_TOL or abs(dz) > SEAT_TOL or tilt > UPRIGHT:
        return Outcome.fail(Reason.GRASP_LOST, f"vessel {off * 1e3:.1f} mm from its place, {dz * 1e3:.1f} mm above "
                            f"the floor, tilt {math.degrees(tilt):.1f}° (tolerance {HOME_TOL * 1e3:.0f} mm)",
                            offset_m=off)
    return Outcome.ok(f"vessel back {off * 1e3:.1f} mm from its place, tilt {math.degrees(tilt):.2f}°", offset_m=off)


def _grasp_vessel(task: TaskSpec) -> list[Leaf]:
    near = tuple(VESSEL_NEAR)
    return [
        Do("solve_grasp_ik", reachable(lambda ep: ep.geometry.vessel_grasp())),
        Do("plan_to_vessel", lambda ep: ep.transit(ep.geometry.pre_vessel())),
        Do("approach_vessel", lambda ep: ep.line(ep.geometry.vessel_grasp(), allowed=near)),
        Do("close_on_vessel", _grip_vessel),
        Do("lift_vessel", lambda ep: ep.line(ep.geometry.vessel_lifted(), check=_grasp_lost)),
        Do("verify_lifted", verify_lifted),
        Do("retreat_with_vessel", lambda ep: ep.line(ep.geometry.pre_vessel(lifted=True), check=_grasp_lost)),
    ]


def _place_in_holder(task: TaskSpec) -> list[Leaf]:
    near = tuple(VESSEL_NEAR)
    return [
        Do("solve_holder_ik", reachable(lambda ep: ep.geometry.holder_grasp())),
        Do("carry_to_holder", lambda ep: ep.carry(_in_hand(ep, ep.geometry.above_holder()), check=_grasp_lost)),
        Do("lower_into_holder", lambda ep: ep.line(_in_hand(ep, _raised(ep.geometry.holder_grasp())), check=_holder_rim,
                                                   collision_check=False)),
        Do("release_in_holder", _release_vessel),
        Do("retreat_from_holder", lambda ep: ep.line(ep.geometry.holder_retreat(), allowed=near)),
        Do("verify_seated", verify_seated),
    ]


def _return_vessel(task: TaskSpec) -> list[Leaf]:
    near = tuple(VESSEL_NEAR)
    return [
        Do("plan_to_holder", lambda ep: ep.transit(ep.geometry.holder_retreat())),
        Do("approach_vessel", lambda ep: ep.line(ep.geometry.holder_grasp(), allowed=near)),
        Do("close_on_vessel", _grip_vessel),
        Do("lift_from_holder", lambda ep: ep.line(ep.geometry.above_holder(), check=_grasp_lost, collision_check=False)),
        Do("carry_to_station", lambda ep: ep.carry(_in_hand(ep, ep.geometry.pre_vessel(lifted=True)), check=_grasp_lost)),
        Do("insert_vessel", lambda ep: ep.line(_in_hand(ep, ep.geometry.vessel_lifted()), check=_grasp_lost)),
        Do("lower_vessel", lambda ep: ep.line(_in_hand(ep, _raised(ep.geometry.vessel_grasp())), check=_grasp_lost,
                                              collision_check=False)),
        Do("release_vessel", _release_vessel),
        Do("retreat_from_vessel", lambda ep: ep.line(ep.geometry.pre_vessel(), allowed=near)),
        Do("verify_returned", verify_returned),
    ]


#: Each step's sub-states, by the step names of the task schema (:data:`~executive.task.spec.STEP_NAMES`).
STEP_BUILDERS: dict[str, Callable[[TaskSpec], list[Leaf]]] = dict(
    zip(STEP_NAMES, (_open_window, _grasp_vessel, _place_in_holder, _return_vessel, _close_window), strict=True))


class Step(Sequence[Episode]):
    """A step: sets its deadline and resets its planning clock on entry."""

    def __init__(self, name: str, children: list[Leaf], *, policy, timeout: float) -> None:
        super().__init__(name, children, policy=policy)
        self.timeout = timeout

    def on_retry(self, ep: Episode, failure: Outcome, retry: int) -> Outcome | None:
        """Before a retry, back off to free space; the step then replans from wherever that leaves the arm.

        Unless the fingers hold the vessel they open; then the TCP backs out along its approach
        axis by ``RETRY_BACK_OFF`` (a failed attempt usually ends with the fingers at the handle or
        around the vessel, where no transit can start). The back-off is collision-checked: it may
        leave the contacts it starts in, never make a new one. A failed back-off ends the retry
        attempt with its outcome.
        """
        if not ep.vessel_in_hand:
            out = ep.gripper(FINGER_OPEN)
            if not out.success:
                return _prefixed(out, "retry back-off, opening the fingers")
        X = np.eye(4)
        p, R = ep.kin.fk(ep.q_hold)
        X[:3, :3], X[:3, 3] = R, p - RETRY_BACK_OFF * R[:, 2]
        out = ep.back_off(X)
        return None if out.success else _prefixed(out, "retry back-off")

    def on_enter(self, ep: Episode) -> None:
        ep.step_name = self.name
        ep.step_deadline = ep.world.time + self.timeout
        ep.plan_time = 0.0
        ep.peak_handle_force = 0.0


def _prefixed(out: Outcome, what: str) -> Outcome:
    return Outcome.fail(out.reason, f"{what}: {out.detail}", **out.metrics)


def _policy(p: PolicySpec):
    return Retry(p.times) if p.mode == "retry" else Abort()


def build_task(task: TaskSpec) -> Sequence[Episode]:
    """The task's state machine: a Sequence of steps in the file's order."""
    steps = [Step(s.name, STEP_BUILDERS[s.name](task), policy=_policy(task.policy_for(s)), timeout=s.timeout)
             for s in task.steps]
    return Sequence("task", steps)
