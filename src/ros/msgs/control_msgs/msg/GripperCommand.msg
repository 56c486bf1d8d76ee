# A parallel gripper's target (control_msgs' definition, wire-identical).
float64 position
float64 max_effort
