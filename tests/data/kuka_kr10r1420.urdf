<?xml version="1.0"?>
<!-- Kinematics of the KUKA KR 10 R1420 from ROS-Industrial's kuka_experimental
     kuka_kr10_support/urdf/kr10r1420_macro.xacro (https://github.com/ros-industrial/kuka_experimental),
     transcribed for weldopt's tests: joint origins, axes, position limits, the fixed joints
     joint_a6-flange and flange-tool0 (rpy 0 pi/2 0) and the links base and tool0 as published
     there; meshes left out. Velocity limits are robot/kuka_kr10r1420.toml's (the xacro's 220 210
     270 381 311 492 deg/s rounded to 0.1 mrad/s), efforts 0 as there (the companion gives them).
     The inertials (not published there) are robot/kuka_kr10r1420.toml's assumed link lumps
     moved into these link frames, so that both files describe one arm. -->
<robot name="kuka_kr10r1420">
  <link name="base_link"/>
  <link name="link_1">
    <inertial><origin xyz="0.0 0.0 -0.1" rpy="0 0 0"/><mass value="20.0"/><inertia ixx="0.5" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.3"/></inertial>
  </link>
  <link name="link_2">
    <inertial><origin xyz="0.305 0.0 0.0" rpy="0 0 0"/><mass value="12.0"/><inertia ixx="0.05" ixy="0.0" ixz="0.0" iyy="0.4" iyz="0.0" izz="0.4"/></inertial>
  </link>
  <link name="link_3">
    <inertial><origin xyz="0.33 0.0 0.0" rpy="0 0 0"/><mass value="8.0"/><inertia ixx="0.03" ixy="0.0" ixz="0.0" iyy="0.3" iyz="0.0" izz="0.3"/></inertial>
  </link>
  <link name="link_4">
    <inertial><origin xyz="0.66 0.0 0.0" rpy="0 0 0"/><mass value="3.0"/><inertia ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.01"/></inertial>
  </link>
  <link name="link_5">
    <inertial><origin xyz="0.0 0.0 0.0" rpy="0 0 0"/><mass value="2.0"/><inertia ixx="0.005" ixy="0.0" ixz="0.0" iyy="0.005" iyz="0.0" izz="0.005"/></inertial>
  </link>
  <link name="link_6">
    <inertial><origin xyz="0.03 0.0 0.0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.002" ixy="0.0" ixz="0.0" iyy="0.002" iyz="0.0" izz="0.002"/></inertial>
  </link>
  <link name="flange"/>
  <link name="base"/>
  <link name="tool0"/>
  <joint name="joint_a1" type="revolute">
    <origin xyz="0 0 0.450" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 -1"/>
    <limit effort="0" lower="-2.9670597283903604" upper="2.9670597283903604" velocity="3.8397"/>
  </joint>
  <joint name="joint_a2" type="revolute">
    <origin xyz="0.150 0 0" rpy="0 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" lower="-3.2288591161895095" upper="1.1344640137963142" velocity="3.6652"/>
  </joint>
  <joint name="joint_a3" type="revolute">
    <origin xyz="0.610 0 0" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" lower="-2.3911010752322315" upper="2.8448866807507573" velocity="4.7124"/>
  </joint>
  <joint name="joint_a4" type="revolute">
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="-1 0 0"/>
    <limit effort="0" lower="-3.2288591161895095" upper="3.2288591161895095" velocity="6.6497"/>
  </joint>
  <joint name="joint_a5" type="revolute">
    <origin xyz="0.660 0 0" rpy="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" lower="-2.0943951023931953" upper="2.0943951023931953" velocity="5.428"/>
  </joint>
  <joint name="joint_a6" type="revolute">
    <origin xyz="0.080 0 0" rpy="0 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="-1 0 0"/>
    <limit effort="0" lower="-6.1086523819801535" upper="6.1086523819801535" velocity="8.587"/>
  </joint>
  <joint name="joint_a6-flange" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="base_link-base" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="base"/>
  </joint>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
