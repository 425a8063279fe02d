"""The vessel steps: ``grasp_vessel``, ``place_in_holder`` and ``return_vessel``.

Before the robot takes the vessel it finds it with the wrist camera (:mod:`executive.execution.localise`);
before it works at the holder it has localised the holder. The vessel is gripped across its
diameter, approached horizontally through the opening, and always carried upright; where it
sits in the fingers is measured before it is placed (:func:`~executive.execution.steps.common.in_hand`).
The put-down in the station retraces a pick's lines: after a drive it chooses them again, from
the belief the look left; the paper's return, with no drive, keeps the pick's. Seated, returned and lifted are
the judges' verdicts, read off the simulated state. After a drive, a sub-state that finds no way to its
fixture from where the base stands docks again and tries once more
(:func:`~executive.execution.steps.drive.redocking`).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from executive.motion.grasps import GraspCandidate, Grasps, Mode, fixed, holder_candidates, station_candidates
from executive.motion.poses import VESSEL_LIFT
from executive.outcome import Outcome, Reason
from executive.execution.episode import Episode
from executive.execution.machine import Leaf
from executive.execution.monitor import Expected
from executive.execution.localise import find_vessel, localise
from executive.execution.steps.drive import redocking
from executive.execution.placement import PlacementTuning, guarded_set_down, position_set_down, search_set_down
from executive.execution.steps.common import (VESSEL_NEAR, Do, adopt, choose, close_on, grasp_lost, holder, in_hand,
                                        raised, release, station)
from executive.task.spec import TaskSpec

SEAT_TOL = 0.003  #: vessel bottom within this of the socket floor counts as seated (m)
RIM_ABOVE = 0.005  #: m; a contact felt while the vessel is believed this far above the socket floor is the rim
HOME_TOL = 0.005  #: vessel back within this of its place in the station (m)
UPRIGHT = math.radians(3.0)  #: seated / returned vessel tilt tolerance


def _vessel_setup(ep: Episode, g: Grasps) -> tuple:
    """How to take the vessel standing in the station: yaw and height, the nominal first."""
    opening = ep.belief.sash_opening
    lift = lambda c: g.models.held(opening, c.height, leaving="station.station_frame")  # noqa: E731
    moved = lambda c: g.models.held(opening, c.height)  # noqa: E731
    return station_candidates(ep.geometry), fixed(adopt(ep, tuple(VESSEL_NEAR))), lift, moved


def _holder_place_setup(ep: Episode, g: Grasps) -> tuple:
    """How to set the held vessel into the holder: the yaw (the nominal first), at the height it is held."""
    after = g.models.get(sash_opening=ep.belief.sash_opening, vessel_W=ep.layout.holder_seat_W,
                         allowed=tuple(VESSEL_NEAR))  # released in the socket, the fingers open
    return holder_candidates(ep.geometry, heights=[station(ep).height]), fixed(after), fixed(ep.checker()), fixed(None)


def _station_place_setup(ep: Episode, g: Grasps) -> tuple:
    """How to put the held vessel back on the station's floor: the pick's lines run backwards, at the height it
    is held, from where the base stands now (the pick's yaw first).

    The put-down carries to the pick's carry start, inserts along its carry line, lowers along its lift and
    retreats along its approach: the lines a pick checks, so they are checked as a pick checks them. The pick's
    poses were computed from the belief before the drive, and its lines checked from that base pose; these come
    from the belief the look left (episode 75 of the f33a732 campaign: the pick's insertion line, from the base
    back within 10 mm of its dock, was blocked by the bench from every branch; the poses made again are clear by
    17 mm at the same yaw).
    """
    opening = ep.belief.sash_opening
    after = g.models.get(sash_opening=opening, vessel_W=ep.layout.vessel_home_W,
                         allowed=tuple(VESSEL_NEAR))  # released where it stood, the fingers open
    lift = lambda c: g.models.held(opening, c.height, leaving="station.station_frame")  # noqa: E731
    moved = lambda c: g.models.held(opening, c.height)  # noqa: E731
    picked = station(ep)
    return (station_candidates(ep.geometry, first=(picked.yaw, picked.height), heights=[picked.height]),
            fixed(after), lift, moved)


def _home(ep: Episode) -> np.ndarray:
    """The arm's home, its TCP pointing into the station: where the put-down's joint solutions are sought. From
    the transport pose the IK lands on an elbow branch that lays the upper arm on the bench."""
    return np.asarray(ep.task.scene.robot.home, dtype=float)


def _holder_grasp_setup(ep: Episode, g: Grasps) -> tuple:
    """How to take the vessel from the holder: as it was set down first, at the pick's height first."""
    opening = ep.belief.sash_opening
    lift = lambda c: g.models.held(opening, c.height, leaving="holder")  # noqa: E731
    moved = lambda c: g.models.held(opening, c.height)  # noqa: E731
    first = (g.holder.yaw if g.holder is not None else 0.0, station(ep).height)
    return holder_candidates(ep.geometry, first=first), fixed(adopt(ep, tuple(VESSEL_NEAR))), lift, moved


def _diameter(ep: Episode) -> float:
    return 2.0 * ep.task.scene.vessel.radius


def grip_vessel(ep: Episode) -> Outcome:
    out = close_on("vessel", None, 0.5 * ep.task.scene.gripper.grip_force, _diameter)(ep)
    if out.success:
        ep.take_vessel()
    return out


IN_HOLDER: Expected = (("held", "holder"),)  #: setting down or lifting: the held vessel meets the socket
ON_FLOOR: Expected = (("held", "station.station_frame"),)  #: … or the station's floor


def release_vessel(onto: Expected) -> Callable[[Episode], Outcome]:
    """Open the fingers over the support ``onto`` (the vessel may settle on it as they open); the vessel counts as
    released only once neither pad touches it (the judges')."""
    def fn(ep: Episode) -> Outcome:
        out = release(ep, onto=onto)
        if not out.success:
            return out  # still held: the monitors, the planner and the model keep carrying it
        pinched = ep.judge.released()
        if pinched is not None:
            return pinched
        ep.let_go_of_vessel()
        return out
    return fn


def verify_lifted(ep: Episode) -> Outcome:
    return ep.judge.lifted(0.5 * VESSEL_LIFT)


def verify_seated(ep: Episode) -> Outcome:
    return ep.judge.seated(seat_tolerance=SEAT_TOL, upright=UPRIGHT)


def verify_returned(ep: Episode) -> Outcome:
    return ep.judge.returned(tolerance=HOME_TOL, seat_tolerance=SEAT_TOL, upright=UPRIGHT)


def _held_at(ep: Episode, c: GraspCandidate, X: np.ndarray) -> np.ndarray:
    return in_hand(ep, X, c.height)  # X of the candidate c, where the fingers really hold the vessel


def grasp_vessel(task: TaskSpec) -> list[Leaf]:
    near = tuple(VESSEL_NEAR)
    return [
        Do("localise", localise),
        Do("find_vessel", find_vessel),
        Do("choose_vessel_grasp", redocking(choose("station", _vessel_setup))),
        Do("plan_to_vessel", redocking(lambda ep: ep.transit(station(ep).X_pre))),
        Do("approach_vessel", lambda ep: ep.line(station(ep).X_grasp, allowed=near)),
        Do("close_on_vessel", grip_vessel),
        Do("lift_vessel", lambda ep: ep.line(station(ep).X_lift, check=grasp_lost)),
        Do("verify_lifted", verify_lifted),
        Do("retreat_with_vessel", lambda ep: ep.line(station(ep).X_carry, check=grasp_lost)),
    ]


def _tuning(ep: Episode) -> PlacementTuning:
    p = ep.task.placement
    return PlacementTuning(descent_speed=p.descent_speed, contact_force=p.contact_force, push_force=p.push_force,
                           spiral_radius=p.spiral_radius)


def set_down_in_holder(ep: Episode) -> Outcome:
    """Lower the held vessel into the socket by the task's ``placement.strategy`` (:mod:`executive.execution.placement`).

    ``position``: the straight line to ``SET_DOWN`` above the socket floor, a rim strike ending it
    (``holder_collision``); ``guarded`` / ``search``: force-guided by the wrist F/T sensor.
    """
    strategy = ep.task.placement.strategy
    if strategy == "position":
        return position_set_down(ep, _held_at(ep, holder(ep), raised(holder(ep).X_grasp)), ep.layout.holder_seat_W,
                                 contact_force=ep.task.placement.contact_force, above=RIM_ABOVE, check=grasp_lost,
                                 expect=IN_HOLDER)
    seat, h = ep.layout.holder_seat_W, ep.task.scene.holder
    if strategy == "guarded":
        return guarded_set_down(ep, seat, _tuning(ep), seat_tolerance=SEAT_TOL, contact_heights=(h.depth,),
                                check=grasp_lost, expect=IN_HOLDER)
    return search_set_down(ep, seat, _tuning(ep), seat_tolerance=SEAT_TOL, clearance=h.clearance,
                           contact_heights=(h.depth,), check=grasp_lost, expect=IN_HOLDER)


def set_down_in_station(ep: Episode) -> Outcome:
    """Lower the held vessel onto the station's floor: a line to ``SET_DOWN`` above it (``position``), or a
    guarded touch-down on the wrist F/T sensor (``guarded`` and ``search``: there is no socket to search)."""
    if ep.task.placement.strategy == "position":
        return ep.line(_held_at(ep, station(ep), raised(station(ep).X_grasp)), check=grasp_lost,
                       collision_check=False, expect=ON_FLOOR)
    return guarded_set_down(ep, ep.layout.vessel_home_W, _tuning(ep), seat_tolerance=SEAT_TOL, check=grasp_lost,
                            expect=ON_FLOOR)


def place_in_holder(task: TaskSpec) -> list[Leaf]:
    near = tuple(VESSEL_NEAR)
    return [
        Do("localise", localise),
        Do("choose_holder_place", redocking(choose("holder", _holder_place_setup, Mode.PLACE))),
        Do("carry_to_holder", redocking(lambda ep: ep.carry(_held_at(ep, holder(ep), holder(ep).X_lift),
                                                            check=grasp_lost,
                                                            on=ep.grasps.configurations.get("holder")))),
        Do("lower_into_holder", set_down_in_holder),
        Do("release_in_holder", release_vessel(IN_HOLDER)),
        Do("retreat_from_holder", lambda ep: ep.line(holder(ep).X_pre, allowed=near)),
        Do("verify_seated", verify_seated),
    ]


def pick_from_holder(task: TaskSpec) -> list[Leaf]:
    """``pick[holder]``: take the vessel from the holder and lift it clear of the socket."""
    near = tuple(VESSEL_NEAR)
    return [
        Do("localise", localise),
        Do("choose_holder_grasp", redocking(choose("holder", _holder_grasp_setup))),
        Do("plan_to_holder", redocking(lambda ep: ep.transit(holder(ep).X_pre))),
        Do("approach_vessel", lambda ep: ep.line(holder(ep).X_grasp, allowed=near)),
        Do("close_on_vessel", grip_vessel),
        Do("lift_from_holder", lambda ep: ep.line(holder(ep).X_lift, check=grasp_lost, collision_check=False,
                                                  expect=IN_HOLDER)),
    ]


def place_in_station(task: TaskSpec) -> list[Leaf]:
    """``place[station]``: carry the held vessel into the station and set it down where it stood.

    The way in is chosen again from where the base stands (``choose_station_place``): a drive since the pick
    leaves the base centimetres from where the pick's lines were checked.
    """
    return [
        Do("localise", localise),
        Do("choose_station_place", redocking(choose("station", _station_place_setup, near=_home))),
        *_put_down_in_station(),
    ]


def _put_down_in_station() -> list[Leaf]:
    near = tuple(VESSEL_NEAR)
    return [
        Do("carry_to_station", redocking(lambda ep: ep.carry(_held_at(ep, station(ep), station(ep).X_carry),
                                                             check=grasp_lost,
                                                             then=_held_at(ep, station(ep), station(ep).X_lift)))),
        Do("insert_vessel", lambda ep: ep.line(_held_at(ep, station(ep), station(ep).X_lift), check=grasp_lost)),
        Do("lower_vessel", set_down_in_station),
        Do("release_vessel", release_vessel(ON_FLOOR)),
        Do("retreat_from_vessel", lambda ep: ep.line(station(ep).X_pre, allowed=near)),
        Do("verify_returned", verify_returned),
    ]


def return_vessel(task: TaskSpec) -> list[Leaf]:
    """The paper's return: ``pick[holder]`` and the put-down of ``place[station]`` in one step (one look, on
    arrival). The base has not moved since the pick, so the pick's checked lines stand and are not chosen again."""
    return [*pick_from_holder(task), *_put_down_in_station()]
