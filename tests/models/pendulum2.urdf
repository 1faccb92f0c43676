<?xml version="1.0"?>
<!-- Two-link planar pendulum hanging along -z, joints about +y. Twin of pendulum2.xml.
     Link i: 1 kg (0.5 kg for link2) point-like mass at 0.25 m below its joint, length 0.5 m (0.4 m). -->
<robot name="pendulum2">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/>
    </inertial>
    <collision><origin xyz="0 0 -0.25" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.4"/></geometry></collision>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/>
    </inertial>
    <collision><origin xyz="0 0 -0.2" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.3"/></geometry></collision>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="20.0" velocity="10.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 -0.5" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="10.0" velocity="10.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
  </joint>
</robot>
