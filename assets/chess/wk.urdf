<?xml version="1.0"?>
<robot name="wk">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.02743" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="3.0504e-05" ixy="0" ixz="0" iyy="3.0504e-05" iyz="0" izz="5.4403e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/king.obj" scale="1 1 1"/></geometry>
      <material name="wk_mat"><color rgba="0.95 0.93 0.86 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.018" length="0.009"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.0195" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0135" length="0.021"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.04675" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0115" length="0.0335"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.06875" rpy="0 0 0"/>
      <geometry><cylinder radius="0.013" length="0.0105"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.0795" rpy="0 0 0"/>
      <geometry><cylinder radius="0.003" length="0.011"/></geometry>
    </collision>
  </link>
</robot>
