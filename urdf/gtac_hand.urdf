<?xml version="1.0"?>
<robot name="devrobot_gtac">
  <material name="white"><color rgba="0.9 0.9 0.88 1"/></material>
  <material name="skin"><color rgba="0.35 0.55 0.85 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="pad"><color rgba="0.85 0.35 0.25 1"/></material>
  <link name="mount">
    <inertial><origin xyz="-0.03 0 0" rpy="0 0 0"/><mass value="0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="-0.03 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.06 0.04"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="-0.03 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.06 0.04"/></geometry></collision>
  </link>
  <link name="palm">
    <inertial><origin xyz="0.0475 0 0" rpy="0 0 0"/><mass value="0.25"/><inertia ixx="0.000159" ixy="0" ixz="0" iyy="0.000200021" iyz="0" izz="0.000335021"/></inertial>
    <visual><origin xyz="0.0475 0 0" rpy="0 0 0"/><geometry><box size="0.095 0.084 0.024"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0475 0 0" rpy="0 0 0"/><geometry><box size="0.095 0.084 0.024"/></geometry></collision>
  </link>
  <link name="index_proximal">
    <inertial><origin xyz="0.0225 0 0" rpy="0 0 0"/><mass value="0.012"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0225 0 0" rpy="0 0 0"/><geometry><box size="0.043 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0225 0 0" rpy="0 0 0"/><geometry><box size="0.043 0.016 0.016"/></geometry></collision>
  </link>
  <link name="index_middle">
    <inertial><origin xyz="0.013 0 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.013 0 0" rpy="0 0 0"/><geometry><box size="0.024 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.013 0 0" rpy="0 0 0"/><geometry><box size="0.024 0.016 0.016"/></geometry></collision>
  </link>
  <link name="index_distal">
    <inertial><origin xyz="0.011 0 0" rpy="0 0 0"/><mass value="0.007"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry></collision>
  </link>
  <link name="middle_proximal">
    <inertial><origin xyz="0.024 0 0" rpy="0 0 0"/><mass value="0.013"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.024 0 0" rpy="0 0 0"/><geometry><box size="0.046 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.024 0 0" rpy="0 0 0"/><geometry><box size="0.046 0.016 0.016"/></geometry></collision>
  </link>
  <link name="middle_middle">
    <inertial><origin xyz="0.0145 0 0" rpy="0 0 0"/><mass value="0.009"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0145 0 0" rpy="0 0 0"/><geometry><box size="0.027 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0145 0 0" rpy="0 0 0"/><geometry><box size="0.027 0.016 0.016"/></geometry></collision>
  </link>
  <link name="middle_distal">
    <inertial><origin xyz="0.012 0 0" rpy="0 0 0"/><mass value="0.007"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.012 0 0" rpy="0 0 0"/><geometry><box size="0.022 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.012 0 0" rpy="0 0 0"/><geometry><box size="0.022 0.016 0.016"/></geometry></collision>
  </link>
  <link name="ring_proximal">
    <inertial><origin xyz="0.0225 0 0" rpy="0 0 0"/><mass value="0.012"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0225 0 0" rpy="0 0 0"/><geometry><box size="0.043 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0225 0 0" rpy="0 0 0"/><geometry><box size="0.043 0.016 0.016"/></geometry></collision>
  </link>
  <link name="ring_middle">
    <inertial><origin xyz="0.0135 0 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0135 0 0" rpy="0 0 0"/><geometry><box size="0.025 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0135 0 0" rpy="0 0 0"/><geometry><box size="0.025 0.016 0.016"/></geometry></collision>
  </link>
  <link name="ring_distal">
    <inertial><origin xyz="0.0115 0 0" rpy="0 0 0"/><mass value="0.007"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.0115 0 0" rpy="0 0 0"/><geometry><box size="0.021 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0115 0 0" rpy="0 0 0"/><geometry><box size="0.021 0.016 0.016"/></geometry></collision>
  </link>
  <link name="little_proximal">
    <inertial><origin xyz="0.019 0 0" rpy="0 0 0"/><mass value="0.01"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.019 0 0" rpy="0 0 0"/><geometry><box size="0.036 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.019 0 0" rpy="0 0 0"/><geometry><box size="0.036 0.016 0.016"/></geometry></collision>
  </link>
  <link name="little_middle">
    <inertial><origin xyz="0.011 0 0" rpy="0 0 0"/><mass value="0.007"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.011 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.016 0.016"/></geometry></collision>
  </link>
  <link name="little_distal">
    <inertial><origin xyz="0.01 0 0" rpy="0 0 0"/><mass value="0.006"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.01 0 0" rpy="0 0 0"/><geometry><box size="0.018 0.016 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.01 0 0" rpy="0 0 0"/><geometry><box size="0.018 0.016 0.016"/></geometry></collision>
  </link>
  <link name="thumb_proximal">
    <inertial><origin xyz="0 0.017 0" rpy="0 0 0"/><mass value="0.014"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0.017 0" rpy="0 0 0"/><geometry><box size="0.016 0.032 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0.017 0" rpy="0 0 0"/><geometry><box size="0.016 0.032 0.016"/></geometry></collision>
  </link>
  <link name="thumb_middle">
    <inertial><origin xyz="0 0.015 0" rpy="0 0 0"/><mass value="0.01"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0.015 0" rpy="0 0 0"/><geometry><box size="0.016 0.028 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0.015 0" rpy="0 0 0"/><geometry><box size="0.016 0.028 0.016"/></geometry></collision>
  </link>
  <link name="thumb_distal">
    <inertial><origin xyz="0 0.013 0" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0.013 0" rpy="0 0 0"/><geometry><box size="0.016 0.024 0.016"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0.013 0" rpy="0 0 0"/><geometry><box size="0.016 0.024 0.016"/></geometry></collision>
  </link>
  <joint name="palm_mount" type="fixed">
    <parent link="mount"/><child link="palm"/>
    <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
  </joint>
  <joint name="index_mcp" type="revolute">
    <parent link="palm"/><child link="index_proximal"/>
    <origin xyz="0.095 0.027 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="index_pip" type="revolute">
    <parent link="index_proximal"/><child link="index_middle"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.74532925" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="index_dip_fixed" type="fixed">
    <parent link="index_middle"/><child link="index_distal"/>
    <origin xyz="0.026 0 0" rpy="0 -0.261799388 0"/>
  </joint>
  <joint name="middle_mcp" type="revolute">
    <parent link="palm"/><child link="middle_proximal"/>
    <origin xyz="0.095 0.009 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="middle_pip" type="revolute">
    <parent link="middle_proximal"/><child link="middle_middle"/>
    <origin xyz="0.048 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.74532925" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="middle_dip_fixed" type="fixed">
    <parent link="middle_middle"/><child link="middle_distal"/>
    <origin xyz="0.029 0 0" rpy="0 -0.261799388 0"/>
  </joint>
  <joint name="ring_mcp" type="revolute">
    <parent link="palm"/><child link="ring_proximal"/>
    <origin xyz="0.095 -0.009 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="ring_pip" type="revolute">
    <parent link="ring_proximal"/><child link="ring_middle"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.74532925" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="ring_dip_fixed" type="fixed">
    <parent link="ring_middle"/><child link="ring_distal"/>
    <origin xyz="0.027 0 0" rpy="0 -0.261799388 0"/>
  </joint>
  <joint name="little_mcp" type="revolute">
    <parent link="palm"/><child link="little_proximal"/>
    <origin xyz="0.095 -0.027 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="little_pip" type="revolute">
    <parent link="little_proximal"/><child link="little_middle"/>
    <origin xyz="0.038 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="1.74532925" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="little_dip_fixed" type="fixed">
    <parent link="little_middle"/><child link="little_distal"/>
    <origin xyz="0.022 0 0" rpy="0 -0.261799388 0"/>
  </joint>
  <joint name="thumb_cmc" type="revolute">
    <parent link="palm"/><child link="thumb_proximal"/>
    <origin xyz="0.03 0.036 0.012" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.74532925" effort="1" velocity="3.49066"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="thumb_mcp" type="revolute">
    <parent link="thumb_proximal"/><child link="thumb_middle"/>
    <origin xyz="0 0.034 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.00000000" upper="1.57079633" effort="1" velocity="6.98132"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="thumb_ip_fixed" type="fixed">
    <parent link="thumb_middle"/><child link="thumb_distal"/>
    <origin xyz="0 0.03 0" rpy="0 0 -0.261799388"/>
  </joint>
</robot>
