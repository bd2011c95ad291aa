//! The pipeline's counters and their diagnostic_msgs form.
//!
//! Counters only, all functions of the input stream: the live node adds wall-clock figures
//! (rates, latencies) in a status of its own.

use super::validate::Rejection;
use crate::msgs::diagnostic_msgs::msg::{DiagnosticStatus, KeyValue};

/// Name of the pipeline's DiagnosticStatus.
pub const STATUS_NAME: &str = "hodyn: pipeline";

/// diagnostic_msgs/DiagnosticStatus levels.
pub const LEVEL_OK: u8 = 0;
pub const LEVEL_WARN: u8 = 1;

/// What the pipeline has seen and done since construction.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counters {
    /// Samples accepted into the fit (including those held for the smoothing block or a
    /// stamp jump and accepted later).
    pub accepted: u64,
    /// Rejected samples by reason, in [`Rejection::REASONS`] order.
    pub rejected: [u64; Rejection::REASONS.len()],
    /// Fits finished and restarted because of a gap longer than `input.max_gap`.
    pub gap_restarts: u64,
    /// Fits restarted by the reset service.
    pub resets: u64,
    /// Knots settled by the cap on unsettled knots rather than by the tolerance.
    pub forced_settles: u64,
    /// Output messages emitted (every kind).
    pub outputs: u64,
    /// Samples that ended in a fit too short to evaluate (fewer knots than the end conditions
    /// need before a gap, reset or finish): they produced no output.
    pub unfitted_samples: u64,
    /// Output groups not published (or published without energies and torques) because a
    /// value was not finite.
    pub non_finite_outputs: u64,
    /// Unsettled knots after the last sample: how far the settled segments lag the newest.
    pub settle_lag_knots: usize,
    /// Smoothing: rms of (sample − smoothed acceleration) over the settled knots.
    pub fit_residual_rms: Option<f64>,
    /// Smoothing: λ per tracked joint, once chosen.
    pub smoothing_lambdas: Vec<f64>,
    /// Joint states: joints of the input that are not tracked and ignored (how many names).
    pub ignored_joints: u64,
    /// Joint states: samples whose zero stamp was replaced by the receive time.
    pub stamp_fallbacks: u64,
    /// Joint states: estimates restarted after consecutive outliers that agreed.
    pub outlier_restarts: u64,
    /// Joint states: σ of the positions per tracked joint, once chosen.
    pub position_sigma: Vec<f64>,
    /// Joint states: the lag in samples, once the sample interval is known.
    pub lag_samples: usize,
    /// Joint states: the largest innovation of an accepted sample, in standard deviations of
    /// its prediction (how close valid data came to the outlier gate).
    pub max_innovation_sigmas: f64,
}

impl Counters {
    /// Rejected samples, all reasons.
    pub fn rejected_total(&self) -> u64 {
        self.rejected.iter().sum()
    }

    /// Rejected samples of one reason (a name of [`Rejection::REASONS`]; others count 0).
    pub fn rejected_by(&self, reason: &str) -> u64 {
        Rejection::REASONS
            .iter()
            .position(|r| *r == reason)
            .map_or(0, |i| self.rejected[i])
    }

    /// (reason, count) for every reason, zeros included.
    pub fn rejections(&self) -> impl Iterator<Item = (&'static str, u64)> + '_ {
        Rejection::REASONS
            .iter()
            .copied()
            .zip(self.rejected.iter().copied())
    }

    /// The counters as a DiagnosticStatus; WARN when samples were rejected since
    /// `rejected_before` (the total at the previous report). `joint_states`: with the position
    /// path's counters.
    pub fn status(
        &self,
        rejected_before: u64,
        joints: &[String],
        mode: &str,
        joint_states: bool,
    ) -> DiagnosticStatus {
        let kv = |key: &str, value: String| KeyValue {
            key: key.to_owned(),
            value,
        };
        let mut values = vec![
            kv("accepted", self.accepted.to_string()),
            kv("rejected", self.rejected_total().to_string()),
        ];
        for (reason, count) in self.rejections() {
            values.push(kv(&format!("rejected.{reason}"), count.to_string()));
        }
        values.extend([
            kv("gap_restarts", self.gap_restarts.to_string()),
            kv("resets", self.resets.to_string()),
            kv("forced_settles", self.forced_settles.to_string()),
            kv("outputs", self.outputs.to_string()),
            kv("unfitted_samples", self.unfitted_samples.to_string()),
            kv("non_finite_outputs", self.non_finite_outputs.to_string()),
            kv("settle_lag_knots", self.settle_lag_knots.to_string()),
            kv(
                "fit_residual_rms",
                self.fit_residual_rms
                    .map_or_else(String::new, |r| format!("{r:e}")),
            ),
        ]);
        if joint_states {
            values.extend([
                kv("ignored_joints", self.ignored_joints.to_string()),
                kv("stamp_fallbacks", self.stamp_fallbacks.to_string()),
                kv("outlier_restarts", self.outlier_restarts.to_string()),
                kv(
                    "position_sigma",
                    self.position_sigma
                        .iter()
                        .map(|s| format!("{s:e}"))
                        .collect::<Vec<_>>()
                        .join(","),
                ),
                kv("lag_samples", self.lag_samples.to_string()),
                kv(
                    "max_innovation_sigmas",
                    format!("{:.1}", self.max_innovation_sigmas),
                ),
            ]);
        }
        values.extend([kv("joints", joints.join(",")), kv("mode", mode.to_owned())]);
        let new_rejections = self.rejected_total().saturating_sub(rejected_before);
        let (level, message) = if new_rejections > 0 {
            (
                LEVEL_WARN,
                format!("{new_rejections} samples rejected since the last report"),
            )
        } else {
            (LEVEL_OK, "ok".to_owned())
        };
        DiagnosticStatus {
            level,
            name: STATUS_NAME.to_owned(),
            message,
            hardware_id: String::new(),
            values,
        }
    }
}
