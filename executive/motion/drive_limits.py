"""What a held vessel of liquid allows of the base's limits, and the check of a timed drive against it.

The vessel, held upright, accelerates with the base (and, held off the base's centre, with its
turns: r·α along, r·ω² towards the centre). Its liquid is the first slosh mode
(:class:`~executive.evaluation.slosh.SloshModel`, the judges' own model, here run on what the
robot believes of its vessel):

* :func:`carry_limits` lowers the base's linear acceleration (and jerk, the profile's shape kept)
  until rest-to-rest straight drives of several lengths keep the asked headroom below the rim,
  and the grip holds the vessel's weight and inertia;
* :func:`wave_along` predicts the wave along a timed drive itself, turns included, and
  :func:`slowed_until_safe` slows a drive (accelerations and jerks by :data:`SLOW_DOWN` at a time)
  until it keeps the headroom: a drive that would spill is slowed, not run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from executive.evaluation.slosh import SloshModel
from executive.motion.navigation import RIDGEBACK, BaseLimits, BaseTrajectory, Pose, time_path
from executive.outcome import Outcome, Reason

__all__ = ["carry_limits", "wave_along", "slowed_until_safe", "CARRY_DISTANCES", "SLOW_DOWN"]

#: m, the drives :func:`carry_limits` tries besides its ``distance`` (the wave's response depends on how
#: the profile's phases fall against the mode's period, hence on the length).
CARRY_DISTANCES = (0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0)


def _drive(slosh: SloshModel, limits: BaseLimits, distance: float, gravity: float) -> tuple[float, float]:
    """(least headroom, peak wave) (m) over a rest-to-rest drive of ``distance`` m and 1.5 periods after it."""
    out, traj = time_path([(0.0, 0.0, 0.0), (distance, 0.0, 0.0)], limits, slosh.dt)
    if traj is None:
        raise ValueError(f"carry_limits: the {distance} m drive cannot be timed: {out.detail}")
    tail = np.zeros(int(math.ceil(1.5 / (slosh.frequency * slosh.dt))))
    a_mean = np.concatenate([np.diff(traj.vel[:, 0]) / slosh.dt, tail])  # the mean over each cycle, as slosh.py wants
    slosh.reset()
    room, peak = math.inf, 0.0
    for a in a_mean:
        w = slosh.step_slopes(-a / gravity, 0.0)  # level vessel: the slope of the apparent gravity, −a/g
        room, peak = min(room, slosh.freeboard - slosh.margin - w), max(peak, w)
    slosh.reset()
    return room, peak


def carry_limits(slosh: SloshModel, *, base: BaseLimits = RIDGEBACK, grip_capacity: float | None = None,
                 vessel_mass: float | None = None, gravity: float = 9.81, margin: float = 0.0,
                 distance: float = 1.0) -> tuple[BaseLimits, dict]:
    """The limits a drive with a held, upright vessel may use: ``base`` with a_lin (and j_lin in proportion,
    the profile's shape kept) lowered until (1) over rest-to-rest straight drives of ``distance`` and of each
    of :data:`CARRY_DISTANCES` m, timed by :func:`time_path` at the limits, the wave stays ``margin`` m or more
    below the model's spill threshold (freeboard − its ``margin``) at every cycle (``step_slopes(−a/g, 0)``,
    a the profile's mean acceleration over the cycle) and for 1.5 periods after the stop (``margin = 0``:
    never ``spill_risk``); and (2) vessel_mass·√(g² + a²) ≤ grip_capacity (N, with its safety factor), when
    both are given. Bisection on the acceleration scale to 1 %, on the safe side (the worst drive is taken as
    monotone in the scale; the result itself is checked); ``base`` itself when it satisfies both; ``slosh`` is
    left reset. Yaw limits are unchanged: what a turn does to the vessel (r·α, r·ω²) depends on where it is held.

    Returns:
        (limits, figures): ``binding`` ('base', 'slosh' or 'grip'), ``scale``, ``a_lin`` (m/s²), ``freeboard``,
        and on the worst drive at those limits ``peak_wave``, ``headroom`` (least), ``worst_distance`` (all m).

    Raises:
        ValueError: the grip cannot hold the weight, or no acceleration ≥ 0.1 % of ``base``'s keeps the margin.
    """
    lengths = sorted({float(distance), *CARRY_DISTANCES})

    def worst(k: float) -> tuple[float, float, float]:
        lim = replace(base, a_lin=base.a_lin * k, j_lin=base.j_lin * k)
        return min((*_drive(slosh, lim, d, gravity), d) for d in lengths)

    hi, binding = 1.0, "base"
    if grip_capacity is not None and vessel_mass is not None:
        if grip_capacity <= vessel_mass * gravity:
            raise ValueError(f"carry_limits: a grip of {grip_capacity} N cannot hold {vessel_mass} kg at rest")
        a_grip = math.sqrt((grip_capacity / vessel_mass) ** 2 - gravity**2)
        hi, binding = (a_grip / base.a_lin, "grip") if a_grip < base.a_lin else (hi, binding)
    at = worst(hi)
    if at[0] < margin:
        binding, lo, at_lo = "slosh", hi, at
        while at_lo[0] < margin:  # halve to a safe scale, then bisect (geometrically) down to 1 %
            hi, lo = lo, 0.5 * lo
            if lo < 1e-3:
                raise ValueError(f"carry_limits: no acceleration down to {lo * base.a_lin:.4f} m/s² keeps {margin} m "
                                 f"below the spill threshold (freeboard {slosh.freeboard} m)")
            at_lo = worst(lo)
        while hi > 1.01 * lo:
            mid = math.sqrt(lo * hi)
            at_mid = worst(mid)
            lo, hi, at_lo = (mid, hi, at_mid) if at_mid[0] >= margin else (lo, mid, at_lo)
        hi, at = lo, at_lo
    limits = base if hi == 1.0 else replace(base, a_lin=base.a_lin * hi, j_lin=base.j_lin * hi)
    return limits, {"binding": binding, "scale": hi, "a_lin": limits.a_lin, "peak_wave": at[1], "headroom": at[0],
                    "freeboard": slosh.freeboard, "worst_distance": at[2]}


SLOW_DOWN = 0.8  #: the factor on accelerations and jerks per slowing of a drive that would spill


def wave_along(slosh: SloshModel, traj: BaseTrajectory, held_B: tuple[float, float], gravity: float = 9.81
               ) -> tuple[float, float]:
    """(least headroom, peak wave) (m) of the liquid in a vessel held at ``held_B`` (m, base frame) along ``traj``
    and 1.5 slosh periods after it: the vessel's acceleration from its own path in the world (the base's
    translation plus the turn's lever), resolved on the base's axes, as the mean over each cycle."""
    if abs(slosh.dt - traj.dt) > 1e-12:
        raise ValueError(f"wave_along: the slosh model's dt {slosh.dt} s differs from the drive's {traj.dt} s")
    x, y, yaw = traj.pose.T
    c, s = np.cos(yaw), np.sin(yaw)
    px, py = x + c * held_B[0] - s * held_B[1], y + s * held_B[0] + c * held_B[1]  # the vessel, world
    vx, vy = np.gradient(px, traj.dt), np.gradient(py, traj.dt)
    ax, ay = np.diff(vx) / traj.dt, np.diff(vy) / traj.dt
    a1, a2 = c[1:] * ax + s[1:] * ay, -s[1:] * ax + c[1:] * ay  # on the vessel's (the base's) axes
    tail = int(math.ceil(1.5 / (slosh.frequency * slosh.dt)))
    slosh.reset()
    room, peak = math.inf, 0.0
    for k in range(len(a1) + tail):
        s1, s2 = (-a1[k] / gravity, -a2[k] / gravity) if k < len(a1) else (0.0, 0.0)
        w = slosh.step_slopes(s1, s2)
        room, peak = min(room, slosh.freeboard - slosh.margin - w), max(peak, w)
    slosh.reset()
    return room, peak


def slowed_until_safe(waypoints: Sequence[Pose], limits: BaseLimits, slosh: SloshModel, held_B: tuple[float, float],
                      *, margin: float, gravity: float = 9.81, tries: int = 20
                      ) -> tuple[Outcome, BaseTrajectory | None, BaseLimits]:
    """The drive timed at ``limits``, slowed by :data:`SLOW_DOWN` until :func:`wave_along` keeps ``margin`` (m).

    Returns the timing's outcome (its metrics: ``peak_wave``, ``headroom``, ``slowed`` (times)), the trajectory
    and the limits it used; ``spill_risk`` with the figures when ``tries`` slowings do not suffice."""
    lim = limits
    for k in range(tries + 1):
        out, traj = time_path(waypoints, lim, slosh.dt)
        if traj is None:
            return out, None, lim
        room, peak = wave_along(slosh, traj, held_B, gravity)
        if room >= margin:
            return (Outcome.ok(out.detail, **out.metrics, peak_wave=peak, headroom=room, slowed=k), traj, lim)
        lim = lim.scaled(SLOW_DOWN)
    return (Outcome.fail(Reason.SPILL_RISK, f"the drive would spill even slowed {tries} times: the wave comes "
                                            f"{-room * 1e3:.1f} mm past {margin * 1e3:.1f} mm below the spill "
                                            f"threshold (freeboard {slosh.freeboard * 1e3:.1f} mm)",
                         peak_wave=peak, headroom=room), None, lim)
