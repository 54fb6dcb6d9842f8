<?xml version="1.0"?>
<robot name="wq">
  <link name="base">
    <contact>
      <lateral_friction value="1.2"/>
      <spinning_friction value="0.003"/>
      <rolling_friction value="0.0002"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.026811" rpy="0 0 0"/>
      <mass value="0.045"/>
      <inertia ixx="2.5822e-05" ixy="0" ixz="0" iyy="2.5822e-05" iyz="0" izz="4.7167e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="../meshes/queen.obj" scale="1 1 1"/></geometry>
      <material name="wq_mat"><color rgba="0.95 0.93 0.86 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0175" length="0.009"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.0195" rpy="0 0 0"/>
      <geometry><cylinder radius="0.013" length="0.021"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.04225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.0245"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.06275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.013" length="0.0165"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.073" rpy="0 0 0"/>
      <geometry><cylinder radius="0.004" length="0.004"/></geometry>
    </collision>
  </link>
</robot>
