//! The start of a fit on joint-state input: the held block's spacing and positions set the
//! position estimator's interval, σ, cutoff and lag (docs/design.md#the-joint-state-estimator).

use super::position_path::{PositionPath, PositionSample};
use super::*;
use crate::config::{PositionLag, PositionNoise};
use crate::spline::position::{
    Measured, PositionConfig, PositionError, PositionEstimator, estimate_sigma, lag_for_bandwidth,
    revolute_encoder_sigma,
};
use joint_state::Fields;

/// Samples held at the start to measure the interval and, with `position.noise: auto`, σ.
pub fn block_samples(noise: PositionNoise) -> usize {
    match noise {
        PositionNoise::Auto => 64,
        _ => 8,
    }
}

/// Highest cutoff used, as a fraction of the sample rate (the model needs f_c h < 1/2).
pub const MAX_BANDWIDTH_FRACTION: f64 = 0.4;

impl Pipeline {
    /// Builds the estimator from the held block and pushes the block's samples.
    pub(super) fn position_start(&mut self, path: &mut PositionPath, out: &mut Vec<Output>) {
        let block = std::mem::take(&mut path.block);
        if block.len() < 2 {
            self.counters.unfitted_samples += block.len() as u64;
            return;
        }
        match self.position_config(path, &block) {
            Ok(config) => match PositionEstimator::new(config) {
                Ok(estimator) => path.estimator = Some(estimator),
                Err(e) => {
                    self.counters.rejected[Rejection::FitError {
                        message: String::new(),
                    }
                    .reason_index()] += block.len() as u64;
                    self.notices.push_back(Notice::EstimatorRefused {
                        message: e.to_string(),
                    });
                    return;
                }
            },
            Err(e) => {
                self.notices.push_back(Notice::EstimatorRefused {
                    message: e.to_string(),
                });
                return;
            }
        }
        for sample in &block {
            if let Err(rejection) = self.position_push(path, sample, out) {
                self.count_rejection(&rejection);
            }
        }
    }

    /// The estimator's settings from the parameters and the block's stamps and positions.
    fn position_config(
        &mut self,
        path: &PositionPath,
        block: &[PositionSample],
    ) -> Result<PositionConfig, PositionError> {
        let settings = &self.config.position;
        let fields = path.fields.unwrap_or(Fields {
            position: true,
            velocity: false,
        });
        let mut spacings: Vec<i64> = block
            .windows(2)
            .map(|w| w[1].stamp_ns - w[0].stamp_ns)
            .collect();
        spacings.sort_unstable();
        let interval_s = spacings[spacings.len() / 2] as f64 * 1e-9;
        let joints = self.joints.len();
        let mut config = PositionConfig::new(joints, interval_s);
        config.measured = match (fields.position, fields.velocity) {
            (true, true) => Measured::PositionVelocity,
            (false, true) => Measured::Velocity,
            _ => Measured::Position,
        };
        config.velocity_sigma = vec![settings.velocity_noise; joints];
        config.position_sigma = match settings.noise {
            PositionNoise::Sigma(sigma) => vec![sigma; joints],
            PositionNoise::ResolutionBits(bits) => vec![revolute_encoder_sigma(bits); joints],
            PositionNoise::Auto if fields.position => {
                let stamps: Vec<i64> = block.iter().map(|s| s.stamp_ns).collect();
                let estimates: Vec<Option<f64>> = (0..joints)
                    .map(|j| {
                        let values: Vec<f64> = block.iter().map(|s| s.positions[j]).collect();
                        estimate_sigma(&stamps, &values).ok()
                    })
                    .collect();
                // A joint that did not move (or moved exactly) in the block has no noise to
                // measure: it takes the smallest estimate of the others, else the default.
                let fallback = estimates
                    .iter()
                    .flatten()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                let fallback = if fallback.is_finite() {
                    fallback
                } else {
                    config.position_sigma[0]
                };
                estimates.iter().map(|e| e.unwrap_or(fallback)).collect()
            }
            PositionNoise::Auto => config.position_sigma.clone(),
        };
        self.counters
            .position_sigma
            .clone_from(&config.position_sigma);
        let limit_hz = MAX_BANDWIDTH_FRACTION / interval_s;
        config.bandwidth_hz = settings.bandwidth_hz;
        if config.bandwidth_hz > limit_hz {
            self.notices.push_back(Notice::BandwidthLimited {
                configured_hz: settings.bandwidth_hz,
                used_hz: limit_hz,
            });
            config.bandwidth_hz = limit_hz;
        }
        config.lag_samples = match settings.lag {
            PositionLag::Auto => lag_for_bandwidth(config.bandwidth_hz, interval_s),
            PositionLag::Seconds(s) => (s / interval_s).round() as usize,
            PositionLag::Samples(n) => n,
        };
        self.counters.lag_samples = config.lag_samples;
        config.window = self.config.spline_window;
        config.validate()?;
        Ok(config)
    }
}
