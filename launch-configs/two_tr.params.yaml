# hodyn on the 2TR robot of the polynomial-interpolation seed (robots/two_tr.urdf, joints
# q1, q2, q3): the parameters of bags/two-tr.
# Relative paths are resolved against the current directory: run from the repository root.
/**:
  ros__parameters:
    robot_description_file: robots/two_tr.urdf
    gravity: [0.0, 0.0, -9.81]
    spline:
      start: jerk
      start_value: 0.0
      leading_edge: not-a-knot
      lag_samples: 1
    input:
      max_gap: 0.5
    output:
      rate_hz: 0.0
