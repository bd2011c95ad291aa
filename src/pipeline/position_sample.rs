//! One accepted joint-state sample of the position path, in tracked order.

/// One accepted sample in tracked order.
#[derive(Clone, Debug, Default)]
pub(super) struct PositionSample {
    pub stamp_ns: i64,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub frame_id: String,
}
