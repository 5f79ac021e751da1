<?xml version="1.0"?>
<robot name="devrobot_cog">
  <material name="white"><color rgba="0.9 0.9 0.88 1"/></material>
  <material name="skin"><color rgba="0.35 0.55 0.85 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="pad"><color rgba="0.85 0.35 0.25 1"/></material>
  <link name="mount">
    <inertial><origin xyz="-0.025 0 0" rpy="0 0 0"/><mass value="0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="-0.025 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.06 0.04"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="-0.025 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.06 0.04"/></geometry></collision>
  </link>
  <link name="palm">
    <inertial><origin xyz="0.0508 0 0" rpy="0 0 0"/><mass value="0.2"/><inertia ixx="0.000182795" ixy="0" ixz="0" iyy="0.000182795" iyz="0" izz="0.000344085"/></inertial>
    <visual><origin xyz="0.0508 0 0" rpy="0 0 0"/><geometry><box size="0.1016 0.1016 0.0254"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0508 0 0" rpy="0 0 0"/><geometry><box size="0.1016 0.1016 0.0254"/></geometry></collision>
  </link>
  <link name="index_proximal">
    <inertial><origin xyz="0.022225 0 0" rpy="0 0 0"/><mass value="0.012"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.022225 0 0" rpy="0 0 0"/><geometry><box size="0.04245 0.0254 0.0254"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.022225 0 0" rpy="0 0 0"/><geometry><box size="0.04245 0.0254 0.0254"/></geometry></collision>
  </link>
  <link name="index_distal">
    <inertial><origin xyz="0.034925 0 0" rpy="0 0 0"/><mass value="0.016"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.034925 0 0" rpy="0 0 0"/><geometry><box size="0.06785 0.0254 0.0254"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.034925 0 0" rpy="0 0 0"/><geometry><box size="0.06785 0.0254 0.0254"/></geometry></collision>
  </link>
  <link name="middle_proximal">
    <inertial><origin xyz="0.022225 0 0" rpy="0 0 0"/><mass value="0.012"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.022225 0 0" rpy="0 0 0"/><geometry><box size="0.04245 0.0254 0.0254"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.022225 0 0" rpy="0 0 0"/><geometry><box size="0.04245 0.0254 0.0254"/></geometry></collision>
  </link>
  <link name="middle_distal">
    <inertial><origin xyz="0.034925 0 0" rpy="0 0 0"/><mass value="0.016"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.034925 0 0" rpy="0 0 0"/><geometry><box size="0.06785 0.0254 0.0254"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.034925 0 0" rpy="0 0 0"/><geometry><box size="0.06785 0.0254 0.0254"/></geometry></collision>
  </link>
  <link name="ring_proximal">
    <inertial><origin xyz="0.022225 0 0" rpy="0 0 0"/><mass value="0.012"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.022225 0 0" rpy="0 0 0"/><geometry><box size="0.04245 0.0254 0.0254"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.022225 0 0" rpy="0 0 0"/><geometry><box size="0.04245 0.0254 0.0254"/></geometry></collision>
  </link>
  <link name="ring_distal">
    <inertial><origin xyz="0.034925 0 0" rpy="0 0 0"/><mass value="0.016"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0.034925 0 0" rpy="0 0 0"/><geometry><box size="0.06785 0.0254 0.0254"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.034925 0 0" rpy="0 0 0"/><geometry><box size="0.06785 0.0254 0.0254"/></geometry></collision>
  </link>
  <link name="thumb">
    <inertial><origin xyz="0 0 0.034925" rpy="0 0 0"/><mass value="0.018"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 0.034925" rpy="0 0 0"/><geometry><box size="0.0254 0.0254 0.06785"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 0.034925" rpy="0 0 0"/><geometry><box size="0.0254 0.0254 0.06785"/></geometry></collision>
  </link>
  <joint name="rig_tilt" type="revolute">
    <parent link="mount"/><child link="palm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.78539816" upper="0.78539816" effort="20" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="index_proximal" type="revolute">
    <parent link="palm"/><child link="index_proximal"/>
    <origin xyz="0.1016 0.0381 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.08726646" upper="1.65806279" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="index_distal" type="revolute">
    <parent link="index_proximal"/><child link="index_distal"/>
    <origin xyz="0.04445 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.17453293" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="middle_proximal" type="revolute">
    <parent link="palm"/><child link="middle_proximal"/>
    <origin xyz="0.1016 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.08726646" upper="1.65806279" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="middle_distal" type="revolute">
    <parent link="middle_proximal"/><child link="middle_distal"/>
    <origin xyz="0.04445 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.17453293" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="ring_proximal" type="revolute">
    <parent link="palm"/><child link="ring_proximal"/>
    <origin xyz="0.1016 -0.0381 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.08726646" upper="1.65806279" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="ring_distal" type="revolute">
    <parent link="ring_proximal"/><child link="ring_distal"/>
    <origin xyz="0.04445 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.17453293" upper="1.57079633" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
  <joint name="thumb" type="revolute">
    <parent link="palm"/><child link="thumb"/>
    <origin xyz="0.00889 -0.01905 0.0127" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.52359878" upper="1.65806279" effort="5" velocity="1.74533"/>
    <dynamics damping="0" friction="0.0"/>
  </joint>
</robot>
