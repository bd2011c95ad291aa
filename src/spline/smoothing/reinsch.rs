//! The Reinsch form of the cubic smoothing spline (Green & Silverman 1994, ch. 2).
//!
//! Knots t_0 < … < t_{n-1}, samples y_i, weights w_i. The spline g minimising
//! Σ w_i (y_i − g(t_i))² + λ ∫ g''² is natural (g'' = 0 at both ends) and is fixed by its knot
//! values g and its interior second derivatives γ_1 … γ_{n-2}, which solve the pentadiagonal
//! symmetric positive definite system
//!
//! ```text
//! (R + λ QᵀW⁻¹Q) γ = Qᵀ y,        g = y − λ W⁻¹ Q γ,
//! ```
//!
//! with h_k = t_{k+1} − t_k and, for interior knot j (one column of Q, one row of R):
//! Q_{j−1,j} = 1/h_{j−1}, Q_{j,j} = −1/h_{j−1} − 1/h_j, Q_{j+1,j} = 1/h_j,
//! R_{j,j} = (h_{j−1} + h_j)/3, R_{j,j+1} = h_j/6.
//!
//! The system is factored as LDLᵀ with L unit lower triangular of bandwidth 2: O(n) work and
//! storage. The band of B⁻¹ needed for the trace of the influence matrix comes from the
//! Hutchinson–de Hoog recursion on the same factor, also O(n).

use super::SmoothingError;

/// Row `j` (interior knot j, 1 ≤ j ≤ n−2) of R and of M = QᵀW⁻¹Q, on and right of the
/// diagonal: R_{j,j}, R_{j,j+1} and M_{j,j}, M_{j,j+1}, M_{j,j+2}; B = R + λM. Entries that
/// would refer to columns past the last interior knot are zero.
///
/// `h(k)` is t_{k+1} − t_k, `inv_w(i)` is 1/w_i. The streaming smoother calls the same function,
/// so both forms round identically.
#[inline]
pub(crate) fn band_parts(
    j: usize,
    h: impl Fn(usize) -> f64,
    inv_w: impl Fn(usize) -> f64,
    n_knots: usize,
) -> BandRow {
    let h_prev = h(j - 1);
    let h_next = h(j);
    let q_prev = 1.0 / h_prev; // Q_{j−1,j}
    let q_mid = -q_prev - 1.0 / h_next; // Q_{j,j}
    let q_next = 1.0 / h_next; // Q_{j+1,j}
    let mut row = BandRow {
        r: [(h_prev + h_next) / 3.0, 0.0],
        m: [
            q_prev * q_prev * inv_w(j - 1)
                + q_mid * q_mid * inv_w(j)
                + q_next * q_next * inv_w(j + 1),
            0.0,
            0.0,
        ],
    };
    if j + 2 >= n_knots {
        return row;
    }
    // Column j+1 of Q: Q_{j,j+1} = 1/h_j, Q_{j+1,j+1} = −1/h_j − 1/h_{j+1}, Q_{j+2,j+1} = 1/h_{j+1}.
    let inv_after = 1.0 / h(j + 1);
    row.r[1] = h_next / 6.0;
    row.m[1] = q_mid * q_next * inv_w(j) + q_next * (-q_next - inv_after) * inv_w(j + 1);
    if j + 3 >= n_knots {
        return row;
    }
    // Column j+2 shares only row j+1 with column j: Q_{j+1,j+2} = 1/h_{j+1}.
    row.m[2] = q_next * inv_after * inv_w(j + 1);
    row
}

/// One row of the band of R and M (see [`band_parts`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BandRow {
    pub r: [f64; 2],
    pub m: [f64; 3],
}

impl BandRow {
    /// (B_{j,j}, B_{j,j+1}, B_{j,j+2}) for B = R + λM.
    #[inline]
    pub fn system(&self, lambda: f64) -> [f64; 3] {
        [
            self.r[0] + lambda * self.m[0],
            self.r[1] + lambda * self.m[1],
            lambda * self.m[2],
        ]
    }
}

/// (Qᵀy)_j for interior knot j.
#[inline]
pub(crate) fn qt_y(j: usize, h: impl Fn(usize) -> f64, y: impl Fn(usize) -> f64) -> f64 {
    let inv_prev = 1.0 / h(j - 1);
    let inv_next = 1.0 / h(j);
    (y(j + 1) - y(j)) * inv_next - (y(j) - y(j - 1)) * inv_prev
}

/// (Qγ)_i for knot i, with γ of the end knots zero (natural ends).
#[inline]
pub(crate) fn q_gamma(
    i: usize,
    n_knots: usize,
    h: impl Fn(usize) -> f64,
    gamma: impl Fn(usize) -> f64,
) -> f64 {
    let mut acc = 0.0;
    if i >= 1 {
        let inv = 1.0 / h(i - 1);
        acc += (gamma(i - 1) - gamma(i)) * inv;
    }
    if i + 1 < n_knots {
        let inv = 1.0 / h(i);
        acc += (gamma(i + 1) - gamma(i)) * inv;
    }
    acc
}

/// One step of the banded LDLᵀ factorisation: given row j's band (B_{j,j}, B_{j−1,j}, B_{j−2,j})
/// and the factor of the two previous rows, returns (l1_j = L_{j,j−1}, l2_j = L_{j,j−2}, d_j).
/// `prev1` = (d_{j−1}, l1_{j−1}), `prev2_d` = d_{j−2}; missing rows are passed as `None`.
#[inline]
pub(crate) fn ldl_step(
    b_jj: f64,
    b_j_jm1: f64,
    b_j_jm2: f64,
    prev1: Option<(f64, f64)>,
    prev2_d: Option<f64>,
) -> (f64, f64, f64) {
    let l2 = match prev2_d {
        Some(d2) => b_j_jm2 / d2,
        None => 0.0,
    };
    let (l1, d) = match prev1 {
        Some((d1, l1_prev)) => {
            let d2 = prev2_d.unwrap_or(0.0);
            let l1 = (b_j_jm1 - l2 * l1_prev * d2) / d1;
            (l1, b_jj - l1 * l1 * d1 - l2 * l2 * d2)
        }
        None => (0.0, b_jj),
    };
    (l1, l2, d)
}

/// The factored system for one set of knots, weights and one λ.
#[derive(Debug, Clone)]
pub struct ReinschFactor {
    lambda: f64,
    knots_s: Vec<f64>,
    inv_weights: Vec<f64>,
    /// Per interior system row r = j − 1 (j the interior knot): L_{r,r−1}, L_{r,r−2}, D_r.
    l1: Vec<f64>,
    l2: Vec<f64>,
    d: Vec<f64>,
    /// Band of M = QᵀW⁻¹Q (for the trace), per row: M_{r,r}, M_{r,r+1}, M_{r,r+2}.
    m_band: Vec<[f64; 3]>,
}

/// One joint smoothed with one λ.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothSolution {
    /// Smoothed values g(t_i) at every knot.
    pub values: Vec<f64>,
    /// Second derivatives γ_i = g''(t_i) at every knot; zero at both ends (natural).
    pub second_derivatives: Vec<f64>,
    /// Σ w_i (y_i − g_i)².
    pub residual_sum_of_squares: f64,
}

impl ReinschFactor {
    /// Builds and factors B = R + λ QᵀW⁻¹Q. `weights` = None means unit weights.
    pub fn new(
        knots_s: &[f64],
        weights: Option<&[f64]>,
        lambda: f64,
    ) -> Result<Self, SmoothingError> {
        super::validate_knots(knots_s)?;
        if !(lambda.is_finite() && lambda >= 0.0) {
            return Err(SmoothingError::InvalidLambda { lambda });
        }
        let n = knots_s.len();
        let inv_weights = match weights {
            None => vec![1.0; n],
            Some(w) => {
                if w.len() != n {
                    return Err(SmoothingError::LengthMismatch {
                        what: "weights",
                        expected: n,
                        got: w.len(),
                    });
                }
                w.iter()
                    .enumerate()
                    .map(|(index, &value)| {
                        if value.is_finite() && value > 0.0 {
                            Ok(1.0 / value)
                        } else {
                            Err(SmoothingError::InvalidWeight { index, value })
                        }
                    })
                    .collect::<Result<Vec<_>, _>>()?
            }
        };
        let rows = n.saturating_sub(2);
        let mut factor = ReinschFactor {
            lambda,
            knots_s: knots_s.to_vec(),
            inv_weights,
            l1: Vec::with_capacity(rows),
            l2: Vec::with_capacity(rows),
            d: Vec::with_capacity(rows),
            m_band: Vec::with_capacity(rows),
        };
        // b_band[r] = (B_{r,r}, B_{r,r+1}, B_{r,r+2}); row r needs B_{r−1,r} and B_{r−2,r}.
        let t = &factor.knots_s;
        let h = |k: usize| t[k + 1] - t[k];
        let iw = &factor.inv_weights;
        let inv_w = |i: usize| iw[i];
        let mut b_band: Vec<[f64; 3]> = Vec::with_capacity(rows);
        for r in 0..rows {
            let row = band_parts(r + 1, h, inv_w, n);
            b_band.push(row.system(lambda));
            factor.m_band.push(row.m);
        }
        for r in 0..rows {
            let b_jj = b_band[r][0];
            let b_jm1 = if r >= 1 { b_band[r - 1][1] } else { 0.0 };
            let b_jm2 = if r >= 2 { b_band[r - 2][2] } else { 0.0 };
            let prev1 = if r >= 1 {
                Some((factor.d[r - 1], factor.l1[r - 1]))
            } else {
                None
            };
            let prev2 = if r >= 2 { Some(factor.d[r - 2]) } else { None };
            let (l1, l2, d) = ldl_step(b_jj, b_jm1, b_jm2, prev1, prev2);
            if !(d.is_finite() && d > 0.0) {
                return Err(SmoothingError::NotPositiveDefinite {
                    row: r + 1,
                    pivot: d,
                });
            }
            factor.l1.push(l1);
            factor.l2.push(l2);
            factor.d.push(d);
        }
        Ok(factor)
    }

    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    pub fn knots_s(&self) -> &[f64] {
        &self.knots_s
    }

    fn h(&self, k: usize) -> f64 {
        self.knots_s[k + 1] - self.knots_s[k]
    }

    /// Solves for one joint's samples.
    pub fn solve(&self, samples: &[f64]) -> Result<SmoothSolution, SmoothingError> {
        let n = self.knots_s.len();
        if samples.len() != n {
            return Err(SmoothingError::LengthMismatch {
                what: "samples",
                expected: n,
                got: samples.len(),
            });
        }
        if let Some(index) = samples.iter().position(|v| !v.is_finite()) {
            return Err(SmoothingError::NonFinite {
                what: "sample",
                index,
            });
        }
        let rows = n.saturating_sub(2);
        let h = |k: usize| self.h(k);
        // Forward substitution L z = Qᵀy.
        let mut z = vec![0.0; rows];
        for r in 0..rows {
            let mut v = qt_y(r + 1, h, |i| samples[i]);
            if r >= 1 {
                v -= self.l1[r] * z[r - 1];
            }
            if r >= 2 {
                v -= self.l2[r] * z[r - 2];
            }
            z[r] = v;
        }
        // Back substitution Lᵀ γ = D⁻¹ z.
        let mut gamma = vec![0.0; n];
        for r in (0..rows).rev() {
            let mut v = z[r] / self.d[r];
            if r + 1 < rows {
                v -= self.l1[r + 1] * gamma[r + 2];
            }
            if r + 2 < rows {
                v -= self.l2[r + 2] * gamma[r + 3];
            }
            gamma[r + 1] = v;
        }
        let mut values = vec![0.0; n];
        let mut rss = 0.0;
        for i in 0..n {
            let correction = self.lambda * self.inv_weights[i] * q_gamma(i, n, h, |k| gamma[k]);
            values[i] = samples[i] - correction;
            rss += correction * correction / self.inv_weights[i];
        }
        Ok(SmoothSolution {
            values,
            second_derivatives: gamma,
            residual_sum_of_squares: rss,
        })
    }

    /// Trace of the influence (hat) matrix A(λ), g = A y: n − λ·tr(B⁻¹ QᵀW⁻¹Q), with the band of
    /// B⁻¹ from the Hutchinson–de Hoog recursion (only |i − j| ≤ 2 is needed since M is
    /// pentadiagonal). O(n).
    pub fn influence_trace(&self) -> f64 {
        let n = self.knots_s.len();
        let rows = n.saturating_sub(2);
        // s0[r] = S_{r,r}, s1[r] = S_{r,r+1}, s2[r] = S_{r,r+2} of S = B⁻¹.
        let mut s0 = vec![0.0; rows];
        let mut s1 = vec![0.0; rows];
        let mut s2 = vec![0.0; rows];
        for r in (0..rows).rev() {
            let a = if r + 1 < rows { self.l1[r + 1] } else { 0.0 }; // L_{r+1,r}
            let b = if r + 2 < rows { self.l2[r + 2] } else { 0.0 }; // L_{r+2,r}
            let s11 = if r + 1 < rows { s0[r + 1] } else { 0.0 };
            let s12 = if r + 1 < rows { s1[r + 1] } else { 0.0 };
            let s22 = if r + 2 < rows { s0[r + 2] } else { 0.0 };
            // Row r of Lᵀ S = D⁻¹ L⁻¹, columns r+2, r+1, r (upper part of D⁻¹L⁻¹ is zero).
            s2[r] = -a * s12 - b * s22;
            s1[r] = -a * s11 - b * s12;
            s0[r] = 1.0 / self.d[r] - a * s1[r] - b * s2[r];
        }
        let mut tr_sm = 0.0;
        for r in 0..rows {
            let m = self.m_band[r];
            tr_sm += s0[r] * m[0];
            if r + 1 < rows {
                tr_sm += 2.0 * s1[r] * m[1];
            }
            if r + 2 < rows {
                tr_sm += 2.0 * s2[r] * m[2];
            }
        }
        n as f64 - self.lambda * tr_sm
    }
}
