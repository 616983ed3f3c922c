<?xml version="1.0"?>
<!--
  SD7/700-class desktop 6R arm with a spherical wrist (docs/modelling.md, 'Arm'; no public model of the STEP SD7/700 exists).
  Geometry: J2 axis 0.433 m above the base, shoulder offset 0.03 m, upper arm 0.35 m, elbow offset 0.03 m,
  forearm 0.35 m (J3 to wrist centre), wrist centre to flange 0.08 m, flange to tool tip 0.10 m.
  Zero pose: upper arm vertical, forearm along +x.  J1 about z; J2, J3, J5 about -y; J4, J6 about x.
  At q(0) = [0, 0, 0, 0, -1.4708, 0.5236] the frame tool_tip is at (0.398, 0, 0.6339) m.
  Masses and inertias: a desktop arm of ~5 kg (tests check positive definiteness and triangle inequalities).
  Reflected motor inertia: drake:rotor_inertia * drake:gear_ratio^2 per joint (docs/modelling.md, 'Robot').
  Effort limits: set far above anything a controller here commands, so that the TorqueSaturation block is
  the only torque limiter (docs/modelling.md, 'Effort limits').
  Frames: tool_tip (contact point, on the tool), camera (optical frame: +z optical axis, +x right, +y down),
  ft_sensor (weld flange -> tool; its reaction force is what the wrist force sensor reads).
-->
<robot name="sd7_700" xmlns:drake="http://drake.mit.edu">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="3.0"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.07" length="0.2"/></geometry>
      <material name="grey"><color rgba="0.55 0.55 0.6 1"/></material>
    </visual>
  </link>

  <link name="link1">
    <inertial>
      <origin xyz="0.01 0 0.12"/>
      <mass value="1.2"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0.116"/>
      <geometry><cylinder radius="0.05" length="0.233"/></geometry>
      <material name="orange"><color rgba="0.95 0.5 0.1 1"/></material>
    </visual>
  </link>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.175"/>
      <mass value="1.0"/>
      <inertia ixx="0.0105" ixy="0" ixz="0" iyy="0.0105" iyz="0" izz="0.0008"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.175"/>
      <geometry><box size="0.05 0.05 0.35"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <link name="link3">
    <inertial>
      <origin xyz="0.05 0 0.03"/>
      <mass value="0.4"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0006"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0.03"/>
      <geometry><box size="0.12 0.05 0.05"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <link name="link4">
    <inertial>
      <origin xyz="0.125 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0022" iyz="0" izz="0.0022"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.025" length="0.25"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <link name="link5">
    <inertial>
      <origin xyz="0.02 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00012" iyz="0" izz="0.00012"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.022" length="0.04"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- link6: flange, force/torque sensor housing and the camera bracket. -->
  <link name="link6">
    <inertial>
      <origin xyz="0.03 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="0.00015"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.04"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- The polishing tool, carried by the wrist force/torque sensor (the weld ft_sensor). -->
  <link name="tool">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00007" iyz="0" izz="0.00007"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.008" length="0.1"/></geometry>
      <material name="steel"><color rgba="0.8 0.8 0.85 1"/></material>
    </visual>
    <!-- Collision: one sphere whose lowest point, with the tool orientation of q(0), is the frame tool_tip;
         its centre is tool_tip + radius * (world up) expressed in the tool frame at q(0). -->
    <collision name="tool_ball">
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

  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.96" upper="2.96" effort="1000" velocity="5"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.03 0 0.233"/><axis xyz="0 -1 0"/>
    <limit lower="-1.57" upper="1.57" effort="1000" velocity="5"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.35"/><axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="2.0" effort="1000" velocity="5"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.1 0 0.03"/><axis xyz="1 0 0"/>
    <limit lower="-2.96" upper="2.96" effort="1000" velocity="6"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.1" upper="2.1" effort="1000" velocity="6"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0.04 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.14" upper="3.14" effort="1000" velocity="6"/>
  </joint>
  <joint name="ft_sensor" type="fixed">
    <parent link="link6"/><child link="tool"/>
    <origin xyz="0.04 0 0"/>
  </joint>

  <frame name="tool_tip" link="tool" xyz="0.1 0 0" rpy="0 0 0"/>
  <!-- Eye-in-hand camera on the flange bracket (docs/modelling.md, 'Camera mount'): at q(0) it sits 0.16 m ahead of and 0.26 m above
       the tool tip in the world, aimed at (0.6, 0, 0.3), image "up" towards world +x. -->
  <frame name="camera" link="link6" xyz="-0.102728 0.092578 0.16035" rpy="-1.60014 -0.5236 -1.570796"/>

  <transmission name="transmission1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor1">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="6.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="transmission2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor2">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="6.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="transmission3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint3"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor3">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="5.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="transmission4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint4"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor4">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="1.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="transmission5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint5"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor5">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="1.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="transmission6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint6"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor6">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
      <drake:rotor_inertia value="1.0e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
</robot>
