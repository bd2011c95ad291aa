//! The settings of a [`QuinticStream`](super::QuinticStream) and what one push reports.

use crate::spline::boundary::EndCondition;
use crate::spline::cubic::CubicConfig;

/// Seconds per nanosecond.
pub(super) const S_PER_NS: f64 = 1e-9;
/// Largest accepted `window` (segments).
pub(super) const MAX_WINDOW: usize = 1 << 24;
/// Largest accepted `max_unsettled` and `lag_samples`.
pub(super) const MAX_UNSETTLED: usize = 1 << 16;

/// Settings of a [`QuinticStream`]. [`StreamConfig::new`] gives the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamConfig {
    /// Condition at the first knot (after construction or a reset). Default `Jerk(0.0)`.
    pub start: EndCondition,
    /// Condition at the newest knot, re-applied at every push. Default not-a-knot (a natural
    /// leading edge forces the newest snap to its value: badly biased at small lag).
    pub leading_edge: EndCondition,
    /// Relative settle tolerance (default 1e-10): a knot settles when a change X of the newest
    /// knot snap could move its snap by at most `settle_tolerance · X`.
    pub settle_tolerance: f64,
    /// Hard cap on unsettled knots (default 64); the oldest beyond it is settled by force
    /// and counted ([`QuinticStream::forced_settle_count`]). With |c'| < 1/2 the tolerance
    /// 1e-10 is always reached within 34 knots, so the cap only bites for smaller tolerances.
    pub max_unsettled: usize,
    /// Settled segments kept for queries (default 1024); older ones are handed out through
    /// [`QuinticStream::dropped_segments`].
    pub window: usize,
    /// Output knot lag in samples behind the newest (default 1).
    pub lag_samples: usize,
    /// q at the first knot, per joint (default zeros).
    pub initial_position: Vec<f64>,
    /// q' at the first knot, per joint (default zeros).
    pub initial_velocity: Vec<f64>,
}

impl StreamConfig {
    /// Defaults for `joints` joints (see the field docs).
    pub fn new(joints: usize) -> Self {
        Self {
            start: EndCondition::Jerk(0.0),
            leading_edge: EndCondition::NotAKnot,
            settle_tolerance: 1e-10,
            max_unsettled: 64,
            window: 1024,
            lag_samples: 1,
            initial_position: vec![0.0; joints],
            initial_velocity: vec![0.0; joints],
        }
    }

    /// The matching settings of the exact interpolating cubic.
    pub fn cubic(&self) -> CubicConfig {
        CubicConfig {
            start: self.start,
            leading_edge: self.leading_edge,
            settle_tolerance: self.settle_tolerance,
            max_unsettled: self.max_unsettled,
        }
    }
}

/// Whether a segment is final or may still move with later samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentStatus {
    /// Settled: in the ring, final within the settle tolerance.
    Settled,
    /// Between the last settled knot and the newest: recomputed at every push.
    Provisional,
}

/// What one push did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PushOutcome {
    /// Whether the fit exists yet (enough knots for the end conditions).
    pub ready: bool,
    /// Segments that settled in this push (the newest ones in the ring).
    pub newly_settled: usize,
    /// Segments that left the ring in this push ([`QuinticStream::dropped_segments`]).
    pub dropped: usize,
}
