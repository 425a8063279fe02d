"""The vessel steps: ``grasp_vessel``, ``place_in_holder`` and ``return_vessel``.

The vessel is gripped across its diameter, approached horizontally through the opening, and
always carried upright; where it sits in the fingers is measured before it is placed
(:func:`~executive.execution.steps.common.in_hand`). The put-down in the station retraces the
pick's checked lines. Seated, returned and lifted are checked physically.
"""

from __future__ import annotations

import math

import numpy as np

from executive.motion.grasps import GraspCandidate, Grasps, Mode, fixed, holder_candidates, station_candidates
from executive.motion.poses import VESSEL_LIFT
from executive.outcome import Outcome, Reason
from executive.execution.episode import Episode
from executive.execution.machine import Leaf
from executive.execution.monitors import Expected, Sample
from executive.execution.placement import PlacementTuning, guarded_set_down, search_set_down
from executive.execution.steps.common import (VESSEL_NEAR, Do, adopt, choose, close_on, grasp_lost, holder, in_hand,
                                        pad_forces, raised, release, station, tilt, vessel_bottom)
from executive.task.spec import TaskSpec

SEAT_TOL = 0.003  #: vessel bottom within this of the socket floor counts as seated (m)
HOME_TOL = 0.005  #: vessel back within this of its place in the station (m)
UPRIGHT = math.radians(3.0)  #: seated / returned vessel tilt tolerance


def _vessel_setup(ep: Episode, g: Grasps) -> tuple:
    """How to take the vessel standing in the station: yaw and height, the nominal first."""
    opening = ep.world.sash_state()[0]
    held = lambda c: g.models.held(opening, c.height)
    return station_candidates(ep.geometry), fixed(adopt(ep, tuple(VESSEL_NEAR))), held, held


def _holder_place_setup(ep: Episode, g: Grasps) -> tuple:
    """How to set the held vessel into the holder: the yaw (the nominal first), at the height it is held."""
    after = g.models.get(sash_opening=ep.world.sash_state()[0], vessel_W=ep.layout.holder_seat_W,
                         allowed=tuple(VESSEL_NEAR))  # released in the socket, the fingers open
    return holder_candidates(ep.geometry, heights=[station(ep).height]), fixed(after), fixed(ep.checker()), fixed(None)


def _holder_grasp_setup(ep: Episode, g: Grasps) -> tuple:
    """How to take the vessel from the holder: as it was set down first, at the pick's height first."""
    opening = ep.world.sash_state()[0]
    held = lambda c: g.models.held(opening, c.height)
    first = (g.holder.yaw if g.holder is not None else 0.0, station(ep).height)
    return holder_candidates(ep.geometry, first=first), fixed(adopt(ep, tuple(VESSEL_NEAR))), held, held


def grip_vessel(ep: Episode) -> Outcome:
    out = close_on("vessel", None, 0.5 * ep.task.scene.gripper.grip_force)(ep)
    if out.success:
        ep.vessel_in_hand = True
        ep.look_again()  # a new grasp: the camera looks at where the vessel now sits in the fingers
        ep.arm.set_payload(ep.plant.model_payload())  # what the controller's model believes it now holds
    return out


def release_vessel(ep: Episode) -> Outcome:
    """Open the fingers; the vessel counts as released only once neither pad touches it."""
    out = release(ep)
    if not out.success:
        return out  # still held: the monitors, the planner and the model keep carrying it
    left, right = pad_forces(ep, "vessel")
    if left > 0.5 or right > 0.5:
        return Outcome.fail(Reason.GRASP_MISSED, f"the vessel is still pinched after opening ({left:.1f} N / {right:.1f} N)")
    ep.vessel_in_hand = False
    ep.arm.set_payload(None)
    return out


def verify_lifted(ep: Episode) -> Outcome:
    p = vessel_bottom(ep)
    left, right = pad_forces(ep, "vessel")
    rise = p[2] - ep.layout.vessel_home_W[2]
    if left < 0.5 or right < 0.5 or rise < 0.5 * VESSEL_LIFT:
        return Outcome.fail(Reason.GRASP_LOST, f"vessel bottom {rise * 1e3:.1f} mm above the floor, pads "
                            f"{left:.1f} N / {right:.1f} N", rise_m=rise)
    return Outcome.ok(f"vessel lifted {rise * 1e3:.1f} mm, pads {left:.1f} N / {right:.1f} N", rise_m=rise)


def _holder_rim(ep: Episode, s: Sample) -> Outcome | None:
    """Lowering into the socket: touching the holder while still above its floor means the rim was struck."""
    lost = grasp_lost(ep, s)
    if lost is not None:
        return lost
    f = ep.world.contact_force("vessel", "holder")
    height = vessel_bottom(ep)[2] - ep.layout.holder_seat_W[2]
    if f > 0.5 and height > 0.005:
        return Outcome.fail(Reason.HOLDER_COLLISION, f"vessel struck the holder rim with {f:.1f} N, "
                            f"{height * 1e3:.1f} mm above the socket floor, at t = {s.t:.2f} s", force_n=f)
    return None


def _placement(ep: Episode, target_W: np.ndarray) -> tuple[float, float, float]:
    """Where the vessel stands against ``target_W``: horizontal offset (m), height above it (m), tilt (rad)."""
    p = vessel_bottom(ep)
    return float(np.linalg.norm(p[:2] - target_W[:2])), float(p[2] - target_W[2]), tilt(ep)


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


def _held_at(ep: Episode, c: GraspCandidate, X: np.ndarray) -> np.ndarray:
    return in_hand(ep, X, c.height)  # X of the candidate c, where the fingers really hold the vessel


def grasp_vessel(task: TaskSpec) -> list[Leaf]:
    near = tuple(VESSEL_NEAR)
    return [
        Do("choose_vessel_grasp", choose("station", _vessel_setup)),
        Do("plan_to_vessel", lambda ep: ep.transit(station(ep).X_pre)),
        Do("approach_vessel", lambda ep: ep.line(station(ep).X_grasp, allowed=near)),
        Do("close_on_vessel", grip_vessel),
        Do("lift_vessel", lambda ep: ep.line(station(ep).X_lift, check=grasp_lost)),
        Do("verify_lifted", verify_lifted),
        Do("retreat_with_vessel", lambda ep: ep.line(station(ep).X_carry, check=grasp_lost)),
    ]


IN_HOLDER: Expected = (("held", "holder"),)  #: setting down or lifting: the held vessel meets the socket
ON_FLOOR: Expected = (("held", "station.station_frame"),)  #: … or the station's floor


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
        return ep.line(_held_at(ep, holder(ep), raised(holder(ep).X_grasp)), check=_holder_rim, collision_check=False,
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
        Do("choose_holder_place", choose("holder", _holder_place_setup, Mode.PLACE)),
        Do("carry_to_holder", lambda ep: ep.carry(_held_at(ep, holder(ep), holder(ep).X_lift), check=grasp_lost)),
        Do("lower_into_holder", set_down_in_holder),
        Do("release_in_holder", release_vessel),
        Do("retreat_from_holder", lambda ep: ep.line(holder(ep).X_pre, allowed=near)),
        Do("verify_seated", verify_seated),
    ]


def return_vessel(task: TaskSpec) -> list[Leaf]:
    near = tuple(VESSEL_NEAR)
    return [
        Do("choose_holder_grasp", choose("holder", _holder_grasp_setup)),
        Do("plan_to_holder", lambda ep: ep.transit(holder(ep).X_pre)),
        Do("approach_vessel", lambda ep: ep.line(holder(ep).X_grasp, allowed=near)),
        Do("close_on_vessel", grip_vessel),
        Do("lift_from_holder", lambda ep: ep.line(holder(ep).X_lift, check=grasp_lost, collision_check=False,
                                                  expect=IN_HOLDER)),
        Do("carry_to_station", lambda ep: ep.carry(_held_at(ep, station(ep), station(ep).X_carry),
                                                   check=grasp_lost)),
        Do("insert_vessel", lambda ep: ep.line(_held_at(ep, station(ep), station(ep).X_lift), check=grasp_lost)),
        Do("lower_vessel", set_down_in_station),
        Do("release_vessel", release_vessel),
        Do("retreat_from_vessel", lambda ep: ep.line(station(ep).X_pre, allowed=near)),
        Do("verify_returned", verify_returned),
    ]
