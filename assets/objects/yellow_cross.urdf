<?xml version="1.0"?>
<robot name="yellow_cross">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.035"/>
      <inertia ixx="4.1475e-06" ixy="0" ixz="0" iyy="4.1475e-06" iyz="0" izz="3.0450e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/yellow_cross.obj" scale="1 1 1"/></geometry>
      <material name="yellow_cross_mat"><color rgba="0.95 0.8 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.03 0.012 0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.012 0.03 0.03"/></geometry>
    </collision>
  </link>
</robot>
