<?xml version="1.0"?>
<!-- The joint `follower` mimics `j1`: a jointed model gives each joint coordinates of its own. -->
<robot name="mimic">
  <link name="base_link"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="link1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="link2"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>
  <joint name="follower" type="revolute"><parent link="base_link"/><child link="link2"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><mimic joint="j1"/></joint>
</robot>
