"""The sash steps: ``open_window`` and ``close_window``.

The handle bar is gripped from above and below (the lower finger lifts the sash by form
closure, not friction alone) and moved along the rail: up to open, down to close. The hand's
vertical force on the handle stays within ``safety.handle_force`` and the sash must follow
the hand; the step ends by checking the sash stays where it was left.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from executive.motion.collision import HANDLE_GRIP
from executive.motion.grasps import Grasps, fixed, handle_candidates
from executive.outcome import Outcome, Reason
from executive.execution.episode import Episode
from executive.execution.machine import Leaf
from executive.execution.monitors import Sample
from executive.execution.steps.common import Do, adopt, choose, chosen, close_on, release, vessel_now
from executive.task.spec import TaskSpec

SASH_TOL = 0.005  #: sash position tolerance for "open" / "closed" (m)
SASH_FOLLOW = 0.015  #: the sash may lag the hand by this much while moved (m)
SASH_AT_STOP = 0.001  #: a closing sash this close to its closed stop is closed (m): the hand stops pushing


def _sash_follows(closing: bool) -> Callable[[Episode, Sample], Outcome | None]:
    """While the hand moves the sash: the handle force stays within the limit and the sash follows.

    Closing, the sash reaching its closed stop ends the motion with success: a controller with a
    steady-state error would otherwise go on pushing the handle down against the stop.
    """
    def check(ep: Episode, s: Sample) -> Outcome | None:
        f = -ep.world.force_on("robot", "station", "sash")[2]  # the hand's force on the sash, vertical
        lim = ep.task.safety.handle_force
        opening = ep.world.sash_state()[0]
        if closing and opening <= SASH_AT_STOP:
            return Outcome.ok(f"sash on its closed stop ({opening * 1e3:.1f} mm) at t = {s.t:.2f} s, "
                              f"handle force {abs(f):.1f} N", stop_force_n=abs(f))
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


def choose_handle_grasp(target: float) -> Callable[[Episode], Outcome]:
    """Where along the bar to grip the handle to move the sash from where it is to ``target`` (m)."""
    def setup(ep: Episode, g: Grasps) -> tuple:
        grip, vessel = tuple(HANDLE_GRIP), vessel_now(ep)
        moved = lambda c: g.models.get(sash_opening=target, vessel_W=vessel, allowed=grip)  # the retreat's cell
        return (handle_candidates(ep.geometry, ep.world.sash_state()[0], target), fixed(adopt(ep, grip)),
                fixed(None), moved)
    return choose("handle", setup)


def _move_sash(target: float, verb: str) -> list[Leaf]:
    grip = tuple(HANDLE_GRIP)
    return [
        Do("choose_handle_grasp", choose_handle_grasp(target)),
        Do("plan_to_handle", lambda ep: ep.transit(chosen(ep, "handle").X_pre)),
        Do("approach_handle", lambda ep: ep.line(chosen(ep, "handle").X_grasp, allowed=grip)),
        Do("grip_handle", close_on("station", "sash", 5.0)),
        Do(f"{verb}_sash", lambda ep: ep.line(chosen(ep, "handle").X_lift, allowed=grip, check=_sash_follows(verb == "lower"),
                                              collision_check=False)),
        Do("release_handle", release),
        Do("retreat_from_handle", lambda ep: ep.line(chosen(ep, "handle").X_carry, allowed=grip)),
    ]


def open_window(task: TaskSpec) -> list[Leaf]:
    o = task.cartesian.window_opening
    return [*_move_sash(o, "lift"), Do("verify_open", verify_sash(o))]


def close_window(task: TaskSpec) -> list[Leaf]:
    return [
        *_move_sash(0.0, "lower"),
        Do("verify_closed", verify_sash(0.0)),
        Do("return_home", lambda ep: ep.transit(q_goal=np.array(ep.task.scene.robot.home))),
    ]
