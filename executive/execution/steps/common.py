"""What every step is built from: the one-call sub-state, the physical readings steps decide on, the grasp choice, the gripper.

Every sub-state is a :class:`~executive.execution.machine.Leaf` doing one thing on the
:class:`~executive.execution.episode.Episode` (plan a transit, follow a line, close the gripper,
verify). Success is always read off the simulated state — contacts on both pads, where the
vessel is, how far the sash is open — never assumed from a command having run.

Grasps are chosen, not fixed: a step's first sub-state (``choose_*``) selects among the
candidates of :mod:`executive.motion.grasps` (yaw and height around the vessel, place along
the bar) and keeps the choice on ``Episode.grasps``; the sub-states after it use its poses,
and its metrics (choice, score, rejections by cause) become the step's.
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from executive.motion.collision import FINGERS
from executive.motion.grasps import CollisionModels, GraspCandidate, GraspChecks, Grasps, Mode, select, station_candidates
from executive.motion.poses import SET_DOWN
from executive.outcome import Outcome, Reason
from executive.robot import FINGER_OPEN, pad_gap
from executive.execution.episode import Episode
from executive.execution.machine import Leaf
from executive.execution.monitors import Sample

VESSEL_NEAR = frozenset((f, "vessel") for f in FINGERS)  # the fingers straddle the free vessel by design


class Do(Leaf[Episode]):
    """A sub-state whose work is one call on the episode."""

    def __init__(self, name: str, fn: Callable[[Episode], Outcome]) -> None:
        super().__init__(name)
        self.fn = fn

    def run(self, ep: Episode) -> Outcome:
        return self.fn(ep)


def pad_forces(ep: Episode, body: str, link: str | None = None) -> tuple[float, float]:
    out = []
    for pad in FINGERS:
        out.append(sum(c.normal_force for c in ep.world.contacts("robot", body, link_a=pad)
                       if link is None or c.link_b == link))
    return out[0], out[1]


def vessel_bottom(ep: Episode) -> np.ndarray:
    return ep.world.body_pose("vessel")[0]


def tilt(ep: Episode) -> float:
    R = ep.world.body_pose("vessel")[1]
    return math.acos(max(-1.0, min(1.0, float(R[2, 2]))))


def in_hand(ep: Episode, X_nominal: np.ndarray, height: float) -> np.ndarray:
    """A goal for the TCP that puts the *held vessel* where a grasp at ``height`` (m) would.

    The fingers centre the vessel across the pads but not along them, and the approach
    leaves millimetres of error: the wrist camera's look at the vessel in the TCP frame
    (:meth:`Episode.in_hand`) shifts the TCP goal by its difference from nominal —
    (0, −height, 0) in the TCP frame for any yaw, the vessel being upright along TCP +y.
    """
    r_meas = ep.in_hand()
    r_nom = np.array([0.0, -height, 0.0])
    X = X_nominal.copy()
    X[:3, 3] += X[:3, :3] @ (r_nom - r_meas)
    return X


def raised(X: np.ndarray) -> np.ndarray:
    X = X.copy()
    X[2, 3] += SET_DOWN
    return X


def grasp_lost(ep: Episode, s: Sample) -> Outcome | None:
    """While carrying: the vessel must stay between both pads."""
    if s.pads_in_contact < 2:
        p = vessel_bottom(ep)
        return Outcome.fail(Reason.GRASP_LOST, f"vessel left the fingers at t = {s.t:.2f} s "
                            f"({s.pads_in_contact} pad(s) in contact, bottom at z = {p[2]:.3f} m)")
    return None


def grasps(ep: Episode) -> Grasps:
    """The run's grasp choices and their collision models (``Episode.grasps``, made on first use)."""
    if ep.grasps is None:
        ep.grasps = Grasps(CollisionModels(ep.layout, padding=ep.task.planning.padding))
    return ep.grasps


def vessel_now(ep: Episode) -> np.ndarray | None:
    """Where the free vessel's bottom stands now, (3,); ``None`` while it is held."""
    return None if ep.vessel_in_hand else np.asarray(ep.world.body_pose("vessel")[0], float)


def adopt(ep: Episode, allowed: tuple[tuple[str, str], ...]):
    """The episode's model of the cell as it is now (the one its next line uses), kept for later grasps."""
    checker = ep.checker(allowed=allowed)
    if not ep.vessel_in_hand:
        grasps(ep).models.adopt(checker, sash_opening=ep.world.sash_state()[0], vessel_W=vessel_now(ep),
                                 finger_opening=float(ep.world.finger_state()[0][0]), allowed=allowed)
    return checker


def choose(role: str, setup: Callable[[Episode, Grasps], tuple],
            mode: Mode = Mode.PICK) -> Callable[[Episode], Outcome]:
    """A sub-state: select among the candidates ``setup`` gives — ``(candidates, free, held, moved)``
    models — from where the arm is, keep the choice as ``Episode.grasps.<role>``; all of it is planning time."""
    def fn(ep: Episode) -> Outcome:
        t0 = time.perf_counter()
        g = grasps(ep)
        candidates, free, held, moved = setup(ep, g)
        checks = GraspChecks(ep.geometry, ep.kin, ep.q_hold.copy(), free=free, held=held, moved=moved,
                             ik=ep.task.planning.ik, seed=int(ep.streams.ik.integers(2**31)))
        out, choice = select(candidates, checks, mode=mode)
        setattr(g, role, None if choice is None else choice.candidate)
        spent = time.perf_counter() - t0
        ep.plan_time += spent
        return Outcome(out.reason, out.detail, {**out.metrics, "grasp_plan_s": spent})  # with the models built
    return fn


def chosen(ep: Episode, role: str) -> GraspCandidate:
    """The candidate this step's ``choose_*`` sub-state kept (the station's: the nominal if this run never picked)."""
    c = getattr(grasps(ep), role)
    if c is None and role == "station":
        return station_candidates(ep.geometry)[0]
    assert c is not None, f"the {role} grasp is chosen before it is used"
    return c


def station(ep: Episode) -> GraspCandidate:
    return chosen(ep, "station")


def holder(ep: Episode) -> GraspCandidate:
    return chosen(ep, "holder")


def close_on(body: str, link: str | None, min_force: float) -> Callable[[Episode], Outcome]:
    def fn(ep: Episode) -> Outcome:
        out = ep.gripper(0.0)
        if not out.success:
            return out
        left, right = pad_forces(ep, body, link)
        d = float(ep.world.finger_state()[0][0])
        if left < min_force or right < min_force:
            return Outcome.fail(Reason.GRASP_MISSED, f"pads on the {link or body}: {left:.1f} N / {right:.1f} N "
                                f"(< {min_force:.0f} N) with the pads {pad_gap(d) * 1e3:.1f} mm apart",
                                left_n=left, right_n=right)
        return Outcome.ok(f"gripped with {left:.1f} N / {right:.1f} N", left_n=left, right_n=right)
    return fn


def release(ep: Episode) -> Outcome:
    return ep.gripper(FINGER_OPEN)
