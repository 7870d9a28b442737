<?xml version="1.0"?>
<!-- jemrms_sfa: the JEMRMS main arm (6 joints, 9.9 m, 780 kg) carrying the Small Fine Arm
     (6 joints, 2.2 m, 190 kg) in one serial chain of 12 revolute joints (Hara, Sato, Kanamiya
     2012, sec. 5, Figs. 9 and 10). JEMRMS joints 1-3 are the passive, spring-loaded macro part;
     JEMRMS joints 4-6 and the SFA joints are the 9-DOF mini part. The paper takes its link
     parameters from a reference we do not have: every number here is an assumption, explained
     in README.md beside this file. Springs, dampers and D_m are in model.toml.
     Frames: world z is the shoulder yaw axis (normal to the JEM mounting face); at q = 0 the
     arm lies straight along world x. Pitch joints turn about -y of their frame, so a positive
     angle raises the next link. Inertias are about the centre of mass: thin-walled tubes
     (I_axial = m r^2, I_trans = m r^2/2 + m L^2/12) for booms, solid cylinders
     (I_axial = m r^2/2, I_trans = m (3 r^2 + L^2)/12) for joint housings. -->
<robot name="jemrms_sfa">
  <link name="world"/>

  <!-- ================= JEMRMS main arm: macro part (passive, joints 1-3) ================= -->

  <!-- JEMRMS joint 1, shoulder yaw, about world z: passive (spring in model.toml) -->
  <joint name="jemrms_shoulder_yaw" type="revolute">
    <parent link="world"/>
    <child link="jemrms_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="0" velocity="0.5"/>
  </joint>

  <!-- shoulder housing (yaw and pitch joints): 130 kg, cylinder L 0.5 m, r 0.25 m -->
  <link name="jemrms_shoulder">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="130"/>
      <inertia ixx="4.74" ixy="0" ixz="0" iyy="4.74" iyz="0" izz="4.062"/>
    </inertial>
  </link>

  <!-- JEMRMS joint 2, shoulder pitch, 0.5 m above joint 1: passive -->
  <joint name="jemrms_shoulder_pitch" type="revolute">
    <parent link="jemrms_shoulder"/>
    <child link="jemrms_upper_boom"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="0" velocity="0.5"/>
  </joint>

  <!-- upper boom (shoulder to elbow): 170 kg, tube L 3.7 m, r 0.2 m -->
  <link name="jemrms_upper_boom">
    <inertial>
      <origin xyz="1.85 0 0" rpy="0 0 0"/>
      <mass value="170"/>
      <inertia ixx="6.8" ixy="0" ixz="0" iyy="197.3" iyz="0" izz="197.3"/>
    </inertial>
  </link>

  <!-- JEMRMS joint 3, elbow pitch: passive -->
  <joint name="jemrms_elbow_pitch" type="revolute">
    <parent link="jemrms_upper_boom"/>
    <child link="mini_base"/>
    <origin xyz="3.7 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="0" velocity="0.5"/>
  </joint>

  <!-- lower boom (elbow to wrist) with the elbow joint: 210 kg, tube L 3.7 m, r 0.2 m.
       The mini part's base: J_m is expressed in this frame (z_4 in Fig. 9) -->
  <link name="mini_base">
    <inertial>
      <origin xyz="1.85 0 0" rpy="0 0 0"/>
      <mass value="210"/>
      <inertia ixx="8.4" ixy="0" ixz="0" iyy="243.8" iyz="0" izz="243.8"/>
    </inertial>
  </link>

  <!-- ================= JEMRMS wrist: mini part, joints 1-3 ================= -->

  <!-- JEMRMS joint 4, wrist pitch (mini joint 1) -->
  <joint name="jemrms_wrist_pitch" type="revolute">
    <parent link="mini_base"/>
    <child link="jemrms_wrist_pitch_link"/>
    <origin xyz="3.7 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="1000" velocity="0.5"/>
  </joint>

  <!-- wrist pitch housing: 90 kg, cylinder L 0.6 m, r 0.25 m -->
  <link name="jemrms_wrist_pitch_link">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="90"/>
      <inertia ixx="2.812" ixy="0" ixz="0" iyy="4.106" iyz="0" izz="4.106"/>
    </inertial>
  </link>

  <!-- JEMRMS joint 5, wrist yaw (mini joint 2) -->
  <joint name="jemrms_wrist_yaw" type="revolute">
    <parent link="jemrms_wrist_pitch_link"/>
    <child link="jemrms_wrist_yaw_link"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="1000" velocity="0.5"/>
  </joint>

  <!-- wrist yaw housing: 80 kg, cylinder L 0.5 m, r 0.25 m -->
  <link name="jemrms_wrist_yaw_link">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="80"/>
      <inertia ixx="2.5" ixy="0" ixz="0" iyy="2.917" iyz="0" izz="2.917"/>
    </inertial>
  </link>

  <!-- JEMRMS joint 6, wrist roll (mini joint 3), axis z_6 of Fig. 10 -->
  <joint name="jemrms_wrist_roll" type="revolute">
    <parent link="jemrms_wrist_yaw_link"/>
    <child link="jemrms_wrist_roll_link"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="1000" velocity="0.5"/>
  </joint>

  <!-- wrist roll housing and end effector: 100 kg, cylinder L 0.9 m, r 0.25 m -->
  <link name="jemrms_wrist_roll_link">
    <inertial>
      <origin xyz="0.45 0 0" rpy="0 0 0"/>
      <mass value="100"/>
      <inertia ixx="3.125" ixy="0" ixz="0" iyy="8.312" iyz="0" izz="8.312"/>
    </inertial>
  </link>

  <!-- ================= Small Fine Arm: mini part, joints 4-9 ================= -->

  <!-- the JEMRMS end effector holds the SFA grapple fixture on its roll axis; sfa_base z is
       along that axis -->
  <joint name="sfa_grapple" type="fixed">
    <parent link="jemrms_wrist_roll_link"/>
    <child link="sfa_base"/>
    <origin xyz="0.9 0 0" rpy="0 1.5707963 0"/>
  </joint>

  <!-- SFA base with its grapple fixture: 30 kg, cylinder L 0.15 m, r 0.2 m,
       centre of mass halfway to SFA joint 1 -->
  <link name="sfa_base">
    <inertial>
      <origin xyz="0 -0.15 0.075" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="0.3563" ixy="0" ixz="0" iyy="0.3563" iyz="0" izz="0.6"/>
    </inertial>
  </link>

  <!-- SFA joint 1, shoulder yaw (mini joint 4), axis z_7: parallel and close to JEMRMS
       joint 6 (paper, sec. 5.3), 0.3 m from it along -y of the roll link. Its zero
       points the SFA booms 45 deg away from the JEMRMS pitch plane (rpy), so that the
       paper's start posture is not planar -->
  <joint name="sfa_shoulder_yaw" type="revolute">
    <parent link="sfa_base"/>
    <child link="sfa_shoulder"/>
    <origin xyz="0 -0.3 0.15" rpy="0 0 0.7853982"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="200" velocity="0.5"/>
  </joint>

  <!-- SFA shoulder housing: 35 kg, cylinder L 0.2 m, r 0.12 m -->
  <link name="sfa_shoulder">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="35"/>
      <inertia ixx="0.2427" ixy="0" ixz="0" iyy="0.2427" iyz="0" izz="0.252"/>
    </inertial>
  </link>

  <!-- SFA joint 2, shoulder pitch (mini joint 5) -->
  <joint name="sfa_shoulder_pitch" type="revolute">
    <parent link="sfa_shoulder"/>
    <child link="sfa_upper_boom"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="200" velocity="0.5"/>
  </joint>

  <!-- SFA upper boom: 40 kg, tube L 0.7 m, r 0.08 m -->
  <link name="sfa_upper_boom">
    <inertial>
      <origin xyz="0.35 0 0" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="0.256" ixy="0" ixz="0" iyy="1.761" iyz="0" izz="1.761"/>
    </inertial>
  </link>

  <!-- SFA joint 3, elbow pitch (mini joint 6) -->
  <joint name="sfa_elbow_pitch" type="revolute">
    <parent link="sfa_upper_boom"/>
    <child link="sfa_lower_boom"/>
    <origin xyz="0.7 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="200" velocity="0.5"/>
  </joint>

  <!-- SFA lower boom with the elbow joint: 35 kg, tube L 0.7 m, r 0.08 m -->
  <link name="sfa_lower_boom">
    <inertial>
      <origin xyz="0.35 0 0" rpy="0 0 0"/>
      <mass value="35"/>
      <inertia ixx="0.224" ixy="0" ixz="0" iyy="1.541" iyz="0" izz="1.541"/>
    </inertial>
  </link>

  <!-- SFA joint 4, wrist pitch (mini joint 7) -->
  <joint name="sfa_wrist_pitch" type="revolute">
    <parent link="sfa_lower_boom"/>
    <child link="sfa_wrist_pitch_link"/>
    <origin xyz="0.7 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="50" velocity="0.5"/>
  </joint>

  <!-- SFA wrist pitch housing: 18 kg, cylinder L 0.15 m, r 0.12 m -->
  <link name="sfa_wrist_pitch_link">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.1296" ixy="0" ixz="0" iyy="0.09855" iyz="0" izz="0.09855"/>
    </inertial>
  </link>

  <!-- SFA joint 5, wrist yaw (mini joint 8) -->
  <joint name="sfa_wrist_yaw" type="revolute">
    <parent link="sfa_wrist_pitch_link"/>
    <child link="sfa_wrist_yaw_link"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="50" velocity="0.5"/>
  </joint>

  <!-- SFA wrist yaw housing: 16 kg, cylinder L 0.15 m, r 0.12 m -->
  <link name="sfa_wrist_yaw_link">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="16"/>
      <inertia ixx="0.1152" ixy="0" ixz="0" iyy="0.0876" iyz="0" izz="0.0876"/>
    </inertial>
  </link>

  <!-- SFA joint 6, wrist roll (mini joint 9) -->
  <joint name="sfa_wrist_roll" type="revolute">
    <parent link="sfa_wrist_yaw_link"/>
    <child link="sfa_wrist_roll_link"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="50" velocity="0.5"/>
  </joint>

  <!-- SFA wrist roll housing and tool: 16 kg, cylinder L 0.15 m, r 0.12 m -->
  <link name="sfa_wrist_roll_link">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="16"/>
      <inertia ixx="0.1152" ixy="0" ixz="0" iyy="0.0876" iyz="0" izz="0.0876"/>
    </inertial>
  </link>

  <!-- the SFA tool centre point: the end effector of the task -->
  <joint name="sfa_tip_joint" type="fixed">
    <parent link="sfa_wrist_roll_link"/>
    <child link="sfa_tip"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
  </joint>

  <link name="sfa_tip"/>
</robot>
