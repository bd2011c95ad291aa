# bags/noisy: the Fanuc arm with 0.5 % acceleration noise, smoothing on. λ is chosen from the
# first 32 samples (σ estimated from high-order differences, then the discrepancy principle);
# lag 5 because the smoothed leading edge is biased for about one cutoff period (see
# src/spline/smoothing/stream.rs). Run from the repository root.
/**:
  ros__parameters:
    robot_description_file: robots/fanuc_arm.urdf
    spline:
      smoothing: auto
      lag_samples: 5
    input:
      max_gap: 0.5
