<?xml version="1.0"?>
<!--
  UR5e + Robotiq Hand-E on a driving Clearpath Ridgeback (planar base joints), written for this project.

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
<robot name="ur5e_hande_ridgeback_mobile">
  <!-- the floor: the fixed root the base joints move on -->
  <link name="floor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <!-- carriage along the floor's x -->
  <link name="base_x_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- carriage along the floor's y -->
  <link name="base_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="base_x" type="prismatic">
    <parent link="floor"/>
    <child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6" upper="6" effort="2000" velocity="1"/>
  </joint>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6" upper="6" effort="2000" velocity="1"/>
  </joint>
  <joint name="base_yaw" type="continuous">
    <parent link="base_y_link"/>
    <child link="ridgeback_base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <material name="ur_grey"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="ur_blue"><color rgba="0.20 0.45 0.75 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="ridgeback_yellow"><color rgba="0.95 0.75 0.10 1"/></material>
  <material name="pad"><color rgba="0.05 0.05 0.05 1"/></material>
  <!-- Ridgeback: stationary base block, 195 kg [P], body from 0.03 m to the 0.306 m top plate -->
  <link name="ridgeback_base_link">
    <inertial>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <mass value="195"/>
      <inertia ixx="11.45665625" ixy="0" ixz="0" iyy="16.21386" iyz="0" izz="25.19479625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.168" rpy="0 0 0"/>
      <geometry><box size="0.96 0.793 0.276"/></geometry>
      <material name="ridgeback_yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.168" rpy="0 0 0"/>
      <geometry><box size="0.96 0.793 0.276"/></geometry>
    </collision>
  </link>
  <joint name="ridgeback_arm_mount" type="fixed">
    <parent link="ridgeback_base_link"/>
    <child link="base_link"/>
    <origin xyz="0.28 0 0.306" rpy="0 0 0"/>
  </joint>
  <!-- UR base_link (ROS convention): x points away from the cable, opposite UR's 'Base' -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592654"/>
  </joint>
  <!-- base: 4.0 kg (UR flags it 'might be incorrect'), cylinder r 0.06 l 0.05 inertia -->
  <link name="base_link_inertia">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.0044333" ixy="0" ixz="0" iyy="0.0044333" iyz="0" izz="0.0072"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.09"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592654"/>
  </joint>
  <!-- UR's 'Base' frame (the DH base) -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1625" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="150" velocity="3.141592654"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.00193 -0.02561" rpy="1.570796327 0 0"/>
      <mass value="3.761"/>
      <inertia ixx="0.0070021" ixy="7.3e-07" ixz="-1.053e-05" iyy="0.00648091" iyz="0.00049994" izz="0.00657286"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.13"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.13"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="150" velocity="3.141592654"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.058"/>
      <inertia ixx="0.01505885" ixy="-5.4e-05" ixz="5.63e-06" iyy="0.33388086" iyz="-1.81e-06" izz="0.33247207"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.17"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.062" length="0.17"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.2125 0 0.125" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.046" length="0.3"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.2125 0 0.125" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.046" length="0.3"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.425 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="-0.425 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592654" upper="3.141592654" effort="150" velocity="3.141592654"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.2422 0 0.0265" rpy="0 0 0"/>
      <mass value="2.846"/>
      <inertia ixx="0.00399632" ixy="-1.365e-05" ixz="0.00137272" iyy="0.07879254" iyz="-6.6e-06" izz="0.0784851"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.1"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.1"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.2011 0 0.02" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.038" length="0.29"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.2011 0 0.02" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.038" length="0.29"/></geometry>
    </collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0.1333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="28" velocity="3.141592654"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.01634 -0.0018" rpy="1.570796327 0 0"/>
      <mass value="1.37"/>
      <inertia ixx="0.00165491" ixy="-2.82e-06" ixz="-4.38e-06" iyy="0.00135962" iyz="0.00010157" izz="0.00126279"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.11"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.11"/></geometry>
    </collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.0997 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="28" velocity="3.141592654"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.01634 -0.0018" rpy="-1.570796327 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.00135617" ixy="-2.74e-06" ixz="4.44e-06" iyy="0.00127827" iyz="-5.048e-05" izz="0.00096614"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.0996 0" rpy="1.570796327 3.141592654 3.141592654"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307" upper="6.283185307" effort="28" velocity="3.141592654"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 -0.001159" rpy="0 0 0"/>
      <mass value="0.365"/>
      <inertia ixx="0.00018694" ixy="6e-08" ixz="-1.7e-07" iyy="0.00018908" iyz="-9.2e-07" izz="0.00025756"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.03"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -1.570796327 -1.570796327"/>
  </joint>
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 1.570796327"/>
  </joint>
  <!-- tool0: z out of the flange (the Hand-E mounts here) -->
  <link name="tool0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tool0-hande_coupler" type="fixed">
    <parent link="tool0"/>
    <child link="hande_coupler"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Hand-E coupler: 0.119 kg, 11 mm [S] -->
  <link name="hande_coupler">
    <inertial>
      <origin xyz="0 0 0.0055" rpy="0 0 0"/>
      <mass value="0.119"/>
      <inertia ixx="4.303585417e-05" ixy="0" ixz="0" iyy="4.303585417e-05" iyz="0" izz="8.3671875e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.011"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.011"/></geometry>
    </collision>
  </link>
  <joint name="hande_coupler-hande_body" type="fixed">
    <parent link="hande_coupler"/>
    <child link="hande_body"/>
    <origin xyz="0 0 0.011" rpy="0 0 0"/>
  </joint>
  <!-- Hand-E body: 0.864 kg, CoM 46 mm above the mounting face, 99 mm to the finger joints [S]; inertia of a solid cylinder [chosen] -->
  <link name="hande_body">
    <inertial>
      <origin xyz="0 0 0.046" rpy="0 0 0"/>
      <mass value="0.864"/>
      <inertia ixx="0.001009422" ixy="0" ixz="0" iyy="0.001009422" iyz="0" izz="0.0006075"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0495" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.099"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0495" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.099"/></geometry>
    </collision>
  </link>
  <joint name="hande_left_finger_joint" type="prismatic">
    <parent link="hande_body"/>
    <child link="hande_left_finger"/>
    <origin xyz="0 0 0.099" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.025" effort="185" velocity="0.15"/>
  </joint>
  <!-- left finger: custom fingertip, 11 x 21 x 70 mm with its pad, 0.050 kg [chosen; stock finger 0.038 kg, tip 0.1455 m from the base]: long enough that the palm clears a 70 mm vessel gripped across its diameter -->
  <link name="hande_left_finger">
    <inertial>
      <origin xyz="0.0215 0 0.035" rpy="0 0 0"/>
      <mass value="0.046"/>
      <inertia ixx="2.047383333e-05" ixy="0" ixz="0" iyy="1.909383333e-05" iyz="0" izz="2.001e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0215 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.009 0.021 0.07"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0215 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.009 0.021 0.07"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0"/>
      <friction_anchor/>
    </contact>
  </link>
  <joint name="hande_left_finger-pad" type="fixed">
    <parent link="hande_left_finger"/>
    <child link="hande_left_finger_pad"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- left pad: the gripping face, 2 x 21 x 40 mm proud of the finger's inner face at its tip (its own link, so that a grip is told from a fingertip or a finger's outside on the glass); polyurethane on glass: friction 1.0 [chosen] -->
  <link name="hande_left_finger_pad">
    <inertial>
      <origin xyz="0.016 0 0.05" rpy="0 0 0"/>
      <mass value="0.004"/>
      <inertia ixx="6.803333333e-07" ixy="0" ixz="0" iyy="5.346666667e-07" iyz="0" izz="1.483333333e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.016 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.002 0.021 0.04"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0.016 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.002 0.021 0.04"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0"/>
      <friction_anchor/>
    </contact>
  </link>
  <joint name="hande_right_finger_joint" type="prismatic">
    <parent link="hande_body"/>
    <child link="hande_right_finger"/>
    <origin xyz="0 0 0.099" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.025" effort="185" velocity="0.15"/>
  </joint>
  <!-- right finger: custom fingertip, 11 x 21 x 70 mm with its pad, 0.050 kg [chosen; stock finger 0.038 kg, tip 0.1455 m from the base]: long enough that the palm clears a 70 mm vessel gripped across its diameter -->
  <link name="hande_right_finger">
    <inertial>
      <origin xyz="-0.0215 0 0.035" rpy="0 0 0"/>
      <mass value="0.046"/>
      <inertia ixx="2.047383333e-05" ixy="0" ixz="0" iyy="1.909383333e-05" iyz="0" izz="2.001e-06"/>
    </inertial>
    <visual>
      <origin xyz="-0.0215 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.009 0.021 0.07"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.0215 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.009 0.021 0.07"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0"/>
      <friction_anchor/>
    </contact>
  </link>
  <joint name="hande_right_finger-pad" type="fixed">
    <parent link="hande_right_finger"/>
    <child link="hande_right_finger_pad"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- right pad: the gripping face, 2 x 21 x 40 mm proud of the finger's inner face at its tip (its own link, so that a grip is told from a fingertip or a finger's outside on the glass); polyurethane on glass: friction 1.0 [chosen] -->
  <link name="hande_right_finger_pad">
    <inertial>
      <origin xyz="-0.016 0 0.05" rpy="0 0 0"/>
      <mass value="0.004"/>
      <inertia ixx="6.803333333e-07" ixy="0" ixz="0" iyy="5.346666667e-07" iyz="0" izz="1.483333333e-07"/>
    </inertial>
    <visual>
      <origin xyz="-0.016 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.002 0.021 0.04"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="-0.016 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.002 0.021 0.04"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0"/>
      <friction_anchor/>
    </contact>
  </link>
  <joint name="hande_body-wrist_camera" type="fixed">
    <parent link="hande_body"/>
    <child link="wrist_camera"/>
    <origin xyz="0 0.062 0.059" rpy="0 0 0"/>
  </joint>
  <!-- wrist camera (RealSense D405): 42 x 42 x 23 mm, 60 g, 62 mm off the tool axis across the fingers, 90 mm behind the TCP -->
  <link name="wrist_camera">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.1465e-05" ixy="0" ixz="0" iyy="1.1465e-05" iyz="0" izz="1.764e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.042 0.042 0.023"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.042 0.042 0.023"/></geometry>
    </collision>
  </link>
  <joint name="wrist_camera-optical" type="fixed">
    <parent link="wrist_camera"/>
    <child link="wrist_camera_optical"/>
    <origin xyz="0 0 0.0115" rpy="0 0 3.141592654"/>
  </joint>
  <!-- the camera's optical frame (OpenCV: z along the view, x right, y down in the image): on the front glass, turned 180 deg about z from the tool frame -->
  <link name="wrist_camera_optical">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="hande_body-hande_tcp" type="fixed">
    <parent link="hande_body"/>
    <child link="hande_tcp"/>
    <origin xyz="0 0 0.149" rpy="0 0 0"/>
  </joint>
  <!-- TCP: between the fingers, 20 mm short of the tips (160 mm from the flange); a frame of the gripper, so a force at the TCP passes the wrist F/T sensor -->
  <link name="hande_tcp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
