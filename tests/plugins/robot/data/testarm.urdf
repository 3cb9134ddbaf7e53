<?xml version="1.0"?>
<robot name="testarm">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.03" length="0.2"/></geometry></collision></link>
  <link name="l2"><collision><geometry><sphere radius="0.04"/></geometry></collision></link>
  <link name="l3"/>
  <link name="l4"/>
  <link name="tip"><collision><origin xyz="-0.03 0 0"/><geometry><box size="0.02 0.04 0.04"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.05" rpy="0 0 0.3"/><axis xyz="0 0.6 0.8"/><limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.1 0 0.2" rpy="0.2 -0.4 1.0"/><axis xyz="1 0 0"/><limit velocity="1" effort="1"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.3" velocity="0.2" effort="1"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.1" rpy="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="tipj" type="fixed"><parent link="l4"/><child link="tip"/><origin xyz="0.05 0 0.02" rpy="0 1.0 0"/></joint>
</robot>
