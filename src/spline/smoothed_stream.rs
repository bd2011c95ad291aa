//! The streaming smoothing spline behind the [`AccelerationSpline`] seam, so that
//! [`QuinticStream`](super::QuinticStream) integrates the *smoothed* q'' exactly as it integrates
//! the interpolating one.
//!
//! [`StreamingSmoother`] does the work (banded LDLᵀ, decay-bound settling); this adapter adds
//! what the seam needs and the smoother does not keep: spacings from the stream's integer
//! stamps (so segment lengths match the ring's nanosecond durations), the raw samples of the
//! unsettled knots (for the fit residual), and restart after `settle_all` (the smoother refuses
//! pushes once finished, so [`reset`](AccelerationSpline::reset) rebuilds it with the same λ).
//!
//! End conditions: the smoothing spline is natural at both ends (q'''' = 0 at the first knot
//! and, provisionally, at the newest); `spline.start` and `spline.leading_edge` do not apply.
//! Take output at a lag (see the smoother's docs: the newest snaps are biased towards 0).

use super::cubic::AccelerationSpline;
use super::error::SplineError;
use super::smoothing::{SmoothingError, StreamingSmoother};

/// Settled knots the smoother keeps beyond the unsettled ones: the stream takes settled knots
/// right after each push, so a few suffice.
const SETTLED_CAPACITY: usize = 8;

/// A [`StreamingSmoother`] usable as the q'' solver of a [`QuinticStream`](super::QuinticStream).
#[derive(Debug, Clone)]
pub struct SmoothedStream {
    lambdas: Vec<f64>,
    settle_tolerance: f64,
    max_unsettled: usize,
    inner: StreamingSmoother,
    joints: usize,
    /// Ring by knot number modulo its length: spacing h_k ending at knot k, s.
    spacing_s: Vec<f64>,
    /// Same ring, per knot and joint (slot·joints + joint): the raw sample.
    sample: Vec<f64>,
    /// Returned for knots that are not held (never asked for by the stream).
    nan_row: Vec<f64>,
    /// Knots below this have been added to the residual.
    residual_upto: usize,
    residual_sum_sq: f64,
    residual_count: u64,
    /// Forced settles of smoothers replaced by earlier resets.
    forced_before: u64,
}

impl SmoothedStream {
    /// One λ per joint (from [`lambda_from_initial_block`](super::smoothing::lambda_from_initial_block)
    /// or a cutoff), the settle tolerance and the cap on unsettled knots.
    pub fn new(
        lambdas: &[f64],
        settle_tolerance: f64,
        max_unsettled: usize,
    ) -> Result<Self, SmoothingError> {
        let inner = StreamingSmoother::with_lambdas(
            lambdas,
            settle_tolerance,
            max_unsettled,
            SETTLED_CAPACITY,
        )?;
        let joints = lambdas.len();
        // Unsettled knots (≤ max_unsettled + 1) plus the anchor and the stream's finalized knot.
        let ring = max_unsettled + SETTLED_CAPACITY + 4;
        Ok(Self {
            lambdas: lambdas.to_vec(),
            settle_tolerance,
            max_unsettled,
            inner,
            joints,
            spacing_s: vec![0.0; ring],
            sample: vec![0.0; ring * joints],
            nan_row: vec![f64::NAN; joints],
            residual_upto: 0,
            residual_sum_sq: 0.0,
            residual_count: 0,
            forced_before: 0,
        })
    }

    /// λ per joint.
    pub fn lambdas(&self) -> &[f64] {
        &self.lambdas
    }

    /// Root mean square of (sample − smoothed value) over every settled knot since
    /// construction (all joints pooled), `None` before any knot settled.
    pub fn residual_rms(&self) -> Option<f64> {
        (self.residual_count > 0)
            .then(|| (self.residual_sum_sq / self.residual_count as f64).sqrt())
    }

    fn slot(&self, knot: usize) -> usize {
        knot % self.spacing_s.len()
    }

    fn add_residuals_upto(&mut self, settled: usize) {
        for knot in self.residual_upto..settled {
            for joint in 0..self.joints {
                let fitted = self.value(knot, joint);
                let raw = self.sample[self.slot(knot) * self.joints + joint];
                self.residual_sum_sq += (raw - fitted).powi(2);
                self.residual_count += 1;
            }
        }
        self.residual_upto = self.residual_upto.max(settled);
    }
}

/// The smoother's push errors in the seam's terms (the stream has already checked stamps).
fn push_error(err: SmoothingError, capacity: usize) -> SplineError {
    match err {
        SmoothingError::LengthMismatch {
            what,
            expected,
            got,
        } => SplineError::LengthMismatch {
            what,
            expected,
            found: got,
        },
        SmoothingError::NonFiniteSample { sample, joint } => SplineError::NonFiniteSample {
            joint,
            index: usize::try_from(sample).unwrap_or(usize::MAX),
            value: f64::NAN,
        },
        SmoothingError::InvalidInterval { sample, dt_s } => SplineError::NonIncreasingKnot {
            index: usize::try_from(sample).unwrap_or(usize::MAX).max(1),
            previous: 0.0,
            value: dt_s,
        },
        _ => SplineError::CapacityExceeded { capacity },
    }
}

impl AccelerationSpline for SmoothedStream {
    fn joint_count(&self) -> usize {
        self.joints
    }

    fn push(&mut self, spacing_s: f64, samples: &[f64]) -> Result<(), SplineError> {
        let knot = self.knot_count();
        self.inner
            .push(spacing_s, samples)
            .map_err(|err| push_error(err, self.spacing_s.len()))?;
        let slot = self.slot(knot);
        self.spacing_s[slot] = if knot == 0 { 0.0 } else { spacing_s };
        self.sample[slot * self.joints..(slot + 1) * self.joints].copy_from_slice(samples);
        Ok(())
    }

    /// The smoother solves at every push; this only accounts the newly settled knots.
    fn solve(&mut self) -> Result<(), SplineError> {
        let settled = self.settled_count();
        self.add_residuals_upto(settled);
        Ok(())
    }

    fn min_knots(&self) -> usize {
        2
    }

    fn knot_count(&self) -> usize {
        usize::try_from(self.inner.knot_count()).unwrap_or(usize::MAX)
    }

    fn settled_count(&self) -> usize {
        usize::try_from(self.inner.settled_count()).unwrap_or(usize::MAX)
    }

    fn forced_settle_count(&self) -> u64 {
        self.forced_before + self.inner.forced_settles().0
    }

    /// A row of NaN for a knot no longer (or not yet) held: the stream never asks for one.
    fn values_at(&self, knot: usize) -> &[f64] {
        self.inner.values_row(knot as u64).unwrap_or(&self.nan_row)
    }

    fn snaps_at(&self, knot: usize) -> &[f64] {
        self.inner.snaps_row(knot as u64).unwrap_or(&self.nan_row)
    }

    fn spacing(&self, knot: usize) -> f64 {
        self.spacing_s[self.slot(knot)]
    }

    fn release_before(&mut self, knot: usize) {
        self.inner.release_settled(knot as u64);
    }

    fn settle_all(&mut self) {
        self.inner.finish();
        let settled = self.settled_count();
        self.add_residuals_upto(settled);
    }

    fn reset(&mut self) {
        self.forced_before += self.inner.forced_settles().0;
        // The parameters were valid at construction, so rebuilding cannot fail; keep the old
        // smoother if it somehow does (its pushes would then report `Finished`).
        if let Ok(fresh) = StreamingSmoother::with_lambdas(
            &self.lambdas,
            self.settle_tolerance,
            self.max_unsettled,
            SETTLED_CAPACITY,
        ) {
            self.inner = fresh;
        }
        self.residual_upto = 0;
    }
}
