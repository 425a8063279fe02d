"""The judges: the lab's verdict on what really happened, read from the simulated world.

Everything here reads the world — the only code outside :mod:`executive.sim` that does. A
judge may end a step as failed (glass overload, spill, an unplanned contact, a vessel that is
not seated …): that is the verdict. A judge never feeds the robot's plan: what the robot
decides uses its own sensors and its belief (:mod:`executive.interface`,
:mod:`executive.execution.belief`), and ``tests/test_architecture.py`` checks that the steps,
the placement and the motion layer never reach the world.

The per-cycle monitors are :mod:`executive.execution.monitor`.

**The verdicts** (:class:`Judge`) are read once, when a step checks its result: whether both
pads grip, whether the vessel is seated in the holder or back at its place, where the sash
stands, what the belief got wrong (reported, never used).
"""

from __future__ import annotations

import math

import numpy as np

from executive.execution.monitor import HELD, PADS, Expected
from executive.outcome import Outcome, Reason
from executive.sim.scene import SceneLayout
from executive.sim.world import World

__all__ = ["Judge"]

def _X(xyz, yaw: float) -> np.ndarray:
    X = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    X[:2, :2], X[:3, 3] = ((c, -s), (s, c)), xyz
    return X


def _planar_error(X_true: np.ndarray, X_believed: np.ndarray) -> tuple[float, float, float]:
    """(dx, dy m, dyaw rad) of the belief from the truth, both in the robot's base frame."""
    D = X_believed @ np.linalg.inv(X_true)
    return float(X_believed[0, 3] - X_true[0, 3]), float(X_believed[1, 3] - X_true[1, 3]), math.atan2(D[1, 0], D[0, 0])


class Judge:
    """The verdicts a step reads once, when it checks its result (module docstring).

    Args:
        world: the simulated cell.
        layout: the world's own geometry (built from the world's scene, not the map).
    """

    def __init__(self, world: World, layout: SceneLayout) -> None:
        self.world = world
        self.layout = layout

    # ---------------------------------------------------------------- readings
    def pad_forces(self, body: str, link: str | None = None) -> tuple[float, float]:
        """Each pad's normal force on ``body`` (optionally one of its links), N."""
        out = []
        for pad in PADS:
            out.append(sum(c.normal_force for c in self.world.contacts("robot", body, link_a=pad)
                           if link is None or c.link_b == link))
        return out[0], out[1]

    def vessel(self) -> tuple[np.ndarray, float]:
        """Where the vessel's bottom centre is (3,) and its tilt from upright (rad)."""
        p, R = self.world.body_pose("vessel")
        return p, math.acos(max(-1.0, min(1.0, float(R[2, 2]))))

    def sash(self) -> float:
        """The sash's opening above closed (m)."""
        return self.world.sash_state()[0]

    def handle_force(self) -> float:
        """The hand's vertical force on the sash (N, up positive)."""
        return -self.world.force_on("robot", "station", "handle")[2]

    def hand_above_handle(self) -> float:
        """How far the TCP stands above the handle's closed height (m)."""
        return self.world.tcp_position()[2] - self.layout.handle_closed_W[2]

    # ---------------------------------------------------------------- verdicts
    def gripped(self, body: str, link: str | None, min_force: float) -> Outcome | None:
        """``grasp_missed`` unless both pads press on the object with ``min_force`` (None: gripped)."""
        left, right = self.pad_forces(body, link)
        if left < min_force or right < min_force:
            return Outcome.fail(Reason.GRASP_MISSED, f"pads on the {link or body}: {left:.1f} N / {right:.1f} N "
                                f"(< {min_force:.0f} N)", left_n=left, right_n=right)
        return None

    def released(self) -> Outcome | None:
        """``grasp_missed`` if the vessel is still pinched after the fingers opened (None: free)."""
        left, right = self.pad_forces("vessel")
        if left > 0.5 or right > 0.5:
            return Outcome.fail(Reason.GRASP_MISSED, f"the vessel is still pinched after opening "
                                                     f"({left:.1f} N / {right:.1f} N)")
        return None

    def held(self) -> bool:
        """Both pads still on the vessel (after an abort: is it kept?)."""
        left, right = self.pad_forces("vessel")
        return left > 0.5 and right > 0.5

    def lifted(self, min_rise: float) -> Outcome:
        """The vessel rose off the station floor between both pads."""
        p, _ = self.vessel()
        left, right = self.pad_forces("vessel")
        rise = p[2] - self.layout.vessel_home_W[2]
        if left < 0.5 or right < 0.5 or rise < min_rise:
            return Outcome.fail(Reason.GRASP_LOST, f"vessel bottom {rise * 1e3:.1f} mm above the floor, pads "
                                f"{left:.1f} N / {right:.1f} N", rise_m=rise)
        return Outcome.ok(f"vessel lifted {rise * 1e3:.1f} mm, pads {left:.1f} N / {right:.1f} N", rise_m=rise)

    def seated(self, *, seat_tolerance: float, upright: float) -> Outcome:
        """The vessel stands in the (real) holder's socket: on its floor, within its clearance, upright."""
        p, tilt = self.vessel()
        seat = self.layout.holder_seat_W
        off, dz = float(np.linalg.norm(p[:2] - seat[:2])), float(p[2] - seat[2])
        clear = self.layout.spec.holder.clearance
        if dz > seat_tolerance or off > clear + 0.001 or tilt > upright:
            return Outcome.fail(Reason.HOLDER_COLLISION, f"vessel not seated: {dz * 1e3:.1f} mm above the socket "
                                f"floor, {off * 1e3:.1f} mm off-centre, tilt {math.degrees(tilt):.1f}°",
                                height_m=dz, offset_m=off)
        return Outcome.ok(f"seated {off * 1e3:.1f} mm off-centre, tilt {math.degrees(tilt):.2f}°", offset_m=off,
                          tilt_deg=math.degrees(tilt))

    def returned(self, *, tolerance: float, seat_tolerance: float, upright: float) -> Outcome:
        """The vessel stands back where it was at the start (the world's place, not the robot's belief of it)."""
        p, tilt = self.vessel()
        home = self.layout.vessel_home_W
        off, dz = float(np.linalg.norm(p[:2] - home[:2])), float(p[2] - home[2])
        if off > tolerance or abs(dz) > seat_tolerance or tilt > upright:
            return Outcome.fail(Reason.GRASP_LOST, f"vessel {off * 1e3:.1f} mm from its place, {dz * 1e3:.1f} mm "
                                f"above the floor, tilt {math.degrees(tilt):.1f}° (tolerance {tolerance * 1e3:.0f} mm)",
                                offset_m=off)
        return Outcome.ok(f"vessel back {off * 1e3:.1f} mm from its place, tilt {math.degrees(tilt):.2f}°",
                          offset_m=off)

    def sash_at(self, target: float, tolerance: float, **metrics: float) -> Outcome:
        """The sash stands at ``target`` (m) within ``tolerance``."""
        opening = self.sash()
        if abs(opening - target) > tolerance:
            return Outcome.fail(Reason.WINDOW_STUCK, f"sash at {opening * 1e3:.1f} mm, {target * 1e3:.0f} ± "
                                f"{tolerance * 1e3:.0f} mm required", opening_m=opening)
        return Outcome.ok(f"sash at {opening * 1e3:.1f} mm", opening_m=opening, **metrics)

    def contacts_now(self, holding: bool) -> Expected:
        """Every contact the robot and the held vessel are in now, link by link, as expected pairs (the names the
        monitor and the planner give: the robot's link, the other's ``body.link`` or ``held``): a motion that only
        leaves them (a back-off, the fingers opening) may touch what it starts touching, nothing else."""
        out = set()
        q = self.world.qualified
        for ua, la, ub, lb, _, _ in self.world.touching_ids():
            a, b = q(ua, la), q(ub, lb)
            for mine, other in ((a, b), (b, a)):
                if mine.startswith("robot.") and not other.startswith("robot."):
                    out.add((mine[6:], "held" if holding and other.startswith("vessel.") else other))
                elif holding and mine.startswith("vessel.") and not other.startswith("robot."):
                    out.add(("held", other))
        return tuple(sorted(out))

    def resting_contacts(self, holding: bool) -> Expected:
        """What the held vessel stands on now (``("held", body)`` pairs): a motion may leave it."""
        return tuple(pair for pair in self.contacts_now(holding) if pair[0] == "held")

    # ---------------------------------------------------------------- what the belief got wrong (reports only)
    def belief_error(self, believed: SceneLayout, *, vessel_W: np.ndarray | None = None) -> dict[str, float]:
        """The belief against the world, in the robot's base frame (what matters to the arm): the station's
        and the holder's planar error (mm, °) and the free vessel's (mm). Reported, never used by the robot."""
        X_B_true = np.linalg.inv(_X(*self.base()))
        X_B_bel = np.linalg.inv(_X(believed.bodies["robot"].xyz, believed.bodies["robot"].yaw))
        out: dict[str, float] = {}
        for name, attr in (("station", "X_WS"), ("holder", "X_WH")):
            dx, dy, dyaw = _planar_error(X_B_true @ getattr(self.layout, attr), X_B_bel @ getattr(believed, attr))
            out[f"{name}_error_mm"] = math.hypot(dx, dy) * 1e3
            out[f"{name}_error_deg"] = abs(math.degrees(dyaw))
        if vessel_W is not None:
            p_true, _ = self.vessel()
            a = X_B_true @ np.array([*p_true, 1.0])
            b = X_B_bel @ np.array([*vessel_W, 1.0])
            out["vessel_error_mm"] = float(np.hypot(*(a[:2] - b[:2]))) * 1e3
        return out

    def base(self) -> tuple[tuple[float, float, float], float]:
        """Where the base truly stands: its URDF frame's (x, y, 0) and yaw (a driving base's from its joints)."""
        if self.world.base is None:
            r = self.layout.bodies["robot"]
            return r.xyz, r.yaw
        (x, y, yaw), _ = self.world.base.state()
        return (float(x), float(y), 0.0), float(yaw)

    def knowledge(self, map_layout: SceneLayout, believed: SceneLayout, *, vessel_W: np.ndarray | None) -> dict:
        """The dock, the station, the holder and the vessel as the world, the map and the belief have them
        (world frame: x, y m; yaw °), and the belief's error in the robot's frame (:meth:`belief_error`)."""
        def where(L: SceneLayout, vessel: np.ndarray | None) -> dict:
            r = L.bodies["robot"]
            out = {"base_xy": [float(r.xyz[0]), float(r.xyz[1])], "base_yaw_deg": math.degrees(r.yaw),
                   "station_xy": [float(L.X_WS[0, 3]), float(L.X_WS[1, 3])],
                   "station_yaw_deg": math.degrees(math.atan2(L.X_WS[1, 0], L.X_WS[0, 0])),
                   "holder_xy": [float(L.X_WH[0, 3]), float(L.X_WH[1, 3])]}
            if vessel is not None:
                out["vessel_xy"] = [float(vessel[0]), float(vessel[1])]
            return out
        p, _ = self.vessel()
        world = where(self.layout, p)
        (bx, by, _), byaw = self.base()
        world["base_xy"], world["base_yaw_deg"] = [bx, by], math.degrees(byaw)
        return {"world": world, "map": where(map_layout, map_layout.vessel_home_W),
                "belief": where(believed, vessel_W), "belief_error": self.belief_error(believed, vessel_W=vessel_W)}
