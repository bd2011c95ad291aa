//! Settings of the position/velocity estimator and the choice of the smoothing weight.

use super::error::PositionError;
use super::model::{
    JointModel, Measured, jerk_density_for_position, jerk_density_for_velocity,
    revolute_encoder_sigma,
};

/// Largest accepted lag, samples.
pub const MAX_LAG_SAMPLES: usize = 1 << 16;
/// Largest accepted window, segments.
pub const MAX_WINDOW: usize = 1 << 24;
/// Default cutoff, Hz.
pub const DEFAULT_BANDWIDTH_HZ: f64 = 16.0;
/// Default encoder resolution for the default position σ, bits.
pub const DEFAULT_RESOLUTION_BITS: u32 = 20;
/// Lag, in units of 1/f_c, beyond which the fixed-lag estimate has converged to the full
/// smoother for derivatives (docs/design.md#the-joint-state-estimator).
pub const LAG_CUTOFF_PERIODS: f64 = 2.5;

/// Settings of a [`PositionEstimator`](super::PositionEstimator). [`PositionConfig::new`]
/// gives the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionConfig {
    /// What every sample measures (default positions).
    pub measured: Measured,
    /// σ of the position samples per joint, rad or m (default: a 20-bit revolute encoder,
    /// 2π/2²⁰/√12 ≈ 1.7e-6 rad).
    pub position_sigma: Vec<f64>,
    /// σ of the velocity samples per joint, rad/s or m/s (default 1e-3).
    pub velocity_sigma: Vec<f64>,
    /// Cutoff f_c of the smoother, Hz (default 16): Q_c = h σ² (2π f_c)⁶ (positions measured)
    /// or h σ_v² (2π f_c)⁴ (velocities only), h = `interval_s`.
    pub bandwidth_hz: f64,
    /// Nominal sample interval h, s (sets Q_c only; the actual stamps may be non-uniform).
    pub interval_s: f64,
    /// Lag in samples at which segments are emitted (default ⌈2.5 / (f_c h)⌉).
    pub lag_samples: usize,
    /// Emitted segments kept for queries (default 1024).
    pub window: usize,
}

impl PositionConfig {
    /// Defaults for `joints` joints sampled every `interval_s` seconds (see the field docs).
    pub fn new(joints: usize, interval_s: f64) -> Self {
        Self {
            measured: Measured::Position,
            position_sigma: vec![revolute_encoder_sigma(DEFAULT_RESOLUTION_BITS); joints],
            velocity_sigma: vec![1e-3; joints],
            bandwidth_hz: DEFAULT_BANDWIDTH_HZ,
            interval_s,
            lag_samples: lag_for_bandwidth(DEFAULT_BANDWIDTH_HZ, interval_s),
            window: 1024,
        }
    }

    /// Joints configured.
    pub fn joints(&self) -> usize {
        self.position_sigma.len()
    }

    /// Q_c of `joint` (see `bandwidth_hz`).
    pub fn jerk_density(&self, joint: usize) -> f64 {
        if self.measured.position() {
            jerk_density_for_position(
                self.bandwidth_hz,
                self.position_sigma[joint],
                self.interval_s,
            )
        } else {
            jerk_density_for_velocity(
                self.bandwidth_hz,
                self.velocity_sigma[joint],
                self.interval_s,
            )
        }
    }

    /// The model of `joint`.
    pub fn model(&self, joint: usize) -> JointModel {
        JointModel {
            measured: self.measured,
            position_sigma: self.position_sigma[joint],
            velocity_sigma: self.velocity_sigma[joint],
            jerk_density: self.jerk_density(joint),
        }
    }

    /// Checks every value; the error names the first bad one.
    pub fn validate(&self) -> Result<(), PositionError> {
        let joints = self.joints();
        if joints == 0 {
            return Err(PositionError::WrongCount {
                what: "position σ (one per joint, at least one joint)",
                expected: 1,
                found: 0,
            });
        }
        if self.velocity_sigma.len() != joints {
            return Err(PositionError::WrongCount {
                what: "velocity σ (one per joint)",
                expected: joints,
                found: self.velocity_sigma.len(),
            });
        }
        let positive = |name, value: f64, expected| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(PositionError::BadParameter {
                    name,
                    value,
                    expected,
                })
            }
        };
        positive("bandwidth_hz", self.bandwidth_hz, "finite and > 0 Hz")?;
        positive("interval_s", self.interval_s, "finite and > 0 s")?;
        if self.bandwidth_hz * self.interval_s >= 0.5 {
            return Err(PositionError::BadParameter {
                name: "bandwidth_hz",
                value: self.bandwidth_hz,
                expected: "below the Nyquist frequency 1 / (2 interval_s)",
            });
        }
        if self.lag_samples > MAX_LAG_SAMPLES {
            return Err(PositionError::BadParameter {
                name: "lag_samples",
                value: self.lag_samples as f64,
                expected: "at most 65536",
            });
        }
        if self.window == 0 || self.window > MAX_WINDOW {
            return Err(PositionError::BadParameter {
                name: "window",
                value: self.window as f64,
                expected: "1 ..= 16777216 segments",
            });
        }
        for joint in 0..joints {
            let checks = [
                (
                    "position σ",
                    self.position_sigma[joint],
                    self.measured.position(),
                ),
                (
                    "velocity σ",
                    self.velocity_sigma[joint],
                    self.measured.velocity(),
                ),
                ("jerk density", self.jerk_density(joint), true),
            ];
            for (name, value, used) in checks {
                if used && !(value.is_finite() && value > 0.0) {
                    return Err(PositionError::BadJointParameter {
                        name,
                        joint,
                        value,
                        expected: "finite and > 0",
                    });
                }
            }
        }
        Ok(())
    }
}

/// The lag (samples) that follows lag ≈ 2.5 / f_c at interval `interval_s`.
pub fn lag_for_bandwidth(bandwidth_hz: f64, interval_s: f64) -> usize {
    let samples = (LAG_CUTOFF_PERIODS / (bandwidth_hz * interval_s)).ceil();
    if samples.is_finite() && samples >= 1.0 {
        (samples as usize).min(MAX_LAG_SAMPLES)
    } else {
        1
    }
}

/// σ of position samples estimated from the samples themselves (high-order divided
/// differences, robust to outliers; see [`crate::spline::smoothing::estimate_noise_sigma`]),
/// never below the rounding noise Δ/√12 of the resolution Δ the samples show
/// ([`resolution_of`]). For quantised encoder data on a moving joint the difference estimate
/// comes out near Δ/√12 by itself; on a joint that barely moves the rounding error is a slow
/// ramp, not white, and the differences see almost none of it (σ̂ ≈ 1e-18 was measured on a
/// joint at rest in the first 64 samples), which would make every later sample an outlier.
pub fn estimate_sigma(stamps_ns: &[i64], values: &[f64]) -> Result<f64, PositionError> {
    let first = stamps_ns.first().copied().unwrap_or(0);
    let knots_s: Vec<f64> = stamps_ns
        .iter()
        .map(|&t| (i128::from(t) - i128::from(first)) as f64 * 1e-9)
        .collect();
    let estimate = crate::spline::smoothing::estimate_noise_sigma(&knots_s, values)?;
    let rounding = resolution_of(values).map_or(0.0, |step| step / 12f64.sqrt());
    let sigma = estimate.sigma.max(rounding);
    if sigma.is_finite() && sigma > 0.0 {
        Ok(sigma)
    } else {
        Err(PositionError::BadParameter {
            name: "estimated σ",
            value: sigma,
            expected: "finite and > 0 (the samples are constant or exact)",
        })
    }
}

/// The smallest step the samples resolve: the smallest non-zero |second difference|. Quantised
/// samples of a smooth motion have second differences of a few whole steps (the motion's own,
/// a·h², is far below one step at encoder resolutions), so this is the step Δ; for unquantised
/// noisy samples it is a small fraction of σ and does not matter. Differences at the level of
/// floating-point rounding of the values are not steps. `None` if there is none.
pub fn resolution_of(values: &[f64]) -> Option<f64> {
    let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let rounding = 64.0 * f64::EPSILON * scale;
    values
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .filter(|d| *d > rounding)
        .fold(None, |min: Option<f64>, d| {
            Some(min.map_or(d, |m| m.min(d)))
        })
}
