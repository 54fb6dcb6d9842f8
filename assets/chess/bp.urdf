<?xml version="1.0"?>
<robot name="bp">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.014831" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="5.3187e-06" ixy="0" ixz="0" iyy="5.3187e-06" iyz="0" izz="1.8903e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/pawn.obj" scale="1 1 1"/></geometry>
      <material name="bp_mat"><color rgba="0.12 0.12 0.14 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.004" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0145" length="0.008"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.0185" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.021"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.037" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.016"/></geometry>
    </collision>
  </link>
</robot>
