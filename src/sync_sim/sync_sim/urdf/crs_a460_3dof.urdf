<?xml version="1.0"?>
<!--
  CRS A460, first three joints (waist, shoulder, elbow), the arm of book Sec 5.4. Rough geometry
  (shoulder 0.33 m above the base, upper arm 0.305 m, forearm 0.33 m to the wrist); masses and
  inertias are assumptions of a few kg, chosen once. Wrist and gripper (joints 4-6, run under PID
  in the book) are lumped as a point mass at the forearm tip (link "tool").

  Joint conventions (they give the book's 12-parameter model exactly, test_regressors.py):
  joint_1 turns about the vertical z; joint_2 and joint_3 turn about the horizontal -y, so a
  positive angle lifts the link. phi2 = 0: upper arm horizontal along x. phi3 = 0: forearm
  perpendicular to the upper arm (along z of its frame); phi3 = -pi/2: arm straight. The upright
  straight pose is (0, pi/2, -pi/2), CRS's "ready" pose, and the book's Table 5.1 angles are used
  as they stand (e.g. (73.3, 60.3, -169.8) deg: upper arm 60 deg up, forearm ahead, about 20 deg
  below horizontal). All centres of mass lie in the arm's vertical plane; link inertias are
  diagonal in their frames, as the model's H12 = H13 = 0 needs.
  Joint damping is the viscous friction fv1..fv3 of (5.29). Pinocchio's RNEA and ABA ignore it,
  so a plant must apply it itself (sync_sim's Manipulator: viscous = [1.5, 1.5, 0.8]).
-->
<robot name="crs_a460_3dof">
  <link name="base_link"/>

  <link name="link_1">
    <inertial>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" effort="100" velocity="3.0"/>
    <dynamics damping="1.5" friction="0"/>
  </joint>

  <link name="link_2">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.032" iyz="0" izz="0.032"/>
    </inertial>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.33" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="3.1416" effort="100" velocity="3.0"/>
    <dynamics damping="1.5" friction="0"/>
  </joint>

  <link name="link_3">
    <inertial>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.023" ixy="0" ixz="0" iyy="0.023" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.305 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.4907" upper="0.3491" effort="50" velocity="3.0"/>
    <dynamics damping="0.8" friction="0"/>
  </joint>

  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link_3"/>
    <child link="tool"/>
    <origin xyz="0 0 0.33" rpy="0 0 0"/>
  </joint>
</robot>
