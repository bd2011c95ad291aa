//! The cubic spline of the accelerations, q'', solved incrementally: the seam between
//! "which cubic goes through (or near) the samples" and the quintic integration.
//!
//! [`AccelerationSpline`] is what the quintic needs from it: knots pushed one at a time,
//! a (value, snap) pair per knot and joint, and how many leading knots are final. The exact
//! interpolant ([`InterpolatingSpline`], here) and a smoothing spline (banded LDLᵀ, to come)
//! both fit behind it; the batch fit and the streaming fit drive the same implementation,
//! so their arithmetic is identical up to the leading edge.

use super::boundary::{EndCondition, min_intervals};
use super::error::SplineError;

/// A cubic spline of the accelerations built knot by knot (see the module docs).
///
/// Knots are numbered from 0 since the last [`reset`](Self::reset). The value and snap of a
/// knot are available from the oldest retained knot (see
/// [`release_before`](Self::release_before)) to the newest.
///
/// Contract for implementations (what [`QuinticStream`](super::stream::QuinticStream)
/// relies on):
/// - `settled_count` never decreases between resets; values and snaps of settled knots no
///   longer change; after every `solve`, `knot_count − settled_count ≤ max_unsettled` of
///   the stream's configuration (the stream sizes its stamp ring by it and refuses a solver
///   that outruns it);
/// - knots from the `release_before` point to the newest stay readable, each as one
///   contiguous row of joints (`values_at`, `snaps_at`);
/// - push and solve allocate nothing after construction.
///
/// A smoothing spline implements it with fitted values ≠ samples and its own settle bound.
pub trait AccelerationSpline {
    /// Joints sharing the knots.
    fn joint_count(&self) -> usize;
    /// Appends one knot `spacing_s` seconds after the previous one (ignored for the first
    /// knot) with one sample per joint. Cost O(joints).
    fn push(&mut self, spacing_s: f64, samples: &[f64]) -> Result<(), SplineError>;
    /// Applies the leading-edge condition at the newest knot, updates the unsettled knots
    /// and advances the settled count. Cost O(unsettled knots · joints).
    fn solve(&mut self) -> Result<(), SplineError>;
    /// Knots needed before [`solve`](Self::solve) succeeds.
    fn min_knots(&self) -> usize;
    /// Knots pushed since the last reset.
    fn knot_count(&self) -> usize;
    /// Leading knots whose value and snap are final (no longer changed by `solve`).
    fn settled_count(&self) -> usize;
    /// Knots settled by the hard cap on unsettled knots rather than by the tolerance.
    fn forced_settle_count(&self) -> u64;
    /// Whether a knot's value never changes after its push (exact interpolation: the value is
    /// the sample), so the stream may keep terms built from values and spacings alone.
    fn values_are_final(&self) -> bool {
        false
    }
    /// Fitted acceleration q'' at `knot` (the sample itself when interpolating).
    fn value(&self, knot: usize, joint: usize) -> f64 {
        self.values_at(knot)[joint]
    }
    /// Knot snap q'''' (second derivative of the cubic) at `knot`.
    fn snap(&self, knot: usize, joint: usize) -> f64 {
        self.snaps_at(knot)[joint]
    }
    /// Spacing t_knot − t_(knot−1) in seconds (0 for knot 0).
    fn spacing(&self, knot: usize) -> f64;
    /// Fitted accelerations of every joint at `knot` (one contiguous row).
    fn values_at(&self, knot: usize) -> &[f64];
    /// Knot snaps of every joint at `knot` (one contiguous row).
    fn snaps_at(&self, knot: usize) -> &[f64];
    /// The caller no longer needs knots before `knot`; their storage may be reused.
    fn release_before(&mut self, knot: usize);
    /// Settles every knot as it stands (the leading-edge condition becomes the end
    /// condition). Call after a final [`solve`](Self::solve).
    fn settle_all(&mut self);
    /// Forgets all knots; the next push is knot 0 again.
    fn reset(&mut self);
}

/// Rows `row` (mutable) and `other` (≠ `row`) of `len` values each of `values`.
fn row_and_other(values: &mut [f64], row: usize, other: usize, len: usize) -> (&mut [f64], &[f64]) {
    if row < other {
        let (low, high) = values.split_at_mut(other);
        (&mut low[row..row + len], &high[..len])
    } else {
        let (low, high) = values.split_at_mut(row);
        (&mut high[..len], &low[other..other + len])
    }
}

/// Settings of an [`InterpolatingSpline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicConfig {
    /// Condition at knot 0.
    pub start: EndCondition,
    /// Condition at the newest knot, applied at every solve.
    pub leading_edge: EndCondition,
    /// A knot settles when a change X of the newest knot snap can move it by at most
    /// `settle_tolerance · X` (relative; see [`InterpolatingSpline`]).
    pub settle_tolerance: f64,
    /// Hard cap on unsettled knots (including the newest); beyond it the oldest is settled
    /// by force and counted.
    pub max_unsettled: usize,
}

/// The exact interpolating cubic spline of the accelerations
/// (docs/design.md#the-acceleration-spline), solved by a Thomas sweep that grows by one row per
/// knot.
///
/// Forward elimination turns row k into M_k = d'_k − c'_k·M_(k+1). The newest knot's snap
/// M_n comes from the leading-edge condition (a temporary last row), and back-substitution
/// runs from it. A later change X of M_n moves M_k by P_k·X with P_k = Π_(j=k..n−1) |c'_j|
/// (|c'_j| < 1/2 for every interior row; ≈ 0.268 for uniform spacing). Knot k is settled once
/// P_k ≤ `settle_tolerance`; P only shrinks as knots arrive, so this is final.
///
/// Storage is a ring of `capacity` knots (rounded up to a power of two) indexed by knot
/// number modulo capacity, one contiguous row of joints per knot: no allocation after
/// construction.
#[derive(Debug, Clone)]
pub struct InterpolatingSpline {
    config: CubicConfig,
    joints: usize,
    capacity: usize,
    knot_count: usize,
    settled: usize,
    retained_from: usize,
    forced: u64,
    /// Per knot: spacing h_k ending at it.
    spacing: Vec<f64>,
    /// Per knot: eliminated super-diagonal c'_k.
    c_prime: Vec<f64>,
    /// Per knot: scratch for the settle bound P_k.
    bound: Vec<f64>,
    /// Per knot and joint (slot·joints + joint): sample, eliminated right side d'_k, snap M_k.
    sample: Vec<f64>,
    d_prime: Vec<f64>,
    snap: Vec<f64>,
}

impl InterpolatingSpline {
    /// A solver for `joints` joints that retains at most `capacity` knots.
    pub fn new(joints: usize, capacity: usize, config: CubicConfig) -> Result<Self, SplineError> {
        if joints == 0 {
            return Err(SplineError::NoJoints);
        }
        if !(0.0..1.0).contains(&config.settle_tolerance) {
            return Err(SplineError::BadSettleTolerance(config.settle_tolerance));
        }
        if config.max_unsettled < 2 {
            return Err(SplineError::BadMaxUnsettled(config.max_unsettled));
        }
        for (what, condition) in [
            ("start value", config.start),
            ("leading-edge value", config.leading_edge),
        ] {
            if let Some(value) = condition.value()
                && !value.is_finite()
            {
                return Err(SplineError::NonFiniteParameter { what, value });
            }
        }
        let capacity = capacity.max(4).next_power_of_two();
        Ok(Self {
            config,
            joints,
            capacity,
            knot_count: 0,
            settled: 0,
            retained_from: 0,
            forced: 0,
            spacing: vec![0.0; capacity],
            c_prime: vec![0.0; capacity],
            bound: vec![0.0; capacity],
            sample: vec![0.0; capacity * joints],
            d_prime: vec![0.0; capacity * joints],
            snap: vec![0.0; capacity * joints],
        })
    }

    /// Storage a streaming solver with this cap on unsettled knots needs.
    pub fn capacity_for(max_unsettled: usize) -> usize {
        max_unsettled + 4
    }

    /// The settings.
    pub fn config(&self) -> &CubicConfig {
        &self.config
    }

    #[inline]
    fn slot(&self, knot: usize) -> usize {
        knot & (self.capacity - 1)
    }

    #[inline]
    fn at(&self, knot: usize, joint: usize) -> usize {
        self.slot(knot) * self.joints + joint
    }

    /// Eliminates row `r` once knot r+1 is present.
    fn eliminate_row(&mut self, r: usize) {
        let joints = self.joints;
        if r == 0 {
            let h1 = self.spacing[self.slot(1)];
            let s0 = self.slot(0);
            match self.config.start {
                EndCondition::Snap(v) => {
                    self.c_prime[s0] = 0.0;
                    for j in 0..joints {
                        self.d_prime[s0 * joints + j] = v;
                    }
                }
                EndCondition::Jerk(v) => {
                    // h1/3·M0 + h1/6·M1 = (a1 − a0)/h1 − v
                    self.c_prime[s0] = 0.5;
                    for j in 0..joints {
                        let slope = (self.sample[self.at(1, j)] - self.sample[self.at(0, j)]) / h1;
                        self.d_prime[s0 * joints + j] = 3.0 * (slope - v) / h1;
                    }
                }
                // M0 is derived from M1, M2 at back-substitution; row 1 absorbs the condition.
                EndCondition::NotAKnot => self.c_prime[s0] = f64::NAN,
            }
            return;
        }
        let h_left = self.spacing[self.slot(r)];
        let h_right = self.spacing[self.slot(r + 1)];
        let (sr, sp) = (self.slot(r), self.slot(r - 1));
        let modified_first_row = r == 1 && self.config.start == EndCondition::NotAKnot;
        let (alpha, denominator, gamma) = if modified_first_row {
            // Row 1 with M0 = ((h1 + h2)·M1 − h1·M2)/h2 substituted.
            let beta = (h_left + h_right) * (h_left + 2.0 * h_right) / (6.0 * h_right);
            let gamma = (h_right * h_right - h_left * h_left) / (6.0 * h_right);
            (0.0, beta, gamma)
        } else {
            let alpha = h_left / 6.0;
            let beta = (h_left + h_right) / 3.0;
            (alpha, beta - alpha * self.c_prime[sp], h_right / 6.0)
        };
        self.c_prime[sr] = gamma / denominator;
        // Shared reciprocals: one division per knot, not per joint.
        let (inv_left, inv_right, inv_denominator) =
            (1.0 / h_left, 1.0 / h_right, 1.0 / denominator);
        let alpha = if modified_first_row { 0.0 } else { alpha };
        let sn = self.slot(r + 1);
        for j in 0..joints {
            let a_prev = self.sample[sp * joints + j];
            let a_here = self.sample[sr * joints + j];
            let a_next = self.sample[sn * joints + j];
            let rhs = (a_next - a_here) * inv_right - (a_here - a_prev) * inv_left;
            let carried = alpha * self.d_prime[sp * joints + j];
            self.d_prime[sr * joints + j] = (rhs - carried) * inv_denominator;
        }
    }

    /// Sets M_n of every joint from the leading-edge condition and the eliminated rows
    /// n−1, n−2.
    fn apply_leading_edge(&mut self, n: usize) {
        let joints = self.joints;
        let h_n = self.spacing[self.slot(n)];
        let (sn, s1) = (self.slot(n), self.slot(n - 1));
        let c1 = self.c_prime[s1];
        match self.config.leading_edge {
            EndCondition::Snap(v) => self.snap[sn * joints..(sn + 1) * joints].fill(v),
            EndCondition::Jerk(v) => {
                // h_n/6·M_(n−1) + h_n/3·M_n = v − (a_n − a_(n−1))/h_n
                let inv_h = 1.0 / h_n;
                let inv = 1.0 / (h_n / 3.0 - h_n * c1 / 6.0);
                for j in 0..joints {
                    let slope =
                        (self.sample[sn * joints + j] - self.sample[s1 * joints + j]) * inv_h;
                    let d1 = self.d_prime[s1 * joints + j];
                    self.snap[sn * joints + j] = (v - slope - h_n * d1 / 6.0) * inv;
                }
            }
            EndCondition::NotAKnot => {
                // h_n·M_(n−2) − (h_(n−1) + h_n)·M_(n−1) + h_(n−1)·M_n = 0
                let h_prev = self.spacing[s1];
                let s2 = self.slot(n - 2);
                let k = h_n * self.c_prime[s2] + h_prev + h_n;
                let inv = 1.0 / (k * c1 + h_prev);
                for j in 0..joints {
                    let (d1, d2) = (self.d_prime[s1 * joints + j], self.d_prime[s2 * joints + j]);
                    self.snap[sn * joints + j] = (k * d1 - h_n * d2) * inv;
                }
            }
        }
    }
}

impl AccelerationSpline for InterpolatingSpline {
    fn joint_count(&self) -> usize {
        self.joints
    }

    fn values_are_final(&self) -> bool {
        true
    }

    fn push(&mut self, spacing_s: f64, samples: &[f64]) -> Result<(), SplineError> {
        if samples.len() != self.joints {
            return Err(SplineError::LengthMismatch {
                what: "samples of one knot",
                expected: self.joints,
                found: samples.len(),
            });
        }
        let knot = self.knot_count;
        if knot + 1 - self.retained_from > self.capacity {
            return Err(SplineError::CapacityExceeded {
                capacity: self.capacity,
            });
        }
        let slot = self.slot(knot);
        self.spacing[slot] = if knot == 0 { 0.0 } else { spacing_s };
        self.sample[slot * self.joints..(slot + 1) * self.joints].copy_from_slice(samples);
        self.knot_count += 1;
        if knot >= 1 {
            self.eliminate_row(knot - 1);
        }
        Ok(())
    }

    fn solve(&mut self) -> Result<(), SplineError> {
        if self.knot_count < self.min_knots() {
            return Err(SplineError::TooFewKnots {
                knots: self.knot_count,
                needed: self.min_knots(),
                start: self.config.start,
                end: self.config.leading_edge,
            });
        }
        let n = self.knot_count - 1;
        if self.settled > n {
            return Ok(());
        }
        let joints = self.joints;
        let derived_first = self.config.start == EndCondition::NotAKnot;
        // Back-substitution over the unsettled knots, newest first; joints innermost
        // (contiguous rows).
        self.apply_leading_edge(n);
        let lowest = self.settled.max(usize::from(derived_first));
        for k in (lowest..n).rev() {
            let (slot, above) = (self.slot(k), self.slot(k + 1));
            let c = self.c_prime[slot];
            let (row, row_above) = (slot * joints, above * joints);
            // (Whole rows, zipped: no bounds check per joint on this per-push path.)
            let (snaps, snaps_above) = row_and_other(&mut self.snap, row, row_above, joints);
            let d_row = &self.d_prime[row..row + joints];
            for ((m, &d), &m_above) in snaps.iter_mut().zip(d_row).zip(snaps_above) {
                *m = d - c * m_above;
            }
        }
        if derived_first && self.settled == 0 {
            let (h1, h2) = (self.spacing[self.slot(1)], self.spacing[self.slot(2)]);
            for j in 0..joints {
                let (m1, m2) = (self.snap[self.at(1, j)], self.snap[self.at(2, j)]);
                let at0 = self.at(0, j);
                self.snap[at0] = ((h1 + h2) * m1 - h1 * m2) / h2;
            }
        }
        // Settling: bound_k = Π_(j=k..n−1) |c'_j| from the newest down to the frontier, then
        // advance the frontier while the bound is within tolerance (in order: a knot settles
        // only after every older one).
        let frontier = self.settled;
        let mut product = 1.0;
        for k in (frontier..=n).rev() {
            if k < n && !(k == 0 && derived_first) {
                product *= self.c_prime[self.slot(k)].abs();
            }
            let slot = self.slot(k);
            self.bound[slot] = product;
        }
        if derived_first && frontier == 0 {
            // |ΔM0| ≤ ((h1 + h2)·|ΔM1| + h1·|ΔM2|)/h2
            let (h1, h2) = (self.spacing[self.slot(1)], self.spacing[self.slot(2)]);
            let (p1, p2) = (self.bound[self.slot(1)], self.bound[self.slot(2)]);
            let slot0 = self.slot(0);
            self.bound[slot0] = ((h1 + h2) * p1 + h1 * p2) / h2;
        }
        while self.settled <= n
            && self.bound[self.slot(self.settled)] <= self.config.settle_tolerance
        {
            self.settled += 1;
        }
        while self.knot_count - self.settled > self.config.max_unsettled {
            self.settled += 1;
            self.forced += 1;
        }
        Ok(())
    }

    fn min_knots(&self) -> usize {
        min_intervals(self.config.start, self.config.leading_edge) + 1
    }

    #[inline]
    fn knot_count(&self) -> usize {
        self.knot_count
    }

    #[inline]
    fn settled_count(&self) -> usize {
        self.settled
    }

    fn forced_settle_count(&self) -> u64 {
        self.forced
    }

    #[inline]
    fn spacing(&self, knot: usize) -> f64 {
        self.spacing[self.slot(knot)]
    }

    #[inline]
    fn values_at(&self, knot: usize) -> &[f64] {
        let slot = self.slot(knot);
        &self.sample[slot * self.joints..(slot + 1) * self.joints]
    }

    #[inline]
    fn snaps_at(&self, knot: usize) -> &[f64] {
        let slot = self.slot(knot);
        &self.snap[slot * self.joints..(slot + 1) * self.joints]
    }

    fn release_before(&mut self, knot: usize) {
        let keep_rows = self.knot_count.saturating_sub(3);
        let allowed = knot.min(self.settled).min(keep_rows);
        self.retained_from = self.retained_from.max(allowed);
    }

    fn settle_all(&mut self) {
        self.settled = self.knot_count;
    }

    fn reset(&mut self) {
        self.knot_count = 0;
        self.settled = 0;
        self.retained_from = 0;
    }
}
