<?xml version="1.0"?>
<!--
  The 2TR robot of the interpolation paper (section 3, Fig. 1): two prismatic joints and
  one revolute joint.
    joint 1 (q1): prismatic along the world x axis; moves links 1, 2, 3 (M1 + M2 + M3)
    joint 2 (q2): prismatic along the vertical z axis (against gravity g); moves links 2, 3 (M2 + M3)
    joint 3 (q3): revolute about the vertical z axis; link 3 has mass M3, its COM at distance a2
                  from the axis (along link 3's x), inertia I_z about the vertical axis through its COM.
  The paper gives no numbers; these are plausible values for a small Cartesian handling robot:
    M1 = 12 kg, M2 = 6.5 kg, M3 = 3.2 kg, a2 = 0.28 m, I_z = 0.045 kg·m²  (g = 9.81 m/s², along −z).
  With gravity along −z and joint 3 vertical, gravity does no work on joint 3, as in the paper's
  closed forms (eqs. (58)-(64); docs/design.md#torques-and-their-derivatives):
  Q2 = (M2 + M3)(q2'' + g), Q3 has no gravity term.
  The inertias of links 1 and 2 about their own axes never matter (they only translate).
-->
<robot name="two_tr">
  <link name="base"/>

  <joint name="q1" type="prismatic">
    <parent link="base"/>
    <child link="carriage_x"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.2" effort="800" velocity="1.5"/>
  </joint>
  <link name="carriage_x">
    <!-- M1 -->
    <inertial>
      <origin xyz="0.02 0 0.05" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.25"/>
    </inertial>
  </link>

  <joint name="q2" type="prismatic">
    <parent link="carriage_x"/>
    <child link="slider_z"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.8" effort="600" velocity="1.0"/>
  </joint>
  <link name="slider_z">
    <!-- M2 -->
    <inertial>
      <origin xyz="0 0.01 0.2" rpy="0 0 0"/>
      <mass value="6.5"/>
      <inertia ixx="0.09" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.01"/>
    </inertial>
  </link>

  <joint name="q3" type="revolute">
    <parent link="slider_z"/>
    <child link="arm"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="120" velocity="3.0"/>
  </joint>
  <link name="arm">
    <!-- M3, COM at a2 = 0.28 m from the axis, I_z = 0.045 kg·m² about the vertical through the COM -->
    <inertial>
      <origin xyz="0.28 0 0.02" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.004" ixy="0" ixz="0.001" iyy="0.047" iyz="0" izz="0.045"/>
    </inertial>
  </link>
</robot>
