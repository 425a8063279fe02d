"""The URDF's kinematics against UR's DH table (independent reference)."""

from __future__ import annotations

import numpy as np

from executive.sim.model import ArmModel
from executive.robot import BASE_JOINTS, MOBILE_URDF, ROBOT_URDF

# UR5e standard DH (a, d, alpha), UR's "DH Parameters for calculations of kinematics and dynamics".
DH = [(0.0, 0.1625, np.pi / 2), (-0.425, 0.0, 0.0), (-0.3922, 0.0, 0.0),
      (0.0, 0.1333, np.pi / 2), (0.0, 0.0997, -np.pi / 2), (0.0, 0.0996, 0.0)]
# UR's DH base frame ("base") is the ROS base_link turned by pi about z.
R_BASELINK_BASE = np.diag([-1.0, -1.0, 1.0])


def dh_fk(q: np.ndarray) -> np.ndarray:
    """Flange pose in UR's DH base frame: T_i = Rz(θ)·Tz(d)·Tx(a)·Rx(α)."""
    T = np.eye(4)
    for th, (a, d, al) in zip(q, DH):
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        T = T @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])
    return T


def tool0_in_base_link(model: ArmModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pb, Rb = model.fk(q, "base_link")
    pt, Rt = model.fk(q, "tool0")
    return Rb.T @ (pt - pb), Rb.T @ Rt


def test_tool0_at_zero_configuration_is_where_ur_publishes_it():
    """At q = 0 the stretched-out arm puts tool0 at (0.8172, 0.2329, 0.0628) m: a2+a3, d4+d6, d1−d5."""
    p, R = tool0_in_base_link(ArmModel(), np.zeros(6))
    np.testing.assert_allclose(p, [0.8172, 0.2329, 0.0628], atol=1e-9)
    np.testing.assert_allclose(R, [[-1, 0, 0], [0, 0, 1], [0, 1, 0]], atol=1e-9)


def test_urdf_forward_kinematics_equals_the_dh_table_at_random_configurations():
    """The URDF's joint origins are UR's DH chain re-expressed, so both FKs agree at every q."""
    model = ArmModel()
    rng = np.random.default_rng(20261214)
    for q in rng.uniform(-np.pi, np.pi, size=(200, 6)):
        p, R = tool0_in_base_link(model, q)
        T = dh_fk(q)
        np.testing.assert_allclose(p, R_BASELINK_BASE @ T[:3, 3], atol=1e-6)
        np.testing.assert_allclose(R, R_BASELINK_BASE @ T[:3, :3], atol=1e-6)


def test_tcp_sits_between_the_finger_pads_on_the_tool_axis():
    """The TCP is 0.160 m out along tool0's z: coupler 11 mm + body 99 mm + 50 mm along the 70 mm fingers."""
    model = ArmModel()
    q = np.array([0.3, -1.2, 1.1, -0.4, 0.9, 0.2])
    p0, R0 = model.fk(q, "tool0")
    pt, Rt = model.fk(q, "hande_tcp")
    np.testing.assert_allclose(pt, p0 + 0.160 * R0[:, 2], atol=1e-9)
    np.testing.assert_allclose(Rt, R0, atol=1e-12)


def test_committed_urdf_is_what_its_generator_writes():
    """The URDF's numbers live in make_urdf.py; a hand edit of the URDF alone would drift from its sources."""
    import importlib.util

    from executive.robot import MOBILE_URDF, ROBOT_URDF

    spec = importlib.util.spec_from_file_location("make_urdf", ROBOT_URDF.with_name("make_urdf.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.text() == ROBOT_URDF.read_text()
    assert mod.mobile_text() == MOBILE_URDF.read_text()


def test_the_mobile_urdf_is_the_same_robot_on_three_planar_joints():
    """A driving base must not change the arm: every link and joint of the robot is there unchanged, under the
    floor → x → y → yaw chain; only the root differs."""
    import xml.etree.ElementTree as ET

    fixed, mobile = ET.parse(ROBOT_URDF).getroot(), ET.parse(MOBILE_URDF).getroot()
    canon = lambda e: ET.tostring(e)  # noqa: E731
    for tag in ("link", "joint"):
        a = {e.get("name"): canon(e) for e in fixed.iter(tag)}
        b = {e.get("name"): canon(e) for e in mobile.iter(tag)}
        assert all(b[n] == v for n, v in a.items())  # the robot itself, element for element
    joints = {e.get("name"): (e.get("type"), e.find("parent").get("link"), e.find("child").get("link"))
              for e in mobile.iter("joint")}
    assert [joints[n] for n in BASE_JOINTS] == [("prismatic", "floor", "base_x_link"),
                                                ("prismatic", "base_x_link", "base_y_link"),
                                                ("continuous", "base_y_link", "ridgeback_base_link")]
