//! The exact start of the recursion: the joint posterior of the first few knots.
//!
//! The smoothing spline has no prior on the start state (q, q', q'' are not penalised: the
//! quadratic polynomials are the null space of ∫ q'''²), so a Kalman filter cannot start from a
//! covariance. Instead the first m knots (m = 3 positions, or 2 samples with velocities) are
//! solved as one small dense least-squares problem — the objective of
//! docs/design.md#the-joint-state-estimator restricted to those knots — which gives their exact
//! joint posterior. From there the covariance-form recursion is exact. A known start state
//! (or, for velocity-only joints, the position at the first knot) enters as fixed variables.

use nalgebra::{Cholesky, Matrix3, SMatrix, SVector, Vector3};

use super::model::{JointModel, State, process_noise, transition};

/// Most knots a start block needs.
pub const MAX_BLOCK: usize = 3;
/// Unknowns of a block: up to three free start components and three increments per interval.
const V: usize = 3 * MAX_BLOCK;
/// Rows: up to two measurements per knot, then one per increment or padding unknown.
const ROWS: usize = 2 * MAX_BLOCK + V;

/// How a (re)start conditions the first knot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartKind {
    /// Nothing known: the smoothing spline. For velocity-only joints the position at the first
    /// knot is 0 (positions are the integral of the velocities from there).
    Diffuse,
    /// The state (q, q', q'') at the first knot is known exactly.
    Known(State),
}

/// Knots the start block of a joint needs before the posterior is proper.
pub fn block_knots(model: &JointModel, start: &StartKind) -> usize {
    match start {
        StartKind::Known(_) => 1,
        StartKind::Diffuse if model.measured.velocity() => 2,
        StartKind::Diffuse => 3,
    }
}

/// The samples of one joint in a start block.
#[derive(Debug, Clone, Copy, Default)]
pub struct BlockSamples {
    /// Knots in the block (1..=MAX_BLOCK).
    pub knots: usize,
    /// Interval before knot i+1, s.
    pub intervals_s: [f64; MAX_BLOCK - 1],
    /// Position samples (unused without positions).
    pub positions: [f64; MAX_BLOCK],
    /// Velocity samples (unused without velocities).
    pub velocities: [f64; MAX_BLOCK],
}

/// Joint posterior of the block knots given the block samples.
#[derive(Debug, Clone, Copy)]
pub struct BlockPosterior {
    /// Posterior means of knots 0..knots.
    pub means: [State; MAX_BLOCK],
    /// Cov(x_j, x_last) for j in 0..knots (the last one is the covariance of the last knot).
    pub cross: [Matrix3<f64>; MAX_BLOCK],
}

/// Solves the start block. `None` if the samples do not determine the state numerically
/// (stamps far too close for the jerk density).
///
/// Posed in whitened increments, x_{i+1} = F_i x_i + L_i z_i with L_i L_iᵀ = Q_i, so the
/// objective is the least-squares problem |[H J/σ; 0 I] w − (y/σ, 0)|² in w = (free start
/// components, z), solved by Householder QR. The knot-state normal equations would be far
/// worse: at 1 kHz their blocks FᵀQ⁻¹F, −FᵀQ⁻¹, Q⁻¹ cancel to ~1e-10 of their size, and the
/// error they leave in the start covariance decays only over ~1/f_c of samples.
pub fn solve_block(
    model: &JointModel,
    start: &StartKind,
    samples: &BlockSamples,
) -> Option<BlockPosterior> {
    let m = samples.knots;
    // Fixed start components (known state; velocity-only: q₀ = 0) and the free ones.
    let mut fixed = [None; 3];
    match start {
        StartKind::Known(state) => fixed = [Some(state[0]), Some(state[1]), Some(state[2])],
        StartKind::Diffuse if !model.measured.position() => fixed[0] = Some(0.0),
        StartKind::Diffuse => {}
    }
    let mut free = [0usize; 3];
    let mut free_count = 0;
    for (component, value) in fixed.iter().enumerate() {
        if value.is_none() {
            free[free_count] = component;
            free_count += 1;
        }
    }
    // x_i = offset_i + J_i w.
    let mut jacobians = [SMatrix::<f64, 3, V>::zeros(); MAX_BLOCK];
    let mut offsets = [Vector3::zeros(); MAX_BLOCK];
    for (c, &component) in free[..free_count].iter().enumerate() {
        jacobians[0][(component, c)] = 1.0;
    }
    offsets[0] = Vector3::new(
        fixed[0].unwrap_or(0.0),
        fixed[1].unwrap_or(0.0),
        fixed[2].unwrap_or(0.0),
    );
    for i in 1..m {
        let h = samples.intervals_s[i - 1];
        let f = transition(h);
        let l = Cholesky::new(process_noise(h, model.jerk_density))?.l();
        offsets[i] = f * offsets[i - 1];
        jacobians[i] = f * jacobians[i - 1];
        let at = free_count + 3 * (i - 1);
        for r in 0..3 {
            for c in 0..3 {
                jacobians[i][(r, at + c)] += l[(r, c)];
            }
        }
    }
    let mut a = SMatrix::<f64, ROWS, V>::zeros();
    let mut b = SVector::<f64, ROWS>::zeros();
    let mut row = 0;
    for i in 0..m {
        let mut measure = |component: usize, y: f64, sigma: f64| {
            for c in 0..V {
                a[(row, c)] = jacobians[i][(component, c)] / sigma;
            }
            b[row] = (y - offsets[i][component]) / sigma;
            row += 1;
        };
        if model.measured.position() {
            measure(0, samples.positions[i], model.position_sigma);
        }
        if model.measured.velocity() {
            measure(1, samples.velocities[i], model.velocity_sigma);
        }
    }
    // Unit prior rows on the increments, and on the unused variables (padding).
    for v in free_count..V {
        a[(row, v)] = 1.0;
        row += 1;
    }
    let mut scale = SVector::<f64, V>::zeros();
    for v in 0..V {
        let norm = a.column(v).norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        scale[v] = 1.0 / norm;
        a.column_mut(v).scale_mut(scale[v]);
    }
    let qr = a.qr();
    let r = qr.r();
    let largest = r.diagonal().abs().max();
    let well_determined = |d: &f64| d.abs() > 1e-13 * largest;
    if !r.diagonal().iter().all(well_determined) {
        return None;
    }
    let qtb = qr.q().transpose() * b;
    let w = r.solve_upper_triangular(&qtb)?.component_mul(&scale);
    // Cov(w) = S (RᵀR)⁻¹ S with S the column scaling; Cov(x_j, x_last) = J_j Cov(w) J_lastᵀ.
    let last = m - 1;
    let scaled_last = SMatrix::<f64, V, 3>::from_fn(|v, c| jacobians[last][(c, v)] * scale[v]);
    let half = r.transpose().solve_lower_triangular(&scaled_last)?;
    let cov_w_jt = r.solve_upper_triangular(&half)?;
    let mut posterior = BlockPosterior {
        means: [[0.0; 3]; MAX_BLOCK],
        cross: [Matrix3::zeros(); MAX_BLOCK],
    };
    for j in 0..m {
        let mean = offsets[j] + jacobians[j] * w;
        posterior.means[j] = [mean[0], mean[1], mean[2]];
        let scaled_j = SMatrix::<f64, 3, V>::from_fn(|c, v| jacobians[j][(c, v)] * scale[v]);
        posterior.cross[j] = scaled_j * cov_w_jt;
    }
    let finite = posterior.means[..m].iter().flatten().all(|v| v.is_finite())
        && posterior.cross[..m]
            .iter()
            .all(|c| c.iter().all(|v| v.is_finite()));
    finite.then_some(posterior)
}
