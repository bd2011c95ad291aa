//! The lagged states of one joint and their exact O(L) update per sample.
//!
//! The fixed-lag smoother keeps, for every knot j in the lag window, its mean given all samples
//! so far, x_{j|k}, and its cross-covariance with the newest state, C_j = Cov(x_j, x_k | y_0..k)
//! (for j = k this is the filter covariance P_k). A new sample at interval h:
//!
//! ```text
//! predict:  Cov(x_j, x_{k+1} | y_0..k) = C_j Fᵀ            (x_{k+1} = F x_k + w, w independent)
//! update:   x_{j|k+1} = x_{j|k} + C_j Fᵀ Hᵀ S⁻¹ ν
//!           C_j ← C_j Fᵀ − (C_j Fᵀ Hᵀ) S⁻¹ H P⁻_{k+1}
//! ```
//!
//! (the augmented-state Kalman filter; Anderson & Moore, Optimal Filtering, ch. 7). A scalar
//! measurement makes the correction rank one; position and velocity together are processed as
//! two scalar updates in sequence (independent noises: exact). Every quantity shared by the
//! slots (h, the gain row S⁻¹ H P⁻, S⁻¹ ν) comes from the newest state alone, so the sweep is
//! one pass over structure-of-arrays storage with no per-slot branching: exact for any stamps,
//! about two dozen multiply-adds per slot. See docs/design.md#the-joint-state-estimator.

use nalgebra::{Matrix3, Vector3};

use super::model::{JointModel, State, process_noise, transition};

/// Gain of one scalar update, shared by all slots.
#[derive(Debug, Clone, Copy, Default)]
struct ScalarGain {
    /// S⁻¹ · (row of P⁻ of the measured component).
    row: [f64; 3],
    /// S⁻¹ ν.
    innovation: f64,
}

/// The lagged states of one joint: a ring of `capacity` slots, structure of arrays.
#[derive(Debug, Clone)]
pub struct LaggedJoint {
    capacity: usize,
    /// Per row r of C_j (and component r of the mean), four arrays of `capacity`:
    /// C_j[r][0], C_j[r][1], C_j[r][2], x_j[r].
    rows: [Vec<f64>; 3],
    /// Mean and covariance of the newest state (also stored in its slot).
    newest_mean: Vector3<f64>,
    newest_cov: Matrix3<f64>,
    /// Whether the CPU has AVX (detected once): the sweep then runs four lanes wide.
    avx: bool,
}

/// The newest state after a sample, computed before anything is stored.
#[derive(Debug, Clone, Copy)]
pub struct Prepared {
    h: f64,
    gains: [ScalarGain; 2],
    measured: usize,
    mean: Vector3<f64>,
    cov: Matrix3<f64>,
    first: usize,
}

impl LaggedJoint {
    /// Storage for `capacity` slots.
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity,
            rows: std::array::from_fn(|_| vec![0.0; 4 * capacity]),
            newest_mean: Vector3::zeros(),
            newest_cov: Matrix3::zeros(),
            avx: has_avx(),
        }
    }

    /// Sets slot `slot` to mean `mean` and cross-covariance `cross` (start block).
    pub fn set_slot(&mut self, slot: usize, mean: &State, cross: &Matrix3<f64>) {
        let n = self.capacity;
        for (r, row) in self.rows.iter_mut().enumerate() {
            for c in 0..3 {
                row[c * n + slot] = cross[(r, c)];
            }
            row[3 * n + slot] = mean[r];
        }
    }

    /// Sets the newest state (its slot must be set as well).
    pub fn set_newest(&mut self, mean: &State, cov: &Matrix3<f64>) {
        self.newest_mean = Vector3::new(mean[0], mean[1], mean[2]);
        self.newest_cov = *cov;
    }

    /// Mean of the state in `slot`.
    pub fn mean(&self, slot: usize) -> State {
        let at = 3 * self.capacity + slot;
        [self.rows[0][at], self.rows[1][at], self.rows[2][at]]
    }

    /// Cross-covariance C_j stored in `slot` (tests and diagnostics).
    pub fn cross(&self, slot: usize) -> Matrix3<f64> {
        let n = self.capacity;
        Matrix3::from_fn(|r, c| self.rows[r][c * n + slot])
    }

    /// Computes the newest state after one sample `h` seconds after the previous knot
    /// (positions/velocities as the model measures). Changes nothing; `None` if the result is
    /// not finite.
    pub fn prepare(
        &self,
        model: &JointModel,
        h: f64,
        position: f64,
        velocity: f64,
    ) -> Option<Prepared> {
        let f = transition(h);
        let mut mean = f * self.newest_mean;
        let mut cov = f * self.newest_cov * f.transpose() + process_noise(h, model.jerk_density);
        let mut prepared = Prepared {
            h,
            gains: [ScalarGain::default(); 2],
            measured: 0,
            mean,
            cov,
            first: 0,
        };
        let mut measurements = [(0usize, 0.0, 0.0); 2];
        let mut count = 0;
        if model.measured.position() {
            measurements[count] = (0, position, model.position_sigma);
            count += 1;
        }
        if model.measured.velocity() {
            measurements[count] = (1, velocity, model.velocity_sigma);
            count += 1;
        }
        for (gain, &(i, y, sigma)) in prepared.gains.iter_mut().zip(&measurements[..count]) {
            let s = cov[(i, i)] + sigma * sigma;
            let column = cov.column(i).into_owned();
            let row = [cov[(i, 0)] / s, cov[(i, 1)] / s, cov[(i, 2)] / s];
            let innovation = (y - mean[i]) / s;
            mean += column * innovation;
            cov -= column * Vector3::from(row).transpose();
            *gain = ScalarGain { row, innovation };
        }
        // Rounding makes the rank-one downdates slightly asymmetric; the true P is symmetric.
        cov = (cov + cov.transpose()) * 0.5;
        prepared.measured = count;
        prepared.first = measurements[0].0;
        prepared.mean = mean;
        prepared.cov = cov;
        let finite = mean.iter().all(|v| v.is_finite()) && cov.iter().all(|v| v.is_finite());
        finite.then_some(prepared)
    }

    /// Applies a prepared sample: updates every slot, then stores the newest state in
    /// `new_slot`.
    pub fn commit(&mut self, prepared: &Prepared, new_slot: usize) {
        let n = self.capacity;
        let p = prepared;
        for row in &mut self.rows {
            let (c0, rest) = row.split_at_mut(n);
            let (c1, rest) = rest.split_at_mut(n);
            let (c2, m) = rest.split_at_mut(n);
            let kind = (p.measured, p.first);
            if self.avx {
                // SAFETY: `avx` is set only when the running CPU reports AVX.
                unsafe { sweep_avx(kind, p.h, &p.gains, c0, c1, c2, m) }
            } else {
                sweep_any(kind, p.h, &p.gains, c0, c1, c2, m)
            }
        }
        let mean = [p.mean[0], p.mean[1], p.mean[2]];
        self.set_slot(new_slot, &mean, &p.cov);
        self.newest_mean = p.mean;
        self.newest_cov = p.cov;
    }
}

#[cfg(target_arch = "x86_64")]
fn has_avx() -> bool {
    std::arch::is_x86_feature_detected!("avx")
}

#[cfg(not(target_arch = "x86_64"))]
fn has_avx() -> bool {
    false
}

type Row<'a> = &'a mut [f64];

/// The sweep for one measurement kind (count, first component), baseline instructions.
fn sweep_any(
    kind: (usize, usize),
    h: f64,
    gains: &[ScalarGain; 2],
    c0: Row,
    c1: Row,
    c2: Row,
    m: Row,
) {
    match kind {
        (1, 0) => sweep::<0, 3>(h, gains, c0, c1, c2, m),
        (1, _) => sweep::<1, 3>(h, gains, c0, c1, c2, m),
        _ => sweep::<0, 1>(h, gains, c0, c1, c2, m),
    }
}

/// The same sweep compiled for AVX. Separate multiplies and adds (no FMA): the results are
/// bit-identical to [`sweep_any`], so live and replay agree whatever the CPU.
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn sweep_avx(
    kind: (usize, usize),
    h: f64,
    gains: &[ScalarGain; 2],
    c0: Row,
    c1: Row,
    c2: Row,
    m: Row,
) {
    match kind {
        (1, 0) => sweep::<0, 3>(h, gains, c0, c1, c2, m),
        (1, _) => sweep::<1, 3>(h, gains, c0, c1, c2, m),
        _ => sweep::<0, 1>(h, gains, c0, c1, c2, m),
    }
}

#[cfg(not(target_arch = "x86_64"))]
unsafe fn sweep_avx(
    kind: (usize, usize),
    h: f64,
    gains: &[ScalarGain; 2],
    c0: Row,
    c1: Row,
    c2: Row,
    m: Row,
) {
    sweep_any(kind, h, gains, c0, c1, c2, m)
}

/// One row of every slot: D = C Fᵀ, then the scalar update(s) on component FIRST (and SECOND
/// unless it is 3). Branch-free over the slots so that it vectorises.
#[inline(always)]
fn sweep<const FIRST: usize, const SECOND: usize>(
    h: f64,
    gains: &[ScalarGain; 2],
    c0: &mut [f64],
    c1: &mut [f64],
    c2: &mut [f64],
    m: &mut [f64],
) {
    let half_h2 = 0.5 * h * h;
    let [g0, g1] = gains;
    let n = m.len();
    let (c0, c1, c2) = (&mut c0[..n], &mut c1[..n], &mut c2[..n]);
    for j in 0..n {
        let (a, b, c) = (c0[j], c1[j], c2[j]);
        // Row of C Fᵀ: (a + h b + h²/2 c, b + h c, c).
        let mut d = [a + h * b + half_h2 * c, b + h * c, c];
        let u = d[FIRST];
        d[0] -= u * g0.row[0];
        d[1] -= u * g0.row[1];
        d[2] -= u * g0.row[2];
        let mut mean = m[j] + u * g0.innovation;
        if SECOND < 3 {
            let u = d[SECOND];
            d[0] -= u * g1.row[0];
            d[1] -= u * g1.row[1];
            d[2] -= u * g1.row[2];
            mean += u * g1.innovation;
        }
        c0[j] = d[0];
        c1[j] = d[1];
        c2[j] = d[2];
        m[j] = mean;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX build of the sweep gives the same bits as the baseline one.
    #[test]
    fn avx_sweep_is_bit_identical() {
        if !has_avx() {
            return;
        }
        let n = 37;
        let start: Vec<f64> = (0..4 * n)
            .map(|i| ((i * 7919) % 1000) as f64 / 333.0 - 1.4)
            .collect();
        let gains = [
            ScalarGain {
                row: [0.3, -1.7e3, 2.5e6],
                innovation: 1.1e-2,
            },
            ScalarGain {
                row: [-2.0e-4, 0.9, 4.0e2],
                innovation: -3.3,
            },
        ];
        for kind in [(1, 0), (1, 1), (2, 0)] {
            let run = |avx: bool| {
                let mut v = start.clone();
                let (c0, rest) = v.split_at_mut(n);
                let (c1, rest) = rest.split_at_mut(n);
                let (c2, m) = rest.split_at_mut(n);
                if avx {
                    // SAFETY: AVX is present (checked above).
                    unsafe { sweep_avx(kind, 1.3e-3, &gains, c0, c1, c2, m) }
                } else {
                    sweep_any(kind, 1.3e-3, &gains, c0, c1, c2, m)
                }
                v
            };
            let (a, b) = (run(false), run(true));
            assert!(
                a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                "{kind:?}"
            );
            assert_ne!(a, start, "the sweep changed the slots");
        }
    }
}
