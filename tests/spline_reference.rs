//! Table 1 of the interpolation paper (docs/validation.md) and the benchmark motion.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hodyn::spline::{Basis, BatchConfig, EndCondition, QuinticSpline, QuinticStream, StreamConfig};

const KNOTS: [f64; 5] = [0.0, 0.15, 0.30, 0.45, 0.60];

fn table1_accelerations(scale: f64) -> Vec<f64> {
    let a = scale * 20.0 * 0.15f64.powi(3);
    vec![0.0, a, 4.0 * a, a, 0.0]
}

fn table1_fit() -> QuinticSpline {
    let mut config = BatchConfig::new(2);
    config.start = EndCondition::Jerk(0.0);
    config.end = EndCondition::Snap(0.0);
    QuinticSpline::fit(
        &KNOTS,
        &[table1_accelerations(0.7681), table1_accelerations(1.0973)],
        &config,
    )
    .expect("Table 1 fit")
}

/// Rows highest power first, as printed.
fn assert_table(
    fit: &QuinticSpline,
    joint: usize,
    table: &[[f64; 6]; 4],
    tolerance: f64,
    what: &str,
) {
    for (i, row) in table.iter().enumerate() {
        let segment = fit.segment(joint, i, Basis::Global);
        for (k, &expected) in row.iter().enumerate() {
            let got = segment.coefficients[5 - k];
            assert!(
                (got - expected).abs() <= tolerance,
                "{what}: joint {joint} segment {i} coefficient of tau^{}: got {got}, expected {expected} (tolerance {tolerance})",
                5 - k
            );
        }
    }
}

/// The exact fit, rounded to 4 decimals (so within 1e-4 incl. rounding 5e-5).
const EXACT_JOINT1: [[f64; 6]; 4] = [
    [0.7681, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-2.3043, 2.3043, -0.6913, 0.1037, -0.0078, 0.0002],
    [2.3043, -4.6086, 3.4564, -1.1406, 0.1789, -0.0110],
    [-0.7681, 2.3043, -2.7652, 1.6591, -0.4511, 0.0457],
];

/// The paper's printed Table 1 ("Polynomial Interpolation Functions in Advanced
/// Dynamics"), joint 1.
const PRINTED_JOINT1: [[f64; 6]; 4] = [
    [0.7681, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-2.3045, 2.3045, -0.6913, 0.1037, -0.0077, 0.0002],
    [2.3045, -4.609, 3.4567, -1.1407, 0.1788, -0.0109],
    [-0.7681, 2.3045, -2.7654, 1.6592, -0.4511, 0.0457],
];

/// Printed joint 2 (second column of the same table; legible in the extracted text).
const PRINTED_JOINT2: [[f64; 6]; 4] = [
    [1.0973, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-3.2921, 3.2921, -0.9876, 0.1481, -0.0111, 0.0003],
    [3.2921, -6.5843, 4.9382, -1.6296, 0.2555, -0.0156],
    [-1.0973, 3.2921, -3.9506, 2.3703, -0.6444, 0.0653],
];

#[test]
fn table1_matches_the_printed_values_for_both_joints() {
    let fit = table1_fit();
    // Within 6e-4 of the printed table (the paper rounded its inputs; up to 5e-4).
    assert_table(&fit, 0, &PRINTED_JOINT1, 6e-4, "printed joint 1");
    assert_table(&fit, 1, &PRINTED_JOINT2, 6e-4, "printed joint 2");
}

#[test]
fn table1_matches_the_exact_table() {
    let fit = table1_fit();
    // The exact table above is rounded to 4 decimals: 1e-4 covers the rounding.
    assert_table(&fit, 0, &EXACT_JOINT1, 1e-4, "exact joint 1");
    // Joint 2 is joint 1 scaled by 1.0973/0.7681 (linearity): compare scaled, same rounding
    // tolerance grown by the scale.
    let scale = 1.0973 / 0.7681;
    for i in 0..4 {
        let (g1, g2) = (
            fit.segment(0, i, Basis::Global),
            fit.segment(1, i, Basis::Global),
        );
        for k in 0..6 {
            let expected = g1.coefficients[k] * scale;
            assert!(
                (g2.coefficients[k] - expected).abs() <= 1e-12 * (1.0 + expected.abs()),
                "joint 2 segment {i} coefficient {k}: {} vs scaled {expected}",
                g2.coefficients[k]
            );
        }
    }
}

// ---- Benchmark motion (docs/design.md#the-leading-edge) ----

const T_MOTION: f64 = 1.7;
const INTERVALS: usize = 51;

/// Derivative `order` (0..=5) of q(t) = π(35x⁴ − 84x⁵ + 70x⁶ − 20x⁷), x = t/T.
fn motion(order: usize, t: f64) -> f64 {
    // Coefficients of x^k, differentiated `order` times with respect to t.
    let mut coefficients = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];
    for _ in 0..order {
        for k in 0..7 {
            coefficients[k] = coefficients[k + 1] * (k + 1) as f64 / T_MOTION;
        }
        coefficients[7] = 0.0;
    }
    let x = t / T_MOTION;
    std::f64::consts::PI * coefficients.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

fn motion_knots() -> Vec<f64> {
    (0..=INTERVALS)
        .map(|i| i as f64 * T_MOTION / INTERVALS as f64)
        .collect()
}

/// Peak |derivative| over a fine grid of the whole motion.
fn peak(order: usize) -> f64 {
    (0..=10_000)
        .map(|i| motion(order, i as f64 * T_MOTION / 10_000.0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn benchmark_motion_batch_jerk_and_snap() {
    let knots = motion_knots();
    let samples: Vec<f64> = knots.iter().map(|&t| motion(2, t)).collect();
    let config = BatchConfig::new(1); // jerk 0 at the start, not-a-knot end
    let fit = QuinticSpline::fit(&knots, &[samples], &config).unwrap();
    let (jerk_peak, snap_peak) = (peak(3), peak(4));
    let (mut jerk_error, mut snap_error) = (0.0f64, 0.0f64);
    let times: Vec<f64> = (0..=1300).map(|i| 0.2 + i as f64 * 1e-3).collect();
    let mut out = vec![[0.0; 6]; times.len()];
    fit.evaluate_sorted(0, &times, &mut out).unwrap();
    for (&t, d) in times.iter().zip(&out) {
        jerk_error = jerk_error.max((d[3] - motion(3, t)).abs());
        snap_error = snap_error.max((d[4] - motion(4, t)).abs());
    }
    eprintln!(
        "batch benchmark motion: jerk error {:.2e} of peak, snap error {:.3} % of peak",
        jerk_error / jerk_peak,
        100.0 * snap_error / snap_peak
    );
    // Jerk ≤ 1e-4 of peak, snap ≤ 0.3 % of peak on [0.2 s, 1.5 s].
    assert!(
        jerk_error <= 1e-4 * jerk_peak,
        "jerk error {jerk_error} vs peak {jerk_peak}"
    );
    assert!(
        snap_error <= 3e-3 * snap_peak,
        "snap error {snap_error} vs peak {snap_peak}"
    );
}

/// Streaming with a not-a-knot leading edge and jerk 0 at the start, whole run.
fn streaming_snap_error(lag: usize) -> f64 {
    let knots = motion_knots();
    let mut config = StreamConfig::new(1);
    config.lag_samples = lag;
    let mut stream = QuinticStream::new(1, config).unwrap();
    let mut worst = 0.0f64;
    for &t in &knots {
        let stamp_ns = (t * 1e9).round() as i64;
        stream.push(stamp_ns, &[motion(2, t)]).unwrap();
        if let Some((stamp, d)) = stream.lagged() {
            let error = (d[0][4] - motion(4, stamp as f64 * 1e-9)).abs();
            worst = worst.max(error);
        }
    }
    worst / peak(4)
}

#[test]
fn benchmark_motion_streaming_snap_at_lag_0_and_1() {
    let (lag0, lag1) = (streaming_snap_error(0), streaming_snap_error(1));
    eprintln!(
        "streaming snap error: lag 0 {:.3} % of peak, lag 1 {:.3} % of peak",
        100.0 * lag0,
        100.0 * lag1
    );
    // Lag 0 within 2 % of peak, lag 1 within 0.3 %, over the whole run.
    assert!(lag0 <= 0.02, "lag 0 snap error {lag0}");
    assert!(lag1 <= 0.003, "lag 1 snap error {lag1}");
}
