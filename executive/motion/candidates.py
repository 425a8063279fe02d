"""Grasp candidates around the vessel and along the handle bar, and the geometry that rules some out.

MoveIt Task Constructor's ``GenerateGraspPose`` is the model: one object, many ways to grip
it, each a set of TCP poses (:class:`GraspCandidate`, poses from
:class:`~executive.motion.poses.GraspGeometry`). :mod:`executive.motion.grasps` checks and
ranks them.

* The vessel, standing in the station (:attr:`Kind.STATION`) or seated in the holder
  (:attr:`Kind.HOLDER`), is axisymmetric, so the grasp may turn by ``yaw`` about the world
  vertical: the approach direction and the closing axis turn together, the TCP's y axis stays
  vertical and the vessel upright. Every :data:`YAW_STEP` (5°) within ±:data:`YAW_MAX` (75°:
  beyond, the approach runs almost along the sash plane). With the pads 80 mm apart and the
  fingers 11 mm thick behind them, a finger's outer face is 51 mm from the vessel's axis: the
  nominal grasp needs 16 mm between the vessel and a side wall, and 26 mm to pass the front
  frame's posts (10 mm inside the walls) on the way in. Turned by ψ towards the wall, the
  wall-side finger reaches 51·cos ψ + 20·sin ψ (its tip is 20 mm beyond the TCP): 15 mm from the
  wall, 55–65° pass, a window 10° wide that 5° steps find. The grasp ``height`` within the safe band
  (:func:`height_band`), the nominal ± :data:`HEIGHT_STEP` (10 mm): walls are vertical, so
  heights are tried after every yaw at the nominal height.
* The handle (:attr:`Kind.HANDLE`) is a bar: the orientation is fixed, the grip slides along it
  by ``offset``, every :data:`OFFSET_STEP` (15 mm) out to
  :attr:`~executive.motion.poses.GraspGeometry.handle_reach` less :data:`HANDLE_MARGIN`.

The first candidate of every list is the nominal one (or the caller's ``first``): checked first,
it keeps the task as it was whenever it is feasible.

:func:`geometric_rejection` rules out, before any IK, an approach through a wall: the line
must cross the front frame with room for the Hand-E's body on both sides, and come from the
robot's side of the holder.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from executive.motion.poses import GraspGeometry
from executive.task.layout import HANDE_RADIUS, PAD_HALF_HEIGHT

__all__ = ["Kind", "GraspCandidate", "station_candidates", "holder_candidates", "handle_candidates", "height_band",
           "geometric_rejection", "YAW_STEP", "YAW_MAX", "HEIGHT_STEP", "OFFSET_STEP", "HANDLE_MARGIN"]

YAW_STEP = math.radians(5.0)  #: vessel grasp yaw resolution (rad)
YAW_MAX = math.radians(75.0)  #: largest turn of the vessel grasp from the nominal approach (rad)
HEIGHT_STEP = 0.010  #: grasp heights tried on either side of the nominal (m)
OFFSET_STEP = 0.015  #: handle grip positions along the bar (m)
HANDLE_MARGIN = 0.005  #: the fingers keep this from the bar's end supports (m)
RIM_MARGIN = 0.005  #: the pads' lower edge stays this far above the holder's socket rim (m)
TOP_MARGIN = 0.005  #: the pads' upper edge stays this far below the vessel's rim (m)
FLOOR_MARGIN = 0.005  #: the Hand-E's body (37.5 mm about the approach axis) stays this far above the floor (m)


class Kind(enum.StrEnum):
    """What a candidate grips, and where."""

    STATION = "station"  #: the vessel standing on the station's floor
    HOLDER = "holder"  #: the vessel seated in the holder
    HANDLE = "handle"  #: the sash's handle bar


@dataclass(frozen=True, slots=True, eq=False)
class GraspCandidate:
    """One way to grip: its parameters and the TCP poses it needs (world frame, (4, 4)).

    Attributes:
        kind: what is gripped, and where.
        yaw: turn about the world vertical from the nominal orientation (rad); 0 on the handle.
        height: pad centre above the vessel's bottom (m); 0 on the handle.
        offset: along the handle bar from its centre (m); 0 on the vessel.
        nominal: the task's single fixed grasp (yaw 0, the spec's height, offset 0).
        X_pre: the stand-off on the approach line (outside the sash plane; beside the holder).
        X_grasp: where the fingers close (or, placing, open).
        X_lift: the object lifted off its support; on the handle, the sash moved to its target.
        X_carry: the end of the carry's first straight line (out of the station, lifted); above
            the holder the carry starts at ``X_lift``; on the handle, the retreat's end.
    """

    kind: Kind
    yaw: float
    height: float
    offset: float
    nominal: bool
    X_pre: np.ndarray
    X_grasp: np.ndarray
    X_lift: np.ndarray
    X_carry: np.ndarray

    @property
    def label(self) -> str:
        """One line for reports, e.g. ``"station yaw +60°, h 55 mm"``."""
        if self.kind is Kind.HANDLE:
            return f"handle offset {self.offset * 1e3:+.0f} mm"
        return f"{self.kind.value} yaw {math.degrees(self.yaw):+.0f}°, h {self.height * 1e3:.0f} mm"


def height_band(G: GraspGeometry) -> tuple[float, float]:
    """(lowest, highest) pad-centre height above the vessel's bottom (m) a grasp may use.

    Low: the pads' lower edge ``RIM_MARGIN`` above the holder's socket rim (the same grasp
    seats the vessel there) and the Hand-E's body ``FLOOR_MARGIN`` above the floor. High: the
    pads' upper edge ``TOP_MARGIN`` below the vessel's rim.
    """
    s = G.layout.spec
    lo = max(s.holder.depth + PAD_HALF_HEIGHT + RIM_MARGIN, HANDE_RADIUS + FLOOR_MARGIN)
    return lo, s.vessel.height - PAD_HALF_HEIGHT - TOP_MARGIN


def _yaws() -> list[float]:
    """0, then ±k·YAW_STEP out to YAW_MAX: the smaller turn first, + before −."""
    n = int(round(YAW_MAX / YAW_STEP))
    return [0.0] + [s * k * YAW_STEP for k in range(1, n + 1) for s in (1, -1)]


def _heights(G: GraspGeometry, first: float) -> list[float]:
    lo, hi = height_band(G)
    out = [first]
    for h in (first + HEIGHT_STEP, first - HEIGHT_STEP):
        if lo - 1e-9 <= h <= hi + 1e-9 and all(abs(h - x) > 1e-6 for x in out):
            out.append(h)
    return out


def _vessel(G: GraspGeometry, kind: Kind, yaw: float, height: float, bottom_W: np.ndarray | None) -> GraspCandidate:
    nominal = yaw == 0.0 and abs(height - G.layout.spec.vessel.grasp_height) < 1e-9
    if kind is Kind.STATION:
        return GraspCandidate(kind, yaw, height, 0.0, nominal,
                              X_pre=G.pre_vessel(bottom_W=bottom_W, yaw=yaw, height=height),
                              X_grasp=G.vessel_grasp(bottom_W, yaw=yaw, height=height),
                              X_lift=G.vessel_lifted(bottom_W, yaw=yaw, height=height),
                              X_carry=G.pre_vessel(lifted=True, bottom_W=bottom_W, yaw=yaw, height=height))
    X_lift = G.above_holder(yaw=yaw, height=height)
    return GraspCandidate(kind, yaw, height, 0.0, nominal, X_pre=G.holder_retreat(yaw=yaw, height=height),
                          X_grasp=G.holder_grasp(yaw=yaw, height=height), X_lift=X_lift, X_carry=X_lift)


def _ordered(G: GraspGeometry, kind: Kind, first: tuple[float, float] | None, heights: Sequence[float] | None,
             bottom_W: np.ndarray | None) -> tuple[GraspCandidate, ...]:
    yaw0, h0 = first or (0.0, G.layout.spec.vessel.grasp_height)
    seen: set[tuple[float, float]] = set()
    out: list[GraspCandidate] = []
    for h in (list(heights) if heights is not None else _heights(G, h0)):  # coarse (the turn) before fine (the height)
        for yaw in [yaw0, *_yaws()]:
            key = (round(yaw, 6), round(h, 6))
            if abs(yaw) <= YAW_MAX + 1e-9 and key not in seen:
                seen.add(key)
                out.append(_vessel(G, kind, yaw, h, bottom_W))
    return tuple(out)


def station_candidates(G: GraspGeometry, bottom_W: np.ndarray | None = None, *,
                       first: tuple[float, float] | None = None,
                       heights: Sequence[float] | None = None) -> tuple[GraspCandidate, ...]:
    """Grasps of the vessel standing at ``bottom_W`` (default: its place): ``first`` (yaw rad,
    height m; default the nominal), then every yaw at that height, then the other heights."""
    return _ordered(G, Kind.STATION, first, heights, bottom_W)


def holder_candidates(G: GraspGeometry, *, first: tuple[float, float] | None = None,
                      heights: Sequence[float] | None = None) -> tuple[GraspCandidate, ...]:
    """Grasps of the vessel seated in the holder, ordered like :func:`station_candidates`.
    Placing, the vessel is already in the fingers: pass ``heights=[its height]``."""
    return _ordered(G, Kind.HOLDER, first, heights, None)


def handle_candidates(G: GraspGeometry, opening: float, target: float) -> tuple[GraspCandidate, ...]:
    """Grips along the handle bar with the sash at ``opening`` (m), to move it to ``target`` (m):
    the bar's centre, then ±OFFSET_STEP, ±2·OFFSET_STEP … out to the usable reach."""
    reach = max(0.0, G.handle_reach - HANDLE_MARGIN)
    n = int(math.floor(reach / OFFSET_STEP + 1e-9))
    offsets = [0.0] + [s * k * OFFSET_STEP for k in range(1, n + 1) for s in (1, -1)]
    if reach - n * OFFSET_STEP > 0.25 * OFFSET_STEP:
        offsets += [reach, -reach]
    unique = list(dict.fromkeys(round(s, 6) for s in offsets))
    return tuple(GraspCandidate(Kind.HANDLE, 0.0, 0.0, s, s == 0.0, X_pre=G.pre_handle(opening, s),
                                X_grasp=G.handle(opening, s), X_lift=G.handle(target, s),
                                X_carry=G.pre_handle(target, s)) for s in unique)


def geometric_rejection(c: GraspCandidate, G: GraspGeometry) -> str | None:
    """Why ``c``'s approach cannot pass, from the geometry alone (no IK), or ``None``.

    Station: the approach axis must enter the station and cross the front frame (its plane and
    its inner face) at least the Hand-E's radius from either post — the body around the axis
    passes there, and its section by the plane is at least that wide. Holder: the approach must
    point away from the robot's base. Handle: the grip must stay off the bar's end supports.
    """
    a, p = c.X_grasp[:3, 2], c.X_grasp[:3, 3]
    if c.kind is Kind.STATION:
        R, o = G.layout.X_WS[:3, :3], G.layout.X_WS[:3, 3]
        a_S, p_S = R.T @ a, R.T @ (p - o)
        if a_S[0] < math.cos(math.radians(89.0)):
            return f"approach {math.degrees(c.yaw):+.0f}° does not enter the station"
        for x in (0.0, G.layout.spec.station.wall):  # the front frame's plane and its inner face
            y = p_S[1] - (p_S[0] - x) * a_S[1] / a_S[0]
            room = G.opening_half_width - abs(y)
            if room < HANDE_RADIUS:
                return (f"approach {math.degrees(c.yaw):+.0f}° crosses the front frame {abs(y) * 1e3:.0f} mm "
                        f"off-centre: {room * 1e3:.0f} mm to the post < the {HANDE_RADIUS * 1e3:.1f} mm Hand-E radius")
    elif c.kind is Kind.HOLDER:
        base = np.asarray(G.layout.bodies["robot"].xyz, float)
        if float(a[:2] @ (p[:2] - base[:2])) <= 0.0:
            return f"approach {math.degrees(c.yaw):+.0f}° points back at the robot"
    elif abs(c.offset) > G.handle_reach + 1e-9:
        return f"grip {c.offset * 1e3:+.0f} mm along the bar is on its end support"
    return None
