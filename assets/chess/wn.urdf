<?xml version="1.0"?>
<robot name="wn">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.021132" rpy="0 0 0"/>
      <mass value="0.035"/>
      <inertia ixx="1.1931e-05" ixy="0" ixz="0" iyy="1.1931e-05" iyz="0" izz="3.2590e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/knight.obj" scale="1 1 1"/></geometry>
      <material name="wn_mat"><color rgba="0.95 0.93 0.86 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.004" rpy="0 0 0"/>
      <geometry><cylinder radius="0.016" length="0.008"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.0315" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.047"/></geometry>
    </collision>
  </link>
</robot>
