<?xml version="1.0"?>
<!-- The 3-DOF arm of the nonlinear-dynamics paper (Fig. 1b), assumed: links 1-2 uniform rods
     (0.40 m 5.0 kg, 0.32 m 3.5 kg); link 3 from the surviving Table 2 row '3 | 0.12 | 2.529 | 0.098 | 0.241'
     read as centre of mass 0.12 m, mass 2.529 kg, inertia about the centre 0.098 kg m^2, length 0.241 m.
     Written by planar_arm_urdf, link 3's centre and inertia then set to that row, and mounted in
     the vertical plane (the mount joint). -->
<robot name="paper_3link">
  <link name="base_link"/>
  <!-- The arm's plane is the world's vertical x-z plane: the mount turns the chain's x axis to point
       down (world -z) and its joint axes to world +y, so the default gravity (-z) swings it and
       q = 0 hangs. -->
  <joint name="mount" type="fixed">
    <parent link="base_link"/>
    <child link="mount"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 1.5707963267948966 0"/>
  </joint>
  <link name="mount"/>
  <joint name="joint_1" type="revolute">
    <parent link="mount"/>
    <child link="link_1"/>
    <origin xyz="0.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000" velocity="100"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.06666666666666667" iyz="0" izz="0.06666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000" velocity="100"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.02986666666666667" iyz="0" izz="0.02986666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.32"/></geometry>
    </visual>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000" velocity="100"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <mass value="2.529"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.098" iyz="0" izz="0.098"/>
    </inertial>
    <visual>
      <origin xyz="0.1205 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.241"/></geometry>
    </visual>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link_3"/>
    <child link="tool"/>
    <origin xyz="0.241 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
