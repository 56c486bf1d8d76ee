<?xml version="1.0"?>
<!-- Makes the build tree's ros/vireskill (and the installed share/vireskill/ros/vireskill)
     a ROS package, so that roslaunch finds the nodes: see docs/ros.md. -->
<package format="2">
  <name>vireskill</name>
  <version>@PROJECT_VERSION@</version>
  <description>vireskill's ROS 1 bridge: vireskill_ros (train, evaluate and replay skills on a ROS robot) and vireskill_sim_ros (the MuJoCo world as a ROS robot).</description>
  <maintainer email="vireskill@example.invalid">vireskill</maintainer>
  <license>see the repository</license>
</package>
