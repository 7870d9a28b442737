<?xml version="1.0"?>
<!-- planar3: a 3R arm on a base that translates along x (Hara, Sato, Kanamiya 2012, sec. 4).
     Every number is explained in README.md beside this file. The base spring and damper and the
     joint damping are in model.toml: URDF cannot say them. -->
<robot name="planar3">
  <link name="world"/>

  <joint name="base_x" type="prismatic">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="1.0" effort="1000" velocity="10"/>
  </joint>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="5" velocity="20"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1.875e-3" iyz="0" izz="1.875e-3"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="5" velocity="20"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.050772 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="5.155e-4" iyz="0" izz="5.155e-4"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.101543 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="5" velocity="20"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.050772 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="2.578e-4" iyz="0" izz="2.578e-4"/>
    </inertial>
  </link>

  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.101543 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tip"/>
</robot>
