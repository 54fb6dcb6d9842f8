<?xml version="1.0"?>
<robot name="conveyor">
  <material name="frame"><color rgba="0.55 0.56 0.6 1"/></material>
  <material name="belt"><color rgba="0.16 0.16 0.18 1"/></material>
  <link name="frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0095" rpy="0 0 0"/>
      <geometry><box size="0.26 1.8 0.019"/></geometry>
      <material name="frame"/>
    </visual>
  </link>
  <link name="surface">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="3.0000e+00" ixy="0" ixz="0" iyy="1.9233e-02" iyz="0" izz="3.0192e+00"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.24 3 0.01"/></geometry>
      <material name="belt"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.24 3 0.01"/></geometry>
    </collision>
  </link>
  <joint name="belt" type="prismatic">
    <parent link="frame"/>
    <child link="surface"/>
    <origin xyz="0 1.2 0.025" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="0.05" effort="500" velocity="1.0"/>
  </joint>
</robot>
