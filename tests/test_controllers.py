"""Controllers, plant mismatch and tracking: the interface, the laws' algebra, and their physics.

Physics tests run the default lab cell in PyBullet (1 kHz) and are marked ``slow``.
"""

from __future__ import annotations

import numpy as np
import pytest

from executive.control import REGISTRY, check_controller, make
from executive.task.control import PlantSpec
from executive.errors import SpecError
from executive.sim.model import ArmModel
from executive.sim.plant import Plant
from executive.sim.scene import build_scene
from executive.task.loader import validate
from executive.control.tune import DEFAULT_TASK, run
from executive.evaluation.tracking import torque_second_difference as chattering
from executive.motion.smoothing import excursion
from executive.motion.trajectory import Trajectory
from executive.task.control import ControllerSpec, NMBSMCGains
from executive.task.spec import load_task
from executive.robot import TORQUE_LIMITS as _TL
from executive.sim.world import World

TORQUE_LIMITS = np.array(_TL)

TASK = load_task(DEFAULT_TASK)
HOME = np.array(TASK.scene.robot.home)
DT = TASK.sim.time_step


@pytest.fixture(scope="module")
def model() -> ArmModel:
    return ArmModel()


# ------------------------------------------------------------------ interface
def test_the_registry_holds_exactly_the_names_the_cli_uses():
    assert set(REGISTRY) == {"mbsmc", "nmbsmc", "pid"}


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_every_registered_controller_conforms_to_the_interface(name, model):
    # shape (6,), finite, within the UR5e limits, identical outputs after reset, saturation counted
    check_controller(make(name, None, model), rng=np.random.default_rng(0))


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_a_huge_error_saturates_every_joint_at_its_limit_and_is_counted(name, model):
    # 5 rad and 300 rad/s off: every law asks for more than any UR5e joint can give
    c = make(name, None, model)
    z = np.zeros(6)
    tau = c.torque(HOME, z, HOME + 5.0, np.full(6, 300.0), z, DT)
    assert np.allclose(np.abs(tau), TORQUE_LIMITS) and c.saturated.all() and c.saturation_count == 1


def test_mbsmc_is_the_derived_law_not_the_papers_printed_equation(model):
    # U = M(q)(q̈_d − (P1/P2)ė − (P3/P2)tanh σ) + C q̇ + G, computed here from crba and nonLinearEffects
    rng = np.random.default_rng(3)
    c = make("mbsmc", {"P1": 100.0, "P2": 2.0, "P3": 60.0}, model)
    q, qd = HOME + rng.normal(0, 0.1, 6), rng.normal(0, 0.3, 6)
    qr, qdr, qddr = HOME, rng.normal(0, 0.3, 6), rng.normal(0, 1.0, 6)
    e, ed = q - qr, qd - qdr
    sigma = 100.0 * e + 2.0 * ed
    expect = model.mass_matrix(q) @ (qddr - 50.0 * ed - 30.0 * np.tanh(sigma)) + model.nonlinear_effects(q, qd)
    assert np.allclose(c.torque(q, qd, qr, qdr, qddr, DT), np.clip(expect, -TORQUE_LIMITS, TORQUE_LIMITS), atol=1e-9)


def test_mbsmc_at_zero_error_and_rest_is_pure_gravity_compensation(model):
    z = np.zeros(6)
    assert np.allclose(make("mbsmc", None, model).torque(HOME, z, HOME, z, z, DT), model.gravity(HOME), atol=1e-9)


def test_nmbsmc_pushes_back_towards_the_reference():
    # the restoring sign: q above q_d gives a negative torque on every joint
    c = make("nmbsmc")
    z = np.zeros(6)
    assert np.all(c.torque(HOME + 1e-3, z, HOME, z, z, DT) < 0)


def test_pid_anti_windup_bounds_the_integral_and_releases_saturation_at_once():
    # 10 s pinned in saturation: the clamped integral stays ≤ τ_max/Ki, so when the error
    # reverses the output leaves the limit within a cycle; without the guard it stays pinned.
    z = np.zeros(6)
    for aw, pinned_ok in ((True, False), (False, True)):
        c = make("pid", {"kp": 100.0, "ki": 100.0, "kd": 0.0}, anti_windup=aw)
        for _ in range(10_000):
            c.torque(z, z, np.full(6, 2.0), z, z, DT)  # kp·e = 200 N·m > every limit
        if aw:
            assert np.all(np.abs(c.ki * c.integral) <= TORQUE_LIMITS + 1e-9)
        tau = c.torque(z, z, np.full(6, -0.05), z, z, DT)  # error reversed, small
        assert np.all(tau >= TORQUE_LIMITS - 1e-9) == pinned_ok


def test_a_controller_section_with_an_unknown_gain_is_rejected_naming_the_key():
    with pytest.raises(SpecError, match=r"gains\.P4"):
        validate(ControllerSpec, {"name": "mbsmc", "gains": {"P4": 1.0}}, "task.yaml")
    spec = validate(ControllerSpec, {"name": "pid", "gains": {"kp": [1, 2, 3, 4, 5, 6]}}, "task.yaml")
    assert make(spec.name, spec.gains).kp.tolist() == [1, 2, 3, 4, 5, 6]


def test_the_ideal_plant_turns_every_mismatch_knob_off():
    p = PlantSpec.ideal()
    assert p.payload_mass == 0 and p.link_mass_scale == 1 and not any(p.viscous + p.coulomb)
    assert p.encoder_noise == p.velocity_noise == 0 and p.delay_cycles == 0 and p.pulses == ()


def test_a_delayed_command_reaches_the_joints_whole_cycles_later_and_noise_is_seeded():
    with World(build_scene(TASK.scene), TASK.sim) as w:
        spec = PlantSpec.ideal().model_copy(update={"delay_cycles": 3, "encoder_noise": 1e-3})
        plant = Plant(spec, w, rng=np.random.default_rng(5))
        cmds = [np.full(6, float(k)) for k in range(8)]
        applied = []
        for c in cmds:
            plant.actuate(c)
            applied.append(w.last_tau[0])
        assert applied == [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0]  # first command held, then k − 3
        q, qd = w.arm_state()
        a = Plant(spec, w, rng=np.random.default_rng(5)).measure(q, qd)[0]
        b = Plant(spec, w, rng=np.random.default_rng(5)).measure(q, qd)[0]
        assert np.array_equal(a, b) and 1e-5 < np.std(a - q) < 1e-2


# ------------------------------------------------------------------ physics (PyBullet)
@pytest.fixture(scope="module")
def reference() -> Trajectory:
    return excursion(HOME, dt=DT, duration=10.0)


@pytest.mark.slow
def test_mbsmc_tracks_the_10s_reference_within_the_papers_threshold_under_the_default_mismatch(reference):
    # model-based: only the mismatch (unknown 0.36 kg vessel, +5 % links, friction, delay, a push) disturbs σ
    log = run("mbsmc", None, TASK, reference)
    assert not log.aborted
    assert np.all(log.joint_rmse() < 5e-3), log.joint_rmse()
    assert log.saturation_fraction() == 0.0


@pytest.mark.slow
def test_mbsmc_sigma_reaches_zero_in_the_time_sigma_dot_equals_minus_p3_tanh_sigma_predicts():
    # start 0.05 rad off on every joint: σ0 = P1·0.05 = 5; on the nominal plant
    # t(σ0 → σ1) = ln(sinh σ0 / sinh σ1)/P3 = 0.11 s for σ1 = 0.1; then |σ| keeps decaying.
    ref = Trajectory.hold(HOME - 0.05, 1.0, DT)
    log = run("mbsmc", None, TASK, ref, plant=PlantSpec.ideal())
    sigma = np.abs(100.0 * log.error + 1.0 * (log.qd - ref.qd))
    assert np.allclose(sigma[0], 5.0)
    t_reach = log.t[np.argmax(np.all(sigma < 0.1, axis=1))]
    predicted = np.log(np.sinh(5.0) / np.sinh(0.1)) / 60.0
    assert abs(t_reach - predicted) < 0.02, (t_reach, predicted)
    assert np.max(sigma[log.t > 0.5]) < 1e-3


@pytest.mark.slow
def test_mbsmc_sigma_stays_small_after_reaching_under_the_default_mismatch():
    # the mismatch d leaves |σ| ≈ P2·|M⁻¹d|/P3 ≪ σ0: the surface is reached and held
    ref = Trajectory.hold(HOME - 0.05, 1.5, DT)
    log = run("mbsmc", None, TASK, ref)
    sigma = np.abs(100.0 * log.error + 1.0 * (log.qd - ref.qd))
    assert np.all(np.mean(sigma[log.t > 0.5], axis=0) < 0.05 * sigma[0])


@pytest.mark.slow
def test_nmbsmc_holds_a_pose_with_the_error_its_gains_and_the_unmodelled_gravity_predict(model):
    # at rest U = −P1·e − P3·tanh(P1·e) must carry G(q): per joint P1·e + P3·tanh(P1·e) = −G_j
    g = NMBSMCGains().model_dump()
    q_hold = HOME + np.array([0.0, 0.3, -0.3, 0.0, 0.0, 0.0])  # arm more outstretched: more gravity
    log = run("nmbsmc", g, TASK, Trajectory.hold(q_hold, 3.0, DT), plant=PlantSpec.ideal())
    e = np.mean(log.error[-200:], axis=0)
    G = model.gravity(log.q[-1])
    P1, P3 = np.array(g["P1"]), np.array(g["P3"])
    lo, hi = np.full(6, -1.0), np.full(6, 1.0)
    for _ in range(100):  # bisection on the monotonic f(e) = P1·e + P3·tanh(P1·e) + G
        mid = 0.5 * (lo + hi)
        f = P1 * mid + P3 * np.tanh(P1 * mid) + G
        lo, hi = np.where(f < 0, mid, lo), np.where(f < 0, hi, mid)
    predicted = 0.5 * (lo + hi)
    assert np.max(np.abs(predicted)) > 1e-3  # a visible error: the law has no gravity term
    assert np.allclose(e, predicted, rtol=0.05, atol=2e-5), (e, predicted)


@pytest.mark.slow
def test_pid_integral_removes_the_gravity_load_a_pd_would_leave():
    # holding a pose, gravity is a constant load: PD leaves e ≈ −G/Kp; the integral drives it
    # to 0 as exp(−t·Ki/Kp). The tuned Ki/Kp of θ1–θ3 is 0.1/s (a 10 s integral time), so Ki
    # is raised to Kp·1/s here: 4 s then leave ≈ e^−4 ≈ 2 % of the PD error.
    ref = Trajectory.hold(HOME, 4.0, DT)
    kp = make("pid").kp
    pid = run("pid", {"ki": tuple(kp)}, TASK, ref, plant=PlantSpec.ideal())
    pd = run("pid", {"ki": 0.0}, TASK, ref, plant=PlantSpec.ideal())
    G = ArmModel().gravity(HOME)
    e_pd, e_pid = np.mean(pd.error[-200:], axis=0), np.mean(pid.error[-200:], axis=0)
    big = np.abs(G) > 1.0  # shoulder lift and elbow carry the arm
    assert np.allclose(e_pd[big], -G[big] / kp[big], rtol=0.1)
    assert np.all(np.abs(e_pid[big]) < 0.05 * np.abs(e_pd[big]))


@pytest.mark.slow
def test_pid_anti_windup_keeps_the_overshoot_after_a_saturating_step_bounded():
    # a 1 rad step of the base joint saturates it for most of the slew; with a strong integral
    # (Ki = 4·Kp, a 0.25 s integral time) a wound-up ∫e would carry the joint far past the target
    q1 = HOME + np.array([1.0, 0, 0, 0, 0, 0])
    ref = Trajectory(DT, np.tile(q1, (3000, 1)), np.zeros((3000, 6)), np.zeros((3000, 6)))
    ki = tuple(4.0 * make("pid").kp)
    overshoot = {}
    for aw in (True, False):
        log = run("pid", {"ki": ki}, TASK, ref, plant=PlantSpec.ideal(), anti_windup=aw)
        assert log.saturated[:, 0].any()
        overshoot[aw] = np.max(log.q[:, 0] - q1[0])
    assert overshoot[True] < 0.05 and overshoot[True] < 0.25 * overshoot[False], overshoot


@pytest.mark.slow
def test_tanh_switching_chatters_less_than_sign_switching_with_the_same_gains():
    # sign(σ) flips the full ±(M/P2)·P3 every time σ crosses zero; tanh(σ) is linear near 0
    ref = excursion(HOME, dt=DT, duration=None, scale=0.5).head(2000)
    chat = {s: chattering(run("mbsmc", None, TASK, ref, switching=s).tau) / TORQUE_LIMITS for s in ("tanh", "sign")}
    assert np.all(chat["tanh"] < chat["sign"]), chat
    assert np.mean(chat["sign"]) > 3 * np.mean(chat["tanh"])


@pytest.mark.slow
def test_the_reference_keeps_the_arm_clear_of_bench_and_station(reference):
    m = ArmModel()
    tcp = np.array([m.fk(q)[0] for q in reference.q[::50]])
    assert tcp[:, 2].min() > 0.9 and tcp[:, 0].max() < 0.7
    assert np.all(np.abs(reference.qd) <= 0.8 + 1e-9) and np.all(np.any(reference.qd != 0, axis=0))


def test_the_log_joins_its_blocks_in_order_and_take_empties_it():
    """Three motions of 3000, 10 and 5 cycles: 3015 rows in cycle order, the same from arrays() and take()."""
    from executive.control.loop import Log

    log = Log()
    k = 0
    for rows in (3000, 10, 5):
        log.reserve(rows)
        for _ in range(rows):
            log.row += 1
            log.t[log.row] = k
            log.q[log.row] = k
            k += 1
    joined = log.arrays()
    taken = log.take()
    assert len(taken["t"]) == 3015 and np.array_equal(taken["t"], np.arange(3015.0))
    assert all(np.array_equal(joined[c], taken[c], equal_nan=True) for c in joined)
    assert len(log) == 0 and len(log.take()["q"]) == 0 and len(log.arrays()["t"]) == 0  # nothing kept
