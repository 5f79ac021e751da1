<?xml version="1.0"?>
<robot name="devrobot_icub_torso">
  <material name="white"><color rgba="0.9 0.9 0.88 1"/></material>
  <material name="skin"><color rgba="0.35 0.55 0.85 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="pad"><color rgba="0.85 0.35 0.25 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><box size="0.1 0.14 0.08"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><box size="0.1 0.14 0.08"/></geometry></collision>
  </link>
  <link name="torso_1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.1"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="torso_2">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.1"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="chest">
    <inertial><origin xyz="0 0 0.125" rpy="0 0 0"/><mass value="3"/><inertia ixx="0.017284" ixy="0" ixz="0" iyy="0.0146" iyz="0" izz="0.007684"/></inertial>
    <visual><origin xyz="0 0 0.125" rpy="0 0 0"/><geometry><box size="0.1 0.144 0.22"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 0.125" rpy="0 0 0"/><geometry><box size="0.1 0.144 0.22"/></geometry></collision>
    <visual><origin xyz="0 0 0.285" rpy="0 0 0"/><geometry><capsule radius="0.03" length="0.05"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 0.285" rpy="0 0 0"/><geometry><capsule radius="0.03" length="0.05"/></geometry></collision>
  </link>
  <link name="head">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.8"/><inertia ixx="0.001352" ixy="0" ixz="0" iyy="0.001352" iyz="0" izz="0.001352"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.065"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <link name="left_shoulder_1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_shoulder_2">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_upper_arm">
    <inertial><origin xyz="0 0 -0.08614" rpy="0 0 0"/><mass value="0.55"/><inertia ixx="0.0013299" ixy="0" ixz="0" iyy="0.0013299" iyz="0" izz="0.0001859"/></inertial>
    <visual><origin xyz="0 0 -0.08614" rpy="0 0 0"/><geometry><capsule radius="0.026" length="0.11228"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.08614" rpy="0 0 0"/><geometry><capsule radius="0.026" length="0.11228"/></geometry></collision>
  </link>
  <link name="left_forearm">
    <inertial><origin xyz="0 0 -0.075" rpy="0 0 0"/><mass value="0.45"/><inertia ixx="0.000982913" ixy="0" ixz="0" iyy="0.000982913" iyz="0" izz="0.000140625"/></inertial>
    <visual><origin xyz="0 0 -0.075" rpy="0 0 0"/><geometry><capsule radius="0.025" length="0.106"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 0 -0.075" rpy="0 0 0"/><geometry><capsule radius="0.025" length="0.106"/></geometry></collision>
  </link>
  <link name="left_wrist_1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.02"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_wrist_2">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.02"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_hand">
    <inertial><origin xyz="0 0 -0.035" rpy="0 0 0"/><mass value="0.15"/><inertia ixx="5.105e-05" ixy="0" ixz="0" iyy="7.88e-05" iyz="0" izz="3.985e-05"/></inertial>
    <visual><origin xyz="0 0 -0.035" rpy="0 0 0"/><geometry><box size="0.052 0.022 0.06"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 0 -0.035" rpy="0 0 0"/><geometry><box size="0.052 0.022 0.06"/></geometry></collision>
  </link>
  <link name="left_index_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.005"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_index_1">
    <inertial><origin xyz="0 0 -0.01475" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="6.92667e-07" ixy="0" ixz="0" iyy="6.92667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01475" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0145"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01475" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0145"/></geometry></collision>
  </link>
  <link name="left_index_2">
    <inertial><origin xyz="0 0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="left_index_3">
    <inertial><origin xyz="0 0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="left_middle_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.005"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_middle_1">
    <inertial><origin xyz="0 0 -0.01575" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="7.74e-07" ixy="0" ixz="0" iyy="7.74e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01575" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0165"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01575" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0165"/></geometry></collision>
  </link>
  <link name="left_middle_2">
    <inertial><origin xyz="0 0 -0.01275" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="5.46e-07" ixy="0" ixz="0" iyy="5.46e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01275" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0105"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01275" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0105"/></geometry></collision>
  </link>
  <link name="left_middle_3">
    <inertial><origin xyz="0 0 -0.01225" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="5.12667e-07" ixy="0" ixz="0" iyy="5.12667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01225" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0095"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 0 -0.01225" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0095"/></geometry></collision>
  </link>
  <link name="left_ring_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.005"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_ring_1">
    <inertial><origin xyz="0 0 -0.01475" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="6.92667e-07" ixy="0" ixz="0" iyy="6.92667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01475" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0145"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01475" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0145"/></geometry></collision>
  </link>
  <link name="left_ring_2">
    <inertial><origin xyz="0 0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="left_ring_3">
    <inertial><origin xyz="0 0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="left_little_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.005"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_little_1">
    <inertial><origin xyz="0 0 -0.01275" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="5.46e-07" ixy="0" ixz="0" iyy="5.46e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01275" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0105"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01275" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0105"/></geometry></collision>
  </link>
  <link name="left_little_2">
    <inertial><origin xyz="0 0 -0.01025" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="3.92667e-07" ixy="0" ixz="0" iyy="3.92667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01025" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0055"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01025" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0055"/></geometry></collision>
  </link>
  <link name="left_little_3">
    <inertial><origin xyz="0 0 -0.01075" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.20667e-07" ixy="0" ixz="0" iyy="4.20667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01075" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0065"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 0 -0.01075" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0065"/></geometry></collision>
  </link>
  <link name="left_thumb_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.01"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="left_thumb_1">
    <inertial><origin xyz="0 0 -0.01375" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="6.16667e-07" ixy="0" ixz="0" iyy="6.16667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01375" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0125"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01375" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0125"/></geometry></collision>
  </link>
  <link name="left_thumb_2">
    <inertial><origin xyz="0 0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="left_thumb_3">
    <inertial><origin xyz="0 0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 0 -0.01175" rpy="0 0 0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="right_shoulder_1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_shoulder_2">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_upper_arm">
    <inertial><origin xyz="0 -0 -0.08614" rpy="0 0 0"/><mass value="0.55"/><inertia ixx="0.0013299" ixy="0" ixz="0" iyy="0.0013299" iyz="0" izz="0.0001859"/></inertial>
    <visual><origin xyz="0 -0 -0.08614" rpy="-0 0 -0"/><geometry><capsule radius="0.026" length="0.11228"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.08614" rpy="-0 0 -0"/><geometry><capsule radius="0.026" length="0.11228"/></geometry></collision>
  </link>
  <link name="right_forearm">
    <inertial><origin xyz="0 -0 -0.075" rpy="0 0 0"/><mass value="0.45"/><inertia ixx="0.000982913" ixy="0" ixz="0" iyy="0.000982913" iyz="0" izz="0.000140625"/></inertial>
    <visual><origin xyz="0 -0 -0.075" rpy="-0 0 -0"/><geometry><capsule radius="0.025" length="0.106"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 -0 -0.075" rpy="-0 0 -0"/><geometry><capsule radius="0.025" length="0.106"/></geometry></collision>
  </link>
  <link name="right_wrist_1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.02"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_wrist_2">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.02"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_hand">
    <inertial><origin xyz="0 -0 -0.035" rpy="0 0 0"/><mass value="0.15"/><inertia ixx="5.105e-05" ixy="0" ixz="0" iyy="7.88e-05" iyz="0" izz="3.985e-05"/></inertial>
    <visual><origin xyz="0 -0 -0.035" rpy="-0 0 -0"/><geometry><box size="0.052 0.022 0.06"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 -0 -0.035" rpy="-0 0 -0"/><geometry><box size="0.052 0.022 0.06"/></geometry></collision>
  </link>
  <link name="right_index_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.005"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_index_1">
    <inertial><origin xyz="0 -0 -0.01475" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="6.92667e-07" ixy="0" ixz="0" iyy="6.92667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01475" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0145"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01475" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0145"/></geometry></collision>
  </link>
  <link name="right_index_2">
    <inertial><origin xyz="0 -0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="right_index_3">
    <inertial><origin xyz="0 -0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="right_middle_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.005"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_middle_1">
    <inertial><origin xyz="0 -0 -0.01575" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="7.74e-07" ixy="0" ixz="0" iyy="7.74e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01575" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0165"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01575" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0165"/></geometry></collision>
  </link>
  <link name="right_middle_2">
    <inertial><origin xyz="0 -0 -0.01275" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="5.46e-07" ixy="0" ixz="0" iyy="5.46e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01275" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0105"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01275" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0105"/></geometry></collision>
  </link>
  <link name="right_middle_3">
    <inertial><origin xyz="0 -0 -0.01225" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="5.12667e-07" ixy="0" ixz="0" iyy="5.12667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01225" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0095"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 -0 -0.01225" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0095"/></geometry></collision>
  </link>
  <link name="right_ring_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.005"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_ring_1">
    <inertial><origin xyz="0 -0 -0.01475" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="6.92667e-07" ixy="0" ixz="0" iyy="6.92667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01475" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0145"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01475" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0145"/></geometry></collision>
  </link>
  <link name="right_ring_2">
    <inertial><origin xyz="0 -0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="right_ring_3">
    <inertial><origin xyz="0 -0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="right_little_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.005"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_little_1">
    <inertial><origin xyz="0 -0 -0.01275" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="5.46e-07" ixy="0" ixz="0" iyy="5.46e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01275" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0105"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01275" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0105"/></geometry></collision>
  </link>
  <link name="right_little_2">
    <inertial><origin xyz="0 -0 -0.01025" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="3.92667e-07" ixy="0" ixz="0" iyy="3.92667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01025" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0055"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01025" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0055"/></geometry></collision>
  </link>
  <link name="right_little_3">
    <inertial><origin xyz="0 -0 -0.01075" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.20667e-07" ixy="0" ixz="0" iyy="4.20667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01075" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0065"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 -0 -0.01075" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0065"/></geometry></collision>
  </link>
  <link name="right_thumb_base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.01"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <link name="right_thumb_1">
    <inertial><origin xyz="0 -0 -0.01375" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="6.16667e-07" ixy="0" ixz="0" iyy="6.16667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01375" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0125"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01375" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0125"/></geometry></collision>
  </link>
  <link name="right_thumb_2">
    <inertial><origin xyz="0 -0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <link name="right_thumb_3">
    <inertial><origin xyz="0 -0 -0.01175" rpy="0 0 0"/><mass value="0.008"/><inertia ixx="4.80667e-07" ixy="0" ixz="0" iyy="4.80667e-07" iyz="0" izz="2.25e-07"/></inertial>
    <visual><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry><material name="skin"/></visual>
    <collision><origin xyz="0 -0 -0.01175" rpy="-0 0 -0"/><geometry><capsule radius="0.0075" length="0.0085"/></geometry></collision>
  </link>
  <joint name="torso_pitch" type="revolute">
    <parent link="base_link"/><child link="torso_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.17453293" upper="1.22173048" effort="60" velocity="1.0472"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="torso_roll" type="revolute">
    <parent link="torso_1"/><child link="torso_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.52359878" upper="0.52359878" effort="60" velocity="1.0472"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="torso_yaw" type="revolute">
    <parent link="torso_2"/><child link="chest"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.87266463" upper="0.87266463" effort="60" velocity="1.0472"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="neck_fixed" type="fixed">
    <parent link="chest"/><child link="head"/>
    <origin xyz="0 0 0.38" rpy="0 0 0"/>
  </joint>
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="chest"/><child link="left_shoulder_1"/>
    <origin xyz="0 0.11374 0.235" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.65806279" upper="0.17453293" effort="8" velocity="1.74533"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder_1"/><child link="left_shoulder_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="2.80648944" effort="8" velocity="1.74533"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="left_shoulder_yaw" type="revolute">
    <parent link="left_shoulder_2"/><child link="left_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.64577182" upper="1.39626340" effort="8" velocity="1.74533"/>
    <dynamics damping="0.03268" friction="0.0"/>
  </joint>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/><child link="left_forearm"/>
    <origin xyz="0 0 -0.15228" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.27052603" upper="1.85004901" effort="8" velocity="1.74533"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="left_wrist_prosup" type="revolute">
    <parent link="left_forearm"/><child link="left_wrist_1"/>
    <origin xyz="0 0 -0.1413" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079633" upper="1.57079633" effort="3" velocity="2.0944"/>
    <dynamics damping="0.0130885" friction="0.0"/>
  </joint>
  <joint name="left_wrist_pitch" type="revolute">
    <parent link="left_wrist_1"/><child link="left_wrist_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.57079633" upper="0.00000000" effort="3" velocity="2.0944"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="left_wrist_yaw" type="revolute">
    <parent link="left_wrist_2"/><child link="left_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.34906585" upper="0.69813170" effort="3" velocity="2.0944"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="left_index_abduction" type="revolute">
    <parent link="left_hand"/><child link="left_index_base"/>
    <origin xyz="0.0185 0 -0.065" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="0.34906585" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00274515" friction="0.0"/>
  </joint>
  <joint name="left_index_flex_1" type="revolute">
    <parent link="left_index_base"/><child link="left_index_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00214515" friction="0.0"/>
  </joint>
  <joint name="left_index_flex_2" type="revolute">
    <parent link="left_index_1"/><child link="left_index_2"/>
    <origin xyz="0 0 -0.024" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.0005181" friction="0.0"/>
  </joint>
  <joint name="left_index_flex_3" type="revolute">
    <parent link="left_index_2"/><child link="left_index_3"/>
    <origin xyz="0 0 -0.018" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="7.977e-05" friction="0.0"/>
  </joint>
  <joint name="left_middle_abduction" type="fixed">
    <parent link="left_hand"/><child link="left_middle_base"/>
    <origin xyz="0.0062 0 -0.065" rpy="0 0 0"/>
  </joint>
  <joint name="left_middle_flex_1" type="revolute">
    <parent link="left_middle_base"/><child link="left_middle_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00250899" friction="0.0"/>
  </joint>
  <joint name="left_middle_flex_2" type="revolute">
    <parent link="left_middle_1"/><child link="left_middle_2"/>
    <origin xyz="0 0 -0.026" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00060426" friction="0.0"/>
  </joint>
  <joint name="left_middle_flex_3" type="revolute">
    <parent link="left_middle_2"/><child link="left_middle_3"/>
    <origin xyz="0 0 -0.02" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="8.553e-05" friction="0.0"/>
  </joint>
  <joint name="left_ring_abduction" type="revolute">
    <parent link="left_hand"/><child link="left_ring_base"/>
    <origin xyz="-0.0062 0 -0.065" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.17453293" upper="0.00000000" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00274515" friction="0.0"/>
  </joint>
  <joint name="left_ring_flex_1" type="revolute">
    <parent link="left_ring_base"/><child link="left_ring_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00214515" friction="0.0"/>
  </joint>
  <joint name="left_ring_flex_2" type="revolute">
    <parent link="left_ring_1"/><child link="left_ring_2"/>
    <origin xyz="0 0 -0.024" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.0005181" friction="0.0"/>
  </joint>
  <joint name="left_ring_flex_3" type="revolute">
    <parent link="left_ring_2"/><child link="left_ring_3"/>
    <origin xyz="0 0 -0.018" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="7.977e-05" friction="0.0"/>
  </joint>
  <joint name="left_little_abduction" type="revolute">
    <parent link="left_hand"/><child link="left_little_base"/>
    <origin xyz="-0.0185 0 -0.065" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.34906585" upper="0.00000000" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00216243" friction="0.0"/>
  </joint>
  <joint name="left_little_flex_1" type="revolute">
    <parent link="left_little_base"/><child link="left_little_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00156243" friction="0.0"/>
  </joint>
  <joint name="left_little_flex_2" type="revolute">
    <parent link="left_little_1"/><child link="left_little_2"/>
    <origin xyz="0 0 -0.02" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.0003957" friction="0.0"/>
  </joint>
  <joint name="left_little_flex_3" type="revolute">
    <parent link="left_little_2"/><child link="left_little_3"/>
    <origin xyz="0 0 -0.015" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="6.897e-05" friction="0.0"/>
  </joint>
  <joint name="left_thumb_oppose" type="revolute">
    <parent link="left_hand"/><child link="left_thumb_base"/>
    <origin xyz="0.024 -0.004 -0.023" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.17453293" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00223313" friction="0.0"/>
  </joint>
  <joint name="left_thumb_flex_1" type="revolute">
    <parent link="left_thumb_base"/><child link="left_thumb_1"/>
    <origin xyz="0.008 0 0" rpy="0 -0.785398163 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00196347" friction="0.0"/>
  </joint>
  <joint name="left_thumb_flex_2" type="revolute">
    <parent link="left_thumb_1"/><child link="left_thumb_2"/>
    <origin xyz="0 0 -0.022" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.0005181" friction="0.0"/>
  </joint>
  <joint name="left_thumb_flex_3" type="revolute">
    <parent link="left_thumb_2"/><child link="left_thumb_3"/>
    <origin xyz="0 0 -0.018" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="7.977e-05" friction="0.0"/>
  </joint>
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="chest"/><child link="right_shoulder_1"/>
    <origin xyz="0 -0.11374 0.235" rpy="-0 0 -0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.65806279" upper="0.17453293" effort="8" velocity="1.74533"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder_1"/><child link="right_shoulder_2"/>
    <origin xyz="0 0 0" rpy="-0 0 -0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.00000000" upper="2.80648944" effort="8" velocity="1.74533"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="right_shoulder_yaw" type="revolute">
    <parent link="right_shoulder_2"/><child link="right_upper_arm"/>
    <origin xyz="0 0 0" rpy="-0 0 -0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.64577182" upper="1.39626340" effort="8" velocity="1.74533"/>
    <dynamics damping="0.03268" friction="0.0"/>
  </joint>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/><child link="right_forearm"/>
    <origin xyz="0 0 -0.15228" rpy="-0 0 -0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.27052603" upper="1.85004901" effort="8" velocity="1.74533"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="right_wrist_prosup" type="revolute">
    <parent link="right_forearm"/><child link="right_wrist_1"/>
    <origin xyz="0 0 -0.1413" rpy="-0 0 -0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.57079633" upper="1.57079633" effort="3" velocity="2.0944"/>
    <dynamics damping="0.0130885" friction="0.0"/>
  </joint>
  <joint name="right_wrist_pitch" type="revolute">
    <parent link="right_wrist_1"/><child link="right_wrist_2"/>
    <origin xyz="0 0 0" rpy="-0 0 -0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.57079633" upper="0.00000000" effort="3" velocity="2.0944"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="right_wrist_yaw" type="revolute">
    <parent link="right_wrist_2"/><child link="right_hand"/>
    <origin xyz="0 0 0" rpy="-0 0 -0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.34906585" upper="0.69813170" effort="3" velocity="2.0944"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <joint name="right_index_abduction" type="revolute">
    <parent link="right_hand"/><child link="right_index_base"/>
    <origin xyz="0.0185 -0 -0.065" rpy="-0 0 -0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.00000000" upper="0.34906585" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00274515" friction="0.0"/>
  </joint>
  <joint name="right_index_flex_1" type="revolute">
    <parent link="right_index_base"/><child link="right_index_1"/>
    <origin xyz="0 -0 0" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00214515" friction="0.0"/>
  </joint>
  <joint name="right_index_flex_2" type="revolute">
    <parent link="right_index_1"/><child link="right_index_2"/>
    <origin xyz="0 -0 -0.024" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.0005181" friction="0.0"/>
  </joint>
  <joint name="right_index_flex_3" type="revolute">
    <parent link="right_index_2"/><child link="right_index_3"/>
    <origin xyz="0 -0 -0.018" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="7.977e-05" friction="0.0"/>
  </joint>
  <joint name="right_middle_abduction" type="fixed">
    <parent link="right_hand"/><child link="right_middle_base"/>
    <origin xyz="0.0062 -0 -0.065" rpy="-0 0 -0"/>
  </joint>
  <joint name="right_middle_flex_1" type="revolute">
    <parent link="right_middle_base"/><child link="right_middle_1"/>
    <origin xyz="0 -0 0" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00250899" friction="0.0"/>
  </joint>
  <joint name="right_middle_flex_2" type="revolute">
    <parent link="right_middle_1"/><child link="right_middle_2"/>
    <origin xyz="0 -0 -0.026" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00060426" friction="0.0"/>
  </joint>
  <joint name="right_middle_flex_3" type="revolute">
    <parent link="right_middle_2"/><child link="right_middle_3"/>
    <origin xyz="0 -0 -0.02" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="8.553e-05" friction="0.0"/>
  </joint>
  <joint name="right_ring_abduction" type="revolute">
    <parent link="right_hand"/><child link="right_ring_base"/>
    <origin xyz="-0.0062 -0 -0.065" rpy="-0 0 -0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.17453293" upper="0.00000000" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00274515" friction="0.0"/>
  </joint>
  <joint name="right_ring_flex_1" type="revolute">
    <parent link="right_ring_base"/><child link="right_ring_1"/>
    <origin xyz="0 -0 0" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00214515" friction="0.0"/>
  </joint>
  <joint name="right_ring_flex_2" type="revolute">
    <parent link="right_ring_1"/><child link="right_ring_2"/>
    <origin xyz="0 -0 -0.024" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.0005181" friction="0.0"/>
  </joint>
  <joint name="right_ring_flex_3" type="revolute">
    <parent link="right_ring_2"/><child link="right_ring_3"/>
    <origin xyz="0 -0 -0.018" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="7.977e-05" friction="0.0"/>
  </joint>
  <joint name="right_little_abduction" type="revolute">
    <parent link="right_hand"/><child link="right_little_base"/>
    <origin xyz="-0.0185 -0 -0.065" rpy="-0 0 -0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.34906585" upper="0.00000000" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00216243" friction="0.0"/>
  </joint>
  <joint name="right_little_flex_1" type="revolute">
    <parent link="right_little_base"/><child link="right_little_1"/>
    <origin xyz="0 -0 0" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00156243" friction="0.0"/>
  </joint>
  <joint name="right_little_flex_2" type="revolute">
    <parent link="right_little_1"/><child link="right_little_2"/>
    <origin xyz="0 -0 -0.02" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.0003957" friction="0.0"/>
  </joint>
  <joint name="right_little_flex_3" type="revolute">
    <parent link="right_little_2"/><child link="right_little_3"/>
    <origin xyz="0 -0 -0.015" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="6.897e-05" friction="0.0"/>
  </joint>
  <joint name="right_thumb_oppose" type="revolute">
    <parent link="right_hand"/><child link="right_thumb_base"/>
    <origin xyz="0.024 0.004 -0.023" rpy="-0 0 -0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.17453293" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00223313" friction="0.0"/>
  </joint>
  <joint name="right_thumb_flex_1" type="revolute">
    <parent link="right_thumb_base"/><child link="right_thumb_1"/>
    <origin xyz="0.008 -0 0" rpy="-0 -0.785398163 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.00196347" friction="0.0"/>
  </joint>
  <joint name="right_thumb_flex_2" type="revolute">
    <parent link="right_thumb_1"/><child link="right_thumb_2"/>
    <origin xyz="0 -0 -0.022" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="0.0005181" friction="0.0"/>
  </joint>
  <joint name="right_thumb_flex_3" type="revolute">
    <parent link="right_thumb_2"/><child link="right_thumb_3"/>
    <origin xyz="0 -0 -0.018" rpy="-0 0 -0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.00000000" upper="1.57079633" effort="0.6" velocity="3.49066"/>
    <dynamics damping="7.977e-05" friction="0.0"/>
  </joint>
</robot>
