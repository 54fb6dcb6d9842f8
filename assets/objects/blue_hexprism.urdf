<?xml version="1.0"?>
<robot name="blue_hexprism">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.016" rpy="0 0 0"/>
      <mass value="0.035"/>
      <inertia ixx="4.8922e-06" ixy="0" ixz="0" iyy="4.8922e-06" iyz="0" izz="3.8111e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/blue_hexprism.obj" scale="1 1 1"/></geometry>
      <material name="blue_hexprism_mat"><color rgba="0.12 0.3 0.85 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/blue_hexprism_collision.obj" scale="1 1 1"/></geometry>
    </collision>
  </link>
</robot>
