<?xml version="1.0"?>
<robot name="chess_board">
  <material name="dark"><color rgba="0.3 0.5 0.34 1"/></material>
  <material name="light"><color rgba="0.78 0.84 0.62 1"/></material>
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
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0 0.05 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0 0.1 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0 0.15 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0 0.2 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0 0.25 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0 0.3 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0 0.35 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.05 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.05 0.05 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.05 0.1 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.05 0.15 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.05 0.2 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.05 0.25 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.05 0.3 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.05 0.35 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.1 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.1 0.05 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.1 0.1 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.1 0.15 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.1 0.2 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.1 0.25 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.1 0.3 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.1 0.35 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.15 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.15 0.05 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.15 0.1 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.15 0.15 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.15 0.2 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.15 0.25 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.15 0.3 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.15 0.35 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.2 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.2 0.05 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.2 0.1 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.2 0.15 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.2 0.2 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.2 0.25 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.2 0.3 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.2 0.35 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.25 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.25 0.05 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.25 0.1 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.25 0.15 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.25 0.2 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.25 0.25 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.25 0.3 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.25 0.35 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.3 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.3 0.05 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.3 0.1 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.3 0.15 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.3 0.2 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.3 0.25 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.3 0.3 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.3 0.35 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.35 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.35 0.05 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.35 0.1 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.35 0.15 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.35 0.2 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.35 0.25 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.35 0.3 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="light"/>
    </visual>
    <visual>
      <origin xyz="0.35 0.35 0.005" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.01"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.175 0.175 0.005" rpy="0 0 0"/>
      <geometry><box size="0.4 0.4 0.01"/></geometry>
    </collision>
  </link>
</robot>
