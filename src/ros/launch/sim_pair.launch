<!-- The MuJoCo world as a ROS robot and vireskill_ros driving it (docs/ros.md):
       ROS_PACKAGE_PATH=<build>/ros roslaunch vireskill sim_pair.launch
     then train, evaluate or replay a task through the node's services
     (vireskill_msgs/RunTask): /vireskill_ros/train, /vireskill_ros/evaluate,
     /vireskill_ros/replay. The sim node publishes its world's configuration
     as the parameter /vireskill/node_config, which vireskill_ros reads. -->
<launch>
  <arg name="robot" default="panda" doc="panda or floating"/>
  <arg name="image_size" default="128"/>
  <arg name="store" default="$(env HOME)/.vireskill/ros_skills.db" doc="the skill store (a SQLite path or postgresql://...)"/>
  <arg name="strategy" default="vireskill"/>
  <node pkg="vireskill" type="vireskill_sim_ros" name="vireskill_sim" output="screen" required="true"
        args="--robot $(arg robot) --image-size $(arg image_size)"/>
  <node pkg="vireskill" type="vireskill_ros" name="vireskill_ros" output="screen"
        args="--store $(arg store) --strategy $(arg strategy)"/>
</launch>
