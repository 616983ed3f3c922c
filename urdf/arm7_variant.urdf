<?xml version="1.0"?>
<!--
  arm7_variant: a 7-DOF variant of the SD7/700-class arm of sd7_700.urdf, for tests/station/test_control.py and
  docs/usage.md (the blocks must not assume the SD7, its joint count or its frame names).  No name of any
  link, joint, frame, geometry, material, transmission or actuator is shared with sd7_700.urdf.

  Kinematics: those of sd7_700.urdf with one extra revolute joint j4, an elbow yaw about the local z axis,
  inserted between the elbow pitch j3 (sd7 joint3) and the forearm roll j5 (sd7 joint4).  The sd7 elbow
  link3 is split after its elbow offset (0.03 m up): seg3 is the elbow block up to j4 at (0.05, 0, 0.03),
  seg4 a short link from j4 to j5 at (0.05, 0, 0) further along x.  j4's axis is parallel to none of the
  other joints' at q0, so the arm is genuinely redundant (7 joints for a 6-D task).
    sd7 joint1..joint3 -> j1..j3, (new) j4, sd7 joint4..joint6 -> j5..j7,
    sd7 base_link -> root, link1..link2 -> seg1..seg2, link3 -> seg3 + seg4, link4..link6 -> seg5..seg7,
    sd7 ft_sensor -> wrist_ft_weld, tool -> polisher, tool_tip -> ee_tip, camera -> eye_cam.
  At q0_7 = [0, 0, 0, 0, 0, -1.4708, 0.5236] (j4 = 0) the frames ee_tip and eye_cam have exactly the
  world poses of the sd7 frames tool_tip and camera at its q(0) = [0, 0, 0, 0, -1.4708, 0.5236]
  (tests/station/test_control.py checks this to 1e-9): ee_tip is at (0.398, 0, 0.6339) m.
  Masses and inertias: as sd7_700.urdf, except that link3's 0.4 kg are shared by seg3 (0.28 kg) and seg4
  (0.12 kg, a 0.05 m x 0.025 m radius roll housing).  Reflected motor inertia: j4 is a wrist-class drive
  like j5..j7 (rotor 1e-5 kg m^2, gear ratio 100: 0.1 kg m^2 reflected).  Effort limits 1000 Nm, so that
  the TorqueSaturation block is the only torque limiter (docs/modelling.md, 'Effort limits').
  Frames: ee_tip (contact point, on the polisher), eye_cam (optical frame: +z optical axis, +x right,
  +y down; the same pose in the last link seg7 as the sd7 camera in link6), wrist_ft_weld (weld
  seg7 -> polisher; its reaction force is what the wrist force sensor reads).
-->
<robot name="arm7_variant" xmlns:drake="http://drake.mit.edu">
  <link name="root">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="3.0"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.07" length="0.2"/></geometry>
      <material name="slate"><color rgba="0.45 0.47 0.52 1"/></material>
    </visual>
  </link>

  <link name="seg1">
    <inertial>
      <origin xyz="0.01 0 0.12"/>
      <mass value="1.2"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0.116"/>
      <geometry><cylinder radius="0.05" length="0.233"/></geometry>
      <material name="teal"><color rgba="0.1 0.6 0.6 1"/></material>
    </visual>
  </link>

  <link name="seg2">
    <inertial>
      <origin xyz="0 0 0.175"/>
      <mass value="1.0"/>
      <inertia ixx="0.0105" ixy="0" ixz="0" iyy="0.0105" iyz="0" izz="0.0008"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.175"/>
      <geometry><box size="0.05 0.05 0.35"/></geometry>
      <material name="teal"/>
    </visual>
  </link>

  <!-- seg3: the elbow block, from the elbow pitch j3 to the extra roll j4 after the 0.03 m elbow offset. -->
  <link name="seg3">
    <inertial>
      <origin xyz="0.03 0 0.03"/>
      <mass value="0.28"/>
      <inertia ixx="0.000117" ixy="0" ixz="0" iyy="0.000173" iyz="0" izz="0.000173"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0.03"/>
      <geometry><box size="0.07 0.05 0.05"/></geometry>
      <material name="teal"/>
    </visual>
  </link>

  <!-- seg4: the extra roll housing (0.05 m long, 0.025 m radius, 0.12 kg), j4 to j5 along the forearm axis. -->
  <link name="seg4">
    <inertial>
      <origin xyz="0.025 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.0000375" ixy="0" ixz="0" iyy="0.0000438" iyz="0" izz="0.0000438"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
      <material name="slate"/>
    </visual>
  </link>

  <link name="seg5">
    <inertial>
      <origin xyz="0.125 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0022" iyz="0" izz="0.0022"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.025" length="0.25"/></geometry>
      <material name="teal"/>
    </visual>
  </link>

  <link name="seg6">
    <inertial>
      <origin xyz="0.02 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00012" iyz="0" izz="0.00012"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.022" length="0.04"/></geometry>
      <material name="slate"/>
    </visual>
  </link>

  <!-- seg7: flange, force/torque sensor housing and the camera bracket. -->
  <link name="seg7">
    <inertial>
      <origin xyz="0.03 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="0.00015"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.04"/></geometry>
      <material name="slate"/>
    </visual>
  </link>

  <!-- The polishing tool, carried by the wrist force/torque sensor (the weld wrist_ft_weld). -->
  <link name="polisher">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00007" iyz="0" izz="0.00007"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.008" length="0.1"/></geometry>
      <material name="chrome"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <!-- Collision: one sphere whose lowest point, with the tool orientation of q0_7, is the frame ee_tip
         (the same sphere, in the same place in the tool body, as in sd7_700.urdf). -->
    <collision name="polisher_ball">
      <origin xyz="0.095025 0.00025 0.000432"/>
      <geometry><sphere radius="0.005"/></geometry>
      <drake:proximity_properties>
        <!-- Two compliant bodies in series: the tool ball is much stiffer (1e6 N/m) than any surface a study uses
             (up to 1e5 N/m); robot.surface_material gives the surface what makes the pair K_e. -->
        <drake:point_contact_stiffness value="1000000"/>
        <drake:hunt_crossley_dissipation value="0.057"/>
        <drake:mu_static value="1.0"/>
        <drake:mu_dynamic value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>

  <joint name="j1" type="revolute">
    <parent link="root"/><child link="seg1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.96" upper="2.96" effort="1000" velocity="5"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="seg1"/><child link="seg2"/>
    <origin xyz="0.03 0 0.233"/><axis xyz="0 -1 0"/>
    <limit lower="-1.57" upper="1.57" effort="1000" velocity="5"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="seg2"/><child link="seg3"/>
    <origin xyz="0 0 0.35"/><axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="2.0" effort="1000" velocity="5"/>
  </joint>
  <!-- The extra elbow yaw: sd7 joint4's origin (0.1, 0, 0.03) split into 0.05 (seg3) + 0.05 (seg4). -->
  <joint name="j4" type="revolute">
    <parent link="seg3"/><child link="seg4"/>
    <origin xyz="0.05 0 0.03"/><axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="1000" velocity="6"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="seg4"/><child link="seg5"/>
    <origin xyz="0.05 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2.96" upper="2.96" effort="1000" velocity="6"/>
  </joint>
  <joint name="j6" type="revolute">
    <parent link="seg5"/><child link="seg6"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.1" upper="2.1" effort="1000" velocity="6"/>
  </joint>
  <joint name="j7" type="revolute">
    <parent link="seg6"/><child link="seg7"/>
    <origin xyz="0.04 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.14" upper="3.14" effort="1000" velocity="6"/>
  </joint>
  <joint name="wrist_ft_weld" type="fixed">
    <parent link="seg7"/><child link="polisher"/>
    <origin xyz="0.04 0 0"/>
  </joint>

  <frame name="ee_tip" link="polisher" xyz="0.1 0 0" rpy="0 0 0"/>
  <!-- Eye-in-hand camera on the flange bracket: the same pose in seg7 as sd7_700.urdf's camera in link6. -->
  <frame name="eye_cam" link="seg7" xyz="-0.102728 0.092578 0.16035" rpy="-1.60014 -0.5236 -1.570796"/>

  <transmission name="drive_j1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="act_j1">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="6.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="drive_j2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="act_j2">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="6.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="drive_j3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j3"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="act_j3">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="5.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="drive_j4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j4"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="act_j4">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="1.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="drive_j5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j5"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="act_j5">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="1.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="drive_j6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j6"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="act_j6">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="1.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="drive_j7">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j7"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="act_j7">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="1.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
</robot>
