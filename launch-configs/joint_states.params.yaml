# hodyn on a robot's sensor_msgs/JointState (joint_states.launch.xml): encoder positions (and
# velocities, when the messages carry them) through the position estimator. The cutoff and the
# lag follow the encoder and the motion: docs/design.md#the-joint-state-estimator has the
# guidance table (e.g. 20-bit encoders: 16 Hz, 160 ms; 16-bit: 8 Hz, 320 ms).
/**:
  ros__parameters:
    gravity: [0.0, 0.0, -9.81]
    input:
      type: joint_states
      # Best effort, keep last 5: matches both reliable (joint_state_broadcaster's default) and
      # best-effort publishers.
      qos: sensor_data
      max_gap: 0.5
    position:
      # sigma of the positions: auto (estimated per joint from the first samples), a value in
      # rad, or position.resolution_bits for a revolute encoder.
      noise: auto
      bandwidth_hz: 16.0
      # auto: 2.5 / bandwidth_hz (156 ms at 16 Hz).
      lag: auto
      use_velocity: auto
