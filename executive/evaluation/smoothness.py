"""Smoothness metrics: the paper's successive-difference profiles, made precise, and rate-independent measures.

Pure functions over uniformly sampled arrays (numpy only). Conventions: time along axis 0,
joint arrays ``(N, k)`` in rad.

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

References: S. Balasubramanian, A. Melendez-Calderon, A. Roby-Brami, E. Burdet, "On the
analysis of movement smoothness", J. NeuroEng. Rehabil. 12:112, 2015.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "EVAL_RATE_HZ",
    "SPARC_AMPLITUDE_THRESHOLD",
    "SPARC_CUTOFF_HZ",
    "SPARC_PAD_LEVEL",
    "SUCCESSIVE_DIFFERENCE_KEYS",
    "evaluation_stride",
    "finite_difference",
    "max_successive_difference",
    "successive_difference_profile",
    "rms_jerk",
    "speed_profile",
    "ldlj",
    "sparc",
]

#: Target rate of the paper's successive-difference metrics (Hz); see the module docstring.
EVAL_RATE_HZ: float = 100.0
#: SPARC parameters of Balasubramanian et al. (2015).
SPARC_AMPLITUDE_THRESHOLD: float = 0.05
SPARC_CUTOFF_HZ: float = 10.0
SPARC_PAD_LEVEL: int = 4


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
