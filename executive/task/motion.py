"""Tunables of the motion pipeline: the task file's ``planning``, ``smoothing`` and ``cartesian`` sections.

Strict, frozen pydantic models (:class:`executive.task.types.Frozen`): an unknown key or a wrong
type is a :class:`~executive.errors.SpecError` naming the key path. Every default is
documented with its unit and why it has that value. SI units, rad.
"""

from __future__ import annotations

import math
from typing import Annotated, Self

from pydantic import Field, model_validator

from executive.robot import POSITION_LIMITS
from executive.task.types import Frozen, NonNegFloat, PosFloat, Vec6

__all__ = ["IKConfig", "PlanningConfig", "SmoothingConfig", "CartesianSpec"]


class IKConfig(Frozen):
    """Damped-least-squares inverse kinematics (a sub-section of ``planning``)."""

    position_tol: PosFloat = 1e-4  #: m; the issue asks ≤ 1e-4 m
    orientation_tol: PosFloat = 1e-3  #: rad; the issue asks ≤ 1e-3 rad
    max_iterations: Annotated[int, Field(ge=1)] = 200  #: per seed; ≈ 5–15 from a near seed, up to ≈ 150 next to a singularity
    seeds: Annotated[int, Field(ge=1)] = 24  #: restarts (current configuration first, then random)
    damping: NonNegFloat = 1e-3  #: λ₀² floor, so the step is defined at singularities
    damping_max: PosFloat = 0.05  #: λ² reached at manipulability 0 (damping grows as w → 0)
    manipulability_threshold: PosFloat = 0.01  #: w = √det(J Jᵀ) below which damping grows (m³·rad³ units)
    max_step: PosFloat = 0.5  #: rad; largest joint change per iteration (keeps DLS in its linear region)
    cartesian_step: PosFloat = 0.005  #: m; spacing of waypoints along a straight line
    cartesian_deviation: PosFloat = 1e-3  #: m; max distance of the TCP from the line, checked between waypoints
    cartesian_max_joint_step: PosFloat = 0.1  #: rad; a larger jump between line waypoints means a flip


class PlanningConfig(Frozen):
    """RRT* in the joint space, and the collision model it plans against (``planning``)."""

    #: s; wall-clock safety net only: the iteration budget ends a search (≈ 0.4 s at most here), and
    #: reaching this limit is a ``no_plan`` failure, so results never depend on the machine's load
    time_limit: PosFloat = 30.0
    max_iterations: Annotated[int, Field(ge=1)] = 3000  #: RRT* iterations; makes a seeded run reproducible
    refine_iterations: Annotated[int, Field(ge=0)] = 50  #: RRT* iterations kept after the first exact solution (≈ 3 ms each)
    #: rad; RRT* extension length (Euclidean, joint space). Long: the task's detours need one or
    #: two intermediate states ≈ 1–1.5 rad apart; short extensions (0.3 rad) took ≈ 50–1000
    #: iterations to escape the 4 cm slab above the bench the transits start in.
    range: PosFloat = 3.0
    #: probability of extending towards the goal. High: one valid intermediate state usually sees
    #: the goal directly (measured on the held-vessel transits: 0.1 → 6–400 iterations, 0.5 → 3–100).
    goal_bias: Annotated[float, Field(ge=0, le=1)] = 0.5
    #: rad; RRT* samples in the box spanned by start and goal grown by this on every joint (∩
    #: ``joint_bounds``): the detours of this cell stay within ≈ 0.5 rad of that box, and ±π on six
    #: joints is ≈ 10⁴ times its volume, so uniform samples there almost never help.
    sample_margin: PosFloat = 0.8
    #: m; no robot point moves more between checked states. 6 mm = 2 × padding: a contact missed
    #: between two checks penetrates the padded shape by ≤ 3 mm, so the real shapes never touch;
    #: tunnelling through the 6 mm glass would need a jump of 6 + 11 (finger) + 6 mm.
    max_point_step: PosFloat = 0.006
    padding: NonNegFloat = 0.003  #: m; robot shapes grown by this (margin for tracking error; < 5 mm finger gap)
    joint_bounds: Vec6 = (math.pi,) * 6  #: rad; ±bounds for the planner (URDF ±2π narrowed: see planner.py)
    simplify: bool = True  #: shortcut and smooth the path (then re-validated)
    ik: IKConfig = IKConfig()

    @model_validator(mode="after")
    def _bounds_in_limits(self) -> Self:
        for i, (b, lim) in enumerate(zip(self.joint_bounds, POSITION_LIMITS)):
            if not 0 < b <= lim + 1e-9:
                raise ValueError(f"joint_bounds[{i}]: must be in (0, {lim:.4f}] rad, got {b}")
        return self


class SmoothingConfig(Frozen):
    """Ruckig time parameterisation (``smoothing``).

    The UR5e's rated joint speed is π rad/s (180 °/s). A filled, open glass beaker is carried
    at about a quarter of that: 0.8 rad/s. UR publishes no joint acceleration limit; 2 rad/s²
    (reached in 0.4 s) and a jerk of 10 rad/s³ keep the liquid's surface tilt small (a lateral
    TCP acceleration of ≈ 0.8 m/s² at 0.4 m reach tilts a free surface by ≈ 4.7°).
    """

    velocity: Vec6 | PosFloat = 0.8  #: rad/s, per joint or one value for all
    acceleration: Vec6 | PosFloat = 2.0  #: rad/s²
    jerk: Vec6 | PosFloat = 10.0  #: rad/s³
    control_rate: PosFloat = 1000.0  #: Hz; the controllers' rate (1 kHz)
    blend: bool = True  #: pass through waypoints without stopping where that stays valid
    blend_velocity_fraction: Annotated[float, Field(ge=0, le=1)] = 0.6  #: waypoint speed as a share of the limit
    max_deviation: PosFloat = 0.05  #: rad; a blended segment may leave the straight chord by this much
    check_every: Annotated[int, Field(ge=1)] = 4  #: collision-check every n-th sample (1 ms × 0.8 rad/s ≪ 3 mm)

    def limits(self) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """(velocity, acceleration, jerk) as 6-tuples."""
        def six(v: tuple[float, ...] | float) -> tuple[float, ...]:
            return tuple(v) if isinstance(v, tuple) else (float(v),) * 6
        return six(self.velocity), six(self.acceleration), six(self.jerk)


class CartesianSpec(Frozen):
    """Straight-line TCP motions (approach, retreat, lifting the sash, lowering into the holder).

    Each runs on a jerk-limited profile along the line. Defaults are gentle: a filled
    glass vessel and a sash handle are moved at 5 cm/s.
    """

    speed: PosFloat = 0.05  #: m/s
    acceleration: PosFloat = 0.25  #: m/s²
    jerk: PosFloat = 2.5  #: m/s³
    window_opening: PosFloat = 0.25  #: how far the sash is raised (m)
    carry_speed: PosFloat = 0.15  #: m/s while carrying the open vessel between the station and the holder
    carry_acceleration: PosFloat = 0.5  #: m/s²: a free liquid surface tilts atan(0.5 / 9.81) ≈ 2.9°
    carry_jerk: PosFloat = 2.5  #: m/s³
    carry_clearance: PosFloat = 0.10  #: rise over a midpoint when the direct carry line is blocked (m)
    settle: PosFloat = 0.3  #: rest at the end of every line before the next action (s)
