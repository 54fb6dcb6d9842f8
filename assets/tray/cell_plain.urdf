<?xml version="1.0"?>
<robot name="tray_cell_plain">
  <material name="floor"><color rgba="0.48 0.5 0.55 1"/></material>
  <material name="wall"><color rgba="0.32 0.35 0.42 1"/></material>
  <link name="base">
    <contact>
      <lateral_friction value="0.8"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.002" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.004"/></geometry>
      <material name="floor"/>
    </visual>
    <visual>
      <origin xyz="-0.0235 0 0.009" rpy="0 0 0"/>
      <geometry><box size="0.003 0.05 0.01"/></geometry>
      <material name="wall"/>
    </visual>
    <visual>
      <origin xyz="0 -0.0235 0.009" rpy="0 0 0"/>
      <geometry><box size="0.044 0.003 0.01"/></geometry>
      <material name="wall"/>
    </visual>
    <visual>
      <origin xyz="0.0235 0 0.009" rpy="0 0 0"/>
      <geometry><box size="0.003 0.05 0.01"/></geometry>
      <material name="wall"/>
    </visual>
    <visual>
      <origin xyz="0 0.0235 0.009" rpy="0 0 0"/>
      <geometry><box size="0.044 0.003 0.01"/></geometry>
      <material name="wall"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.002" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.004"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.0235 0 0.009" rpy="0 0 0"/>
      <geometry><box size="0.003 0.05 0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.0235 0.009" rpy="0 0 0"/>
      <geometry><box size="0.044 0.003 0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0235 0 0.009" rpy="0 0 0"/>
      <geometry><box size="0.003 0.05 0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0235 0.009" rpy="0 0 0"/>
      <geometry><box size="0.044 0.003 0.01"/></geometry>
    </collision>
  </link>
</robot>
