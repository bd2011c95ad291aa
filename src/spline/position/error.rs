//! Errors of the position/velocity estimator. Joints by index from 0, stamps in ns.

/// Why the estimator refused a configuration, a start state or a sample. A refused sample
/// leaves the estimator exactly as it was.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PositionError {
    #[error("{name} = {value} is out of range: {expected}")]
    BadParameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("{name} of joint {joint} = {value} is out of range: {expected}")]
    BadJointParameter {
        name: &'static str,
        joint: usize,
        value: f64,
        expected: &'static str,
    },
    #[error("{what}: expected {expected} values, got {found}")]
    WrongCount {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    #[error("{what} of joint {joint} at stamp {stamp_ns} ns is not finite ({value})")]
    NonFiniteSample {
        what: &'static str,
        joint: usize,
        stamp_ns: i64,
        value: f64,
    },
    #[error("start state of joint {joint} is not finite: {state:?}")]
    NonFiniteStart { joint: usize, state: [f64; 3] },
    #[error(
        "sample stamp {stamp_ns} ns is not after the previous one {previous_ns} ns: stamps must strictly increase"
    )]
    NonIncreasingStamp { previous_ns: i64, stamp_ns: i64 },
    #[error(
        "joint {joint}: the estimate at stamp {stamp_ns} ns is not finite (a {interval_s} s interval; restart after a gap)"
    )]
    NumericalOverflow {
        joint: usize,
        stamp_ns: i64,
        interval_s: f64,
    },
    #[error(
        "joint {joint}: the start block ending at stamp {stamp_ns} ns is numerically singular (stamps {min_interval_ns} ns apart)"
    )]
    SingularStart {
        joint: usize,
        stamp_ns: i64,
        min_interval_ns: i64,
    },
    #[error("the estimate was finished: restart it before pushing again")]
    Finished,
    #[error("noise estimate: {0}")]
    NoiseEstimate(#[from] crate::spline::smoothing::SmoothingError),
    #[error("{what}: {found} samples, need at least {needed}")]
    TooFewSamples {
        what: &'static str,
        needed: usize,
        found: usize,
    },
}
