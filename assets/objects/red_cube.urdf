<?xml version="1.0"?>
<robot name="red_cube">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.0145" rpy="0 0 0"/>
      <mass value="0.035"/>
      <inertia ixx="4.9058e-06" ixy="0" ixz="0" iyy="4.9058e-06" iyz="0" izz="4.9058e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/red_cube.obj" scale="1 1 1"/></geometry>
      <material name="red_cube_mat"><color rgba="0.85 0.12 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0145" rpy="0 0 0"/>
      <geometry><box size="0.029 0.029 0.029"/></geometry>
    </collision>
  </link>
</robot>
