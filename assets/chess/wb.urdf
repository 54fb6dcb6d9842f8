<?xml version="1.0"?>
<robot name="wb">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.021229" rpy="0 0 0"/>
      <mass value="0.035"/>
      <inertia ixx="1.4092e-05" ixy="0" ixz="0" iyy="1.4092e-05" iyz="0" izz="3.1488e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/bishop.obj" scale="1 1 1"/></geometry>
      <material name="wb_mat"><color rgba="0.95 0.93 0.86 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.004" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0165" length="0.008"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.024" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0115" length="0.032"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.0525" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.025"/></geometry>
    </collision>
  </link>
</robot>
