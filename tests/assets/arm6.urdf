<?xml version="1.0"?>
<!-- A small 6R arm that is not a UR: a fixed pedestal joint before the first axis, joint axes
     along x, y and z, turned joint origins, capsules and spheres, a turned tool frame.
     Test asset of tests/test_robots.py (kgp.robot.get_robot from a path). -->
<robot name="arm6">
  <link name="base_link">
    <inertial><mass value="4"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.1"/></geometry></collision>
  </link>
  <link name="pedestal">
    <inertial><mass value="0.1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="link1">
    <inertial><mass value="3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.095" rpy="0 0 0"/><geometry><capsule radius="0.06" length="0.05"/></geometry></collision>
  </link>
  <link name="link2">
    <inertial><mass value="3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.2" rpy="0 0 0"/><geometry><capsule radius="0.05" length="0.4"/></geometry></collision>
  </link>
  <link name="link3">
    <inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.175" rpy="0 0 0"/><geometry><capsule radius="0.045" length="0.35"/></geometry></collision>
  </link>
  <link name="link4">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.02" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="link5">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.07" rpy="0 0.4 0"/><geometry><capsule radius="0.04" length="0.06"/></geometry></collision>
  </link>
  <link name="link6">
    <inertial><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.02" rpy="0 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="tool0">
    <inertial><mass value="0.001"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="pedestal_joint" type="fixed">
    <parent link="base_link"/><child link="pedestal"/><origin xyz="0 0 0.1" rpy="0 0 0.3"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="pedestal"/><child link="link1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="100" velocity="3"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0 0 0.12" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="100" velocity="3"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3"/><origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="3"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="link3"/><child link="link4"/><origin xyz="0 0 0.35" rpy="0 0 0.5"/><axis xyz="1 0 0"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="3"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="link4"/><child link="link5"/><origin xyz="0 0 0.06" rpy="0.2 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="3"/>
  </joint>
  <joint name="j6" type="revolute">
    <parent link="link5"/><child link="link6"/><origin xyz="0 0 0.1" rpy="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="20" velocity="3"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/><child link="tool0"/><origin xyz="0 0 0.06" rpy="3.14159 0 0"/>
  </joint>
</robot>
