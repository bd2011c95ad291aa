# The parameters of `hodyn demo --input joint-states`: the Fanuc arm's joint j3 as a 20-bit
# encoder reports it (sensor_msgs/JointState on /joint_states, 1 kHz), through the position
# estimator with its default cutoff and lag. Replaying the demo's recording with this file
# reproduces the live node's outputs. Run from the repository root.
/**:
  ros__parameters:
    robot_description_file: robots/fanuc_arm.urdf
    input:
      type: joint_states
    position:
      resolution_bits: 20
