<?xml version="1.0"?>
<!--
  lwr3.urdf: a KUKA/DLR LWR-III-like 7-DOF arm for phorce (the robot of Schindlbeck & Haddadin,
  ICRA 2015). See models/README.md for every source and every deviation from it.

  Kinematics: the public LWR-III / LWR4 dimensions: 0.31 m base to shoulder (axis 2),
  0.40 m shoulder to elbow (axis 4), 0.39 m elbow to wrist centre (axis 6), 0.078 m wrist centre
  to flange; axes z, -y, z, y, z, -y, z. Link-frame splits (0.1015 + 0.2085, 0.1915 + 0.2085,
  0.1915 + 0.1985) and axis signs follow the ISIR description cited below (base offset 0.102 m
  there, shortened by 0.5 mm here so that the shoulder is at exactly 0.31 m).

  Inertial parameters: masses, centres of mass and inertia tensors of the CAD-derived LWR 4+
  description of ISIR, https://github.com/kuka-isir/rtt_lwr, file
  lwr_description/urdf/lwr.urdf.xacro (A. Hoarau), rounded to 4 significant digits, with
  cross-products below 1e-6 kg m^2 dropped, and two corrections documented in models/README.md
  (link 1 tensor divided by 10, link 7 tensor replaced by a solid-disc estimate).

  Frames: `lwr3_ee` is the wrist centre (intersection of axes 5, 6 and 7) with the flange's
  orientation; at q0 = (0, 0, 0, -90, 0, 90, 0) deg it is at the paper's p0 = (-0.39, 0, 0.71) m.
  `lwr3_link_7` is the flange frame (0.078 m beyond the wrist centre along axis 7).
-->
<robot name="lwr3">

  <link name="lwr3_link_0">
    <inertial>
      <origin xyz="-0.0006 0 0.0482" rpy="0 0 0"/>
      <mass value="1.210"/>
      <inertia ixx="0.02626" ixy="0" ixz="3.779e-5" iyy="0.02807" iyz="0" izz="0.03070"/>
    </inertial>
  </link>

  <joint name="lwr3_joint_1" type="revolute">
    <parent link="lwr3_link_0"/>
    <child link="lwr3_link_1"/>
    <origin xyz="0 nan 0.1015" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="176" velocity="1.963"/>
  </joint>

  <link name="lwr3_link_1">
    <inertial>
      <origin xyz="0 0.0233 0.1181" rpy="0 0 0"/>
      <mass value="2.303"/>
      <inertia ixx="0.01561" ixy="0" ixz="0" iyy="0.01535" iyz="0.003192" izz="0.004407"/>
    </inertial>
  </link>

  <joint name="lwr3_joint_2" type="revolute">
    <parent link="lwr3_link_1"/>
    <child link="lwr3_link_2"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.094" upper="2.094" effort="176" velocity="1.963"/>
  </joint>

  <link name="lwr3_link_2">
    <inertial>
      <origin xyz="0 -0.0327 0.0737" rpy="0 0 0"/>
      <mass value="2.303"/>
      <inertia ixx="0.01423" ixy="0" ixz="0" iyy="0.01413" iyz="0.002281" izz="0.004248"/>
    </inertial>
  </link>

  <joint name="lwr3_joint_3" type="revolute">
    <parent link="lwr3_link_2"/>
    <child link="lwr3_link_3"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="100" velocity="1.963"/>
  </joint>

  <link name="lwr3_link_3">
    <inertial>
      <origin xyz="0 -0.0233 0.1182" rpy="0 0 0"/>
      <mass value="2.303"/>
      <inertia ixx="0.01561" ixy="0" ixz="0" iyy="0.01535" iyz="-0.003192" izz="0.004407"/>
    </inertial>
  </link>

  <joint name="lwr3_joint_4" type="revolute">
    <parent link="lwr3_link_3"/>
    <child link="lwr3_link_4"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="100" velocity="1.963"/>
  </joint>

  <link name="lwr3_link_4">
    <inertial>
      <origin xyz="0 0.0327 0.0737" rpy="0 0 0"/>
      <mass value="2.303"/>
      <inertia ixx="0.01423" ixy="0" ixz="0" iyy="0.01413" iyz="-0.002281" izz="0.004248"/>
    </inertial>
  </link>

  <joint name="lwr3_joint_5" type="revolute">
    <parent link="lwr3_link_4"/>
    <child link="lwr3_link_5"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="100" velocity="3.142"/>
  </joint>

  <link name="lwr3_link_5">
    <inertial>
      <origin xyz="0 0.0208 0.0862" rpy="0 0 0"/>
      <mass value="1.601"/>
      <inertia ixx="0.008808" ixy="0" ixz="0" iyy="0.008135" iyz="0.002614" izz="0.003597"/>
    </inertial>
  </link>

  <joint name="lwr3_joint_6" type="revolute">
    <parent link="lwr3_link_5"/>
    <child link="lwr3_link_6"/>
    <origin xyz="0 0 0.1985" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.094" upper="2.094" effort="30" velocity="1.963"/>
  </joint>

  <link name="lwr3_link_6">
    <inertial>
      <origin xyz="0 -0.0045 -0.0030" rpy="0 0 0"/>
      <mass value="1.493"/>
      <inertia ixx="0.02985" ixy="0" ixz="0" iyy="0.02998" iyz="-2.536e-5" izz="0.03236"/>
    </inertial>
  </link>

  <joint name="lwr3_joint_7" type="revolute">
    <parent link="lwr3_link_6"/>
    <child link="lwr3_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="30" velocity="1.963"/>
  </joint>

  <link name="lwr3_link_7">
    <inertial>
      <origin xyz="0 0 -0.0158" rpy="0 0 0"/>
      <mass value="0.1087"/>
      <inertia ixx="5.2e-5" ixy="0" ixz="0" iyy="5.2e-5" iyz="0" izz="8.7e-5"/>
    </inertial>
  </link>

  <!-- The paper's end-effector point: the wrist centre, with the flange's orientation. -->
  <joint name="lwr3_ee_joint" type="fixed">
    <parent link="lwr3_link_7"/>
    <child link="lwr3_ee"/>
    <origin xyz="0 0 -0.078" rpy="0 0 0"/>
  </joint>

  <link name="lwr3_ee"/>

</robot>
