<?xml version="1.0"?>
<!-- A UR5-class 6-DOF arm with a small cleaning disk, for propcover's fixed-base example.
     Kinematics: Universal Robots' published UR5 parameters (d1 = 0.089159, a2 = 0.425,
     a3 = 0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 m; joint limits ±2π, 3.15 rad/s),
     laid out as in the ROS description's joint frames. Collision geometry: primitive
     cylinders written for this example (not the vendor's meshes), each enclosing its link.
     The tool frame tool_link sits at the centre of the disk's contact face with x toward
     the surface; the disk body ends 10 mm behind that face (the compliant face is not a body). -->
<robot name="ur5_cleaner">
  <link name="base_link">
    <collision><origin xyz="0 0 0.0425"/><geometry><cylinder radius="0.06" length="0.085"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <collision><origin xyz="0 0.06 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <collision><origin xyz="0 0 0.2125"/><geometry><cylinder radius="0.054" length="0.425"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <collision><origin xyz="0 0 0.196"/><geometry><cylinder radius="0.04" length="0.36"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <collision><origin xyz="0 0.05 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.08"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.035" length="0.08"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <collision><origin xyz="0 0.06 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.04"/></geometry></collision>
  </link>
  <link name="ee_link"/>
  <link name="tool_link">
    <collision><origin xyz="-0.06 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.015" length="0.08"/></geometry></collision>
    <collision><origin xyz="-0.015 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.03" length="0.01"/></geometry></collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.15" effort="150"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5708 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.15" effort="150"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425"/><axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="3.1416" velocity="3.15" effort="150"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5708 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465"/><axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.2" effort="28"/>
  </joint>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="ee_link"/>
    <origin xyz="0 0.0823 0" rpy="0 0 1.5708"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="ee_link"/><child link="tool_link"/>
    <origin xyz="0.1 0 0"/>
  </joint>
</robot>
