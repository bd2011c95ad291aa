//! The position path's state inside the [`Pipeline`](super::Pipeline): the estimator, the
//! samples held at its start, the gap rule's held sample and the outlier gate.

use super::joint_state::Fields;
use super::position_gate::Gate;
pub(super) use super::position_sample::PositionSample;
use crate::spline::position::PositionEstimator;

/// The position path's state inside the [`Pipeline`].
pub(super) struct PositionPath {
    pub estimator: Option<PositionEstimator>,
    /// What the samples measure, fixed by the first valid message (`position.use_velocity`).
    pub fields: Option<Fields>,
    pub block: Vec<PositionSample>,
    pub held: Option<PositionSample>,
    pub sample: PositionSample,
    pub order: Vec<usize>,
    /// Whether the next emitted segment is the first of its fit (its start knot is output too).
    pub fit_start: bool,
    pub reported_untracked: bool,
    pub reported_fallback: bool,
    pub gate: Gate,
    /// Consecutive outlier rejections (reset by an accepted sample).
    pub outliers_in_a_row: usize,
}

impl PositionPath {
    pub fn new() -> Self {
        Self {
            estimator: None,
            fields: None,
            block: Vec::new(),
            held: None,
            sample: PositionSample::default(),
            order: Vec::new(),
            fit_start: true,
            reported_untracked: false,
            reported_fallback: false,
            gate: Gate::default(),
            outliers_in_a_row: 0,
        }
    }
}
