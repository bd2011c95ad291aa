# The parameters of `hodyn demo --robot two-tr --input joint-states`: the 2TR robot's joints
# q1, q2, q3 as 20-bit encoders report them (sensor_msgs/JointState on /joint_states, 1 kHz),
# through the position estimator with its default cutoff and lag. Replaying the demo's
# recording with this file reproduces the live node's outputs. Run from the repository root.
/**:
  ros__parameters:
    robot_description_file: robots/two_tr.urdf
    input:
      type: joint_states
    position:
      resolution_bits: 20
