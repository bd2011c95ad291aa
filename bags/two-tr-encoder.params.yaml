# bags/two-tr-encoder: the 2TR robot's three joints as 16-bit encoders with a noisy velocity
# channel and +-20 % stamp jitter (sensor_msgs/JointState on /joint_states, 250 Hz): a coarser
# encoder wants a lower cutoff. Run from the repository root.
/**:
  ros__parameters:
    robot_description_file: robots/two_tr.urdf
    input:
      type: joint_states
    position:
      resolution_bits: 16
      bandwidth_hz: 8.0
      use_velocity: auto
      lag: 160 ms
    velocity:
      noise: 0.001
