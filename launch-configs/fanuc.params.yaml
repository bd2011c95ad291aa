# hodyn on the single rotating arm of the acceleration-energies seed (robots/fanuc_arm.urdf,
# joint j3): the parameters of bags/fanuc-rotation and bags/fanuc-sudden-stop.
# Relative paths are resolved against the current directory: run from the repository root.
/**:
  ros__parameters:
    robot_description_file: robots/fanuc_arm.urdf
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
