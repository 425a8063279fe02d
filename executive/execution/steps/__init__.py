"""The task's steps, each a container of sub-states, and the task as a sequence of steps.

:mod:`.sash` builds ``open_window`` and ``close_window``, :mod:`.vessel` the three vessel
steps, both from :mod:`.common`. A :class:`Step` sets its deadline on entry and backs off to
free space before a retry.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from executive.outcome import Outcome, Reason
from executive.robot import FINGER_OPEN
from executive.execution.episode import Episode
from executive.execution.machine import Abort, Leaf, Retry, Sequence
from executive.execution.steps.drive import drive_to
from executive.execution.steps.sash import close_window, open_window
from executive.execution.steps.vessel import (grasp_vessel, pick_from_holder, place_in_holder, place_in_station,
                                             return_vessel)
from executive.task.spec import DRIVE, PICK, PLACE, STEP_NAMES, PolicySpec, StepSpec, TaskSpec

__all__ = ["build_task", "STEP_BUILDERS", "Step"]

RETRY_BACK_OFF = 0.08  #: how far the TCP backs out along its approach axis before a retry (m)
CONTACT_BACK_OFF = 0.05  #: after an unplanned contact, the TCP first moves this far away from it, horizontally (m)
LIFT_CLEAR = 0.04  #: how far a held vessel is lifted before a retry of its set-down: above the 30 mm socket rim (m)

#: Each step's sub-states, by the step names of the task schema (:data:`~executive.task.spec.STEP_NAMES`).
STEP_BUILDERS: dict[str, Callable[[TaskSpec], list[Leaf]]] = dict(
    zip(STEP_NAMES, (open_window, grasp_vessel, place_in_holder, return_vessel, close_window), strict=True))


class Step(Sequence[Episode]):
    """A step: sets its deadline and resets its planning clock on entry."""

    def __init__(self, name: str, children: list[Leaf], *, policy, timeout: float) -> None:
        super().__init__(name, children, policy=policy)
        self.timeout = timeout

    def on_retry(self, ep: Episode, failure: Outcome, retry: int) -> Outcome | None:
        """Before a retry, back off to free space; the step then replans from wherever that leaves the arm.

        * An unplanned contact teaches the planner what the robot sensed of it (:meth:`Episode.learn`:
          the wrist F/T sensor or the joint torques place it), and the TCP moves ``CONTACT_BACK_OFF``
          along the sensed contact's normal, away from it (or, failing that, up).
        * Holding the vessel after it met the holder or loaded the glass (``holder_collision``,
          ``glass_overload``), it is lifted straight up ``LIFT_CLEAR``, clear of the socket's rim,
          and the camera looks again at where it sits in the fingers.
        * Otherwise the fingers open (unless they hold the vessel) and the TCP backs out along its
          approach axis by ``RETRY_BACK_OFF``: a failed attempt usually ends with the fingers at the
          handle or around the vessel, where no transit can start.

        Either move is collision-checked: it may leave the contacts it starts in, never make a new
        one. A failed back-off ends the retry attempt with its outcome.
        """
        ep.sensed = None
        ep.learn(failure)  # places the contact with the robot's own sensors (ep.sensed) and learns a box behind it
        p, R = ep.kin.fk(ep.q_hold)
        X = np.eye(4)
        X[:3, :3] = R
        if ep.vessel_in_hand and failure.reason in (Reason.HOLDER_COLLISION, Reason.GLASS_OVERLOAD):
            ep.look_again()
            X[:3, 3] = p + np.array([0.0, 0.0, LIFT_CLEAR])
            out = ep.back_off(X)
            return None if out.success else _prefixed(out, "retry lift clear")
        if failure.reason is Reason.COLLISION:
            sensed = ep.sensed
            away = None if sensed is None else np.asarray(sensed.normal_W, float)
            for step in (None if away is None else away * CONTACT_BACK_OFF, np.array([0.0, 0.0, CONTACT_BACK_OFF])):
                if step is not None:
                    X[:3, 3] = p + step  # away from the contact, keeping the orientation (a held vessel upright)
                    out = ep.back_off(X)
                    if out.success:
                        return None
            return _prefixed(out, "retry back-off from the contact")
        if not ep.vessel_in_hand:
            out = ep.gripper(FINGER_OPEN, expect=ep.judge.contacts_now(False))
            if not out.success:
                return _prefixed(out, "retry back-off, opening the fingers")
        X[:3, 3] = p - RETRY_BACK_OFF * R[:, 2]
        out = ep.back_off(X)
        return None if out.success else _prefixed(out, "retry back-off")

    def on_enter(self, ep: Episode) -> None:
        ep.step_name = self.name
        ep.step_deadline = ep.robot.time() + self.timeout
        ep.plan_time = 0.0
        ep.peak_handle_force = 0.0


def _prefixed(out: Outcome, what: str) -> Outcome:
    return Outcome.fail(out.reason, f"{what}: {out.detail}", **out.metrics)


def _policy(p: PolicySpec):
    return Retry(p.times) if p.mode == "retry" else Abort()


def build_task(task: TaskSpec) -> Sequence[Episode]:
    """The task's state machine: a Sequence of step instances in the file's order, each named by its label
    (``pick``-style steps by their name, a drive as ``drive[<dock>]``)."""
    steps = [Step(s.label, _children(task, s), policy=_policy(task.policy_for(s)), timeout=s.timeout)
             for s in task.steps]
    return Sequence("task", steps)


#: ``pick`` and ``place`` by fixture: the paper's vessel steps, or their halves (``return_vessel`` is both)
_BY_FIXTURE: dict[tuple[str, str], Callable[[TaskSpec], list[Leaf]]] = {
    (PICK, "station"): grasp_vessel, (PLACE, "holder"): place_in_holder,
    (PICK, "holder"): pick_from_holder, (PLACE, "station"): place_in_station}


def _children(task: TaskSpec, s: StepSpec) -> list[Leaf]:
    if s.name == DRIVE:
        return drive_to(task, s)
    if s.at is not None:
        return _BY_FIXTURE[s.name, s.at](task)
    return STEP_BUILDERS[s.name](task)
