//! The exact start of the recursion: the joint posterior of the first few knots.
//!
//! The smoothing spline has no prior on the start state (q, q', q'' are not penalised: the
//! quadratic polynomials are the null space of ∫ q'''²), so a Kalman filter cannot start from a
//! covariance. Instead the first m knots (m = 3 positions, or 2 samples with velocities) are
//! solved as one small dense problem in information form — the objective of
//! docs/design.md#the-joint-state-estimator restricted to those knots — which gives their exact
//! joint posterior. From there the covariance-form recursion is exact. A known start state
//! (or, for velocity-only joints, the position at the first knot) enters as fixed variables.

use nalgebra::{Cholesky, Matrix3, SMatrix, SVector};

use super::model::{JointModel, State, process_noise_inverse, transition};

/// Most knots a start block needs.
pub const MAX_BLOCK: usize = 3;
const N: usize = 3 * MAX_BLOCK;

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

/// Solves the start block. `None` if the information matrix is not numerically positive
/// definite (stamps far too close for the jerk density).
pub fn solve_block(
    model: &JointModel,
    start: &StartKind,
    samples: &BlockSamples,
) -> Option<BlockPosterior> {
    let m = samples.knots;
    let mut info = SMatrix::<f64, N, N>::zeros();
    let mut rhs = SVector::<f64, N>::zeros();
    // Dynamics: (x_i − F x_{i−1})ᵀ Q⁻¹ (x_i − F x_{i−1}).
    for i in 1..m {
        let h = samples.intervals_s[i - 1];
        let f = transition(h);
        let qi = process_noise_inverse(h, model.jerk_density);
        let (a, b) = (3 * (i - 1), 3 * i);
        let ftq = f.transpose() * qi;
        add_block(&mut info, a, a, &(ftq * f));
        add_block(&mut info, a, b, &(-ftq));
        add_block(&mut info, b, a, &(-ftq.transpose()));
        add_block(&mut info, b, b, &qi);
    }
    // Measurements: (y − H x)ᵀ R⁻¹ (y − H x).
    for i in 0..m {
        if model.measured.position() {
            let w = 1.0 / (model.position_sigma * model.position_sigma);
            info[(3 * i, 3 * i)] += w;
            rhs[3 * i] += w * samples.positions[i];
        }
        if model.measured.velocity() {
            let w = 1.0 / (model.velocity_sigma * model.velocity_sigma);
            info[(3 * i + 1, 3 * i + 1)] += w;
            rhs[3 * i + 1] += w * samples.velocities[i];
        }
    }
    // Fixed variables: conditioning on x = value removes them from the system.
    let mut fixed = [None; 3];
    match start {
        StartKind::Known(state) => fixed = [Some(state[0]), Some(state[1]), Some(state[2])],
        StartKind::Diffuse if !model.measured.position() => fixed[0] = Some(0.0),
        StartKind::Diffuse => {}
    }
    for (v, value) in fixed.iter().enumerate() {
        if let Some(value) = *value {
            for r in 0..N {
                rhs[r] -= info[(r, v)] * value;
                info[(r, v)] = 0.0;
                info[(v, r)] = 0.0;
            }
            info[(v, v)] = 1.0;
            rhs[v] = value;
        }
    }
    // Unused variables (fewer than MAX_BLOCK knots) and symmetric diagonal scaling, so that
    // Cholesky works on entries of order one whatever the units and the spacing.
    let mut scale = SVector::<f64, N>::zeros();
    for v in 0..N {
        if v >= 3 * m {
            info[(v, v)] = 1.0;
        }
        let d = info[(v, v)];
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return None;
        }
        scale[v] = 1.0 / d.sqrt();
    }
    let scaled = SMatrix::<f64, N, N>::from_fn(|r, c| info[(r, c)] * scale[r] * scale[c]);
    let cholesky = Cholesky::new(scaled)?;
    let inverse = cholesky.inverse();
    let scaled_rhs = rhs.component_mul(&scale);
    let mean = cholesky.solve(&scaled_rhs).component_mul(&scale);
    let mut posterior = BlockPosterior {
        means: [[0.0; 3]; MAX_BLOCK],
        cross: [Matrix3::zeros(); MAX_BLOCK],
    };
    let last = 3 * (m - 1);
    for j in 0..m {
        posterior.means[j] = [mean[3 * j], mean[3 * j + 1], mean[3 * j + 2]];
        posterior.cross[j] = Matrix3::from_fn(|r, c| {
            let (vr, vc) = (3 * j + r, last + c);
            if fixed.get(vr).is_some_and(Option::is_some)
                || fixed.get(vc).is_some_and(Option::is_some)
            {
                0.0
            } else {
                inverse[(vr, vc)] * scale[vr] * scale[vc]
            }
        });
    }
    let finite = posterior.means[..m].iter().flatten().all(|v| v.is_finite())
        && posterior.cross[..m]
            .iter()
            .all(|c| c.iter().all(|v| v.is_finite()));
    finite.then_some(posterior)
}

fn add_block(info: &mut SMatrix<f64, N, N>, row: usize, col: usize, block: &Matrix3<f64>) {
    for r in 0..3 {
        for c in 0..3 {
            info[(row + r, col + c)] += block[(r, c)];
        }
    }
}
