/**:
  ros__parameters:
    robot_description_file: robots/two_tr.urdf
    joints: [q1, q2, q3]
    gravity: [0.0, 0.0, -9.81]
    spline:
      start: jerk
      start_value: 0.0
      leading_edge: not-a-knot
      lag_samples: 1
      settle_tolerance: 1.0e-10
      window: 64
      smoothing: auto
    initial:
      position: [0.1, 0.2, 0.3]
      velocity: [0, 0, 0]
    input:
      qos: reliable
      max_gap: 0.5
    output:
      rate_hz: 100.0
    record:
      path: ""
hodyn:
  ros__parameters:
    spline.lag_samples: 2
    use_sim_time: true
/arm/hodyn:
  ros__parameters:
    output: {rate_hz: 1000}
