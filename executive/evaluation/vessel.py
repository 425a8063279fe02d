"""Vessel metrics: tilt of the glass and of the liquid's free surface, peak accelerations and forces.

Pure functions (numpy only). The liquid-surface tilt is quasi-static: the angle between the
vessel's axis and −g_app, g_app = g − a the apparent gravity in the vessel. A free surface
follows g_app only as fast as its first slosh mode (:func:`slosh_frequency`, 3–4 Hz for a
250 mL beaker), so the acceleration fed to it is low-passed at that frequency: a sustained
acceleration tilts it fully, a millisecond knock (a set-down, a release) does not.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "GRAVITY",
    "slosh_frequency",
    "vessel_tilt",
    "liquid_surface_tilt",
    "peak_tilt",
    "peak_liquid_tilt",
    "peak_acceleration",
    "peak_force",
]

#: Standard gravity (m/s²), world −z; a run's own gravity comes from its task's ``sim.gravity``.
GRAVITY: tuple[float, float, float] = (0.0, 0.0, -9.81)


#: First zero of J1′, the Bessel function's derivative: the first antisymmetric slosh mode's wave number × R.
_XI_11 = 1.8412


def slosh_frequency(radius: float, depth: float, gravity: float = 9.81) -> float:
    """The first antisymmetric slosh mode of liquid in an upright circular cylinder, Hz.

    ω² = (g·ξ/R)·tanh(ξ·h/R), ξ = 1.8412 (linear potential-flow theory: Abramson, *The Dynamic
    Behavior of Liquids in Moving Containers*, NASA SP-106, 1966; Ibrahim, *Liquid Sloshing
    Dynamics*, 2005, ch. 2). 200 mL in a 66 mm bore: 3.7 Hz. An empty vessel (h = 0): 0.

    Args:
        radius: inner radius R, m (> 0). depth: liquid depth h, m (≥ 0). gravity: m/s².
    """
    if radius <= 0 or depth < 0:
        raise ValueError(f"slosh_frequency: needs R > 0 and h ≥ 0, got R = {radius}, h = {depth}")
    k = _XI_11 / radius
    return math.sqrt(gravity * k * math.tanh(k * depth)) / (2.0 * math.pi)


# --------------------------------------------------------------------------------------
# Vessel
# --------------------------------------------------------------------------------------


def _angle_between(u: FloatArray, v: FloatArray) -> FloatArray:
    """Angle between row vectors, rad; atan2 keeps small angles accurate."""
    cross = np.linalg.norm(np.cross(u, v), axis=-1)
    return np.arctan2(cross, np.sum(u * v, axis=-1))


def vessel_tilt(axis: ArrayLike) -> FloatArray:
    """Angle between the vessel axis and world +z.

    Args:
        axis: ``(N, 3)`` or ``(3,)`` vessel symmetry axis in world (any length > 0).

    Returns:
        ``(N,)`` or ``()`` rad.
    """
    a = np.asarray(axis, dtype=float)
    return _angle_between(a, np.broadcast_to([0.0, 0.0, 1.0], a.shape))


def liquid_surface_tilt(
    axis: ArrayLike, acc: ArrayLike, *, gravity: ArrayLike = GRAVITY
) -> FloatArray:
    """Quasi-static tilt of the liquid surface relative to the vessel.

    The angle between the vessel axis and −g_app = a − g (a free surface lies normal to the
    apparent gravity g_app = g − a).

    Args:
        axis: ``(N, 3)`` or ``(3,)`` vessel axis in world.
        acc: ``(N, 3)`` or ``(3,)`` vessel linear acceleration in world, m/s².
        gravity: ``(3,)`` world gravity, m/s².

    Returns:
        ``(N,)`` or ``()`` rad.
    """
    a = np.asarray(axis, dtype=float)
    up_apparent = np.asarray(acc, dtype=float) - np.asarray(gravity, dtype=float)
    return _angle_between(a, np.broadcast_to(up_apparent, a.shape))


def _peak(x: FloatArray) -> float:
    return float(np.max(x)) if x.size else math.nan


def peak_tilt(axis: ArrayLike) -> float:
    """Peak vessel tilt, rad, of ``(N, 3)`` axis samples."""
    return _peak(vessel_tilt(axis))


def peak_liquid_tilt(axis: ArrayLike, acc: ArrayLike, *, gravity: ArrayLike = GRAVITY) -> float:
    """Peak liquid-surface tilt, rad (see :func:`liquid_surface_tilt`)."""
    return _peak(liquid_surface_tilt(axis, acc, gravity=gravity))


def peak_acceleration(acc: ArrayLike) -> float:
    """Peak ‖a‖, m/s², of ``(N, 3)`` acceleration samples."""
    return _peak(np.linalg.norm(np.asarray(acc, dtype=float), axis=-1))


def peak_force(force: ArrayLike) -> float:
    """Peak force magnitude, N, of ``(N,)`` magnitudes or ``(N, 3)`` vectors."""
    f = np.asarray(force, dtype=float)
    return _peak(np.abs(f) if f.ndim == 1 else np.linalg.norm(f, axis=-1))
