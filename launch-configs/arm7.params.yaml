# hodyn on a 7-DOF arm (e.g. a Panda without its fingers): the URDF comes from the launch file's
# `urdf` argument (robot_description_file), the joints from the model. 1 kHz interpolated
# outputs from the joint accelerations, reliable input for a loss-free link.
/**:
  ros__parameters:
    gravity: [0.0, 0.0, -9.81]
    spline:
      start: jerk
      start_value: 0.0
      leading_edge: not-a-knot
      lag_samples: 1
      window: 1024
    input:
      qos: reliable
      max_gap: 0.5
    output:
      rate_hz: 0.0
