"""Metrics: pure functions over logged samples (numpy only — no simulator, no Pinocchio).

Conventions
-----------
Time runs along axis 0: ``t`` is ``(N,)`` in s, joint arrays are ``(N, k)`` (k = 6 for the
UR5e) in rad, rad/s or N·m, Cartesian positions ``(N, 3)`` in m, rotations ``(N, 3, 3)``
(world ← frame). Tracking error uses the paper's sign, ``e = q − q_d``. Logs must be
uniformly sampled (the control loop's fixed period); :func:`evaluate_run` rejects others.

The paper's smoothness metrics, made precise
--------------------------------------------
The paper says only that velocity continuity (rad/s), acceleration profile (rad/s²), jerk
(rad/s³) and snap (rad/s⁴) were "calculated by determining the maximum difference between
successive joint values". Read as a peak velocity, its MBSMC value of 3·10⁻³ rad/s would
make a 45° move last over four minutes; the name "continuity" and the units point instead
to the largest jump of each derivative signal between successive samples. So, with the
measured joint angle ``q`` on a uniform grid of period Δt = 1/f_e and Δ the forward
difference, ``D¹q = Δq/Δt, D²q = Δ²q/Δt², …`` and

    velocity continuity   VC = max_k |Δ(D¹q)[k]| = max |Δ²q| / Δt      (rad/s)
    acceleration profile  AP = max_k |Δ(D²q)[k]| = max |Δ³q| / Δt²     (rad/s²)
    jerk profile          JP = max_k |Δ(D³q)[k]| = max |Δ⁴q| / Δt³     (rad/s³)
    snap profile          SP = max_k |Δ(D⁴q)[k]| = max |Δ⁵q| / Δt⁴     (rad/s⁴)

per joint (:func:`successive_difference_profile`). Derivatives come from the measured
angle, not from logged velocities, as the paper's wording implies.

**These values depend on the rate.** For motion smooth on the scale of Δt,
Δ(Dⁿq) ≈ q⁽ⁿ⁺¹⁾·Δt, so each metric ≈ max|q⁽ⁿ⁺¹⁾| / f_e and halves when f_e doubles;
only a true jump of height h in the n-th derivative reads h at every rate. Values are
comparable only at one f_e, which every report states (``eval_rate_hz``).

The evaluation rate is f_e ≈ 100 Hz, reached by keeping every m-th logged sample with
m = max(1, round(f_log / 100 Hz)) (1 kHz → 100 Hz, 240 Hz → 120 Hz). Why decimate and not
interpolate: linear interpolation between 240 Hz samples adds an error of up to q̈·h²/8 whose
phase cycles from one output sample to the next, and the fifth difference behind SP
multiplies it by 32·f_e⁴ — thousands of rad/s⁴ of pure artefact. Why ~100 Hz: the round-off
floor of SP is about 32·ε·|q|·f_e⁴ (ε = 2.2·10⁻¹⁶, |q| ≈ π), 2·10⁻⁶ rad/s⁴ at 100 Hz but
2·10⁻² rad/s⁴ at 1 kHz, above the paper's 5·10⁻³ threshold; and 100 Hz keeps the Nyquist
frequency (50 Hz) five times above the 10 Hz motion band SPARC uses. There is no anti-alias
filter: chatter above f_e/2 folds into the band and still counts as roughness.

Rate-independent smoothness
---------------------------
These converge as Δt → 0 for band-limited motion, so they compare across rates:

* RMS jerk ``sqrt(mean (Δ³x/Δt³)²)`` per axis (rad/s³ or m/s³). For A·sin ωt it is A·ω³/√2
  up to a relative error ≈ (ωΔt)²/8.
* LDLJ, log dimensionless jerk (Hogan & Sternad 2009; Balasubramanian et al. 2015) of a
  speed profile v: ``−ln( T³/v_peak² · ∫ (d²v/dt²)² dt )`` over the window length T.
  Dimensionless; closer to zero is smoother; a minimum-jerk reach gives −ln(720/1.875²).
* SPARC, spectral arc length (Balasubramanian et al. 2015, as in the authors' reference
  code): the negative arc length of the Fourier magnitude spectrum of v, normalised to its
  peak, zero-padded to 2^(⌈log₂N⌉ + 4) points, over the band from the first to the last
  frequency ≤ 10 Hz where the magnitude is ≥ 0.05, frequency normalised to that band.
  Closer to zero is smoother.

Speed profiles are the joint-space speed ‖q̇‖₂ (rad/s) and the TCP speed ‖ṗ‖ (m/s), both by
central differences of positions on the evaluation grid. LDLJ and SPARC are defined for one
discrete movement; over a whole run they fold every sub-movement (and rest) in, so per-step
slices are the meaningful use.

Tracking, effort, vessel
------------------------
* RMSE ``sqrt(mean_k e[k]²)`` over the samples of the slice (a time average, as samples are
  uniform).
* Steady-state error: mean |e| per joint over the settling window — the last
  ``window_s`` (0.5 s) of the slice, clipped to start no earlier than the reference comes to
  rest (the first sample after which max_j |q̇_d,j| ≤ 10⁻⁶ rad/s holds to the end). No
  window (reference still moving at the end) gives NaN.
* Cartesian: position error p − p_ref per world axis (m). Orientation error is the rotation
  vector of R_ref⊤·R — the TCP's rotation relative to its reference, in the reference TCP
  frame — split on that frame's x, y, z axes as α, β, γ (rad). It has no wrapping or gimbal
  lock and equals roll/pitch/yaw errors to first order. (The paper does not state its
  convention.)
* Effort ``∫τ² dt`` (N²·m²·s) and ``∫|τ| dt`` (N·m·s), trapezoidal, per joint and summed.
* Chattering index: the fraction of the torque's variation energy above f_c = 10 Hz — the
  one-sided DFT power above f_c over the total, after removing the line through the end
  samples (which suppresses end-point leakage). 0 for smooth torque, → 1 for switching.
  Rate-aware: the cutoff is in Hz, so it measures the same physical band at any log rate
  ≥ 2·f_c. Its magnitude companion is the RMS of that above-cutoff part (N·m).
* Saturation fraction: the fraction of samples with |τ_i| ≥ τ_limit,i − 10⁻⁶ N·m.
* Vessel tilt: the angle between the vessel axis and world +z. Liquid-surface tilt: the angle
  between the vessel axis and −g_app, where g_app = g − a is the apparent gravity in the
  vessel (g = (0, 0, −9.81) m/s², a the vessel's world acceleration); a quasi-static free
  surface lies normal to g_app. Upright with lateral a it is atan(|a|/g); it ignores sloshing.

References: S. Balasubramanian, A. Melendez-Calderon, A. Roby-Brami, E. Burdet, "On the
analysis of movement smoothness", J. NeuroEng. Rehabil. 12:112, 2015.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "RunLog",
    "evaluate_run",
    # joint tracking
    "rmse",
    "settling_mask",
    "steady_state_error",
    # the paper's successive-difference metrics
    "evaluation_stride",
    "finite_difference",
    "max_successive_difference",
    "successive_difference_profile",
    # rate-independent smoothness
    "rms_jerk",
    "speed_profile",
    "ldlj",
    "sparc",
    # Cartesian
    "rotation_vector",
    "orientation_error",
    # effort
    "effort_squared",
    "effort_abs",
    "chattering_index",
    "chatter_rms",
    "saturation_fraction",
    # vessel
    "vessel_tilt",
    "liquid_surface_tilt",
    "peak_tilt",
    "peak_liquid_tilt",
    "peak_acceleration",
    "peak_force",
    # defaults
    "EVAL_RATE_HZ",
    "SETTLE_WINDOW_S",
    "REST_SPEED",
    "CHATTER_CUTOFF_HZ",
    "SATURATION_ATOL",
    "GRAVITY",
    "SUCCESSIVE_DIFFERENCE_KEYS",
    "SPARC_AMPLITUDE_THRESHOLD",
    "SPARC_CUTOFF_HZ",
    "SPARC_PAD_LEVEL",
]

FloatArray = NDArray[np.float64]

#: Target rate of the paper's successive-difference metrics (Hz); see the module docstring.
EVAL_RATE_HZ: float = 100.0
#: Length of the steady-state window at the end of a slice (s).
SETTLE_WINDOW_S: float = 0.5
#: Reference speed at or below which the reference counts as at rest (rad/s).
REST_SPEED: float = 1e-6
#: Cutoff above which torque content counts as chatter (Hz).
CHATTER_CUTOFF_HZ: float = 10.0
#: Tolerance below the limit at which a torque counts as saturated (N·m).
SATURATION_ATOL: float = 1e-6
#: World gravity (m/s²), as the simulated scene sets it.
GRAVITY: tuple[float, float, float] = (0.0, 0.0, -9.81)
#: SPARC parameters of Balasubramanian et al. (2015).
SPARC_AMPLITUDE_THRESHOLD: float = 0.05
SPARC_CUTOFF_HZ: float = 10.0
SPARC_PAD_LEVEL: int = 4

_TIME_TOL_S = 1e-9  # slack for comparing sample times against window edges


# --------------------------------------------------------------------------------------
# Joint tracking
# --------------------------------------------------------------------------------------


def rmse(error: ArrayLike) -> FloatArray:
    """Root-mean-square of ``error`` over samples.

    Args:
        error: ``(N,)`` or ``(N, k)`` error samples (any unit).

    Returns:
        ``()`` or ``(k,)``, same unit as ``error``.
    """
    e = np.asarray(error, dtype=float)
    return np.sqrt(np.mean(e**2, axis=0))


def settling_mask(
    t: ArrayLike,
    ref_velocity: ArrayLike,
    *,
    window_s: float = SETTLE_WINDOW_S,
    rest_speed: float = REST_SPEED,
) -> NDArray[np.bool_]:
    """Samples in the steady-state window: the last ``window_s`` after the reference rests.

    Args:
        t: ``(N,)`` sample times, s, increasing.
        ref_velocity: ``(N,)`` or ``(N, k)`` reference velocity, rad/s.
        window_s: window length, s.
        rest_speed: max |reference velocity| that counts as rest, rad/s.

    Returns:
        ``(N,)`` bool; all False when the reference is still moving at the last sample.
    """
    tt = np.asarray(t, dtype=float)
    v = np.abs(np.asarray(ref_velocity, dtype=float).reshape(tt.size, -1))
    moving = np.max(v, axis=1) > rest_speed
    if tt.size == 0 or moving[-1]:
        return np.zeros(tt.size, dtype=bool)
    moving_idx = np.flatnonzero(moving)
    t_rest = tt[moving_idx[-1] + 1] if moving_idx.size else tt[0]
    start = max(t_rest, tt[-1] - window_s)
    return tt >= start - _TIME_TOL_S


def steady_state_error(
    t: ArrayLike,
    error: ArrayLike,
    ref_velocity: ArrayLike,
    *,
    window_s: float = SETTLE_WINDOW_S,
    rest_speed: float = REST_SPEED,
) -> FloatArray:
    """Mean |error| over the settling window (see :func:`settling_mask`).

    Args:
        t: ``(N,)`` sample times, s.
        error: ``(N,)`` or ``(N, k)`` tracking error q − q_d, rad.
        ref_velocity: ``(N,)`` or ``(N, k)`` reference velocity q̇_d, rad/s.
        window_s: window length, s.
        rest_speed: reference speed that counts as rest, rad/s.

    Returns:
        ``()`` or ``(k,)`` in rad; NaN when there is no settling window.
    """
    e = np.abs(np.asarray(error, dtype=float))
    mask = settling_mask(t, ref_velocity, window_s=window_s, rest_speed=rest_speed)
    if not mask.any():
        return np.full(e.shape[1:], np.nan)
    return np.mean(e[mask], axis=0)


# --------------------------------------------------------------------------------------
# The paper's successive-difference metrics (rate-dependent by construction)
# --------------------------------------------------------------------------------------


def evaluation_stride(log_rate_hz: float, target_rate_hz: float = EVAL_RATE_HZ) -> int:
    """Integer decimation factor m bringing ``log_rate_hz`` closest to ``target_rate_hz``.

    The evaluation rate is then ``log_rate_hz / m``; never above the log rate.
    """
    if log_rate_hz <= 0 or target_rate_hz <= 0:
        raise ValueError("rates must be positive")
    return max(1, int(round(log_rate_hz / target_rate_hz)))


def finite_difference(x: ArrayLike, rate_hz: float, order: int) -> FloatArray:
    """The ``order``-th derivative by repeated forward differences, ``Δⁿx · fⁿ``.

    Args:
        x: ``(N,)`` or ``(N, k)`` uniformly sampled signal.
        rate_hz: sample rate f, Hz.
        order: derivative order n ≥ 1.

    Returns:
        ``(N − n,)`` or ``(N − n, k)``, unit of ``x`` per sⁿ.
    """
    return np.diff(np.asarray(x, dtype=float), n=order, axis=0) * rate_hz**order


def max_successive_difference(x: ArrayLike) -> FloatArray:
    """``max_k |x[k+1] − x[k]|`` along axis 0.

    Args:
        x: ``(N,)`` or ``(N, k)``.

    Returns:
        ``()`` or ``(k,)``, unit of ``x``; NaN when N < 2.
    """
    a = np.asarray(x, dtype=float)
    if a.shape[0] < 2:
        return np.full(a.shape[1:], np.nan)
    return np.max(np.abs(np.diff(a, axis=0)), axis=0)


#: Output keys of :func:`successive_difference_profile`, by derivative order 1…4.
SUCCESSIVE_DIFFERENCE_KEYS: tuple[str, ...] = (
    "velocity_continuity_rad_s",
    "acceleration_profile_rad_s2",
    "jerk_profile_rad_s3",
    "snap_profile_rad_s4",
)


def successive_difference_profile(q: ArrayLike, rate_hz: float) -> dict[str, FloatArray]:
    """The paper's VC, AP, JP and SP: max successive difference of Dⁿq, n = 1…4.

    Args:
        q: ``(N,)`` or ``(N, k)`` measured joint angles on a uniform grid, rad.
        rate_hz: that grid's rate f_e, Hz. The results scale with 1/f_e for smooth motion.

    Returns:
        ``{key: ()/(k,)}`` for :data:`SUCCESSIVE_DIFFERENCE_KEYS`, in rad/sⁿ; NaN when the
        grid is too short (fewer than n + 2 samples).
    """
    return {
        key: max_successive_difference(finite_difference(q, rate_hz, n))
        for n, key in enumerate(SUCCESSIVE_DIFFERENCE_KEYS, start=1)
    }


# --------------------------------------------------------------------------------------
# Rate-independent smoothness
# --------------------------------------------------------------------------------------


def rms_jerk(x: ArrayLike, rate_hz: float) -> FloatArray:
    """RMS of the third derivative, by third forward differences.

    Args:
        x: ``(N,)`` or ``(N, k)`` uniformly sampled positions (rad or m).
        rate_hz: sample rate, Hz.

    Returns:
        ``()`` or ``(k,)`` in unit/s³; NaN when N < 4.
    """
    a = np.asarray(x, dtype=float)
    if a.shape[0] < 4:
        return np.full(a.shape[1:], np.nan)
    return np.sqrt(np.mean(finite_difference(a, rate_hz, 3) ** 2, axis=0))


def speed_profile(x: ArrayLike, rate_hz: float) -> FloatArray:
    """Speed ‖ẋ‖₂ by central differences (one-sided, second order, at the ends).

    Args:
        x: ``(N,)`` or ``(N, d)`` uniformly sampled positions, N ≥ 3.
        rate_hz: sample rate, Hz.

    Returns:
        ``(N,)`` speed in unit/s.
    """
    a = np.asarray(x, dtype=float)
    v = np.gradient(a, 1.0 / rate_hz, axis=0, edge_order=2)
    return np.abs(v) if v.ndim == 1 else np.linalg.norm(v.reshape(a.shape[0], -1), axis=1)


def ldlj(speed: ArrayLike, rate_hz: float) -> float:
    """Log dimensionless jerk of a speed profile, ``−ln(T³/v_peak² · ∫ v̈² dt)``.

    ``v̈`` is the compact second difference; the integral is trapezoidal over the whole
    window, with the second difference held constant over the first and last sample step.

    Args:
        speed: ``(N,)`` speed profile (rad/s or m/s), uniformly sampled.
        rate_hz: sample rate, Hz.

    Returns:
        Dimensionless, ≤ 0 for real movements; NaN without motion or with N < 3; +inf for a
        profile with no jerk at all (constant or linear speed).
    """
    v = np.asarray(speed, dtype=float)
    if v.size < 3:
        return math.nan
    v_peak = float(np.max(np.abs(v)))
    if v_peak <= 0.0:
        return math.nan
    dt = 1.0 / rate_hz
    d2 = np.diff(v, n=2) / dt**2
    d2 = np.concatenate(([d2[0]], d2, [d2[-1]]))
    integral = float(np.trapezoid(d2**2, dx=dt))
    duration = (v.size - 1) * dt
    dimensionless = duration**3 / v_peak**2 * integral
    return math.inf if dimensionless <= 0.0 else -math.log(dimensionless)


def sparc(
    speed: ArrayLike,
    rate_hz: float,
    *,
    amplitude_threshold: float = SPARC_AMPLITUDE_THRESHOLD,
    cutoff_hz: float = SPARC_CUTOFF_HZ,
    pad_level: int = SPARC_PAD_LEVEL,
) -> float:
    """Spectral arc length of a speed profile (Balasubramanian et al. 2015).

    Args:
        speed: ``(N,)`` speed profile, uniformly sampled.
        rate_hz: sample rate, Hz.
        amplitude_threshold: normalised magnitude bounding the band, default 0.05.
        cutoff_hz: highest frequency considered, Hz, default 10.
        pad_level: zero padding to ``2^(ceil(log2 N) + pad_level)`` points, default 4.

    Returns:
        Dimensionless, < 0; closer to zero is smoother. NaN without motion or when the band
        collapses to one frequency.
    """
    v = np.asarray(speed, dtype=float)
    if v.size < 2:
        return math.nan
    nfft = 2 ** (math.ceil(math.log2(v.size)) + pad_level)
    magnitude = np.abs(np.fft.rfft(v, nfft))
    peak = float(magnitude.max())
    if peak <= 0.0:
        return math.nan
    magnitude /= peak
    freq = np.fft.rfftfreq(nfft, 1.0 / rate_hz)
    in_band = freq <= cutoff_hz
    f_sel, m_sel = freq[in_band], magnitude[in_band]
    above = np.flatnonzero(m_sel >= amplitude_threshold)
    if above.size < 2:
        return math.nan
    f_sel = f_sel[above[0] : above[-1] + 1]
    m_sel = m_sel[above[0] : above[-1] + 1]
    bandwidth = f_sel[-1] - f_sel[0]
    return -float(np.sum(np.hypot(np.diff(f_sel) / bandwidth, np.diff(m_sel))))


# --------------------------------------------------------------------------------------
# Cartesian
# --------------------------------------------------------------------------------------


def rotation_vector(rot: ArrayLike) -> FloatArray:
    """Rotation vectors (axis·angle, angle in [0, π]) of rotation matrices.

    Goes through the unit quaternion (Shepperd's branch choice), so it stays accurate near
    0 and π where ``arccos`` of the trace does not.

    Args:
        rot: ``(3, 3)`` or ``(N, 3, 3)`` rotation matrices.

    Returns:
        ``(3,)`` or ``(N, 3)``, rad.
    """
    r = np.asarray(rot, dtype=float)
    single = r.ndim == 2
    r = r.reshape(-1, 3, 3)
    m00, m11, m22 = r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]
    trace = m00 + m11 + m22
    branch = np.argmax(np.stack([trace, m00, m11, m22], axis=1), axis=1)
    quat = np.empty((r.shape[0], 4))  # (w, x, y, z)
    with np.errstate(invalid="ignore", divide="ignore"):
        # Each branch is exact where its pivot is largest; the others are discarded.
        s0 = 2.0 * np.sqrt(np.maximum(1.0 + trace, 0.0))
        s1 = 2.0 * np.sqrt(np.maximum(1.0 + m00 - m11 - m22, 0.0))
        s2 = 2.0 * np.sqrt(np.maximum(1.0 + m11 - m00 - m22, 0.0))
        s3 = 2.0 * np.sqrt(np.maximum(1.0 + m22 - m00 - m11, 0.0))
        r01, r02, r10 = r[:, 0, 1], r[:, 0, 2], r[:, 1, 0]
        r12, r20, r21 = r[:, 1, 2], r[:, 2, 0], r[:, 2, 1]
        candidates = np.stack(
            [
                np.stack([s0 / 4, (r21 - r12) / s0, (r02 - r20) / s0, (r10 - r01) / s0], axis=1),
                np.stack([(r21 - r12) / s1, s1 / 4, (r01 + r10) / s1, (r02 + r20) / s1], axis=1),
                np.stack([(r02 - r20) / s2, (r01 + r10) / s2, s2 / 4, (r12 + r21) / s2], axis=1),
                np.stack([(r10 - r01) / s3, (r02 + r20) / s3, (r12 + r21) / s3, s3 / 4], axis=1),
            ],
            axis=0,
        )
    quat[:] = candidates[branch, np.arange(r.shape[0])]
    quat[quat[:, 0] < 0] *= -1.0  # w ≥ 0 picks the angle in [0, π]
    vec = quat[:, 1:]
    sin_half = np.linalg.norm(vec, axis=1)
    angle = 2.0 * np.arctan2(sin_half, quat[:, 0])
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(sin_half > 1e-12, angle / sin_half, 2.0 / quat[:, 0])
    out = vec * scale[:, None]
    return out[0] if single else out


def orientation_error(rot: ArrayLike, rot_ref: ArrayLike) -> FloatArray:
    """Rotation vector of ``R_ref⊤·R``: components (α, β, γ) on the reference frame's axes.

    Args:
        rot: ``(N, 3, 3)`` measured TCP orientation, world ← TCP.
        rot_ref: ``(N, 3, 3)`` reference TCP orientation, world ← TCP_ref.

    Returns:
        ``(N, 3)``, rad.
    """
    r = np.asarray(rot, dtype=float).reshape(-1, 3, 3)
    r_ref = np.asarray(rot_ref, dtype=float).reshape(-1, 3, 3)
    return rotation_vector(np.einsum("nji,njk->nik", r_ref, r))


# --------------------------------------------------------------------------------------
# Control effort
# --------------------------------------------------------------------------------------


def effort_squared(t: ArrayLike, tau: ArrayLike) -> FloatArray:
    """``∫ τ² dt`` per joint (trapezoidal).

    Args:
        t: ``(N,)`` s. tau: ``(N,)`` or ``(N, k)`` N·m.

    Returns:
        ``()`` or ``(k,)`` in N²·m²·s.
    """
    return np.trapezoid(np.asarray(tau, dtype=float) ** 2, np.asarray(t, dtype=float), axis=0)


def effort_abs(t: ArrayLike, tau: ArrayLike) -> FloatArray:
    """``∫ |τ| dt`` per joint (trapezoidal).

    Args:
        t: ``(N,)`` s. tau: ``(N,)`` or ``(N, k)`` N·m.

    Returns:
        ``()`` or ``(k,)`` in N·m·s.
    """
    return np.trapezoid(np.abs(np.asarray(tau, dtype=float)), np.asarray(t, dtype=float), axis=0)


def _power_split(
    x: ArrayLike, rate_hz: float, cutoff_hz: float
) -> tuple[FloatArray, FloatArray, int]:
    """One-sided DFT power (Parseval-weighted) above the cutoff and in total, per column."""
    a = np.asarray(x, dtype=float)
    n = a.shape[0]
    ramp = np.linspace(0.0, 1.0, n).reshape((n,) + (1,) * (a.ndim - 1))
    detrended = a - (a[0] + (a[-1] - a[0]) * ramp)  # the line through the end samples
    power = np.abs(np.fft.rfft(detrended, axis=0)) ** 2
    weight = np.full(power.shape[0], 2.0)
    weight[0] = 1.0
    if n % 2 == 0:
        weight[-1] = 1.0  # the Nyquist bin has no mirror
    weight = weight.reshape((-1,) + (1,) * (a.ndim - 1))
    high = np.fft.rfftfreq(n, 1.0 / rate_hz) > cutoff_hz
    weighted = weight * power
    return np.sum(weighted[high], axis=0), np.sum(weighted, axis=0), n


def chattering_index(
    tau: ArrayLike, rate_hz: float, *, cutoff_hz: float = CHATTER_CUTOFF_HZ
) -> FloatArray:
    """Fraction of the torque's variation energy above ``cutoff_hz`` (see module docstring).

    Args:
        tau: ``(N,)`` or ``(N, k)`` torque, uniformly sampled, N·m.
        rate_hz: sample rate, Hz (≥ 2·cutoff for the index to mean anything).
        cutoff_hz: chatter cutoff, Hz.

    Returns:
        ``()`` or ``(k,)`` in [0, 1]; 0 for a torque that varies only linearly.
    """
    high, total, _ = _power_split(tau, rate_hz, cutoff_hz)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0.0, high / np.where(total > 0.0, total, 1.0), 0.0)


def chatter_rms(
    tau: ArrayLike, rate_hz: float, *, cutoff_hz: float = CHATTER_CUTOFF_HZ
) -> FloatArray:
    """RMS of the torque's content above ``cutoff_hz``, N·m (``()`` or ``(k,)``)."""
    high, _, n = _power_split(tau, rate_hz, cutoff_hz)
    return np.sqrt(high) / n


def saturation_fraction(
    tau: ArrayLike, limit: ArrayLike, *, atol: float = SATURATION_ATOL
) -> FloatArray:
    """Fraction of samples with ``|τ| ≥ limit − atol``.

    Args:
        tau: ``(N,)`` or ``(N, k)`` N·m.
        limit: ``()`` or ``(k,)`` positive torque limits, N·m.
        atol: tolerance below the limit, N·m.

    Returns:
        ``()`` or ``(k,)`` in [0, 1].
    """
    saturated = np.abs(np.asarray(tau, dtype=float)) >= np.asarray(limit, dtype=float) - atol
    return np.mean(saturated, axis=0)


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


# --------------------------------------------------------------------------------------
# A logged run and its evaluation
# --------------------------------------------------------------------------------------

_SERIES_SHAPES: dict[str, tuple[str, ...]] = {
    "q": ("N", "k"),
    "qd": ("N", "k"),
    "q_ref": ("N", "k"),
    "qd_ref": ("N", "k"),
    "tau": ("N", "k"),
    "tcp_pos": ("N", "3"),
    "tcp_pos_ref": ("N", "3"),
    "tcp_rot": ("N", "3", "3"),
    "tcp_rot_ref": ("N", "3", "3"),
    "vessel_axis": ("N", "3"),
    "vessel_acc": ("N", "3"),
    "glass_force": ("N",),
    "grip_force": ("N",),
}


@dataclass(frozen=True, slots=True)
class RunLog:
    """One logged run, uniformly sampled at the control period. Arrays are read-only copies.

    Attributes:
        t: ``(N,)`` time, s, strictly increasing.
        q, qd: ``(N, k)`` measured joint angles (rad) and velocities (rad/s).
        q_ref, qd_ref: ``(N, k)`` reference joint angles and velocities.
        tau: ``(N, k)`` commanded (applied) joint torque, N·m.
        tau_limit: ``(k,)`` positive torque limits, N·m.
        tcp_pos, tcp_pos_ref: ``(N, 3)`` TCP position and its reference in world, m.
        tcp_rot, tcp_rot_ref: ``(N, 3, 3)`` TCP orientation and its reference, world ← TCP.
        vessel_axis: optional ``(N, 3)`` vessel symmetry axis in world.
        vessel_acc: optional ``(N, 3)`` vessel linear acceleration in world, m/s².
        glass_force: optional ``(N,)`` contact force magnitude on the glass, N.
        grip_force: optional ``(N,)`` grip force, N.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    q_ref: FloatArray
    qd_ref: FloatArray
    tau: FloatArray
    tau_limit: FloatArray
    tcp_pos: FloatArray
    tcp_pos_ref: FloatArray
    tcp_rot: FloatArray
    tcp_rot_ref: FloatArray
    vessel_axis: FloatArray | None = None
    vessel_acc: FloatArray | None = None
    glass_force: FloatArray | None = None
    grip_force: FloatArray | None = None

    def __post_init__(self) -> None:
        t = self._freeze("t")
        if t.ndim != 1 or t.size == 0:
            raise ValueError(f"RunLog.t: expected shape (N,), got {t.shape}")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ValueError("RunLog.t: times must be strictly increasing")
        limit = self._freeze("tau_limit")
        if limit.ndim != 1 or not np.all(limit > 0):
            raise ValueError(f"RunLog.tau_limit: expected positive (k,), got {limit!r}")
        dims = {"N": t.size, "k": limit.size, "3": 3}
        for name, symbols in _SERIES_SHAPES.items():
            if getattr(self, name) is None:
                continue
            arr = self._freeze(name)
            expected = tuple(dims[s] for s in symbols)
            if arr.shape != expected:
                raise ValueError(f"RunLog.{name}: expected shape {expected}, got {arr.shape}")

    def _freeze(self, name: str) -> FloatArray:
        arr = np.array(getattr(self, name), dtype=float)  # a copy the caller cannot alias
        arr.setflags(write=False)
        object.__setattr__(self, name, arr)
        return arr

    @property
    def n_joints(self) -> int:
        """Number of joints k."""
        return int(self.tau_limit.size)

    def between(self, t0: float | None = None, t1: float | None = None) -> "RunLog":
        """The samples with ``t0 ≤ t ≤ t1`` (either bound may be open), as a new log."""
        lo = -math.inf if t0 is None else t0 - _TIME_TOL_S
        hi = math.inf if t1 is None else t1 + _TIME_TOL_S
        keep = (self.t >= lo) & (self.t <= hi)
        if not keep.any():
            raise ValueError(f"RunLog.between: no samples in [{t0}, {t1}] s")
        series = {"t": self.t[keep]}
        for name in _SERIES_SHAPES:
            value = getattr(self, name)
            series[name] = None if value is None else value[keep]
        return dataclasses.replace(self, **series)


def evaluate_run(
    log: RunLog,
    *,
    t0: float | None = None,
    t1: float | None = None,
    rate_hz: float = EVAL_RATE_HZ,
    settle_window_s: float = SETTLE_WINDOW_S,
    rest_speed: float = REST_SPEED,
    chatter_cutoff_hz: float = CHATTER_CUTOFF_HZ,
    saturation_atol: float = SATURATION_ATOL,
    gravity: tuple[float, float, float] = GRAVITY,
) -> dict[str, Any]:
    """Every metric of a run, or of its slice ``[t0, t1]`` (s), as a JSON-ready dict.

    Per-joint values are lists of k floats, Cartesian ones lists of 3 (x, y, z or α, β, γ).
    Undefined values (no settling window, too few samples, no vessel data) are ``None``.
    Key names carry units; the paper's rows use the same keys (:mod:`.paper`).

    Args:
        log: the logged run (uniformly sampled).
        t0, t1: slice bounds, s, inclusive; None for the run's ends.
        rate_hz: target rate of the paper's successive-difference metrics and of the
            speed-profile measures, Hz; the log is decimated by an integer factor, so the
            rate used (``eval_rate_hz``) is the nearest reachable one, never above the log's.
        settle_window_s: steady-state window length, s.
        rest_speed: reference speed counted as rest, rad/s.
        chatter_cutoff_hz: chattering-index cutoff, Hz.
        saturation_atol: torque saturation tolerance, N·m.
        gravity: world gravity, m/s².

    Raises:
        ValueError: empty slice, fewer than 2 samples, or non-uniform sampling.
    """
    run = log.between(t0, t1)
    t = run.t
    if t.size < 2:
        raise ValueError("evaluate_run: a slice needs at least 2 samples")
    dt = np.diff(t)
    period = float(np.median(dt))
    if np.max(np.abs(dt - period)) > 0.01 * period:
        raise ValueError("evaluate_run: the log is not uniformly sampled (dt varies > 1 %)")
    log_rate = 1.0 / period
    stride = evaluation_stride(log_rate, rate_hz)
    eval_rate = log_rate / stride
    q_eval = run.q[::stride]
    p_eval = run.tcp_pos[::stride]

    error = run.q - run.q_ref
    window = settling_mask(t, run.qd_ref, window_s=settle_window_s, rest_speed=rest_speed)
    pos_err = run.tcp_pos - run.tcp_pos_ref
    rot_err = orientation_error(run.tcp_rot, run.tcp_rot_ref)
    enough = q_eval.shape[0] >= 3  # speed profiles need three samples
    joint_speed = speed_profile(q_eval, eval_rate) if enough else np.zeros(0)
    tcp_speed = speed_profile(p_eval, eval_rate) if enough else np.zeros(0)
    tau2 = effort_squared(t, run.tau)
    tau_abs = effort_abs(t, run.tau)
    saturated = np.abs(run.tau) >= run.tau_limit - saturation_atol

    metrics: dict[str, Any] = {
        "t0_s": t[0],
        "t1_s": t[-1],
        "duration_s": t[-1] - t[0],
        "n_samples": int(t.size),
        "log_rate_hz": log_rate,
        "eval_rate_hz": eval_rate,
        # joint tracking
        "joint_rmse_rad": rmse(error),
        "joint_max_abs_error_rad": np.max(np.abs(error), axis=0),
        "joint_velocity_rmse_rad_s": rmse(run.qd - run.qd_ref),
        "steady_state_error_rad": steady_state_error(
            t, error, run.qd_ref, window_s=settle_window_s, rest_speed=rest_speed
        ),
        "settle_window_s": [t[window][0], t[window][-1]] if window.any() else None,
        # the paper's successive-difference smoothness (at eval_rate_hz)
        **successive_difference_profile(q_eval, eval_rate),
        # rate-independent smoothness
        "joint_rms_jerk_rad_s3": rms_jerk(q_eval, eval_rate),
        "joint_speed_ldlj": ldlj(joint_speed, eval_rate) if enough else math.nan,
        "joint_speed_sparc": sparc(joint_speed, eval_rate) if enough else math.nan,
        "tcp_rms_jerk_m_s3": float(np.linalg.norm(rms_jerk(p_eval, eval_rate))),
        "tcp_speed_ldlj": ldlj(tcp_speed, eval_rate) if enough else math.nan,
        "tcp_speed_sparc": sparc(tcp_speed, eval_rate) if enough else math.nan,
        # Cartesian tracking
        "cartesian_rmse_m": rmse(pos_err),
        "cartesian_rmse_rad": rmse(rot_err),
        "cartesian_position_rmse_m": float(np.sqrt(np.mean(np.sum(pos_err**2, axis=1)))),
        "cartesian_angle_rmse_rad": float(np.sqrt(np.mean(np.sum(rot_err**2, axis=1)))),
        "cartesian_max_position_error_m": float(np.max(np.linalg.norm(pos_err, axis=1))),
        "cartesian_max_angle_error_rad": float(np.max(np.linalg.norm(rot_err, axis=1))),
        # control effort
        "effort_tau2_N2m2s": tau2,
        "effort_tau2_total_N2m2s": float(np.sum(tau2)),
        "effort_abs_tau_Nms": tau_abs,
        "effort_abs_tau_total_Nms": float(np.sum(tau_abs)),
        "chattering_index": chattering_index(run.tau, log_rate, cutoff_hz=chatter_cutoff_hz),
        "chatter_rms_Nm": chatter_rms(run.tau, log_rate, cutoff_hz=chatter_cutoff_hz),
        "saturation_fraction": np.mean(saturated, axis=0),
        "saturation_fraction_any": float(np.mean(np.any(saturated, axis=1))),
        # vessel
        "vessel_peak_tilt_rad": None if run.vessel_axis is None else peak_tilt(run.vessel_axis),
        "vessel_peak_liquid_tilt_rad": (
            None
            if run.vessel_axis is None or run.vessel_acc is None
            else peak_liquid_tilt(run.vessel_axis, run.vessel_acc, gravity=gravity)
        ),
        "vessel_peak_acceleration_m_s2": (
            None if run.vessel_acc is None else peak_acceleration(run.vessel_acc)
        ),
        "glass_peak_force_N": None if run.glass_force is None else peak_force(run.glass_force),
        "grip_peak_force_N": None if run.grip_force is None else peak_force(run.grip_force),
    }
    return {key: _jsonable(value) for key, value in metrics.items()}


def _jsonable(value: Any) -> Any:
    """Numpy scalars/arrays → floats/lists; NaN and ±inf → None (strict JSON has neither)."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    arr = np.asarray(value, dtype=float)
    if arr.ndim:
        return [_jsonable(v) for v in arr]
    x = float(arr)
    return x if math.isfinite(x) else None
