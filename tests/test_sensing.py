"""The robot's own senses of force: the wrist F/T sensor, the momentum observer on the joints, and where they place a contact.

The arm holds still (or moves) under MBSMC on the default cell; pushes are applied at known points
with known forces, so what the sensors read back can be checked against them.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from executive.execution.contact import FT_THRESHOLD, ContactSense, locate_on_tool, tool_shapes
from executive.execution.episode import Episode
from executive.outcome import Reason
from executive.robot import FLANGE_FRAME
from executive.sim.ft import FTNoise, WristFTSensor
from executive.sim.model import ArmModel
from executive.task.spec import load_task

from conftest import DEFAULT_TASK


def _episode(**changes) -> Episode:
    task = load_task(DEFAULT_TASK).updated({"plant.pulses": [], "perception.localise": False, **changes})
    return Episode(task)


def _readings(ep: Episode, sensor: WristFTSensor, seconds: float, push=None) -> np.ndarray:
    out: list[np.ndarray] = []
    seen = [-1]

    def read(e, s):
        if push is not None:
            push(e)
        w = sensor.read_raw_compensated()
        if sensor.samples != seen[0]:
            seen[0] = sensor.samples
            out.append(w.copy())
        return None

    ep.hold(seconds, check=read, monitored=False)
    return np.array(out)


def test_the_ft_sensor_samples_at_500_hz_with_its_datasheet_noise_and_a_bias_a_tare_removes():
    """UR's e-Series sensor: a new sample every 2 ms, white noise σ 1.75 N, a start-up offset of the order of 2 N
    per axis: the mean of a still window is the offset, and zeroing on it leaves the mean at zero."""
    ep = _episode()
    try:
        ft = ep.robot.ft
        ep.hold(0.2)
        w = _readings(ep, ft, 1.0)
        assert len(w) == pytest.approx(500, abs=2)  # 1 s at 500 Hz
        assert 1.4 < w[:, :3].std(axis=0).mean() < 2.1
        offset = w[:, :3].mean(axis=0)
        assert np.linalg.norm(offset) > 0.3  # the bias is there (σ 2 N per axis: |b| < 0.3 N has p ≈ 0.002)
        ft.tare(w.mean(axis=0))
        after = _readings(ep, ft, 1.0) - ft.zero
        assert np.all(np.abs(after[:, :3].mean(axis=0)) < 0.3)  # 4σ of a 500-sample mean, plus 1 s of drift
    finally:
        ep.close()


def test_the_compensation_removes_the_tools_weight_and_a_known_payloads():
    """Noise-free sensor, arm still: the gripper's own 1.1 kg reads zero; a 0.36 kg load carried at the TCP reads its
    weight until the compensation knows it, then zero again."""
    ep = _episode(**{"plant.payload_mass": 0.0})
    try:
        w = ep.world
        m, c = w.tool_mass_and_com()
        ft = WristFTSensor(w, rng=np.random.default_rng(0), tool_mass=m, tool_com=c, noise=FTNoise.ideal())
        ep.hold(0.3)
        assert np.linalg.norm(_readings(ep, ft, 0.1)[-1, :3]) < 0.05
        load = np.array([0.0, 0.0, -0.36 * 9.81])
        push = lambda e: e.world.apply_external_force("robot", "hande_tcp", load)  # noqa: E731
        f = _readings(ep, ft, 0.3, push)[-1, :3]
        R = ep.world.flange_pose()[1]
        assert R @ f == pytest.approx(load, abs=0.05)  # the external force, in world axes
        ft.set_payload(0.36, tuple(np.linalg.inv(ep.fk_measured(FLANGE_FRAME))[:3, :3] @ (
            ep.fk_measured()[:3, 3] - ep.fk_measured(FLANGE_FRAME)[:3, 3])))
        assert np.linalg.norm(_readings(ep, ft, 0.1, push)[-1, :3]) < 0.05
    finally:
        ep.close()


def test_a_known_push_on_the_gripper_is_read_back_and_placed_where_it_pushed():
    """10 N on the side of the Hand-E's body: the F/T reads 10 N, and the line of action of its force and moment
    enters the tool at the body, within a few millimetres of where the push was."""
    ep = _episode()
    try:
        w = ep.world
        m, c = w.tool_mass_and_com()
        ft = WristFTSensor(w, rng=np.random.default_rng(1), tool_mass=m, tool_com=c)
        ep.hold(0.3)
        ft.tare(_readings(ep, ft, 0.2).mean(axis=0))
        X_WT = ep.fk_measured()
        p_T = np.array([0.0375, 0.0, -0.08])  # on the body's cylinder (r 37.5 mm), 80 mm behind the TCP
        p_W = X_WT[:3, :3] @ p_T + X_WT[:3, 3]
        F_W = -10.0 * X_WT[:3, 0]  # pushing it sideways, into the body
        wr = _readings(ep, ft, 0.3, lambda e: e.world.apply_external_force("robot", "hande_body", F_W, p_W))
        wr = wr[len(wr) // 2:].mean(axis=0) - ft.zero
        X_WF = ep.fk_measured(FLANGE_FRAME)
        assert np.linalg.norm(X_WF[:3, :3] @ wr[:3] - F_W) < 0.6  # 10 N back, within the 0.15 s mean's noise
        sensed = locate_on_tool(wr[:3], wr[3:], X_WF, X_WT, tool_shapes(ep.robot.gripper.position(), None))
        assert "gripper body" in sensed.source, sensed.source
        assert np.linalg.norm(sensed.point_W - p_W) < 0.01
        assert float(sensed.normal_W @ F_W) > 9.0  # it pushes the way the force pushed
    finally:
        ep.close()


def test_the_momentum_observer_feels_a_10_n_push_within_20_ms():
    """De Luca's residual at 50 /s with its baseline and dynamic thresholds: 10 N at the TCP (≈ 5 N·m on the
    shoulder) crosses the threshold long before the residual's own 20 ms time constant."""
    ep = _episode(**{"plant.encoder_noise": 1e-5})
    try:
        ep.hold(0.3)
        t0 = ep.robot.time() + 0.3
        X = ep.fk_measured()

        def push(e, s):
            if s.t >= t0:
                e.world.apply_external_force("robot", "hande_tcp", 10.0 * X[:3, 1])
            return None

        out = ep.hold(1.0, check=push)
        assert out.reason is Reason.COLLISION and "joint torques" in str(out.metrics.get("sensed_by")), out.detail
        t = float(out.detail.rsplit("t = ", 1)[1].split()[0])
        assert t0 <= t <= t0 + 0.020, (t0, t)
    finally:
        ep.close()


def test_the_robots_contact_stop_stays_quiet_through_free_transits():
    """The model's errors (5 % heavier links, friction, a one-cycle delay) move the residual with the motion, not as
    a contact does: a sequence of transits across the cell trips nothing."""
    ep = _episode()
    try:
        home = ep.q_hold.copy()
        for dq in ((0.6, 0.3, -0.4, 0.2, 0.3, 0.5), (-0.8, -0.2, 0.3, -0.3, -0.2, -0.6), (0.0,) * 6):
            out = ep.transit(q_goal=home + np.array(dq))
            assert out.success, out.detail
            assert ep.contact.armed
    finally:
        ep.close()


def test_the_wrist_stop_feels_a_push_on_the_tool_above_its_threshold():
    """A free motion's F/T stop: 8 N on the fingers while holding still (armed) trips it; its threshold is 9σ of the
    20 ms mean, so the sensor's own noise never does."""
    ep = _episode()
    try:
        ep.hold(0.3)
        t0 = ep.robot.time() + 0.2
        X = ep.fk_measured()
        push = lambda e, s: e.world.apply_external_force("robot", "hande_body", 8.0 * X[:3, 2]) if s.t >= t0 else None  # noqa: E731
        out = ep.hold(0.6, check=push)
        assert out.reason is Reason.COLLISION and out.metrics.get("sensed_by") == "ft", out.detail
        t = float(out.detail.rsplit("t = ", 1)[1].split()[0])
        assert t0 < t <= t0 + 0.030  # the 20 ms window's mean crosses 5 N within it
        assert FT_THRESHOLD < 8.0
    finally:
        ep.close()


@pytest.mark.parametrize("side", ["left", "right"])
def test_a_contact_on_a_finger_is_placed_on_that_finger_from_the_joint_torques_alone(side):
    """Beyond the last joint the six joint torques fix the whole wrench at the flange, so a contact the F/T cannot
    feel (a finger pushed along its own travel loads the gear, not the wrist) is still placed on the tool: 10 N
    into the outer face of a finger, as J(q)ᵀ·F, comes back on that finger within 1 mm."""
    kin = ArmModel()
    sense = ContactSense(None, kin, 0.001)
    q = np.array(load_task(DEFAULT_TASK).scene.robot.home)
    p, R = kin.fk(q)
    X_WT = np.eye(4)
    X_WT[:3, :3], X_WT[:3, 3] = R, p
    shapes = tool_shapes(0.01, None)
    finger = next(s for s in shapes if s.name == f"{side} finger")
    sgn = 1.0 if side == "left" else -1.0
    p_T = finger.X_TS[:3, 3] + np.array([sgn * finger.size[0], 0.0, 0.02])  # on its outer face, 20 mm above centre
    p_W = R @ p_T + p
    F_W = -sgn * 10.0 * R[:, 0]  # pushing the finger inward, towards the other
    fid = kin.model.getFrameId("hande_tcp")
    pin.computeJointJacobians(kin.model, kin.data, q)
    pin.framesForwardKinematics(kin.model, kin.data, q)
    J = pin.getFrameJacobian(kin.model, kin.data, fid, pin.LOCAL_WORLD_ALIGNED)
    r = p_W - p
    Jp = J[:3] - np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]]) @ J[3:]
    tau = Jp.T @ F_W
    sensed = sense.locate(None, q, tau, X_WT, shapes, kin=kin)
    assert f"{side} finger" in sensed.source, sensed.source
    assert np.linalg.norm(sensed.point_W - p_W) < 0.001
    assert float(sensed.normal_W @ F_W) > 9.9


@pytest.mark.parametrize("seconds, resumes", [(0.1, True), (3.0, False)])
def test_a_brush_against_the_arm_stops_the_transit_which_resumes_once_it_has_gone(seconds, resumes):
    """8 N on the tool for 0.1 s during a transit: the robot stops (its F/T feels it), listens 0.5 s, finds nothing
    pressing any more and plans the transit anew, which completes. The same push held for 3 s still presses when the
    robot listens: something stands there, and the stop stands (collision, the robot's own detail)."""
    ep = _episode(**{"plant.pulses": [{"t": 0.4, "duration": seconds, "force": [0.0, 8.0, 0.0]}]})
    try:
        goal = ep.q_hold + np.array([0.5, 0.2, -0.3, 0.2, 0.3, 0.4])
        out = ep.transit(q_goal=goal)
        if resumes:
            assert out.success and out.metrics.get("resumed") == 1, out.detail
            assert "resumed after 1 stop(s) on a contact that went away" in out.detail
            assert np.max(np.abs(ep.q_hold - goal)) < 1e-6
        else:
            assert out.reason is Reason.COLLISION and "sensed_by" in out.metrics, out.detail
            assert "resumed" not in out.metrics
    finally:
        ep.close()


def test_the_detector_trips_exactly_where_its_full_dynamic_thresholds_say():
    """The detector skips the dynamic thresholds when every joint is within its static one (they only add to
    it): on random motions with pushes near the thresholds, each step's verdict and the trip's thresholds are
    those of the full computation (written out here from the class's docstring), so the shortcut changes
    nothing the robot decides."""
    import math

    from executive.control.observer import CollisionDetector, MomentumObserver

    model = ArmModel()
    thr = np.array([2.0, 2.0, 1.4, 0.35, 0.35, 0.115])
    fast = CollisionDetector(MomentumObserver(model, 1e-3, divider=1), thr, warmup_s=0.005, baseline_s=0.5)
    ob = MomentumObserver(model, 1e-3, divider=1)  # the reference's own observer
    a = 1.0 - math.exp(-ob.h / 0.5)
    rng = np.random.default_rng(3)
    trips = 0
    for _ in range(40):
        q, qd = rng.uniform(-2, 2, 6), rng.uniform(-1, 1, 6)
        fast.reset(q, qd)
        ob.reset(q, qd)
        g = pin.rnea(model.model, model.data, q, np.zeros(6), np.zeros(6))
        push = rng.normal(0.0, 1.0, 6) * thr * rng.uniform(0.5, 2.0)
        for k in range(60):
            tau = g + (push if k > 20 else 0.0) + rng.normal(0.0, 0.05, 6)
            qdd_ref = rng.normal(0.0, 2.0, 6)
            got = fast.update(q, qd, tau, qdd_ref)
            ob.update(q, qd, tau)
            if ob.steps <= fast.warmup:  # settling: the baseline follows the residual
                baseline, n_lp = ob.residual.copy(), ob.nle.copy()
                assert got is None
                continue
            difference = ob.residual - baseline
            baseline += a * difference
            n_lp += a * (ob.nle - n_lp)
            limit = thr + fast.inertia_error * (np.abs(ob.M @ qdd_ref) + np.abs(ob.nle - n_lp))
            over = np.abs(difference) / limit
            want = int(np.argmax(over)) if over.max() > 1.0 else None
            assert got == want, (k, got, want)
            if want is not None:
                trips += 1
                assert np.array_equal(fast.limit, limit)
    assert trips > 10  # the pushes do cross the thresholds
