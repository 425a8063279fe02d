"""What every step is built from: the one-call sub-state, the grasp choice, the gripper.

Every sub-state is a :class:`~executive.execution.machine.Leaf` doing one thing on the
:class:`~executive.execution.episode.Episode` (plan a transit, follow a line, close the gripper,
verify). What the robot decides uses its own sensors and its belief
(``ep.robot``, ``ep.belief``); whether a step succeeded is the judges' verdict, read off the
simulated state (``ep.judge``: contacts on both pads, where the vessel is, how far the sash is
open) — never assumed from a command having run.

Grasps are chosen, not fixed: a step's first sub-state (``choose_*``) selects among the
candidates of :mod:`executive.motion.grasps` (yaw and height around the vessel, place along
the bar) and keeps the choice on ``Episode.grasps``; the sub-states after it use its poses,
and its metrics (choice, score, rejections by cause) become the step's.
"""

from __future__ import annotations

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
from executive.execution.monitor import Expected, Sample

VESSEL_NEAR = frozenset((f, "vessel") for f in FINGERS)  # the fingers straddle the free vessel by design


class Do(Leaf[Episode]):
    """A sub-state whose work is one call on the episode."""

    def __init__(self, name: str, fn: Callable[[Episode], Outcome]) -> None:
        super().__init__(name)
        self.fn = fn

    def run(self, ep: Episode) -> Outcome:
        return self.fn(ep)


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
    """While carrying: the vessel must stay between both pads (the judges' sample)."""
    if s.pads_in_contact < 2:
        p, _ = ep.judge.vessel()
        return Outcome.fail(Reason.GRASP_LOST, f"vessel left the fingers at t = {s.t:.2f} s "
                            f"({s.pads_in_contact} pad(s) in contact, bottom at z = {p[2]:.3f} m)")
    return None


def grasps(ep: Episode) -> Grasps:
    """The run's grasp choices and their collision models (``Episode.grasps``, made on first use)."""
    if ep.grasps is None:
        ep.grasps = Grasps(CollisionModels(ep.layout, padding=ep.task.planning.padding, learned=ep.belief.learned))
    else:
        ep.refresh_models()  # up to the belief: a new layout, newly learned obstacles
    return ep.grasps


def vessel_now(ep: Episode) -> np.ndarray | None:
    """Where the robot believes the free vessel's bottom stands, (3,); ``None`` while it is held."""
    return None if ep.vessel_in_hand else ep.belief.vessel_W


def adopt(ep: Episode, allowed: tuple[tuple[str, str], ...]):
    """The episode's model of the cell as it is now (the one its next line uses), kept for later grasps."""
    checker = ep.checker(allowed=allowed)
    if not ep.vessel_in_hand:
        grasps(ep).models.adopt(checker, sash_opening=ep.belief.sash_opening, vessel_W=vessel_now(ep),
                                 finger_opening=ep.robot.gripper.position(), allowed=allowed)
    return checker


def choose(role: str, setup: Callable[[Episode, Grasps], tuple], mode: Mode = Mode.PICK, *,
           near: Callable[[Episode], np.ndarray] | None = None) -> Callable[[Episode], Outcome]:
    """A sub-state: select among the candidates ``setup`` gives — ``(candidates, free, held, moved)``
    models — keep the choice as ``Episode.grasps.<role>``; all of it is planning time. The candidates' joint
    solutions are sought near where the arm is, or near ``near(ep)`` (rad, (6,)) when the motion there starts
    from a pose folded another way."""
    def fn(ep: Episode) -> Outcome:
        t0 = time.perf_counter()
        g = grasps(ep)
        candidates, free, held, moved = setup(ep, g)
        q0 = ep.q_hold.copy() if near is None else np.array(near(ep), dtype=float)
        checks = GraspChecks(ep.geometry, ep.kin, q0, free=free, held=held, moved=moved,
                             ik=ep.task.planning.ik, seed=int(ep.streams.ik.integers(2**31)))
        out, choice = select(candidates, checks, mode=mode)
        setattr(g, role, None if choice is None else choice.candidate)
        if choice is None:
            g.configurations.pop(role, None)
        else:
            g.configurations[role] = choice.q_grasp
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


#: m; the fingers stopping within this of the object's width (from the map) means they closed on it: a
#: pad's compliance and the register's 0.1 mm counts are well inside, a missed object lets them close 30 mm more
GRIP_WIDTH_TOL = 0.004


def close_on(body: str, link: str | None, min_force: float, width: Callable[[Episode], float]
             ) -> Callable[[Episode], Outcome]:
    """Close the fingers on an object ``width(ep)`` wide (m, from the map).

    The robot's own check is the Hand-E's: the fingers stopped on something (the position register
    stands where the object's width puts it, not at the closed stop). The judges' is the pads' contact
    forces (both at least ``min_force``, N): a grasp that looks right to the gripper but holds on one
    pad fails there.
    """
    obj = f"{body}.{link}" if link else body

    def fn(ep: Episode) -> Outcome:
        # the fingers close on the object (its link, not the body it is part of); a held vessel stands on its support
        out = ep.gripper(0.0, expect=tuple((f, obj) for f in FINGERS) + ep.judge.resting_contacts(ep.vessel_in_hand))
        if not out.success:
            return out
        gap, want = pad_gap(ep.robot.gripper.position()), width(ep)
        if abs(gap - want) > GRIP_WIDTH_TOL:
            return Outcome.fail(Reason.GRASP_MISSED, f"the fingers stopped with the pads {gap * 1e3:.1f} mm apart "
                                f"on a {want * 1e3:.1f} mm {link or body} (tolerance {GRIP_WIDTH_TOL * 1e3:.0f} mm)",
                                gap_m=gap)
        verdict = ep.judge.gripped(body, link, min_force)
        if verdict is not None:
            return Outcome.fail(verdict.reason, f"{verdict.detail} with the pads {gap * 1e3:.1f} mm apart",
                                **verdict.metrics)
        left, right = ep.judge.pad_forces(body, link)
        return Outcome.ok(f"gripped with {left:.1f} N / {right:.1f} N, the pads {gap * 1e3:.1f} mm apart",
                          left_n=left, right_n=right, gap_m=gap)
    return fn


def release(ep: Episode, *, onto: Expected = ()) -> Outcome:
    """Open the fingers: they leave what they touch now (the handle, the vessel), which stands on its support.

    ``onto``: what the held vessel may come to rest on as the fingers let it go (its support): a set-down
    that ends just above the support (the paper's position line) lets the vessel drop that last bit.
    """
    return ep.gripper(FINGER_OPEN, expect=ep.judge.contacts_now(ep.vessel_in_hand) + tuple(onto))
