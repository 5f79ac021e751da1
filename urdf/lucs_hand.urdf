<?xml version="1.0"?>
<robot name="devrobot_lucs">
  <material name="white"><color rgba="0.9 0.9 0.88 1"/></material>
  <material name="skin"><color rgba="0.35 0.55 0.85 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="pad"><color rgba="0.85 0.35 0.25 1"/></material>
  <link name="mount">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.06"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.06"/></geometry></collision>
  </link>
  <link name="carriage">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.15"/><inertia ixx="1.845e-05" ixy="0" ixz="0" iyy="1.845e-05" iyz="0" izz="2.25e-05"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.03 0.024"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.03 0.024"/></geometry></collision>
    <visual><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><box size="0.008 0.008 0.038"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><box size="0.008 0.008 0.038"/></geometry></collision>
  </link>
  <link name="plate">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.08"/><inertia ixx="1.09067e-05" ixy="0" ixz="0" iyy="1.09067e-05" iyz="0" izz="2.13333e-05"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.006"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.006"/></geometry></collision>
    <visual><origin xyz="0.0325 0 0" rpy="0 0 0"/><geometry><box size="0.081 0.024 0.006"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0325 0 0" rpy="0 0 0"/><geometry><box size="0.081 0.024 0.006"/></geometry></collision>
    <visual><origin xyz="-0.01625 0.0281458 0" rpy="0 0 2.0944"/><geometry><box size="0.081 0.024 0.006"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.01625 0.0281458 0" rpy="0 0 2.0944"/><geometry><box size="0.081 0.024 0.006"/></geometry></collision>
    <visual><origin xyz="-0.01625 -0.0281458 0" rpy="0 0 4.18879"/><geometry><box size="0.081 0.024 0.006"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.01625 -0.0281458 0" rpy="0 0 4.18879"/><geometry><box size="0.081 0.024 0.006"/></geometry></collision>
  </link>
  <link name="f0_proximal">
    <inertial><origin xyz="0 0 -0.03" rpy="0 0 0"/><mass value="0.055"/><inertia ixx="1.72517e-05" ixy="0" ixz="0" iyy="1.60783e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.058"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.058"/></geometry></collision>
  </link>
  <link name="f0_distal">
    <inertial><origin xyz="0 0 -0.025" rpy="0 0 0"/><mass value="0.045"/><inertia ixx="1.014e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.048"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.048"/></geometry></collision>
  </link>
  <link name="f1_proximal">
    <inertial><origin xyz="0 0 -0.03" rpy="0 0 0"/><mass value="0.055"/><inertia ixx="1.72517e-05" ixy="0" ixz="0" iyy="1.60783e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.058"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.058"/></geometry></collision>
  </link>
  <link name="f1_distal">
    <inertial><origin xyz="0 0 -0.025" rpy="0 0 0"/><mass value="0.045"/><inertia ixx="1.014e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.048"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.048"/></geometry></collision>
  </link>
  <link name="f2_proximal">
    <inertial><origin xyz="0 0 -0.03" rpy="0 0 0"/><mass value="0.055"/><inertia ixx="1.72517e-05" ixy="0" ixz="0" iyy="1.60783e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.058"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.058"/></geometry></collision>
  </link>
  <link name="f2_distal">
    <inertial><origin xyz="0 0 -0.025" rpy="0 0 0"/><mass value="0.045"/><inertia ixx="1.014e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.048"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><box size="0.012 0.02 0.048"/></geometry></collision>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="mount"/><child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.00000000" upper="0.17000000" effort="20" velocity="0.25"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="carriage"/><child link="plate"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079633" upper="1.57079633" effort="0.6" velocity="5.23599"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="f0_proximal" type="revolute">
    <parent link="plate"/><child link="f0_proximal"/>
    <origin xyz="0.065 0 -0.011" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.17453293" upper="1.39626340" effort="0.94" velocity="6.54498"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="f0_distal" type="revolute">
    <parent link="f0_proximal"/><child link="f0_distal"/>
    <origin xyz="0 0 -0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.78539816" upper="1.57079633" effort="0.94" velocity="6.54498"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="f1_proximal" type="revolute">
    <parent link="plate"/><child link="f1_proximal"/>
    <origin xyz="-0.0325 0.0562917 -0.011" rpy="0 0 2.0943951"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.17453293" upper="1.39626340" effort="0.94" velocity="6.54498"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="f1_distal" type="revolute">
    <parent link="f1_proximal"/><child link="f1_distal"/>
    <origin xyz="0 0 -0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.78539816" upper="1.57079633" effort="0.94" velocity="6.54498"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="f2_proximal" type="revolute">
    <parent link="plate"/><child link="f2_proximal"/>
    <origin xyz="-0.0325 -0.0562917 -0.011" rpy="0 0 4.1887902"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.17453293" upper="1.39626340" effort="0.94" velocity="6.54498"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="f2_distal" type="revolute">
    <parent link="f2_proximal"/><child link="f2_distal"/>
    <origin xyz="0 0 -0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.78539816" upper="1.57079633" effort="0.94" velocity="6.54498"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
</robot>
