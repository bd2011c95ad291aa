//! The full (fixed-interval) smoother of one joint over a whole record: Kalman filter forward,
//! Rauch–Tung–Striebel backward. O(n); the reference the streaming estimator converges to,
//! and the offline option where the whole record is at hand.

use nalgebra::{Cholesky, Matrix3, Vector3};

use super::super::segment::{Basis, Segment};
use super::error::PositionError;
use super::model::{JointModel, State, hermite, process_noise, state, transition, vector};
use super::start::{BlockSamples, StartKind, block_knots, solve_block};

/// Seconds per nanosecond.
const S_PER_NS: f64 = 1e-9;

/// Smoothed (q, q', q'') at every stamp of a record of one joint. `positions` / `velocities`:
/// one value per stamp for what `model` measures, empty otherwise.
pub fn smooth_joint(
    model: &JointModel,
    start: StartKind,
    stamps_ns: &[i64],
    positions: &[f64],
    velocities: &[f64],
) -> Result<Vec<State>, PositionError> {
    validate(model, stamps_ns, positions, velocities)?;
    let n = stamps_ns.len();
    let m = block_knots(model, &start);
    if n < m {
        return Err(PositionError::TooFewSamples {
            what: "full smoother",
            needed: m,
            found: n,
        });
    }
    let value = |values: &[f64], k: usize| values.get(k).copied().unwrap_or(0.0);
    let interval =
        |k: usize| (i128::from(stamps_ns[k]) - i128::from(stamps_ns[k - 1])) as f64 * S_PER_NS;
    let mut block = BlockSamples {
        knots: m,
        ..BlockSamples::default()
    };
    for k in 0..m {
        block.positions[k] = value(positions, k);
        block.velocities[k] = value(velocities, k);
        if k > 0 {
            block.intervals_s[k - 1] = interval(k);
        }
    }
    let singular = PositionError::SingularStart {
        joint: 0,
        stamp_ns: stamps_ns[m - 1],
        min_interval_ns: stamps_ns[..m]
            .windows(2)
            .map(|w| w[1] - w[0])
            .min()
            .unwrap_or(0),
    };
    let posterior = solve_block(model, &start, &block).ok_or(singular.clone())?;

    // Forward: filtered means/covariances from the block's last knot on.
    let mut filtered_mean = vec![Vector3::zeros(); n];
    let mut filtered_cov = vec![Matrix3::zeros(); n];
    let mut predicted_mean = vec![Vector3::zeros(); n];
    let mut predicted_cov = vec![Matrix3::zeros(); n];
    filtered_mean[m - 1] = vector(&posterior.means[m - 1]);
    filtered_cov[m - 1] = posterior.cross[m - 1];
    for k in m..n {
        let h = interval(k);
        let f = transition(h);
        let mut mean = f * filtered_mean[k - 1];
        let mut cov =
            f * filtered_cov[k - 1] * f.transpose() + process_noise(h, model.jerk_density);
        predicted_mean[k] = mean;
        predicted_cov[k] = cov;
        let mut update = |i: usize, y: f64, sigma: f64| {
            let s = cov[(i, i)] + sigma * sigma;
            let gain = cov.column(i) / s;
            let row = cov.row(i).into_owned();
            mean += gain * (y - mean[i]);
            cov -= gain * row;
        };
        if model.measured.position() {
            update(0, positions[k], model.position_sigma);
        }
        if model.measured.velocity() {
            update(1, velocities[k], model.velocity_sigma);
        }
        filtered_mean[k] = mean;
        filtered_cov[k] = (cov + cov.transpose()) * 0.5;
        if !mean.iter().chain(cov.iter()).all(|v| v.is_finite()) {
            return Err(PositionError::NumericalOverflow {
                joint: 0,
                stamp_ns: stamps_ns[k],
                interval_s: h,
            });
        }
    }

    // Backward (RTS): x_{k|n} = x_{k|k} + G_k (x_{k+1|n} − x_{k+1|k}),
    // G_k = P_{k|k} Fᵀ P_{k+1|k}⁻¹.
    let mut smoothed = vec![Vector3::zeros(); n];
    smoothed[n - 1] = filtered_mean[n - 1];
    for k in (m - 1..n - 1).rev() {
        let f = transition(interval(k + 1));
        let cholesky = Cholesky::new(predicted_cov[k + 1]).ok_or(singular.clone())?;
        // Gᵀ = P_{k+1|k}⁻¹ F P_{k|k} (both covariances symmetric).
        let gain_t = cholesky.solve(&(f * filtered_cov[k]));
        smoothed[k] =
            filtered_mean[k] + gain_t.transpose() * (smoothed[k + 1] - predicted_mean[k + 1]);
    }
    // Knots before the block's last: given x_{m−1}, they are independent of later samples, so
    // x_{j|n} = x_{j|block} + Cov(x_j, x_{m−1}) P_{m−1}⁻¹ (x_{m−1|n} − x_{m−1|block}).
    if m > 1 {
        let correction = smoothed[m - 1] - filtered_mean[m - 1];
        let cholesky = Cholesky::new(filtered_cov[m - 1]).ok_or(singular)?;
        let weighted = cholesky.solve(&correction);
        for (j, x) in smoothed.iter_mut().enumerate().take(m - 1) {
            *x = vector(&posterior.means[j]) + posterior.cross[j] * weighted;
        }
    }
    Ok(smoothed.iter().map(state).collect())
}

/// The quintic Hermite segments of smoothed states at `stamps_ns` (local basis, times in s).
pub fn hermite_segments(stamps_ns: &[i64], states: &[State]) -> Vec<Segment> {
    stamps_ns
        .windows(2)
        .zip(states.windows(2))
        .map(|(t, x)| {
            let h = (i128::from(t[1]) - i128::from(t[0])) as f64 * S_PER_NS;
            let start = t[0] as f64 * S_PER_NS;
            Segment {
                start,
                end: start + h,
                coefficients: hermite(&x[0], &x[1], h),
                basis: Basis::Local,
            }
        })
        .collect()
}

fn validate(
    model: &JointModel,
    stamps_ns: &[i64],
    positions: &[f64],
    velocities: &[f64],
) -> Result<(), PositionError> {
    let n = stamps_ns.len();
    for (what, values, used) in [
        ("positions", positions, model.measured.position()),
        ("velocities", velocities, model.measured.velocity()),
    ] {
        let expected = if used { n } else { 0 };
        if values.len() != expected {
            return Err(PositionError::WrongCount {
                what,
                expected,
                found: values.len(),
            });
        }
        if let Some((k, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(PositionError::NonFiniteSample {
                what,
                joint: 0,
                stamp_ns: stamps_ns[k],
                value,
            });
        }
    }
    if let Some(w) = stamps_ns.windows(2).find(|w| w[1] <= w[0]) {
        return Err(PositionError::NonIncreasingStamp {
            previous_ns: w[0],
            stamp_ns: w[1],
        });
    }
    Ok(())
}
