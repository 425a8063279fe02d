"""The paper's published values, as data — for comparison, never as targets to force.

Transcribed from the seed LaTeX (``shared/seed/000_70c5412aa4221ea4.txt``): Table
"COMPARISON OF SIMULATION RESULTS" (``tab:controller_comparison_reduced``), Table
"COMPARISON OF EXPERIMENTATION RESULTS" (``tab:controller_comparison``) and the thresholds
stated in the text after the simulation table. Keys are the keys of
:func:`executive.evaluation.metrics.evaluate_run`'s output, so a measured run and a paper
row are looked up the same way; per-joint rows are tuples over θ1…θ6, Cartesian rows over
(x, y, z) in m and (α, β, γ) in rad. Entries printed as ``0.7×10⁻⁴`` are kept as 0.7e-4.

The paper does not say at which rate its successive-difference rows were computed, nor its
α, β, γ convention; our definitions are in :mod:`executive.evaluation.metrics`.

Inconsistencies in the source, kept as printed:
* Simulation text: NMBSMC Cartesian RMSE "up to 5.3·10⁻³ m", but the table's NMBSMC y is
  3.5·10⁻² m (z is 5.3·10⁻³).
* Experiment text: NMBSMC and PID Cartesian errors "up to 6.2·10⁻² m and 6.1·10⁻¹ m";
  6.2·10⁻² is NMBSMC's β (rad) — its largest position entry is y = 5.8·10⁻² m.
* The text says MBSMC attains every threshold, yet its simulated velocity continuity
  (up to 3.0·10⁻³ rad/s) exceeds the 1·10⁻³ rad/s threshold on four joints, and its
  acceleration profile on θ3 (5.3·10⁻³ rad/s²) exceeds 5·10⁻³.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

__all__ = [
    "CONTROLLERS",
    "JOINTS",
    "CARTESIAN_POSITION_AXES",
    "CARTESIAN_ANGLE_AXES",
    "JOINT_ROWS",
    "SIMULATION",
    "EXPERIMENT",
    "THRESHOLDS",
]

CONTROLLERS: tuple[str, ...] = ("MBSMC", "NMBSMC", "PID")
JOINTS: tuple[str, ...] = ("θ1", "θ2", "θ3", "θ4", "θ5", "θ6")
CARTESIAN_POSITION_AXES: tuple[str, ...] = ("x", "y", "z")
CARTESIAN_ANGLE_AXES: tuple[str, ...] = ("α", "β", "γ")

#: The per-joint rows of both tables, in the paper's order, with the paper's row names.
JOINT_ROWS: Mapping[str, str] = MappingProxyType(
    {
        "joint_rmse_rad": "RMSE of joint motions (rad)",
        "velocity_continuity_rad_s": "Velocity Continuity (rad/s)",
        "acceleration_profile_rad_s2": "Acceleration Profile (rad/s^2)",
        "jerk_profile_rad_s3": "Jerk Profile (rad/s^3)",
        "snap_profile_rad_s4": "Snap Profile (rad/s^4)",
        "steady_state_error_rad": "Steady state error (rad)",
    }
)

Table = Mapping[str, Mapping[str, tuple[float, ...]]]


def _table(rows: dict[str, dict[str, tuple[float, ...]]]) -> Table:
    return MappingProxyType({c: MappingProxyType(v) for c, v in rows.items()})


# Table "COMPARISON OF SIMULATION RESULTS" (\label{tab:controller_comparison_reduced}).
SIMULATION: Table = _table(
    {
        "MBSMC": {
            "joint_rmse_rad": (2.8e-4, 6.0e-4, 2.1e-4, 4.1e-4, 0.7e-4, 2.0e-4),
            "velocity_continuity_rad_s": (2.1e-3, 2.9e-3, 3.0e-3, 2.0e-3, 3.1e-4, 4.0e-4),
            "acceleration_profile_rad_s2": (4.1e-3, 5.0e-3, 5.3e-3, 3.8e-3, 2.9e-4, 3.7e-4),
            "jerk_profile_rad_s3": (2.0e-4, 4.0e-4, 1.6e-3, 1.9e-3, 1.4e-4, 2.0e-4),
            "snap_profile_rad_s4": (0.9e-4, 0.7e-4, 2.8e-4, 1.3e-4, 0.5e-4, 0.3e-4),
            "steady_state_error_rad": (0.3e-4, 0.7e-4, 0.5e-4, 0.6e-4, 0.2e-4, 2.0e-4),
            "cartesian_rmse_m": (2.6e-3, 1.3e-3, 2.9e-3),
            "cartesian_rmse_rad": (1.9e-3, 1.5e-3, 2.0e-3),
        },
        "NMBSMC": {
            "joint_rmse_rad": (2.1e-3, 1.6e-3, 3.2e-4, 3.4e-3, 2.1e-4, 1.2e-4),
            "velocity_continuity_rad_s": (4.2e-3, 3.0e-3, 1.1e-2, 2.5e-3, 1.6e-3, 3.2e-2),
            "acceleration_profile_rad_s2": (5.4e-3, 1.3e-2, 4.2e-3, 1.9e-2, 3.8e-3, 2.9e-2),
            "jerk_profile_rad_s3": (6.0e-3, 9.0e-3, 2.1e-3, 4.3e-3, 1.6e-2, 1.9e-3),
            "snap_profile_rad_s4": (3.0e-3, 1.3e-2, 2.2e-3, 1.2e-2, 3.2e-2, 1.6e-3),
            "steady_state_error_rad": (6.0e-3, 9.0e-3, 1.8e-3, 3.5e-2, 2.1e-3, 5.9e-3),
            "cartesian_rmse_m": (1.7e-2, 3.5e-2, 5.3e-3),
            "cartesian_rmse_rad": (2.9e-3, 4.1e-2, 2.9e-3),
        },
        "PID": {
            "joint_rmse_rad": (1.3e-1, 5.2e-1, 3.3e-2, 7.1e-2, 1.0e-3, 4.2e-3),
            "velocity_continuity_rad_s": (4.1e-2, 5.1e-1, 3.3e-2, 1.0e-2, 3.2e-3, 3.8e-2),
            "acceleration_profile_rad_s2": (1.4e-1, 4.9e-2, 1.0e-2, 1.3e-1, 0.3e-1, 5.6e-2),
            "jerk_profile_rad_s3": (1.5e-1, 2.0e-2, 6.0e-3, 9.0e-3, 1.0e-1, 3.6e-3),
            "snap_profile_rad_s4": (2.0e-2, 1.8e-1, 3.3e-2, 3.0e-2, 2.6e-1, 5.6e-2),
            "steady_state_error_rad": (9.0e-3, 1.8e-2, 2.9e-2, 4.3e-2, 4.0e-2, 4.4e-2),
            "cartesian_rmse_m": (1.1e-2, 5.3e-2, 5.7e-2),
            "cartesian_rmse_rad": (1.9e-2, 1.0e-2, 4.4e-2),
        },
    }
)

# Table "COMPARISON OF EXPERIMENTATION RESULTS" (\label{tab:controller_comparison}).
EXPERIMENT: Table = _table(
    {
        "MBSMC": {
            "joint_rmse_rad": (4.3e-4, 8.1e-4, 3.8e-4, 5.9e-4, 1.2e-4, 3.1e-4),
            "velocity_continuity_rad_s": (3.5e-3, 4.2e-3, 5.2e-3, 3.1e-3, 5.6e-4, 7.4e-4),
            "acceleration_profile_rad_s2": (6.8e-3, 7.2e-3, 8.5e-3, 6.1e-3, 5.1e-4, 6.2e-4),
            "jerk_profile_rad_s3": (3.5e-4, 7.2e-4, 2.8e-3, 3.1e-3, 2.6e-4, 3.4e-4),
            "snap_profile_rad_s4": (1.5e-4, 1.2e-4, 4.8e-4, 2.1e-4, 0.9e-4, 0.6e-4),
            "steady_state_error_rad": (0.5e-4, 1.2e-4, 0.8e-4, 1.1e-4, 0.3e-4, 3.4e-4),
            "cartesian_rmse_m": (4.5e-3, 2.2e-3, 4.8e-3),
            "cartesian_rmse_rad": (3.1e-3, 2.6e-3, 3.4e-3),
        },
        "NMBSMC": {
            "joint_rmse_rad": (3.0e-3, 2.5e-3, 4.9e-4, 5.8e-3, 3.5e-4, 1.8e-4),
            "velocity_continuity_rad_s": (7.0e-3, 5.1e-3, 2.0e-2, 4.1e-3, 2.7e-3, 5.6e-2),
            "acceleration_profile_rad_s2": (9.1e-3, 2.2e-2, 7.1e-3, 3.1e-2, 6.3e-3, 4.9e-2),
            "jerk_profile_rad_s3": (1.0e-2, 1.5e-2, 3.5e-3, 7.2e-3, 2.8e-2, 3.1e-3),
            "snap_profile_rad_s4": (5.0e-3, 2.3e-2, 3.8e-3, 2.0e-2, 5.5e-2, 2.8e-3),
            "steady_state_error_rad": (1.0e-2, 1.5e-2, 3.0e-3, 5.9e-2, 3.5e-3, 9.8e-3),
            "cartesian_rmse_m": (2.9e-2, 5.8e-2, 8.8e-3),
            "cartesian_rmse_rad": (4.9e-3, 6.2e-2, 7.1e-3),
        },
        "PID": {
            "joint_rmse_rad": (2.5e-1, 9.1e-1, 5.8e-2, 1.2e-1, 1.6e-3, 7.4e-3),
            "velocity_continuity_rad_s": (7.5e-2, 8.8e-1, 5.8e-2, 1.8e-2, 5.6e-3, 6.4e-2),
            "acceleration_profile_rad_s2": (2.5e-1, 8.1e-2, 1.8e-2, 2.2e-1, 0.6e-1, 9.4e-2),
            "jerk_profile_rad_s3": (2.6e-1, 3.4e-2, 1.0e-2, 1.5e-2, 1.8e-1, 6.1e-3),
            "snap_profile_rad_s4": (3.5e-2, 3.1e-1, 5.8e-2, 5.2e-2, 4.6e-1, 9.4e-2),
            "steady_state_error_rad": (1.5e-2, 3.1e-2, 4.8e-2, 7.2e-2, 6.6e-2, 7.4e-2),
            "cartesian_rmse_m": (4.3e-2, 7.8e-2, 6.1e-1),
            "cartesian_rmse_rad": (2.8e-1, 9.7e-2, 8.1e-2),
        },
    }
)

# Thresholds for chemical-lab manipulation, from the paragraph after the simulation table
# ("To establish meaningful interpretation of the reported metrics, performance thresholds
# were defined …"). Each is a strict upper bound ("below") on every joint / axis.
THRESHOLDS: Mapping[str, float] = MappingProxyType(
    {
        "joint_rmse_rad": 5e-3,
        "velocity_continuity_rad_s": 1e-3,
        "acceleration_profile_rad_s2": 5e-3,
        "jerk_profile_rad_s3": 5e-3,
        "snap_profile_rad_s4": 5e-3,
        "cartesian_rmse_m": 5e-3,
    }
)
