<?xml version="1.0"?>
<!-- A planar joint inside the tree: only the base may be planar. -->
<robot name="planar_inside">
  <link name="base_link"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="link1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="link2"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>
  <joint name="slider" type="planar"><parent link="link1"/><child link="link2"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>
</robot>
