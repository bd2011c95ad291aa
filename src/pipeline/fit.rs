//! The fit the pipeline drives: a [`QuinticStream`] over either the exact interpolating cubic
//! or the streaming smoother, chosen by `spline.smoothing`.

use crate::config::{EndKind, HodynConfig};
use crate::spline::cubic::{AccelerationSpline, InterpolatingSpline};
use crate::spline::error::{SplineError, StreamError};
use crate::spline::smoothing::{Smoothing, SmoothingError};
use crate::spline::{EndCondition, QuinticStream, SmoothedStream, StreamConfig};

/// Cap on unsettled knots with smoothing: the decay bound settles within ~40 knots at the
/// benchmark's automatic λ; stronger smoothing decays more slowly.
pub const SMOOTHING_MAX_UNSETTLED: usize = 128;

/// Samples held at the start of a smoothed run to choose λ (`lambda_from_initial_block`):
/// the noise estimate needs ≥ 10; 32 is about one second at 30 Hz.
pub const SMOOTHING_BLOCK_SAMPLES: usize = 32;

/// The q'' solver of the pipeline's stream.
// One solver per pipeline, on the hot path: no boxing for the size difference.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Solver {
    Exact(InterpolatingSpline),
    Smoothed(SmoothedStream),
}

macro_rules! delegate {
    ($self:ident, $s:ident => $body:expr) => {
        match $self {
            Solver::Exact($s) => $body,
            Solver::Smoothed($s) => $body,
        }
    };
}

impl AccelerationSpline for Solver {
    // #[inline]: called per knot and joint in the stream's inner loops.
    #[inline]
    fn joint_count(&self) -> usize {
        delegate!(self, s => s.joint_count())
    }
    #[inline]
    fn push(&mut self, spacing_s: f64, samples: &[f64]) -> Result<(), SplineError> {
        delegate!(self, s => s.push(spacing_s, samples))
    }
    #[inline]
    fn solve(&mut self) -> Result<(), SplineError> {
        delegate!(self, s => s.solve())
    }
    #[inline]
    fn min_knots(&self) -> usize {
        delegate!(self, s => s.min_knots())
    }
    #[inline]
    fn knot_count(&self) -> usize {
        delegate!(self, s => s.knot_count())
    }
    #[inline]
    fn settled_count(&self) -> usize {
        delegate!(self, s => s.settled_count())
    }
    #[inline]
    fn forced_settle_count(&self) -> u64 {
        delegate!(self, s => s.forced_settle_count())
    }
    #[inline]
    fn values_at(&self, knot: usize) -> &[f64] {
        delegate!(self, s => s.values_at(knot))
    }
    #[inline]
    fn snaps_at(&self, knot: usize) -> &[f64] {
        delegate!(self, s => s.snaps_at(knot))
    }
    #[inline]
    fn spacing(&self, knot: usize) -> f64 {
        delegate!(self, s => s.spacing(knot))
    }
    #[inline]
    fn release_before(&mut self, knot: usize) {
        delegate!(self, s => s.release_before(knot))
    }
    #[inline]
    fn settle_all(&mut self) {
        delegate!(self, s => s.settle_all())
    }
    #[inline]
    fn reset(&mut self) {
        delegate!(self, s => s.reset())
    }
}

pub type Fit = QuinticStream<Solver>;

fn end_condition(kind: EndKind, value: f64) -> EndCondition {
    match kind {
        EndKind::Jerk => EndCondition::Jerk(value),
        EndKind::Snap => EndCondition::Snap(value),
        EndKind::NotAKnot => EndCondition::NotAKnot,
    }
}

/// The stream settings of `config` for `joints` joints starting at (q, q').
pub fn stream_config(
    config: &HodynConfig,
    smoothing: Smoothing,
    position: &[f64],
    velocity: &[f64],
) -> StreamConfig {
    let mut stream = StreamConfig::new(position.len());
    stream.start = end_condition(config.spline_start, config.spline_start_value);
    stream.leading_edge = end_condition(config.spline_leading_edge, 0.0);
    stream.settle_tolerance = config.spline_settle_tolerance;
    stream.window = config.spline_window;
    stream.lag_samples = config.spline_lag_samples;
    stream.initial_position = position.to_vec();
    stream.initial_velocity = velocity.to_vec();
    if smoothing != Smoothing::Off {
        stream.max_unsettled = SMOOTHING_MAX_UNSETTLED;
    }
    stream
}

/// Why a fit could not be built from its settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error(transparent)]
    Spline(#[from] SplineError),
    #[error(transparent)]
    Smoothing(#[from] SmoothingError),
    #[error(transparent)]
    Stream(#[from] StreamError),
}

/// A new fit: exact when `lambdas` is `None`, smoothed with those λ otherwise.
pub fn build_fit(stream: StreamConfig, lambdas: Option<&[f64]>) -> Result<Fit, FitError> {
    let solver = match lambdas {
        None => Solver::Exact(InterpolatingSpline::new(
            stream.initial_position.len(),
            InterpolatingSpline::capacity_for(stream.max_unsettled),
            stream.cubic(),
        )?),
        Some(lambdas) => Solver::Smoothed(SmoothedStream::new(
            lambdas,
            stream.settle_tolerance,
            stream.max_unsettled,
        )?),
    };
    Ok(QuinticStream::with_solver(solver, stream)?)
}

/// [`build_fit`] with the error as text, for callers that keep errors as text; new code
/// calls [`build_fit`].
pub fn new_fit(stream: StreamConfig, lambdas: Option<&[f64]>) -> Result<Fit, String> {
    build_fit(stream, lambdas).map_err(|e| e.to_string())
}
