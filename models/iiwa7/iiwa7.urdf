<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 7 R800 with an electric screwdriver, authored for HRSF-Drake from published data
  (sources: ../../README.md and shared/reference/reference_numbers.md, section 4):
  - kinematics d1 = 0.340, d3 = 0.400, d5 = 0.400, d7 = 0.126 m (gonzafernan/iiwa_matlab, IFL-CAMP
    iiwa_stack, RobotLocomotion/models iiwa7 SDFs). Link frames follow the Drake iiwa SDF convention,
    so the inertial parameters below are in the frames they were published in. In the zero pose the
    arm points straight up and the flange face is 1.266 m above the base.
  - joint position, velocity and torque limits: KUKA technical data as quoted by RobotLocomotion/models
    (iiwa_description/README.md) and lbr_fri_ros2_stack (reference table 4.2).
  - link masses, centres of mass and principal inertias: RobotLocomotion/models sdf/iiwa7_*.sdf
    (reference table 4.3). KUKA does not publish the dynamic model; CAD-derived masses differ by up to
    4 kg in total (reference section 4.3).
  - collision and visual geometry: primitives at the published housing diameter 0.136 m (links 1-5),
    the wrist box 0.1323 x 0.1774 x 0.1374 m, the flange disc 0.104 m x 0.045 m and the base box
    0.2169 x 0.2079 x 0.1575 m (reference table 4.4).

  Total moving mass (links 1-7): M = 15.2233 kg. Payload (the screwdriver, link "tool"): m_L = 1.0 kg.
  ISO/TS 15066 A.4: m_R = M/2 + m_L = 8.612 kg. hrsf_drake.robot_data reads these masses from this
  file; tests check that Drake's plant agrees.
-->
<robot name="iiwa7" xmlns:drake="http://drake.mit.edu">
  <material name="iiwa_grey"><color rgba="0.80 0.80 0.82 1"/></material>
  <material name="iiwa_orange"><color rgba="1.0 0.42 0.04 1"/></material>
  <material name="tool_black"><color rgba="0.12 0.12 0.13 1"/></material>
  <material name="tool_steel"><color rgba="0.65 0.66 0.70 1"/></material>

  <link name="iiwa_link_0">
    <inertial>
      <origin xyz="-0.013 0 0.07" rpy="0 0 0"/>
      <mass value="3.863"/>
      <inertia ixx="0.0141" ixy="0" ixz="0" iyy="0.0171" iyz="0" izz="0.0178"/>
    </inertial>
    <visual name="iiwa_link_0">
      <origin xyz="-0.01 0 0.07875" rpy="0 0 0"/>
      <geometry><box size="0.2169 0.2079 0.1575"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_0">
      <origin xyz="-0.01 0 0.07875" rpy="0 0 0"/>
      <geometry><box size="0.2169 0.2079 0.1575"/></geometry>
    </collision>
  </link>

  <!-- Link 1: frame at z 0.1575 above the base, z up; the capsule runs up to the A2 axis. -->
  <link name="iiwa_link_1">
    <inertial>
      <origin xyz="0 -0.0347 0.113" rpy="0 0 0"/>
      <mass value="2.7025"/>
      <inertia ixx="0.0171" ixy="0" ixz="0" iyy="0.0163" iyz="0" izz="0.006"/>
    </inertial>
    <visual name="iiwa_link_1">
      <origin xyz="0 0 0.10625" rpy="0 0 0"/>
      <geometry><capsule radius="0.068" length="0.1525"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_1">
      <origin xyz="0 0 0.10625" rpy="0 0 0"/>
      <geometry><capsule radius="0.068" length="0.1525"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="176" velocity="1.71042"/>
    <dynamics damping="0.5"/>
  </joint>

  <!-- Link 2: frame on the A2 axis (d1 = 0.340 m); its y axis points along the arm. -->
  <link name="iiwa_link_2">
    <inertial>
      <origin xyz="0 0.0668 0.0344" rpy="0 0 0"/>
      <mass value="2.7258"/>
      <inertia ixx="0.0170" ixy="0" ixz="0" iyy="0.0061" iyz="0" izz="0.0162"/>
    </inertial>
    <visual name="iiwa_link_2">
      <origin xyz="0 0.09225 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.068" length="0.1845"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_2">
      <origin xyz="0 0.09225 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.068" length="0.1845"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.1825" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="176" velocity="1.71042"/>
    <dynamics damping="0.5"/>
  </joint>

  <!-- Link 3: frame 0.1845 m above A2, z along the arm. -->
  <link name="iiwa_link_3">
    <inertial>
      <origin xyz="0 0.0296 0.1265" rpy="0 0 0"/>
      <mass value="3.175"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.0238" iyz="0" izz="0.0076"/>
    </inertial>
    <visual name="iiwa_link_3">
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><capsule radius="0.068" length="0.2155"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_3">
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><capsule radius="0.068" length="0.2155"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0.1845 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="110" velocity="1.74533"/>
    <dynamics damping="0.5"/>
  </joint>

  <!-- Link 4: frame on the A4 axis (d1 + d3 = 0.740 m); y along the arm. -->
  <link name="iiwa_link_4">
    <inertial>
      <origin xyz="0 0.067 0.034" rpy="0 0 0"/>
      <mass value="2.73"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.0061" iyz="0" izz="0.0162"/>
    </inertial>
    <visual name="iiwa_link_4">
      <origin xyz="0 0.09225 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.068" length="0.1845"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_4">
      <origin xyz="0 0.09225 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.068" length="0.1845"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="110" velocity="2.26893"/>
    <dynamics damping="0.5"/>
  </joint>

  <!-- Link 5: frame 0.1845 m above A4, z along the arm. -->
  <link name="iiwa_link_5">
    <inertial>
      <origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/>
      <mass value="1.69"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.00449"/>
    </inertial>
    <visual name="iiwa_link_5">
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><capsule radius="0.068" length="0.2155"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_5">
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><capsule radius="0.068" length="0.2155"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="110" velocity="2.44346"/>
    <dynamics damping="0.5"/>
  </joint>

  <!-- Link 6 (wrist): frame on the A6 axis (d1 + d3 + d5 = 1.140 m); y along the arm. -->
  <link name="iiwa_link_6">
    <inertial>
      <origin xyz="0 0.0026 0.0005" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0051" ixy="0" ixz="0" iyy="0.0049" iyz="0" izz="0.0035"/>
    </inertial>
    <visual name="iiwa_link_6">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1323 0.1774 0.1374"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_6">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1323 0.1774 0.1374"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="40" velocity="3.14159"/>
    <dynamics damping="0.5"/>
  </joint>

  <!-- Link 7 (flange): frame 0.081 m above A6, z along the arm; flange face at z = 0.045. -->
  <link name="iiwa_link_7">
    <inertial>
      <origin xyz="0 0 0.0294" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0005"/>
    </inertial>
    <visual name="iiwa_link_7">
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.052" length="0.045"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_7">
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.052" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05433" upper="3.05433" effort="40" velocity="3.14159"/>
    <dynamics damping="0.5"/>
  </joint>

  <!-- The flange: the mounting face of link 7 (d7 = 0.126 m from A6). -->
  <frame name="iiwa_flange" link="iiwa_link_7" xyz="0 0 0.045" rpy="0 0 0"/>

  <!-- Screwdriver: a 1.0 kg electric screwdriver on the flange, motor housing 0.07 m diameter and
       0.16 m long, a 0.05 m bit; the tool centre point (TCP) is the bit's tip, 0.21 m from the flange,
       with z pointing out of the tool. -->
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00244" ixy="0" ixz="0" iyy="0.00244" iyz="0" izz="0.00061"/>
    </inertial>
    <visual name="tool_body">
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.16"/></geometry>
      <material name="tool_black"/>
    </visual>
    <collision name="tool_body">
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.16"/></geometry>
    </collision>
    <visual name="tool_bit">
      <origin xyz="0 0 0.185" rpy="0 0 0"/>
      <geometry><cylinder radius="0.004" length="0.05"/></geometry>
      <material name="tool_steel"/>
    </visual>
    <collision name="tool_bit">
      <origin xyz="0 0 0.185" rpy="0 0 0"/>
      <geometry><cylinder radius="0.004" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="tool"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
  <frame name="tcp" link="tool" xyz="0 0 0.21" rpy="0 0 0"/>

  <!-- The arm's links and tool never touch each other on the studied paths; modelling self-contact
       would only add stiff, spurious contacts between the overlapping primitives. -->
  <drake:collision_filter_group name="iiwa_self">
    <drake:member link="iiwa_link_0"/>
    <drake:member link="iiwa_link_1"/>
    <drake:member link="iiwa_link_2"/>
    <drake:member link="iiwa_link_3"/>
    <drake:member link="iiwa_link_4"/>
    <drake:member link="iiwa_link_5"/>
    <drake:member link="iiwa_link_6"/>
    <drake:member link="iiwa_link_7"/>
    <drake:member link="tool"/>
    <drake:ignored_collision_filter_group name="iiwa_self"/>
  </drake:collision_filter_group>

  <transmission type="SimpleTransmission" name="iiwa_tran_1">
    <robotNamespace>/iiwa</robotNamespace><joint name="iiwa_joint_1"/>
    <actuator name="iiwa_motor_1"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission type="SimpleTransmission" name="iiwa_tran_2">
    <robotNamespace>/iiwa</robotNamespace><joint name="iiwa_joint_2"/>
    <actuator name="iiwa_motor_2"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission type="SimpleTransmission" name="iiwa_tran_3">
    <robotNamespace>/iiwa</robotNamespace><joint name="iiwa_joint_3"/>
    <actuator name="iiwa_motor_3"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission type="SimpleTransmission" name="iiwa_tran_4">
    <robotNamespace>/iiwa</robotNamespace><joint name="iiwa_joint_4"/>
    <actuator name="iiwa_motor_4"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission type="SimpleTransmission" name="iiwa_tran_5">
    <robotNamespace>/iiwa</robotNamespace><joint name="iiwa_joint_5"/>
    <actuator name="iiwa_motor_5"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission type="SimpleTransmission" name="iiwa_tran_6">
    <robotNamespace>/iiwa</robotNamespace><joint name="iiwa_joint_6"/>
    <actuator name="iiwa_motor_6"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission type="SimpleTransmission" name="iiwa_tran_7">
    <robotNamespace>/iiwa</robotNamespace><joint name="iiwa_joint_7"/>
    <actuator name="iiwa_motor_7"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
