<?xml version="1.0"?>
<robot name="devrobot_tendon13">
  <material name="white"><color rgba="0.9 0.9 0.88 1"/></material>
  <material name="skin"><color rgba="0.35 0.55 0.85 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="pad"><color rgba="0.85 0.35 0.25 1"/></material>
  <link name="mount">
    <inertial><origin xyz="-0.02 0 -0.02" rpy="0 0 0"/><mass value="0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="-0.02 0 -0.02" rpy="0 0 0"/><geometry><box size="0.03 0.06 0.04"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="-0.02 0 -0.02" rpy="0 0 0"/><geometry><box size="0.03 0.06 0.04"/></geometry></collision>
  </link>
  <link name="palm">
    <inertial><origin xyz="0.045 0 0" rpy="0 0 0"/><mass value="0.25"/><inertia ixx="0.000157083" ixy="0" ixz="0" iyy="0.000178833" iyz="0" izz="0.00031575"/></inertial>
    <visual><origin xyz="0.045 0 0" rpy="0 0 0"/><geometry><box size="0.09 0.084 0.022"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.045 0 0" rpy="0 0 0"/><geometry><box size="0.09 0.084 0.022"/></geometry></collision>
    <visual><origin xyz="0.05 0.036 0.014" rpy="0 0 0"/><geometry><box size="0.064 0.01 0.006"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.05 0.036 0.014" rpy="0 0 0"/><geometry><box size="0.064 0.01 0.006"/></geometry></collision>
    <visual><origin xyz="0.05 -0.036 0.014" rpy="0 0 0"/><geometry><box size="0.064 0.01 0.006"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.05 -0.036 0.014" rpy="0 0 0"/><geometry><box size="0.064 0.01 0.006"/></geometry></collision>
    <visual><origin xyz="0.01 0 0.0185" rpy="0 0 0"/><geometry><box size="0.016 0.06 0.015"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.01 0 0.0185" rpy="0 0 0"/><geometry><box size="0.016 0.06 0.015"/></geometry></collision>
  </link>
  <link name="index_knuckle">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.002"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="index_proximal">
    <inertial><origin xyz="0.022 0 0" rpy="0 0 0"/><mass value="0.012"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.022 0 0" rpy="0 0 0"/><geometry><box size="0.042 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.022 0 0" rpy="0 0 0"/><geometry><box size="0.042 0.016 0.016"/></geometry></collision>
  </link>
  <link name="index_middle">
    <inertial><origin xyz="0.013 0 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.013 0 0" rpy="0 0 0"/><geometry><box size="0.024 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.013 0 0" rpy="0 0 0"/><geometry><box size="0.024 0.016 0.016"/></geometry></collision>
  </link>
  <link name="index_distal">
    <inertial><origin xyz="0.011 0 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry></collision>
  </link>
  <link name="middle_proximal">
    <inertial><origin xyz="0.0235 0 0" rpy="0 0 0"/><mass value="0.013"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0235 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0235 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.016 0.016"/></geometry></collision>
  </link>
  <link name="middle_middle">
    <inertial><origin xyz="0.0145 0 0" rpy="0 0 0"/><mass value="0.009"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0145 0 0" rpy="0 0 0"/><geometry><box size="0.027 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0145 0 0" rpy="0 0 0"/><geometry><box size="0.027 0.016 0.016"/></geometry></collision>
  </link>
  <link name="middle_distal">
    <inertial><origin xyz="0.0115 0 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0115 0 0" rpy="0 0 0"/><geometry><box size="0.021 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0115 0 0" rpy="0 0 0"/><geometry><box size="0.021 0.016 0.016"/></geometry></collision>
  </link>
  <link name="ring_proximal">
    <inertial><origin xyz="0.022 0 0" rpy="0 0 0"/><mass value="0.012"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.022 0 0" rpy="0 0 0"/><geometry><box size="0.042 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.022 0 0" rpy="0 0 0"/><geometry><box size="0.042 0.016 0.016"/></geometry></collision>
  </link>
  <link name="ring_middle">
    <inertial><origin xyz="0.0135 0 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0135 0 0" rpy="0 0 0"/><geometry><box size="0.025 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0135 0 0" rpy="0 0 0"/><geometry><box size="0.025 0.016 0.016"/></geometry></collision>
  </link>
  <link name="ring_distal">
    <inertial><origin xyz="0.011 0 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry></collision>
  </link>
  <link name="little_knuckle">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.002"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="little_proximal">
    <inertial><origin xyz="0.018 0 0" rpy="0 0 0"/><mass value="0.01"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.018 0 0" rpy="0 0 0"/><geometry><box size="0.034 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.018 0 0" rpy="0 0 0"/><geometry><box size="0.034 0.016 0.016"/></geometry></collision>
  </link>
  <link name="little_middle">
    <inertial><origin xyz="0.011 0 0" rpy="0 0 0"/><mass value="0.007"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry></collision>
  </link>
  <link name="little_distal">
    <inertial><origin xyz="0.01 0 0" rpy="0 0 0"/><mass value="0.007"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.01 0 0" rpy="0 0 0"/><geometry><box size="0.018 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.01 0 0" rpy="0 0 0"/><geometry><box size="0.018 0.016 0.016"/></geometry></collision>
  </link>
  <link name="thumb_metacarpal">
    <inertial><origin xyz="0 0.015 0" rpy="0 0 0"/><mass value="0.012"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0.015 0" rpy="0 0 0"/><geometry><box size="0.016 0.028 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0.015 0" rpy="0 0 0"/><geometry><box size="0.016 0.028 0.016"/></geometry></collision>
  </link>
  <link name="thumb_proximal">
    <inertial><origin xyz="0 0.014 0" rpy="0 0 0"/><mass value="0.009"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0.014 0" rpy="0 0 0"/><geometry><box size="0.016 0.026 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0.014 0" rpy="0 0 0"/><geometry><box size="0.016 0.026 0.016"/></geometry></collision>
  </link>
  <link name="thumb_distal">
    <inertial><origin xyz="0 0.011 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0.011 0" rpy="0 0 0"/><geometry><box size="0.016 0.02 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0.011 0" rpy="0 0 0"/><geometry><box size="0.016 0.02 0.016"/></geometry></collision>
  </link>
  <joint name="rig_tilt" type="revolute">
    <parent link="mount"/><child link="palm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.78539816" upper="0.78539816" effort="20" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="index_spread" type="revolute">
    <parent link="palm"/><child link="index_knuckle"/>
    <origin xyz="0.09 0.027 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.26179939" upper="0.26179939" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="index_mcp" type="revolute">
    <parent link="index_knuckle"/><child link="index_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="index_pip" type="revolute">
    <parent link="index_proximal"/><child link="index_middle"/>
    <origin xyz="0.044 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="index_dip" type="revolute">
    <parent link="index_middle"/><child link="index_distal"/>
    <origin xyz="0.026 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.39626340" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="middle_mcp" type="revolute">
    <parent link="palm"/><child link="middle_proximal"/>
    <origin xyz="0.09 0.009 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="middle_pip" type="revolute">
    <parent link="middle_proximal"/><child link="middle_middle"/>
    <origin xyz="0.047 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="middle_dip" type="revolute">
    <parent link="middle_middle"/><child link="middle_distal"/>
    <origin xyz="0.029 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.39626340" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="ring_mcp" type="revolute">
    <parent link="palm"/><child link="ring_proximal"/>
    <origin xyz="0.09 -0.009 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="ring_pip" type="revolute">
    <parent link="ring_proximal"/><child link="ring_middle"/>
    <origin xyz="0.044 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="ring_dip" type="revolute">
    <parent link="ring_middle"/><child link="ring_distal"/>
    <origin xyz="0.027 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.39626340" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="little_spread" type="revolute">
    <parent link="palm"/><child link="little_knuckle"/>
    <origin xyz="0.09 -0.027 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.26179939" upper="0.26179939" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="little_mcp" type="revolute">
    <parent link="little_knuckle"/><child link="little_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="little_pip" type="revolute">
    <parent link="little_proximal"/><child link="little_middle"/>
    <origin xyz="0.036 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="little_dip" type="revolute">
    <parent link="little_middle"/><child link="little_distal"/>
    <origin xyz="0.022 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.39626340" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="thumb_opposition" type="revolute">
    <parent link="palm"/><child link="thumb_metacarpal"/>
    <origin xyz="0.03 0.042 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="thumb_mcp" type="revolute">
    <parent link="thumb_metacarpal"/><child link="thumb_proximal"/>
    <origin xyz="0 0.03 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.39626340" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="thumb_ip" type="revolute">
    <parent link="thumb_proximal"/><child link="thumb_distal"/>
    <origin xyz="0 0.028 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.39626340" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
</robot>
