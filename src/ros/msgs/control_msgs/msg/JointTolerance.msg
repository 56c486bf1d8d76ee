# How far a joint may stray from its set point (control_msgs' definition,
# kept wire-identical so that ros_control's controllers serve it).
# 0: the controller's default; -1: no limit.
string name
float64 position
float64 velocity
float64 acceleration
