<?xml version="1.0"?>
<!--
  The single rotating arm of the acceleration-energies paper (section 4, Fig. 4): the arm of a Fanuc
  LR Mate 100iB turning about its third (horizontal) joint axis over (0, π) in 1.7 s, with a
  mono-axial accelerometer on the arm. The paper's energies (eqs. 88-90) use
  J = M3·x_C3² + M3·z_C3² + I_y about the joint's y axis; it gives no numbers. These are plausible
  estimates for the LR Mate 100iB forearm (a 5-6 kg class arm with 0.62 m reach, whose forearm and
  wrist weigh a few kg), not manufacturer data:
    arm (forearm + wrist):   M3 = 4.1 kg, COM at x_C3 = 0.16 m, z_C3 = 0.025 m from the J3 axis,
                             I_y = 0.052 kg·m² about the COM (axis parallel to J3)
    transducer (accelerometer and its mount), fixed to the arm at x = 0.30 m:
                             0.06 kg, I_y = 2e-5 kg·m² (merged into the arm body)
  So J = 4.1·(0.16² + 0.025²) + 0.052 + 0.06·0.30² + 2e-5 about the axis.
  Joint 1 and 2 of the real robot are held still; the base here is the upper arm's end.
-->
<robot name="fanuc_arm">
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.02"/>
    </inertial>
  </link>

  <joint name="j3" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.2" upper="3.2" effort="30" velocity="5.5"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0.16 0 0.025" rpy="0 0 0"/>
      <mass value="4.1"/>
      <inertia ixx="0.006" ixy="0" ixz="0.0008" iyy="0.052" iyz="0" izz="0.05"/>
    </inertial>
  </link>

  <joint name="transducer_mount" type="fixed">
    <parent link="forearm"/>
    <child link="transducer"/>
    <origin xyz="0.30 0 0" rpy="0 0 0"/>
  </joint>
  <link name="transducer">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="1e-5"/>
    </inertial>
  </link>
</robot>
