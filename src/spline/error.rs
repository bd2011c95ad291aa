//! Errors of the spline fits. Indices are knot (sample) indices from 0; joints by index.

use super::boundary::EndCondition;

/// Why a batch fit, an evaluation or the acceleration-spline solver refused its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplineError {
    #[error(
        "{knots} knots ({intervals} intervals) are too few for start {start} and end {end}: they need at least {needed} knots"
    , intervals = knots.saturating_sub(1))]
    TooFewKnots {
        knots: usize,
        needed: usize,
        start: EndCondition,
        end: EndCondition,
    },
    #[error("knot {index} at t = {value} s is not after knot {previous_index} at t = {previous} s: times must strictly increase", previous_index = index - 1)]
    NonIncreasingKnot {
        index: usize,
        previous: f64,
        value: f64,
    },
    #[error("knot {index} has a non-finite time {value}")]
    NonFiniteKnot { index: usize, value: f64 },
    #[error("acceleration of joint {joint} at knot {index} is not finite ({value})")]
    NonFiniteSample {
        joint: usize,
        index: usize,
        value: f64,
    },
    #[error("{what}: expected {expected} values, got {found}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    #[error("{what} is not finite ({value})")]
    NonFiniteParameter { what: &'static str, value: f64 },
    #[error("a fit needs at least one joint")]
    NoJoints,
    #[error("t = {t} s is outside the fitted range [{start}, {end}] s (no extrapolation)")]
    OutOfRange { t: f64, start: f64, end: f64 },
    #[error("joint index {joint} out of range: the fit has {joints} joints")]
    NoSuchJoint { joint: usize, joints: usize },
    #[error("settle tolerance {0} must be in [0, 1)")]
    BadSettleTolerance(f64),
    #[error("max unsettled knots {0} must be at least 2")]
    BadMaxUnsettled(usize),
    #[error(
        "solver storage of {capacity} knots exceeded (release settled knots before pushing more)"
    )]
    CapacityExceeded { capacity: usize },
}

/// Why the streaming fit refused a sample, a configuration or a query.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StreamError {
    #[error(
        "sample stamp {stamp_ns} ns is not after the previous one {previous_ns} ns: stamps must strictly increase"
    )]
    NonIncreasingStamp { previous_ns: i64, stamp_ns: i64 },
    #[error("sample has {found} accelerations, the stream has {expected} joints")]
    WrongJointCount { expected: usize, found: usize },
    #[error("acceleration of joint {joint} at stamp {stamp_ns} ns is not finite ({value})")]
    NonFiniteSample {
        joint: usize,
        stamp_ns: i64,
        value: f64,
    },
    #[error("stamp {stamp_ns} ns is outside the buffered range [{start_ns}, {end_ns}] ns")]
    OutOfRange {
        stamp_ns: i64,
        start_ns: i64,
        end_ns: i64,
    },
    #[error("no fit yet: {knots} knots received, the end conditions need {needed}")]
    NotReady { knots: usize, needed: usize },
    #[error("{name} = {value} is out of range: {expected}")]
    BadParameter {
        name: &'static str,
        value: usize,
        expected: &'static str,
    },
    #[error("the fit was finished: reset it (with the state to start from) before pushing again")]
    Finished,
    #[error(transparent)]
    Spline(#[from] SplineError),
}
