//! The smoothing spline one sample at a time, for a fixed λ per joint.
//!
//! Appending knot N makes knot N−1 interior and adds row and column N−1 to the pentadiagonal
//! system B γ = Qᵀy, B = R + λQᵀQ. No earlier entry changes: column j of Q touches knots
//! j−1..j+1 only and row j of R intervals h_{j−1}, h_j, so the new column N−1 brings the new
//! entries B_{N−1,N−1}, B_{N−2,N−1}, B_{N−3,N−1} (from h_{N−3}..h_{N−1}) and (Qᵀy)_{N−1} (from
//! y_{N−2}..y_N), while rows ≤ N−2 of B and of Qᵀy involve only knots ≤ N−1 and are final.
//! Hence the banded LDLᵀ factor and the forward substitution L z = Qᵀy extend by one row in
//! O(1) and never change afterwards.
//!
//! Only the back substitution (from the newest knot down) changes with new data. The change
//! δγ it causes in older knots obeys the homogeneous recurrence
//! δγ_i = −L_{i+1,i} δγ_{i+1} − L_{i+2,i} δγ_{i+2}, whose coefficients below the newest two
//! interior knots are already known. So every held knot's future change is exactly
//! δγ_i = α_i δγ_{F−1} + β_i δγ_F in terms of the future change of the two newest interior
//! snaps (F the newest interior knot), and G_i = |α_i| + |β_i| is a run-time bound of how much
//! later samples can still move it, relative to how much they move the leading snaps. Knot k
//! is *settled* (frozen) once G ≤ settle_tolerance for the snaps it depends on, with the value
//! g_k = y_k − λ (Qγ)_k held to the same relative bound after converting snap to value units
//! with the cutoff scale (λ h)^(1/2) = 1/ω_c². G decays geometrically with age, at a rate set
//! by λ (about e^{−ω_c h/√2} per knot), so the number of unsettled knots K is bounded; each
//! push costs O(K · joints), independent of history length, and allocates nothing.
//!
//! # Leading edge and lag
//! The newest knot is a natural end (g'' = 0) like the batch spline, so the newest snaps are
//! biased towards zero until about one cutoff period of later samples has arrived: take output
//! at a lag, not at the leading edge. Measured on the benchmark (30 Hz, automatic λ, f_c ≈ 5 Hz,
//! test `streaming_leading_edge_bias_falls_with_lag`): snap rms error 32 % of peak at lag 0
//! (the snap there is 0), 14–18 % at lag 1, 6–7 % at lag 2, 4–6 % at lag 5, then the batch
//! level. Settled knots (bound ≤ 1e-10) lag by K ≈ 35–40 samples at that λ.
//!
//! # Choosing λ for streaming
//! λ is fixed for the run. hodyn takes it from an initial block of samples with the batch rule
//! ([`lambda_from_initial_block`]: σ configured or estimated, then the discrepancy principle),
//! or from a cutoff frequency via [`super::lambda_for_cutoff`]. Changing λ mid-run would change
//! every row of B.

use super::reinsch::{band_parts, ldl_step, q_gamma, qt_y};
use super::{Smoothing, SmoothingError, smooth_joint};

/// Default relative settle tolerance.
pub const DEFAULT_SETTLE_TOLERANCE: f64 = 1e-10;

/// Streaming Reinsch smoother; see the module documentation.
#[derive(Debug, Clone)]
pub struct StreamingSmoother {
    lambdas: Vec<f64>,
    settle_tolerance: f64,
    max_unsettled: usize,
    capacity: usize,
    n_joints: usize,
    /// Number of knots pushed (knots 0..count exist).
    count: u64,
    /// Knots 0..settled are settled.
    settled: u64,
    /// Knots below this were released by the consumer.
    first_visible: u64,
    finished: bool,
    forced_settles: u64,
    worst_forced_gain: f64,
    // Ring storage, slot = knot % capacity.
    t_s: Vec<f64>,
    h_before_s: Vec<f64>,
    gain: Vec<f64>,
    // Per slot and joint (index slot * n_joints + joint).
    y: Vec<f64>,
    z: Vec<f64>,
    gamma: Vec<f64>,
    value: Vec<f64>,
    d: Vec<f64>,
    l1: Vec<f64>,
    l2: Vec<f64>,
}

impl StreamingSmoother {
    /// One λ shared by `n_joints` joints. `max_unsettled` bounds the lookback: if the decay
    /// bound has not settled the oldest knot when more than that many are unsettled, it is
    /// settled anyway and counted in [`Self::forced_settles`]. Settled knots not yet released
    /// may number up to `max_unsettled` too (see [`Self::with_lambdas`]).
    pub fn new(
        n_joints: usize,
        lambda: f64,
        settle_tolerance: f64,
        max_unsettled: usize,
    ) -> Result<Self, SmoothingError> {
        Self::with_lambdas(
            &vec![lambda; n_joints],
            settle_tolerance,
            max_unsettled,
            max_unsettled,
        )
    }

    /// One λ per joint, and room for `settled_capacity` settled knots not yet released.
    pub fn with_lambdas(
        lambdas: &[f64],
        settle_tolerance: f64,
        max_unsettled: usize,
        settled_capacity: usize,
    ) -> Result<Self, SmoothingError> {
        if lambdas.is_empty() {
            return Err(SmoothingError::InvalidCapacity {
                what: "number of joints",
                min: 1,
                got: 0,
            });
        }
        if let Some(&lambda) = lambdas.iter().find(|l| !(l.is_finite() && **l >= 0.0)) {
            return Err(SmoothingError::InvalidLambda { lambda });
        }
        if !(settle_tolerance.is_finite() && settle_tolerance > 0.0 && settle_tolerance < 1.0) {
            return Err(SmoothingError::InvalidSettleTolerance {
                tolerance: settle_tolerance,
            });
        }
        if max_unsettled < 4 {
            return Err(SmoothingError::InvalidCapacity {
                what: "max_unsettled",
                min: 4,
                got: max_unsettled,
            });
        }
        let n_joints = lambdas.len();
        // Unsettled knots (one more than max_unsettled right after a push), settled ones not
        // released, and the newest settled knot kept as the anchor of the oldest unsettled value.
        let capacity = max_unsettled + 1 + settled_capacity + 1;
        let per_joint = vec![0.0; capacity * n_joints];
        Ok(StreamingSmoother {
            lambdas: lambdas.to_vec(),
            settle_tolerance,
            max_unsettled,
            capacity,
            n_joints,
            count: 0,
            settled: 0,
            first_visible: 0,
            finished: false,
            forced_settles: 0,
            worst_forced_gain: 0.0,
            t_s: vec![0.0; capacity],
            h_before_s: vec![0.0; capacity],
            gain: vec![0.0; capacity],
            y: per_joint.clone(),
            z: per_joint.clone(),
            gamma: per_joint.clone(),
            value: per_joint.clone(),
            d: per_joint.clone(),
            l1: per_joint.clone(),
            l2: per_joint,
        })
    }

    fn slot(&self, knot: u64) -> usize {
        (knot % self.capacity as u64) as usize
    }

    fn at(&self, knot: u64, joint: usize) -> usize {
        self.slot(knot) * self.n_joints + joint
    }

    /// Oldest knot physically held: the consumer's oldest, or the anchor below the oldest
    /// unsettled knot.
    fn physical_first(&self) -> u64 {
        self.first_visible.min(self.settled.saturating_sub(1))
    }

    /// Appends a sample `dt_s` seconds after the previous one (ignored for the first sample),
    /// one value per joint.
    pub fn push(&mut self, dt_s: f64, samples: &[f64]) -> Result<(), SmoothingError> {
        let sample = self.count;
        if self.finished {
            return Err(SmoothingError::Finished { sample });
        }
        if samples.len() != self.n_joints {
            return Err(SmoothingError::LengthMismatch {
                what: "sample values",
                expected: self.n_joints,
                got: samples.len(),
            });
        }
        if sample > 0 && !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(SmoothingError::InvalidInterval { sample, dt_s });
        }
        if let Some(joint) = samples.iter().position(|v| !v.is_finite()) {
            return Err(SmoothingError::NonFiniteSample { sample, joint });
        }
        let held = (sample + 1 - self.physical_first()) as usize;
        if held > self.capacity {
            return Err(SmoothingError::BufferFull {
                sample,
                held,
                capacity: self.capacity,
            });
        }
        let n = sample; // the new knot's index
        let slot = self.slot(n);
        self.h_before_s[slot] = if n == 0 { 0.0 } else { dt_s };
        self.t_s[slot] = if n == 0 {
            0.0
        } else {
            self.t_s[self.slot(n - 1)] + dt_s
        };
        for (joint, &v) in samples.iter().enumerate() {
            let i = slot * self.n_joints + joint;
            self.y[i] = v;
            self.z[i] = 0.0;
            self.gamma[i] = 0.0;
            self.value[i] = v;
        }
        self.gain[slot] = 1.0;
        self.count = n + 1;
        if n >= 2 {
            self.add_interior_row(n - 1);
        }
        self.settle();
        Ok(())
    }

    fn h(&self, k: usize) -> f64 {
        self.h_before_s[self.slot(k as u64 + 1)]
    }

    /// Adds system row j (knot j just became interior), re-solves the unsettled knots and
    /// their gains.
    fn add_interior_row(&mut self, j: u64) {
        let n_knots = self.count as usize;
        let ju = j as usize;
        let (h_before, cap) = (&self.h_before_s, self.capacity as u64);
        let h = |k: usize| h_before[((k as u64 + 1) % cap) as usize];
        let one = |_: usize| 1.0;
        let row_j = band_parts(ju, h, one, n_knots);
        let row_jm1 = if j >= 2 {
            Some(band_parts(ju - 1, h, one, n_knots))
        } else {
            None
        };
        let row_jm2 = if j >= 3 {
            Some(band_parts(ju - 2, h, one, n_knots))
        } else {
            None
        };
        let lowest = self.settled.max(1);
        for gi in lowest..=j {
            let gs = self.slot(gi);
            self.gain[gs] = 0.0;
        }
        for joint in 0..self.n_joints {
            let lambda = self.lambdas[joint];
            let b_jj = row_j.system(lambda)[0];
            let b_jm1 = row_jm1.map_or(0.0, |r| r.system(lambda)[1]);
            let b_jm2 = row_jm2.map_or(0.0, |r| r.system(lambda)[2]);
            let prev1 = (j >= 2).then(|| {
                let i = self.at(j - 1, joint);
                (self.d[i], self.l1[i])
            });
            let prev2 = (j >= 3).then(|| self.d[self.at(j - 2, joint)]);
            let (l1, l2, d) = ldl_step(b_jj, b_jm1, b_jm2, prev1, prev2);
            let mut zj = qt_y(ju, h, |k| self.y[self.at(k as u64, joint)]);
            if j >= 2 {
                zj -= l1 * self.z[self.at(j - 1, joint)];
            }
            if j >= 3 {
                zj -= l2 * self.z[self.at(j - 2, joint)];
            }
            let ij = self.at(j, joint);
            self.l1[ij] = l1;
            self.l2[ij] = l2;
            self.d[ij] = d;
            self.z[ij] = zj;
            // Back substitution from the newest interior knot down to the oldest unsettled
            // one, in the batch solver's order (γ_{j+1} = γ_{j+2} = 0 at the natural end),
            // with the homogeneous responses α (unit change at j−1) and β (unit at j).
            let (mut g1, mut g2) = (0.0, 0.0); // γ_{i+1}, γ_{i+2}
            let (mut a1, mut a2, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0);
            let mut i = j;
            while i >= lowest {
                let ii = self.at(i, joint);
                let mut v = self.z[ii] / self.d[ii];
                let (mut alpha, mut beta) = (0.0, 0.0);
                if i < j {
                    let l_next = self.l1[self.at(i + 1, joint)];
                    v -= l_next * g1;
                    alpha = -l_next * a1;
                    beta = -l_next * b1;
                }
                if i + 1 < j {
                    let l_after = self.l2[self.at(i + 2, joint)];
                    v -= l_after * g2;
                    alpha -= l_after * a2;
                    beta -= l_after * b2;
                }
                if i == j {
                    (alpha, beta) = (0.0, 1.0);
                } else if i + 1 == j {
                    (alpha, beta) = (1.0, 0.0);
                }
                self.gamma[ii] = v;
                let gs = self.slot(i);
                self.gain[gs] = self.gain[gs].max(alpha.abs() + beta.abs());
                (g2, g1) = (g1, v);
                (a2, a1) = (a1, alpha);
                (b2, b1) = (b1, beta);
                i -= 1;
            }
            // Values of the unsettled knots (the newest, an end, has γ = 0).
            for k in self.settled..self.count {
                let correction = lambda
                    * q_gamma(k as usize, n_knots, h, |m| {
                        self.gamma[self.at(m as u64, joint)]
                    });
                let ik = self.at(k, joint);
                self.value[ik] = self.y[ik] - correction;
            }
        }
    }

    /// Snap-gain bound that knot k needs so that its value is settled too: the value moves by
    /// λ |Q δγ|_k ≤ λ (2/h_{k−1} + 2/h_k) max|δγ|; converted to value units by (λh)^(1/2).
    fn snap_tolerance(&self, k: u64) -> f64 {
        let h_next = self.h(k as usize);
        let h_prev = if k >= 1 {
            self.h(k as usize - 1)
        } else {
            h_next
        };
        let mut tightest = self.settle_tolerance;
        for &lambda in &self.lambdas {
            if lambda > 0.0 {
                let scale = (lambda * 0.5 * (h_prev + h_next)).sqrt();
                let factor = lambda * (2.0 / h_prev + 2.0 / h_next) / scale;
                tightest = tightest.min(self.settle_tolerance / factor.max(1.0));
            }
        }
        tightest
    }

    fn settle(&mut self) {
        // Knot k depends on γ_{k−1}, γ_k, γ_{k+1}; γ_{k−1} froze with knot k−1, so check
        // γ_k and γ_{k+1} (the newest knot k = count−1 and its predecessor never pass: G = 1).
        while self.settled + 2 < self.count {
            let k = self.settled;
            let tol = self.snap_tolerance(k);
            let converged = |knot: u64| knot == 0 || self.gain[self.slot(knot)] <= tol;
            if converged(k) && converged(k + 1) {
                self.settled += 1;
            } else {
                break;
            }
        }
        while (self.count - self.settled) as usize > self.max_unsettled {
            let k = self.settled;
            let worst = self.gain[self.slot(k)].max(self.gain[self.slot(k + 1)]);
            self.worst_forced_gain = self.worst_forced_gain.max(worst);
            self.forced_settles += 1;
            self.settled += 1;
        }
    }

    /// Declares the current newest knot the natural end of the record: every knot becomes
    /// settled with the batch solution of the whole history. Later pushes are refused.
    pub fn finish(&mut self) {
        self.finished = true;
        self.settled = self.count;
    }

    /// Knots 0..settled_count() are settled.
    pub fn settled_count(&self) -> u64 {
        self.settled
    }

    /// Number of knots pushed.
    pub fn knot_count(&self) -> u64 {
        self.count
    }

    /// Knots currently readable with [`Self::knot`].
    pub fn held(&self) -> std::ops::Range<u64> {
        self.first_visible..self.count
    }

    /// (smoothed value g_k, snap γ_k = g''(t_k)) of knot k for one joint; settled knots are
    /// final, unsettled ones are the current solution with a natural newest end.
    pub fn knot(&self, knot: u64, joint: usize) -> Result<(f64, f64), SmoothingError> {
        if joint >= self.n_joints {
            return Err(SmoothingError::JointOutOfRange {
                joint,
                n_joints: self.n_joints,
            });
        }
        if !(self.first_visible..self.count).contains(&knot) {
            return Err(SmoothingError::KnotNotHeld {
                knot,
                first: self.first_visible,
                end: self.count,
            });
        }
        let i = self.at(knot, joint);
        Ok((self.value[i], self.gamma[i]))
    }

    /// Smoothed values of every joint at `knot` (one contiguous row), or `None` if not held.
    pub fn values_row(&self, knot: u64) -> Option<&[f64]> {
        self.row(knot).map(|r| &self.value[r])
    }

    /// Snaps (second derivatives) of every joint at `knot`, or `None` if not held.
    pub fn snaps_row(&self, knot: u64) -> Option<&[f64]> {
        self.row(knot).map(|r| &self.gamma[r])
    }

    fn row(&self, knot: u64) -> Option<std::ops::Range<usize>> {
        (self.first_visible..self.count).contains(&knot).then(|| {
            let start = self.at(knot, 0);
            start..start + self.n_joints
        })
    }

    /// Time of knot k in seconds since the first sample.
    pub fn knot_time_s(&self, knot: u64) -> Result<f64, SmoothingError> {
        if !(self.first_visible..self.count).contains(&knot) {
            return Err(SmoothingError::KnotNotHeld {
                knot,
                first: self.first_visible,
                end: self.count,
            });
        }
        Ok(self.t_s[self.slot(knot)])
    }

    /// Releases knots below `up_to` (clamped to the settled ones): the consumer has taken them.
    pub fn release_settled(&mut self, up_to: u64) {
        self.first_visible = self.first_visible.max(up_to.min(self.settled));
    }

    /// How often the lookback bound `max_unsettled` settled a knot before its decay bound did,
    /// and the largest gain G such a knot still had.
    pub fn forced_settles(&self) -> (u64, f64) {
        (self.forced_settles, self.worst_forced_gain)
    }

    pub fn lambdas(&self) -> &[f64] {
        &self.lambdas
    }
}

/// λ per joint for streaming, chosen by the batch rule `smoothing` on an initial block of
/// samples (per joint, on `knots_s`). `Smoothing::Off` gives λ = 0.
pub fn lambda_from_initial_block<S: AsRef<[f64]>>(
    knots_s: &[f64],
    joints: &[S],
    smoothing: Smoothing,
) -> Result<Vec<f64>, SmoothingError> {
    joints
        .iter()
        .map(|samples| Ok(smooth_joint(knots_s, samples.as_ref(), smoothing)?.lambda))
        .collect()
}
