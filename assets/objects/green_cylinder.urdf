<?xml version="1.0"?>
<robot name="green_cylinder">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <mass value="0.035"/>
      <inertia ixx="5.7488e-06" ixy="0" ixz="0" iyy="5.7488e-06" iyz="0" izz="3.9375e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/green_cylinder.obj" scale="1 1 1"/></geometry>
      <material name="green_cylinder_mat"><color rgba="0.15 0.7 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.036"/></geometry>
    </collision>
  </link>
</robot>
