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

  <!-- shoulder housing (yaw and pitch joints): 80 kg, cylinder L 0.5 m, r 0.25 m -->
  <link name="jemrms_shoulder">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="80"/>
      <inertia ixx="2.91667" ixy="0" ixz="0" iyy="2.91667" iyz="0" izz="2.5"/>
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

  <!-- upper boom (shoulder to elbow): tube 70 kg, L 3.57 m, r 0.2 m, with the elbow joint housing (102 kg, cylinder L 0.4 m, r 0.25 m) at its distal end -->
  <link name="jemrms_upper_boom">
    <inertial>
      <origin xyz="2.72494 0 0" rpy="0 0 0"/>
      <mass value="172"/>
      <inertia ixx="5.9875" ixy="0" ixz="0" iyy="182.986" iyz="0" izz="182.986"/>
    </inertial>
  </link>

  <!-- JEMRMS joint 3, elbow pitch: passive -->
  <joint name="jemrms_elbow_pitch" type="revolute">
    <parent link="jemrms_upper_boom"/>
    <child link="mini_base"/>
    <origin xyz="3.57 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="0" velocity="0.5"/>
  </joint>

  <!-- lower boom (elbow to wrist): tube 86 kg, L 3.21 m, r 0.2 m, with the stator of JEMRMS joint 4 (172 kg, cylinder L 0.4 m, r 0.25 m) at its distal end.
       The mini part's base: J_m is expressed in this frame (z_4 in Fig. 9) -->
  <link name="mini_base">
    <inertial>
      <origin xyz="2.54167 0 0" rpy="0 0 0"/>
      <mass value="258"/>
      <inertia ixx="8.815" ixy="0" ixz="0" iyy="193.724" iyz="0" izz="193.724"/>
    </inertial>
  </link>

  <!-- ================= JEMRMS wrist: mini part, joints 1-3 ================= -->

  <!-- JEMRMS joint 4, wrist pitch (mini joint 1) -->
  <joint name="jemrms_wrist_pitch" type="revolute">
    <parent link="mini_base"/>
    <child link="jemrms_wrist_pitch_link"/>
    <origin xyz="3.21 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="1000" velocity="0.5"/>
  </joint>

  <!-- wrist pitch housing: 59 kg, cylinder L 0.84 m, r 0.25 m -->
  <link name="jemrms_wrist_pitch_link">
    <inertial>
      <origin xyz="0.42 0 0" rpy="0 0 0"/>
      <mass value="59"/>
      <inertia ixx="1.84375" ixy="0" ixz="0" iyy="4.39107" iyz="0" izz="4.39107"/>
    </inertial>
  </link>

  <!-- JEMRMS joint 5, wrist yaw (mini joint 2) -->
  <joint name="jemrms_wrist_yaw" type="revolute">
    <parent link="jemrms_wrist_pitch_link"/>
    <child link="jemrms_wrist_yaw_link"/>
    <origin xyz="0.84 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="1000" velocity="0.5"/>
  </joint>

  <!-- wrist yaw housing: 41 kg, cylinder L 0.69 m, r 0.25 m -->
  <link name="jemrms_wrist_yaw_link">
    <inertial>
      <origin xyz="0.345 0 0" rpy="0 0 0"/>
      <mass value="41"/>
      <inertia ixx="1.28125" ixy="0" ixz="0" iyy="2.2673" iyz="0" izz="2.2673"/>
    </inertial>
  </link>

  <!-- JEMRMS joint 6, wrist roll (mini joint 3), axis z_6 of Fig. 10 -->
  <joint name="jemrms_wrist_roll" type="revolute">
    <parent link="jemrms_wrist_yaw_link"/>
    <child link="jemrms_wrist_roll_link"/>
    <origin xyz="0.69 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="1000" velocity="0.5"/>
  </joint>

  <!-- wrist roll housing and end effector: 170 kg, cylinder L 1.09 m, r 0.25 m -->
  <link name="jemrms_wrist_roll_link">
    <inertial>
      <origin xyz="0.545 0 0" rpy="0 0 0"/>
      <mass value="170"/>
      <inertia ixx="5.3125" ixy="0" ixz="0" iyy="19.4877" iyz="0" izz="19.4877"/>
    </inertial>
  </link>

  <!-- ================= Small Fine Arm: mini part, joints 4-9 ================= -->

  <!-- the JEMRMS end effector holds the SFA grapple fixture on its roll axis; sfa_base z is
       along that axis -->
  <joint name="sfa_grapple" type="fixed">
    <parent link="jemrms_wrist_roll_link"/>
    <child link="sfa_base"/>
    <origin xyz="1.09 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>

  <!-- SFA base with its grapple fixture: 18 kg, cylinder L 0.05 m, r 0.2 m,
       centre of mass halfway to SFA joint 1 -->
  <link name="sfa_base">
    <inertial>
      <origin xyz="0 -0.15 0.025" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.18375" ixy="0" ixz="0" iyy="0.18375" iyz="0" izz="0.36"/>
    </inertial>
  </link>

  <!-- SFA joint 1, shoulder yaw (mini joint 4), axis z_7: parallel and close to JEMRMS
       joint 6 (paper, sec. 5.3), 0.3 m from it along -y of the roll link. Its zero
       points the SFA booms 58 deg away from the JEMRMS pitch plane (rpy), so that the
       paper's start posture is not planar -->
  <joint name="sfa_shoulder_yaw" type="revolute">
    <parent link="sfa_base"/>
    <child link="sfa_shoulder"/>
    <origin xyz="0 -0.3 0.05" rpy="0 0 1.0122910"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="200" velocity="0.5"/>
  </joint>

  <!-- SFA shoulder housing: 28 kg, cylinder L 0.09 m, r 0.12 m -->
  <link name="sfa_shoulder">
    <inertial>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <mass value="28"/>
      <inertia ixx="0.1197" ixy="0" ixz="0" iyy="0.1197" iyz="0" izz="0.2016"/>
    </inertial>
  </link>

  <!-- SFA joint 2, shoulder pitch (mini joint 5) -->
  <joint name="sfa_shoulder_pitch" type="revolute">
    <parent link="sfa_shoulder"/>
    <child link="sfa_upper_boom"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="200" velocity="0.5"/>
  </joint>

  <!-- SFA upper boom: 38 kg, tube L 0.85 m, r 0.08 m -->
  <link name="sfa_upper_boom">
    <inertial>
      <origin xyz="0.425 0 0" rpy="0 0 0"/>
      <mass value="38"/>
      <inertia ixx="0.2432" ixy="0" ixz="0" iyy="2.40952" iyz="0" izz="2.40952"/>
    </inertial>
  </link>

  <!-- SFA joint 3, elbow pitch (mini joint 6) -->
  <joint name="sfa_elbow_pitch" type="revolute">
    <parent link="sfa_upper_boom"/>
    <child link="sfa_lower_boom"/>
    <origin xyz="0.85 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="200" velocity="0.5"/>
  </joint>

  <!-- SFA lower boom with the elbow joint: 40 kg, tube L 0.85 m, r 0.08 m -->
  <link name="sfa_lower_boom">
    <inertial>
      <origin xyz="0.425 0 0" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="0.256" ixy="0" ixz="0" iyy="2.53633" iyz="0" izz="2.53633"/>
    </inertial>
  </link>

  <!-- SFA joint 4, wrist pitch (mini joint 7) -->
  <joint name="sfa_wrist_pitch" type="revolute">
    <parent link="sfa_lower_boom"/>
    <child link="sfa_wrist_pitch_link"/>
    <origin xyz="0.85 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="50" velocity="0.5"/>
  </joint>

  <!-- SFA wrist pitch housing: 22 kg, cylinder L 0.12 m, r 0.12 m -->
  <link name="sfa_wrist_pitch_link">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <mass value="22"/>
      <inertia ixx="0.1584" ixy="0" ixz="0" iyy="0.1056" iyz="0" izz="0.1056"/>
    </inertial>
  </link>

  <!-- SFA joint 5, wrist yaw (mini joint 8) -->
  <joint name="sfa_wrist_yaw" type="revolute">
    <parent link="sfa_wrist_pitch_link"/>
    <child link="sfa_wrist_yaw_link"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="50" velocity="0.5"/>
  </joint>

  <!-- SFA wrist yaw housing: 22 kg, cylinder L 0.12 m, r 0.12 m -->
  <link name="sfa_wrist_yaw_link">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <mass value="22"/>
      <inertia ixx="0.1584" ixy="0" ixz="0" iyy="0.1056" iyz="0" izz="0.1056"/>
    </inertial>
  </link>

  <!-- SFA joint 6, wrist roll (mini joint 9) -->
  <joint name="sfa_wrist_roll" type="revolute">
    <parent link="sfa_wrist_yaw_link"/>
    <child link="sfa_wrist_roll_link"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-4.7124" upper="4.7124" effort="50" velocity="0.5"/>
  </joint>

  <!-- SFA wrist roll housing and tool: 22 kg, cylinder L 0.12 m, r 0.12 m -->
  <link name="sfa_wrist_roll_link">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <mass value="22"/>
      <inertia ixx="0.1584" ixy="0" ixz="0" iyy="0.1056" iyz="0" izz="0.1056"/>
    </inertial>
  </link>

  <!-- the SFA tool centre point: the end effector of the task -->
  <joint name="sfa_tip_joint" type="fixed">
    <parent link="sfa_wrist_roll_link"/>
    <child link="sfa_tip"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>


  <link name="sfa_tip"/>
</robot>
