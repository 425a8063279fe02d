"""Metrics against analytic signals: each expected value follows from calculus or physics."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from executive.evaluation import metrics as m
from executive.evaluation import smoothness, tracking, vessel
from executive.evaluation import paper


def _grid(rate_hz: float, duration_s: float) -> np.ndarray:
    """Uniform sample times 0…duration inclusive, s."""
    return np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz


def _min_jerk(t: np.ndarray, t_start: float, duration: float, distance: float) -> np.ndarray:
    """Minimum-jerk reach of ``distance`` starting at ``t_start``, at rest outside it."""
    s = np.clip((t - t_start) / duration, 0.0, 1.0)
    return distance * (10 * s**3 - 15 * s**4 + 6 * s**5)


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _run(t: np.ndarray, q: np.ndarray, q_ref: np.ndarray, **overrides: np.ndarray) -> m.RunLog:
    """A log with a static TCP on its reference and a constant 1 N·m torque, unless overridden."""
    n, k = q.shape
    fields = dict(
        t=t,
        q=q,
        qd=np.gradient(q, t, axis=0),
        q_ref=q_ref,
        qd_ref=np.gradient(q_ref, t, axis=0),
        tau=np.ones((n, k)),
        tau_limit=np.full(k, 150.0),
        tcp_pos=np.zeros((n, 3)),
        tcp_pos_ref=np.zeros((n, 3)),
        tcp_rot=np.broadcast_to(np.eye(3), (n, 3, 3)),
        tcp_rot_ref=np.broadcast_to(np.eye(3), (n, 3, 3)),
    )
    fields.update(overrides)
    return m.RunLog(**fields)


# --- the paper's successive-difference metrics --------------------------------------------


def test_a_constant_acceleration_ramp_has_zero_jerk_and_snap() -> None:
    """q = ½·a·t² has q⃛ ≡ 0, so jerk and its successive differences vanish; q̈ = a exactly."""
    rate, a = 100.0, 2.0
    t = _grid(rate, 2.0)
    q = 0.5 * a * t**2
    assert smoothness.finite_difference(q, rate, 2) == pytest.approx(np.full(t.size - 2, a), rel=1e-9)
    assert float(smoothness.rms_jerk(q, rate)) == pytest.approx(0.0, abs=1e-6)
    profile = smoothness.successive_difference_profile(q, rate)
    assert float(profile["acceleration_profile_rad_s2"]) == pytest.approx(0.0, abs=1e-6)
    assert float(profile["jerk_profile_rad_s3"]) == pytest.approx(0.0, abs=1e-6)
    assert float(profile["snap_profile_rad_s4"]) == pytest.approx(0.0, abs=1e-6)
    # …while the velocity still steps by a·Δt each sample.
    assert float(profile["velocity_continuity_rad_s"]) == pytest.approx(a / rate, rel=1e-9)


def test_a_steps_maximum_successive_difference_is_its_height() -> None:
    """A step of height h changes by h between exactly one pair of samples, by 0 elsewhere."""
    x = np.where(np.arange(50) < 20, 0.3, 0.3 - 0.7)
    assert float(smoothness.max_successive_difference(x)) == pytest.approx(0.7, rel=1e-12)
    two = np.column_stack([x, 2.0 * x])
    assert smoothness.max_successive_difference(two) == pytest.approx([0.7, 1.4], rel=1e-12)


def test_the_papers_velocity_continuity_scales_with_the_sample_period() -> None:
    """For smooth motion VC ≈ max|q̈|/f, so a 4× faster grid reads 4× less: rate dependence."""
    slow, fast = 250.0, 1000.0
    vc = []
    for rate in (slow, fast):
        profile = smoothness.successive_difference_profile(_min_jerk(_grid(rate, 3.0), 0.5, 2.0, 1.0), rate)
        vc.append(float(profile["velocity_continuity_rad_s"]))
    max_acc = 1.0 * 10 / math.sqrt(3) / 2.0**2  # min-jerk peak acceleration D·10/√3/T²
    assert vc[0] == pytest.approx(max_acc / slow, rel=0.02)
    assert vc[0] / vc[1] == pytest.approx(4.0, rel=0.02)


# --- rate-independent smoothness -----------------------------------------------------------


def test_a_sinusoids_rms_jerk_matches_its_closed_form() -> None:
    """d³/dt³ (A sin ωt) = −Aω³ cos ωt, whose RMS over whole periods is Aω³/√2."""
    rate, amplitude, omega = 1000.0, 0.4, 2 * math.pi * 1.5
    t = _grid(rate, 4.0)
    value = float(smoothness.rms_jerk(amplitude * np.sin(omega * t), rate))
    assert value == pytest.approx(amplitude * omega**3 / math.sqrt(2), rel=5e-3)


def test_rms_jerk_ldlj_and_sparc_agree_at_1_khz_and_250_hz() -> None:
    """A smooth reach's spectrum lies far below both Nyquist rates, so the measures converge."""
    results = []
    for rate in (1000.0, 250.0):
        q = _min_jerk(_grid(rate, 3.0), 0.5, 2.0, 1.0)
        speed = smoothness.speed_profile(q, rate)
        results.append((float(smoothness.rms_jerk(q, rate)), smoothness.ldlj(speed, rate), smoothness.sparc(speed, rate)))
    (j_fast, l_fast, s_fast), (j_slow, l_slow, s_slow) = results
    assert j_slow == pytest.approx(j_fast, rel=0.03)
    assert l_slow == pytest.approx(l_fast, rel=0.03)
    assert s_slow == pytest.approx(s_fast, rel=0.03)
    # The closed form pins the RMS jerk: ∫₀ᵀ j² dt = 720·D²/T⁵ over a 3 s window.
    assert j_fast == pytest.approx(math.sqrt(720 / 2.0**5 / 3.0), rel=0.01)


def test_a_minimum_jerk_reach_has_the_closed_form_ldlj() -> None:
    """Over the reach, ∫ v̈² dt · T³/v_peak² = 720/1.875² (v̈ is 60·P̃₂, v_peak = 1.875 D/T)."""
    rate, duration, distance = 1000.0, 1.2, 0.5
    s = _grid(rate, duration) / duration
    speed = distance / duration * 30 * s**2 * (1 - s) ** 2  # the reach's analytic speed
    assert smoothness.ldlj(speed, rate) == pytest.approx(-math.log(720 / 1.875**2), abs=1e-3)


def test_sparc_is_lower_for_a_reach_with_tremor() -> None:
    """A 4 Hz tremor adds spectral peaks inside the 10 Hz band, lengthening the arc."""
    rate = 500.0
    t = _grid(rate, 2.0)
    reach = _min_jerk(t, 0.0, 2.0, 1.0)
    speed_smooth = smoothness.speed_profile(reach, rate)
    speed_tremor = smoothness.speed_profile(reach + 0.01 * np.sin(2 * math.pi * 4.0 * t), rate)
    assert smoothness.sparc(speed_tremor, rate) < smoothness.sparc(speed_smooth, rate) - 0.5
    assert smoothness.ldlj(speed_tremor, rate) < smoothness.ldlj(speed_smooth, rate)


def test_sparc_ignores_ripple_above_its_10_hz_cutoff() -> None:
    """Only the spectrum below 10 Hz enters the arc, so a 25 Hz ripple leaves SPARC unchanged."""
    rate = 500.0
    t = _grid(rate, 2.0)
    speed = smoothness.speed_profile(_min_jerk(t, 0.0, 2.0, 1.0), rate)
    rippled = np.abs(speed + 0.2 * speed.max() * np.sin(2 * math.pi * 25.0 * t))
    assert smoothness.sparc(rippled, rate) == pytest.approx(smoothness.sparc(speed, rate), abs=0.01)


# --- tracking -------------------------------------------------------------------------------


def test_rmse_of_a_constant_offset_equals_the_offset() -> None:
    """√(mean c²) = |c| for every sample equal to c."""
    offsets = np.array([1e-3, -2e-3, 0.0, 5e-4, 0.1, -0.3])
    e = np.broadcast_to(offsets, (40, 6))
    assert tracking.rmse(e) == pytest.approx(np.abs(offsets), rel=1e-12)
    # Unlike the mean |e|, the RMS of a sinusoid of amplitude A over whole periods is A/√2.
    t = _grid(1000.0, 1.0)[:-1]
    assert float(tracking.rmse(0.2 * np.sin(2 * math.pi * 3.0 * t))) == pytest.approx(0.2 / math.sqrt(2))


def test_steady_state_error_uses_only_the_settling_window() -> None:
    """Errors before the last 0.5 s, or while the reference moves, must not enter the mean."""
    t = _grid(1000.0, 3.0)
    ref_velocity = np.where(t < 1.0, 0.2, 0.0)  # the reference rests from t = 1 s
    error = np.select([t < 1.0, t < 2.5], [0.1, 0.05], default=0.002)
    last = float(tracking.steady_state_error(t, error, ref_velocity, window_s=0.5))
    assert last == pytest.approx(0.002, rel=1e-12)
    # A window longer than the rest is clipped at the rest time, so the 0.1 never enters.
    clipped = float(tracking.steady_state_error(t, error, ref_velocity, window_s=5.0))
    assert clipped == pytest.approx(float(np.mean(error[t >= 1.0])), rel=1e-12)
    # A reference still moving at the end has no steady state.
    assert math.isnan(float(tracking.steady_state_error(t, error, np.full_like(t, 0.2))))


def test_orientation_error_is_the_rotation_vector_in_the_reference_frame() -> None:
    """R = R_ref·Rx(δ) is a rotation δ about the reference TCP's own x axis, whatever R_ref is."""
    r_ref = _rot_z(0.7) @ _rot_x(-0.4)
    for delta in (1e-7, 0.2, 3.0, -3.0):
        err = tracking.orientation_error((r_ref @ _rot_x(delta))[None], r_ref[None])[0]
        assert err == pytest.approx([delta, 0.0, 0.0], abs=1e-9)


# --- effort ---------------------------------------------------------------------------------


def test_the_effort_of_a_constant_torque_is_tau_squared_times_duration() -> None:
    """∫ τ² dt = τ²·T and ∫ |τ| dt = |τ|·T when τ does not change."""
    t = _grid(500.0, 2.5)
    tau = np.broadcast_to([3.0, -4.0], (t.size, 2))
    assert tracking.effort_squared(t, tau) == pytest.approx([9.0 * 2.5, 16.0 * 2.5], rel=1e-12)
    assert tracking.effort_abs(t, tau) == pytest.approx([3.0 * 2.5, 4.0 * 2.5], rel=1e-12)


def test_the_saturation_fraction_counts_samples_at_the_limit() -> None:
    """Only samples at ±limit (within the tolerance) are saturated; 3 of 10 here."""
    tau = np.array([0.0, 150.0, -150.0, 149.0, 150.0 - 1e-9, 150.0 - 1e-3, 10.0, 0.0, 0.0, 0.0])
    assert float(tracking.saturation_fraction(tau, 150.0)) == pytest.approx(0.3, rel=1e-12)


def test_the_chattering_index_measures_energy_above_10_hz_at_any_rate() -> None:
    """Equal-amplitude 2 Hz and 40 Hz tones split the variance in half, at 1 kHz as at 250 Hz."""
    for rate in (1000.0, 250.0):
        t = _grid(rate, 2.0)
        # The cutoff is in hertz, not in DFT bins: 8 Hz is motion, 12 Hz is chatter.
        assert float(tracking.chattering_index(np.sin(2 * math.pi * 8.0 * t), rate)) < 0.02
        assert float(tracking.chattering_index(np.sin(2 * math.pi * 12.0 * t), rate)) > 0.98
        smooth = np.sin(2 * math.pi * 2.0 * t)
        assert float(tracking.chattering_index(smooth, rate)) < 0.01
        mixed = smooth + np.sin(2 * math.pi * 40.0 * t)
        assert float(tracking.chattering_index(mixed, rate)) == pytest.approx(0.5, abs=0.02)
        assert float(tracking.chatter_rms(mixed, rate)) == pytest.approx(1 / math.sqrt(2), rel=0.03)


# --- vessel ---------------------------------------------------------------------------------


def test_an_upright_vessel_accelerating_laterally_tilts_its_liquid_by_atan_a_over_g() -> None:
    """The free surface is normal to g − a; upright, lateral a leans it atan(a/g)."""
    a = 2.5
    axis = np.array([[0.0, 0.0, 1.0]])
    acc = np.array([[a, 0.0, 0.0]])
    assert vessel.peak_liquid_tilt(axis, acc) == pytest.approx(math.atan(a / 9.81), rel=1e-12)
    assert vessel.peak_tilt(axis) == pytest.approx(0.0, abs=1e-15)
    assert vessel.peak_acceleration(acc) == pytest.approx(a)


def test_a_tilted_vessel_at_rest_has_its_liquid_tilted_by_the_vessel_tilt() -> None:
    """At rest g_app = g: the surface stays level, so relative to the vessel leans by the tilt."""
    tilt = math.radians(12.0)
    axis = np.array([[math.sin(tilt), 0.0, math.cos(tilt)]])
    assert vessel.peak_tilt(axis) == pytest.approx(tilt, rel=1e-12)
    assert vessel.peak_liquid_tilt(axis, np.zeros((1, 3))) == pytest.approx(tilt, rel=1e-12)


def test_a_vessel_leaned_into_its_acceleration_by_atan_a_over_g_keeps_its_liquid_square() -> None:
    """The waiter's trick: leaning the axis along a − g aligns it with the surface normal."""
    a = 3.0
    lean = math.atan(a / 9.81)
    axis = np.array([[math.sin(lean), 0.0, math.cos(lean)]])
    assert vessel.peak_liquid_tilt(axis, np.array([[a, 0.0, 0.0]])) == pytest.approx(0.0, abs=1e-12)
    # Braking instead (a pointing away from the lean) doubles the relative tilt.
    braking = vessel.peak_liquid_tilt(axis, np.array([[-a, 0.0, 0.0]]))
    assert braking == pytest.approx(2 * lean, rel=1e-12)


# --- the run-level evaluation ---------------------------------------------------------------


def test_evaluate_run_reports_a_joint_offset_as_its_rmse_and_steady_state_error() -> None:
    """A reach tracked with a constant offset c has RMSE c, steady-state error c, effort τ²·T·k."""
    t = _grid(1000.0, 3.0)
    q_ref = np.column_stack([_min_jerk(t, 0.2, 2.0, 0.5 * (j + 1)) for j in range(6)])
    offset = np.array([1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3])
    result = m.evaluate_run(_run(t, q_ref + offset, q_ref))
    assert result["joint_rmse_rad"] == pytest.approx(offset, rel=1e-9)
    assert result["steady_state_error_rad"] == pytest.approx(offset, rel=1e-9)
    assert result["settle_window_s"] == pytest.approx([2.5, 3.0], abs=1e-9)
    assert result["eval_rate_hz"] == pytest.approx(100.0)
    assert result["effort_tau2_total_N2m2s"] == pytest.approx(6 * 3.0, rel=1e-12)


def test_evaluate_run_on_a_slice_is_json_ready_and_keyed_like_the_paper() -> None:
    """Per-step use: the slice bounds hold, no vessel data is None, strict JSON accepts it."""
    rate = 240.0  # PyBullet's default step: decimated by 2 to 120 Hz, not interpolated
    t = _grid(rate, 2.0)
    q_ref = np.column_stack([_min_jerk(t, 0.0, 2.0, 0.3)] * 6)
    log = _run(t, q_ref, q_ref, glass_force=np.linspace(0.0, 4.0, t.size))
    result = m.evaluate_run(log, t0=0.5, t1=1.5)
    assert result["t0_s"] == pytest.approx(0.5) and result["t1_s"] == pytest.approx(1.5)
    assert result["eval_rate_hz"] == pytest.approx(120.0)
    assert result["vessel_peak_tilt_rad"] is None
    assert result["glass_peak_force_N"] == pytest.approx(3.0, rel=1e-2)
    assert result["steady_state_error_rad"] == [None] * 6  # the reference moves to the end
    json.dumps(result, allow_nan=False)
    for key in (*paper.JOINT_ROWS, "cartesian_rmse_m", "cartesian_rmse_rad"):
        assert len(result[key]) == len(paper.SIMULATION["MBSMC"][key])
    assert set(paper.THRESHOLDS) <= set(result)


def test_a_run_log_rejects_arrays_of_the_wrong_shape() -> None:
    """A (N, 5) joint array beside a 6-joint torque limit is a caller's fault, named by field."""
    t = _grid(100.0, 1.0)
    q = np.zeros((t.size, 6))
    with pytest.raises(ValueError, match="RunLog.qd"):
        _run(t, q, q, qd=np.zeros((t.size, 5)))


def test_a_runlog_copies_writeable_arrays_and_shares_frozen_ones():
    """A caller's writeable array cannot alias the log; a frozen one, and a slice of the log, cost no copy."""
    n = 50
    t = np.arange(n) * 1e-3
    q = np.zeros((n, 6))
    frozen = np.zeros((n, 6))
    frozen.setflags(write=False)
    rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    log = m.RunLog(t=t, q=q, qd=frozen, q_ref=q, qd_ref=q, tau=q, tau_limit=np.full(6, 28.0), tcp_pos=np.zeros((n, 3)),
                 tcp_pos_ref=np.zeros((n, 3)), tcp_rot=rot, tcp_rot_ref=rot)
    q[0, 0] = 1.0
    assert log.q[0, 0] == 0.0 and not log.q.flags.writeable  # copied
    assert np.shares_memory(log.qd, frozen)  # shared
    part = log.between(0.010, 0.019)
    assert len(part.t) == 10 and part.t[0] == pytest.approx(0.010) and np.shares_memory(part.q, log.q)
