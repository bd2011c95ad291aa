//! The outlier gate of the position path (docs/design.md#gaps-and-validation): a sample whose
//! innovation — measured minus predicted position (or velocity) — is beyond
//! [`OUTLIER_SIGMAS`] standard deviations of its prediction is rejected as `outlier`.
//!
//! The prediction is the estimator's own: the filter state at the newest knot moved over the
//! interval, x⁻ = F x, with variance S = (F P Fᵀ + Q)_ii + σ² (the Kalman filter's innovation
//! variance, [`crate::spline::position::model`]). For valid data from the model S would make
//! |ν|/√S a standard normal, and k = 6 would do; real motions are not the model's white-jerk
//! process (a sudden stop puts a jerk far beyond what Q_c expects into one sample), and the
//! quantisation error is not Gaussian. So k is set from measurement: over every motion of
//! `hodyn synth` through 16- and 20-bit encoders at 30 Hz … 1 kHz, with and without velocities
//! and stamp jitter, the largest |ν|/√S of valid samples is ~20 for the smooth motions and ~900
//! for `fanuc-sudden-stop` at 20 bits, whose snap steps are far from white jerk
//! (tests/pipeline_joint_states.rs prints and bounds it). k = 10⁴ keeps a factor 10 over that
//! and still rejects any glitch beyond ~0.03 rad at 20 bits (~0.4 rad at 16): a 100× position
//! jump of any joint not within a few mrad of zero.
//!
//! A joint that really jumps (a re-homed encoder, an angle wrapped by its driver) sends
//! samples that agree with each other but not with the estimate: after [`OUTLIER_RESTART`] in
//! a row the estimate restarts at the latest (the earlier ones stay rejected).

use super::Rejection;
use super::position_sample::PositionSample;
use crate::spline::position::PositionEstimator;
use crate::spline::position::model::{process_noise, transition, vector};

/// Gate width in standard deviations of the predicted measurement (see the module docs).
pub const OUTLIER_SIGMAS: f64 = 1e4;

/// Consecutive outliers after which the estimate restarts at the latest.
pub const OUTLIER_RESTART: usize = 3;

/// The gate, and the largest |ν|/√S of accepted samples (diagnostics: how close valid data
/// came to the gate).
#[derive(Clone, Debug, Default)]
pub struct Gate {
    pub max_ratio: f64,
}

impl Gate {
    /// `Err(Outlier)` if a measured value of `sample` is beyond the gate. Passes while the
    /// estimate is not ready (the start block) or the newest knot is unknown.
    pub fn check(
        &mut self,
        estimator: &PositionEstimator,
        joints: &[String],
        newest_ns: Option<i64>,
        sample: &PositionSample,
    ) -> Result<(), Rejection> {
        let Some(newest_ns) = newest_ns.filter(|_| estimator.ready()) else {
            return Ok(());
        };
        let h = (i128::from(sample.stamp_ns) - i128::from(newest_ns)) as f64 * 1e-9;
        let f = transition(h);
        let mut largest = 0.0f64;
        for j in 0..estimator.joint_count() {
            let (Some(model), Some(state), Some(cov)) = (
                estimator.model(j),
                estimator.state_at_lag(j, 0),
                estimator.cross_covariance_at_lag(j, 0),
            ) else {
                continue;
            };
            let predicted = f * vector(&state);
            let cov = f * cov * f.transpose() + process_noise(h, model.jerk_density);
            let measured = [
                (0, sample.positions.get(j), model.position_sigma),
                (1, sample.velocities.get(j), model.velocity_sigma),
            ];
            for (i, value, sigma) in measured {
                let Some(&value) = value else { continue };
                let limit = OUTLIER_SIGMAS * (cov[(i, i)] + sigma * sigma).sqrt();
                let innovation = (value - predicted[i]).abs();
                if innovation.is_nan() || innovation > limit {
                    return Err(Rejection::Outlier {
                        joint: joints.get(j).cloned().unwrap_or_default(),
                        value,
                        predicted: predicted[i],
                        limit,
                    });
                }
                largest = largest.max(innovation / limit * OUTLIER_SIGMAS);
            }
        }
        self.max_ratio = self.max_ratio.max(largest);
        Ok(())
    }
}
