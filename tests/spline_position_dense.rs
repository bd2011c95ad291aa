//! The full smoother (Kalman filter + RTS) against a dense solve of the smoothing-spline
//! objective over all knot states — a test-only reference independent of the recursion.
//!
//! Why the objective below is the smoothing spline's: for fixed states x_k = (q, q', q'') at
//! the knots, the q of least ∫ q'''² on [t_k, t_{k+1}] joining them solves q⁽⁶⁾ = 0 (Euler–
//! Lagrange), i.e. it is the quintic Hermite of the two states, and its ∫ q'''² is the least
//! control energy steering the triple integrator from F_k x_k to x_{k+1} in time h_k:
//! dᵀ W⁻¹ d with d = x_{k+1} − F_k x_k and W = ∫₀ʰ e^{As} b bᵀ e^{Aᵀs} ds = Q_k / Q_c (the
//! Gramian). So Σ_k (y_k − q_k)²/σ² + Σ_k dᵀ Q_k⁻¹ d is Σ (y − q)²/σ² + (1/Q_c) ∫ q'''² at
//! its minimum over curves through those states, and minimising it over all knot states
//! minimises the smoothing-spline functional (Wahba 1978; Wecker & Ansley 1983).
//! [`hermite_energy_is_the_quadratic_form`] checks that identity numerically.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod spline_position_support;

use hodyn::spline::position::model::{hermite, process_noise, process_noise_inverse, transition};
use hodyn::spline::position::{
    JointModel, Measured, PositionConfig, StartKind, State, revolute_encoder_sigma, smooth_joint,
};
use nalgebra::{DMatrix, DVector};
use spline_position_support::{Motion, encoder_positions, seconds, stamps_ns};

/// Minimises the objective by one dense SPD solve (scaled, one step of iterative
/// refinement). Velocity-only: q at the first knot is fixed at 0, as the estimator does.
fn dense_solve(
    model: &JointModel,
    stamps: &[i64],
    positions: &[f64],
    velocities: &[f64],
) -> Vec<State> {
    let n = stamps.len();
    let size = 3 * n;
    let mut a = DMatrix::<f64>::zeros(size, size);
    let mut b = DVector::<f64>::zeros(size);
    for k in 1..n {
        let h = seconds(stamps[k] - stamps[k - 1]);
        let f = transition(h);
        let qi = process_noise_inverse(h, model.jerk_density);
        // d = x_k − F x_{k−1} = E z with E = [−F, I] on the two knots' variables.
        let mut e = DMatrix::<f64>::zeros(3, 6);
        for r in 0..3 {
            for c in 0..3 {
                e[(r, c)] = -f[(r, c)];
            }
            e[(r, 3 + r)] = 1.0;
        }
        let qd = DMatrix::from_fn(3, 3, |r, c| qi[(r, c)]);
        let block = e.transpose() * qd * &e;
        let at = 3 * (k - 1);
        for r in 0..6 {
            for c in 0..6 {
                a[(at + r, at + c)] += block[(r, c)];
            }
        }
    }
    for k in 0..n {
        if model.measured.position() {
            let w = 1.0 / model.position_sigma.powi(2);
            a[(3 * k, 3 * k)] += w;
            b[3 * k] += w * positions[k];
        }
        if model.measured.velocity() {
            let w = 1.0 / model.velocity_sigma.powi(2);
            a[(3 * k + 1, 3 * k + 1)] += w;
            b[3 * k + 1] += w * velocities[k];
        }
    }
    if !model.measured.position() {
        // q_0 = 0: drop the variable (its column times 0 moves nothing to the right side).
        for r in 0..size {
            a[(r, 0)] = 0.0;
            a[(0, r)] = 0.0;
        }
        a[(0, 0)] = 1.0;
        b[0] = 0.0;
    }
    let scale = DVector::from_fn(size, |i, _| 1.0 / a[(i, i)].sqrt());
    let scaled = DMatrix::from_fn(size, size, |r, c| a[(r, c)] * scale[r] * scale[c]);
    let cholesky = scaled
        .clone()
        .cholesky()
        .expect("the objective is positive definite");
    let rhs = b.component_mul(&scale);
    // The scaled system still has a condition number near 1e10 (the cutoff is far below the
    // sample rate), so a plain f64 solve is good to ~1e-7 only. Iterative refinement with the
    // residual in double-double arithmetic converges to the f64-exact solution of this system.
    let mut z = cholesky.solve(&rhs);
    for _ in 0..8 {
        let residual = residual_double_double(&scaled, &z, &rhs);
        let dz = cholesky.solve(&residual);
        z += &dz;
        if dz.norm() <= 1e-17 * z.norm() {
            break;
        }
    }
    let x = z.component_mul(&scale);

    (0..n)
        .map(|k| [x[3 * k], x[3 * k + 1], x[3 * k + 2]])
        .collect()
}

/// b − A z with every product and sum error-free (two-product by fma, two-sum), rounded once.
fn residual_double_double(a: &DMatrix<f64>, z: &DVector<f64>, b: &DVector<f64>) -> DVector<f64> {
    let two_sum = |x: f64, y: f64| {
        let s = x + y;
        let v = s - x;
        (s, (x - (s - v)) + (y - v))
    };
    DVector::from_fn(b.len(), |r, _| {
        let (mut hi, mut lo) = (b[r], 0.0);
        for c in 0..z.len() {
            let p = -a[(r, c)] * z[c];
            let p_error = (-a[(r, c)]).mul_add(z[c], -p);
            let (s, e) = two_sum(hi, p);
            hi = s;
            lo += e + p_error;
        }
        hi + lo
    })
}

/// The same minimiser in whitened increments: x_{k+1} = F_k x_k + L_k z_k with L_k Lᵀ_k = Q_k
/// turns the dynamics term into |z|², so the objective is the linear least-squares problem
/// |[M/σ; 0 I] (x₀, z) − (y/σ, 0)|², solved densely by QR. At 1 kHz the knot-state normal
/// equations above are too ill-conditioned for a 1e-8 reference in f64 (the assembled blocks
/// FᵀQ⁻¹F, −FᵀQ⁻¹, Q⁻¹ cancel to ~1e-10 of their size for smooth motion); this form has no
/// such cancellation and squares no condition number.
fn dense_solve_whitened(
    model: &JointModel,
    stamps: &[i64],
    positions: &[f64],
    velocities: &[f64],
) -> Vec<State> {
    let n = stamps.len();
    // Free start components: all three, or q' and q'' (velocity-only: q₀ = 0).
    let free: Vec<usize> = if model.measured.position() {
        vec![0, 1, 2]
    } else {
        vec![1, 2]
    };
    let variables = free.len() + 3 * (n - 1);
    let mut jacobians = Vec::with_capacity(n);
    let mut jacobian = DMatrix::<f64>::zeros(3, variables);
    for (c, &component) in free.iter().enumerate() {
        jacobian[(component, c)] = 1.0;
    }
    jacobians.push(jacobian.clone());
    for k in 1..n {
        let h = seconds(stamps[k] - stamps[k - 1]);
        let f = transition(h);
        let l = nalgebra::Cholesky::new(process_noise(h, model.jerk_density))
            .expect("Q is positive definite")
            .l();
        let fd = DMatrix::from_fn(3, 3, |r, c| f[(r, c)]);
        jacobian = &fd * &jacobian;
        let at = free.len() + 3 * (k - 1);
        for r in 0..3 {
            for c in 0..3 {
                jacobian[(r, at + c)] += l[(r, c)];
            }
        }
        jacobians.push(jacobian.clone());
    }
    let mut rows: Vec<(usize, f64, f64)> = Vec::new(); // (knot·3 + component, y, σ)
    for k in 0..n {
        if model.measured.position() {
            rows.push((3 * k, positions[k], model.position_sigma));
        }
        if model.measured.velocity() {
            rows.push((3 * k + 1, velocities[k], model.velocity_sigma));
        }
    }
    let prior_rows = 3 * (n - 1);
    let mut a = DMatrix::<f64>::zeros(rows.len() + prior_rows, variables);
    let mut b = DVector::<f64>::zeros(rows.len() + prior_rows);
    for (i, &(at, y, sigma)) in rows.iter().enumerate() {
        let (k, component) = (at / 3, at % 3);
        for c in 0..variables {
            a[(i, c)] = jacobians[k][(component, c)] / sigma;
        }
        b[i] = y / sigma;
    }
    for r in 0..prior_rows {
        a[(rows.len() + r, free.len() + r)] = 1.0;
    }
    // Column scaling (the start columns carry 1/σ, the increments 1).
    let scale = DVector::from_fn(variables, |c, _| 1.0 / a.column(c).norm());
    for c in 0..variables {
        let s = scale[c];
        a.column_mut(c).scale_mut(s);
    }
    let qr = a.qr();
    let qtb = qr.q().transpose() * &b;
    let w = qr
        .r()
        .solve_upper_triangular(&qtb)
        .expect("full column rank")
        .component_mul(&scale);
    jacobians
        .iter()
        .map(|j| {
            let x = j * &w;
            [x[0], x[1], x[2]]
        })
        .collect()
}

fn max_relative(a: &[State], b: &[State]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for d in 0..3 {
        let peak = b.iter().map(|s| s[d].abs()).fold(0.0, f64::max);
        out[d] = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x[d] - y[d]).abs())
            .fold(0.0, f64::max)
            / peak;
    }
    out
}

fn check(measured: Measured, rate_hz: f64, bandwidth_hz: f64, jitter: bool, whitened: bool) {
    let n_seconds = if whitened { 200.0 } else { 300.0 } / rate_hz;
    let stamps = stamps_ns(n_seconds, rate_hz, jitter, 3);
    let positions = encoder_positions(Motion::TwoSines, &stamps, 16);
    let velocities: Vec<f64> = stamps
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            Motion::TwoSines.derivatives(seconds(t))[1]
                + 2e-3 * (((k * 37) % 11) as f64 / 5.0 - 1.0)
        })
        .collect();
    let mut config = PositionConfig::new(1, 1.0 / rate_hz);
    config.measured = measured;
    config.position_sigma = vec![revolute_encoder_sigma(16)];
    config.velocity_sigma = vec![1.2e-3];
    config.bandwidth_hz = bandwidth_hz;
    let model = config.model(0);
    let p: &[f64] = if measured.position() { &positions } else { &[] };
    let v: &[f64] = if measured.velocity() {
        &velocities
    } else {
        &[]
    };
    let recursive = smooth_joint(&model, StartKind::Diffuse, &stamps, p, v).unwrap();
    let dense = if whitened {
        dense_solve_whitened(&model, &stamps, p, v)
    } else {
        dense_solve(&model, &stamps, p, v)
    };
    let error = max_relative(&recursive, &dense);

    let form = if whitened {
        "whitened, QR"
    } else {
        "knot states, SPD"
    };
    println!(
        "{measured:?}, {rate_hz} Hz, f_c {bandwidth_hz} Hz, jitter {jitter}, {form}: {error:?}"
    );
    for (d, e) in error.iter().enumerate() {
        assert!(*e <= 1e-8, "{measured:?} {rate_hz} Hz d{d}: {error:?}");
    }
}

#[test]
fn full_smoother_equals_the_dense_minimiser_of_the_objective() {
    for measured in [
        Measured::Position,
        Measured::Velocity,
        Measured::PositionVelocity,
    ] {
        check(measured, 100.0, 5.0, true, true);
        check(measured, 1000.0, 16.0, true, true);
        check(measured, 1000.0, 8.0, false, true);
        // The knot-state normal equations are accurate enough for 1e-8 only at a low rate, and
        // with positions measured: with velocities alone q enters only through the dynamics
        // blocks and that form itself is good to ~3e-8.
        if measured.position() {
            check(measured, 100.0, 5.0, true, false);
        }
    }
}

#[test]
fn hermite_energy_is_the_quadratic_form() {
    let (x0, x1, h, qc) = ([0.2, -1.0, 3.0], [0.1, 0.4, -5.0], 0.03, 2.5);
    let c = hermite(&x0, &x1, h);
    // q''' = 6c3 + 24c4 s + 60c5 s²: a quadratic, so 3-point Gauss–Legendre integrates its
    // square (degree 4) exactly.
    let jerk = |s: f64| 6.0 * c[3] + 24.0 * c[4] * s + 60.0 * c[5] * s * s;
    let nodes = [-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()];
    let weights = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
    let energy: f64 = nodes
        .iter()
        .zip(weights)
        .map(|(&x, w)| w * jerk(0.5 * h * (x + 1.0)).powi(2))
        .sum::<f64>()
        * 0.5
        * h;
    let f = transition(h);
    let d = nalgebra::Vector3::from(x1) - f * nalgebra::Vector3::from(x0);
    let form = (d.transpose() * process_noise_inverse(h, qc) * d)[(0, 0)];
    assert!(
        (energy / qc - form).abs() <= 1e-10 * form,
        "∫q'''²/Q_c = {} vs dᵀQ⁻¹d = {form}",
        energy / qc
    );
}
