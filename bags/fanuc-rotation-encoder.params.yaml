# bags/fanuc-rotation-encoder: the Fanuc arm's joint j3 rotating 0 -> pi in 1.7 s as a 20-bit
# encoder reports it (sensor_msgs/JointState on /joint_states, 1 kHz), through the position
# estimator with the robot model. Run from the repository root.
/**:
  ros__parameters:
    robot_description_file: robots/fanuc_arm.urdf
    input:
      type: joint_states
    position:
      resolution_bits: 20
      bandwidth_hz: 16.0
      lag: 160 ms
