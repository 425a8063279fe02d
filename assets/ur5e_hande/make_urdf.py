"""Writes ur5e_hande_ridgeback.urdf from the sourced numbers (run: python assets/ur5e_hande/make_urdf.py).

Kept beside the URDF so that a change of a number is made once, here, and the inertia
arithmetic of the primitive-shaped gripper parts is reproducible; tests check the committed
URDF equals this script's output.
"""
import math
import sys
from pathlib import Path
PI = math.pi
def cyl_I(m, r, l):
    return (m*(3*r*r+l*l)/12, m*(3*r*r+l*l)/12, m*r*r/2)
def box_I(m, x, y, z):
    return (m*(y*y+z*z)/12, m*(x*x+z*z)/12, m*(x*x+y*y)/12)
f = lambda v: f"{v:.10g}"
def inertial(m, xyz=(0,0,0), rpy=(0,0,0), I=(0,0,0,0,0,0)):
    ixx, ixy, ixz, iyy, iyz, izz = I
    return (f'    <inertial>\n      <origin xyz="{f(xyz[0])} {f(xyz[1])} {f(xyz[2])}" rpy="{f(rpy[0])} {f(rpy[1])} {f(rpy[2])}"/>\n'
            f'      <mass value="{f(m)}"/>\n'
            f'      <inertia ixx="{f(ixx)}" ixy="{f(ixy)}" ixz="{f(ixz)}" iyy="{f(iyy)}" iyz="{f(iyz)}" izz="{f(izz)}"/>\n    </inertial>\n')
ZERO = inertial(0.0)
def geom(kind, dims):
    if kind == "box": return f'<box size="{f(dims[0])} {f(dims[1])} {f(dims[2])}"/>'
    if kind == "cyl": return f'<cylinder radius="{f(dims[0])}" length="{f(dims[1])}"/>'
def shape(kind, dims, xyz=(0,0,0), rpy=(0,0,0), material="ur_grey", name=None):
    o = f'<origin xyz="{f(xyz[0])} {f(xyz[1])} {f(xyz[2])}" rpy="{f(rpy[0])} {f(rpy[1])} {f(rpy[2])}"/>'
    g = geom(kind, dims)
    return (f'    <visual>\n      {o}\n      <geometry>{g}</geometry>\n      <material name="{material}"/>\n    </visual>\n'
            f'    <collision>\n      {o}\n      <geometry>{g}</geometry>\n    </collision>\n')
def link(name, body, extra="", comment=None):
    c = f"  <!-- {comment} -->\n" if comment else ""
    return f'{c}  <link name="{name}">\n{body}{extra}  </link>\n'
def joint(name, typ, parent, child, xyz=(0,0,0), rpy=(0,0,0), axis=None, limit=None, dyn=None):
    s = f'  <joint name="{name}" type="{typ}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    s += f'    <origin xyz="{f(xyz[0])} {f(xyz[1])} {f(xyz[2])}" rpy="{f(rpy[0])} {f(rpy[1])} {f(rpy[2])}"/>\n'
    if axis: s += f'    <axis xyz="{axis}"/>\n'
    if limit: s += f'    <limit lower="{f(limit[0])}" upper="{f(limit[1])}" effort="{f(limit[2])}" velocity="{f(limit[3])}"/>\n'
    if dyn: s += f'    <dynamics damping="{f(dyn[0])}" friction="{f(dyn[1])}"/>\n'
    return s + '  </joint>\n'

out = ['<?xml version="1.0"?>\n',
'''<!--
  UR5e + Robotiq Hand-E on a stationary Clearpath Ridgeback, written for this project.

  Sources (see shared/reference/hardware.md):
  * UR5e joint origins, masses, centres of mass, inertias and limits: UniversalRobots
    Universal_Robots_ROS2_Description, config/ur5e/*.yaml (inertias: the measured values of
    2.5.0 / 3.1.0), equal to UR's DH table (tested in tests/test_kinematics.py).
  * Collision geometry: primitives (cylinders, boxes) that cover the real links; visuals are
    the same primitives. [chosen]
  * Robotiq Hand-E: stroke 0..25 mm per finger, mass/CoM of coupler, body and fingers, tip
    0.1455 m from the gripper base. The fingertips are custom (as on the lab's robot, which
    handles a 70 mm vessel that the stock 50 mm stroke cannot span): each pad's inner face
    sits 15 mm outboard of the stock position, so the gap spans 30..80 mm, and the fingers are
    70 mm long (stock: 46.5 mm) so that the palm clears the vessel when the pads close across
    its diameter. The TCP lies between the pads, 50 mm from the finger joints. [chosen]
  * Ridgeback: footprint 0.960 x 0.793 m, arm mount plate 0.306 m above the floor; the mount
    is 0.28 m ahead of the base centre to give the arm reach over the bench. [chosen]
  Every frame link carries an explicit zero inertial: PyBullet gives a link without one
  1 kg and unit inertia, which Pinocchio does not.
-->
<robot name="ur5e_hande_ridgeback">
  <material name="ur_grey"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="ur_blue"><color rgba="0.20 0.45 0.75 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="ridgeback_yellow"><color rgba="0.95 0.75 0.10 1"/></material>
  <material name="pad"><color rgba="0.05 0.05 0.05 1"/></material>
''']
# Ridgeback (root link, frame on the floor at the base centre, x forward)
out.append(link("ridgeback_base_link",
    inertial(195.0, (0,0,0.17), I=(*[0]*0, *(lambda I:(I[0],0,0,I[1],0,I[2]))(box_I(195.0,0.96,0.793,0.276)))) +
    shape("box", (0.96, 0.793, 0.276), (0,0,0.168), material="ridgeback_yellow"),
    comment="Ridgeback: stationary base block, 195 kg [P], body from 0.03 m to the 0.306 m top plate"))
out.append(joint("ridgeback_arm_mount", "fixed", "ridgeback_base_link", "base_link", xyz=(0.28,0,0.306)))
out.append(link("base_link", ZERO, comment="UR base_link (ROS convention): x points away from the cable, opposite UR's 'Base'"))
out.append(joint("base_link-base_link_inertia", "fixed", "base_link", "base_link_inertia", rpy=(0,0,PI)))
out.append(link("base_link_inertia",
    inertial(4.0, I=(0.0044333, 0, 0, 0.0044333, 0, 0.0072)) +
    shape("cyl", (0.075, 0.09), (0,0,0.045), material="ur_grey"),
    comment="base: 4.0 kg (UR flags it 'might be incorrect'), cylinder r 0.06 l 0.05 inertia"))
out.append(joint("base_link-base_fixed_joint", "fixed", "base_link", "base", rpy=(0,0,PI)))
out.append(link("base", ZERO, comment="UR's 'Base' frame (the DH base)"))

L = lambda lo, hi, eff: (lo, hi, eff, PI)
# shoulder
out.append(joint("shoulder_pan_joint", "revolute", "base_link_inertia", "shoulder_link", xyz=(0,0,0.1625), axis="0 0 1", limit=L(-2*PI, 2*PI, 150)))
out.append(link("shoulder_link",
    inertial(3.761, (0,-0.00193,-0.02561), (PI/2,0,0), (0.00700210, 0.00000073, -0.00001053, 0.00648091, 0.00049994, 0.00657286)) +
    shape("cyl", (0.062, 0.13), (0,0,-0.005), material="ur_blue")))
out.append(joint("shoulder_lift_joint", "revolute", "shoulder_link", "upper_arm_link", rpy=(PI/2,0,0), axis="0 0 1", limit=L(-2*PI, 2*PI, 150)))
out.append(link("upper_arm_link",
    inertial(8.058, (-0.2125,0,0.11336), (0,0,0), (0.01505885, -0.00005400, 0.00000563, 0.33388086, -0.00000181, 0.33247207)) +
    shape("cyl", (0.062, 0.17), (0,0,0.085), material="ur_blue") +
    shape("cyl", (0.046, 0.30), (-0.2125,0,0.125), (0,PI/2,0), material="ur_grey") +
    shape("cyl", (0.055, 0.12), (-0.425,0,0.11), material="ur_blue")))
out.append(joint("elbow_joint", "revolute", "upper_arm_link", "forearm_link", xyz=(-0.425,0,0), axis="0 0 1", limit=L(-PI, PI, 150)))
out.append(link("forearm_link",
    inertial(2.846, (-0.2422,0,0.0265), (0,0,0), (0.00399632, -0.00001365, 0.00137272, 0.07879254, -0.00000660, 0.07848510)) +
    shape("cyl", (0.055, 0.10), (0,0,0.0), material="ur_blue") +
    shape("cyl", (0.038, 0.29), (-0.2011,0,0.02), (0,PI/2,0), material="ur_grey")))
out.append(joint("wrist_1_joint", "revolute", "forearm_link", "wrist_1_link", xyz=(-0.3922,0,0.1333), axis="0 0 1", limit=L(-2*PI, 2*PI, 28)))
out.append(link("wrist_1_link",
    inertial(1.37, (0,-0.01634,-0.0018), (PI/2,0,0), (0.00165491, -0.00000282, -0.00000438, 0.00135962, 0.00010157, 0.00126279)) +
    shape("cyl", (0.045, 0.11), (0,0,-0.01), material="ur_blue")))
out.append(joint("wrist_2_joint", "revolute", "wrist_1_link", "wrist_2_link", xyz=(0,-0.0997,0), rpy=(PI/2,0,0), axis="0 0 1", limit=L(-2*PI, 2*PI, 28)))
out.append(link("wrist_2_link",
    inertial(1.3, (0,0.01634,-0.0018), (-PI/2,0,0), (0.00135617, -0.00000274, 0.00000444, 0.00127827, -0.00005048, 0.00096614)) +
    shape("cyl", (0.045, 0.10), (0,0,-0.005), material="ur_blue")))
out.append(joint("wrist_3_joint", "revolute", "wrist_2_link", "wrist_3_link", xyz=(0,0.0996,0), rpy=(PI/2,PI,PI), axis="0 0 1", limit=L(-2*PI, 2*PI, 28)))
out.append(link("wrist_3_link",
    inertial(0.365, (0,0,-0.001159), (0,0,0), (0.00018694, 0.00000006, -0.00000017, 0.00018908, -0.00000092, 0.00025756)) +
    shape("cyl", (0.045, 0.03), (0,0,-0.015), material="ur_grey")))
out.append(joint("wrist_3-flange", "fixed", "wrist_3_link", "flange", rpy=(0,-PI/2,-PI/2)))
out.append(link("flange", ZERO))
out.append(joint("flange-tool0", "fixed", "flange", "tool0", rpy=(PI/2,0,PI/2)))
out.append(link("tool0", ZERO, comment="tool0: z out of the flange (the Hand-E mounts here)"))
# Hand-E
Ic = cyl_I(0.119, 0.0375, 0.011)
out.append(joint("tool0-hande_coupler", "fixed", "tool0", "hande_coupler"))
out.append(link("hande_coupler",
    inertial(0.119, (0,0,0.0055), I=(Ic[0],0,0,Ic[1],0,Ic[2])) +
    shape("cyl", (0.0375, 0.011), (0,0,0.0055), material="dark"),
    comment="Hand-E coupler: 0.119 kg, 11 mm [S]"))
Ib = cyl_I(0.864, 0.0375, 0.099)
out.append(joint("hande_coupler-hande_body", "fixed", "hande_coupler", "hande_body", xyz=(0,0,0.011)))
out.append(link("hande_body",
    inertial(0.864, (0,0,0.046), I=(Ib[0],0,0,Ib[1],0,Ib[2])) +
    shape("cyl", (0.0375, 0.099), (0,0,0.0495), material="dark"),
    comment="Hand-E body: 0.864 kg, CoM 46 mm above the mounting face, 99 mm to the finger joints [S]; inertia of a solid cylinder [chosen]"))
FO = 0.015  # pad inner face at d = 0, outboard of the centreline [chosen, see header]
fx, fy, fz = 0.011, 0.021, 0.070
tp, lp = 0.002, 0.040  # the pad: 2 mm proud of the finger's inner face, over the last 40 mm of the finger [chosen]
mp = 0.004  # the pad's polyurethane, of the finger's 0.050 kg
If = box_I(0.050 - mp, fx - tp, fy, fz)
Ip = box_I(mp, tp, fy, lp)
contact = ('    <contact>\n      <lateral_friction value="1.0"/>\n      <spinning_friction value="0.003"/>\n'
           '      <rolling_friction value="0.0"/>\n      <friction_anchor/>\n    </contact>\n')
for side, sgn in (("left", 1), ("right", -1)):
    out.append(joint(f"hande_{side}_finger_joint", "prismatic", "hande_body", f"hande_{side}_finger", xyz=(0,0,0.099),
                     axis=f"{sgn} 0 0", limit=(0.0, 0.025, 185.0, 0.15)))
    cx = sgn*(FO + tp + (fx - tp)/2)
    out.append(link(f"hande_{side}_finger",
        inertial(0.050 - mp, (cx,0,fz/2), I=(If[0],0,0,If[1],0,If[2])) +
        shape("box", (fx - tp, fy, fz), (cx, 0, fz/2), material="dark"), extra=contact,
        comment=f"{side} finger: custom fingertip, 11 x 21 x 70 mm with its pad, 0.050 kg [chosen; stock finger 0.038 kg, tip 0.1455 m from the base]: long enough that the palm clears a 70 mm vessel gripped across its diameter"))
    cp = sgn*(FO + tp/2)
    out.append(joint(f"hande_{side}_finger-pad", "fixed", f"hande_{side}_finger", f"hande_{side}_finger_pad"))
    out.append(link(f"hande_{side}_finger_pad",
        inertial(mp, (cp,0,fz - lp/2), I=(Ip[0],0,0,Ip[1],0,Ip[2])) +
        shape("box", (tp, fy, lp), (cp, 0, fz - lp/2), material="pad"), extra=contact,
        comment=f"{side} pad: the gripping face, 2 x 21 x 40 mm proud of the finger's inner face at its tip (its own link, so that a grip is told from a fingertip or a finger's outside on the glass); polyurethane on glass: friction 1.0 [chosen]"))
# Wrist camera: an Intel RealSense D405 (42 x 42 x 23 mm, 60 g [P: D405 datasheet]) on a bracket on the Hand-E
# body, across the fingers' closing axis (+y: above the gripper when it takes the vessel), its optical axis parallel
# to the approach: the fingertips stay at the bottom edge of its view, a vessel held between the pads in its lower
# middle. Beside the fingers (+x) the open fingers covered a third of the image; below (-y) it would strike the
# station's floor when the pads close 55 mm above it. [chosen]
Icam = box_I(0.060, 0.042, 0.042, 0.023)
out.append(joint("hande_body-wrist_camera", "fixed", "hande_body", "wrist_camera", xyz=(0, 0.062, 0.059)))
out.append(link("wrist_camera",
    inertial(0.060, I=(Icam[0],0,0,Icam[1],0,Icam[2])) +
    shape("box", (0.042, 0.042, 0.023), material="dark"),
    comment="wrist camera (RealSense D405): 42 x 42 x 23 mm, 60 g, 62 mm off the tool axis across the fingers, 90 mm behind the TCP"))
out.append(joint("wrist_camera-optical", "fixed", "wrist_camera", "wrist_camera_optical", xyz=(0, 0, 0.0115), rpy=(0,0,PI)))
out.append(link("wrist_camera_optical", ZERO, comment="the camera's optical frame (OpenCV: z along the view, x right, y down in the image): on the front glass, turned 180 deg about z from the tool frame"))
out.append(joint("hande_body-hande_tcp", "fixed", "hande_body", "hande_tcp", xyz=(0,0,0.099+0.050)))
out.append(link("hande_tcp", ZERO, comment="TCP: between the fingers, 20 mm short of the tips (160 mm from the flange); a frame of the gripper, so a force at the TCP passes the wrist F/T sensor"))
out.append("</robot>\n")
URDF = Path(__file__).with_name("ur5e_hande_ridgeback.urdf")
MOBILE_URDF = Path(__file__).with_name("ur5e_hande_ridgeback_mobile.urdf")

# The mobile variant, for tasks that drive: the same robot on three planar joints (x, y along the floor's axes,
# then the yaw) from a massless root on the floor, the way a holonomic (mecanum) base moves. The simulator drives
# them as the Ridgeback's wheel controller drives its wheels: velocity servos with a force cap. Zero-mass frame
# links carry a tiny inertia: Featherstone's articulated inertia of a moving link must not be singular, and 1 g
# beside the 195 kg base changes nothing measurable. [chosen]
TINY = inertial(0.001, I=(1e-6, 0, 0, 1e-6, 0, 1e-6))
_planar = [link("floor", ZERO, comment="the floor: the fixed root the base joints move on"),
           link("base_x_link", TINY, comment="carriage along the floor's x"),
           link("base_y_link", TINY, comment="carriage along the floor's y"),
           joint("base_x", "prismatic", "floor", "base_x_link", axis="1 0 0", limit=(-6, 6, 2000, 1.0)),
           joint("base_y", "prismatic", "base_x_link", "base_y_link", axis="0 1 0", limit=(-6, 6, 2000, 1.0)),
           joint("base_yaw", "continuous", "base_y_link", "ridgeback_base_link", axis="0 0 1")]


def text() -> str:
    return "".join(out)


def mobile_text() -> str:
    head = text().split("<robot name=\"ur5e_hande_ridgeback\">\n", 1)
    return (head[0].replace("on a stationary Clearpath Ridgeback", "on a driving Clearpath Ridgeback (planar base joints)")
            + "<robot name=\"ur5e_hande_ridgeback_mobile\">\n" + "".join(_planar) + head[1])


if __name__ == "__main__":
    URDF.write_text(text())
    MOBILE_URDF.write_text(mobile_text())
    sys.stdout.write(f"wrote {URDF} and {MOBILE_URDF}\n")
