//! Smoothing mode (docs/design.md#smoothing): the Reinsch cubic smoothing spline of the
//! accelerations.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hodyn::spline::smoothing::{
    ReinschFactor, Smoothing, SmoothingError, StreamingSmoother, continuous_gain,
    cutoff_frequency_hz, discrete_gain, estimate_noise_sigma, eval_cubic, lambda_for_cutoff,
    lambda_from_initial_block, smooth_joint, smooth_joints,
};
use proptest::prelude::*;

// ---------- deterministic noise: SplitMix64 + Box–Muller (no OS entropy) ----------

struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

// ---------- the benchmark motion (docs/design.md#smoothing) ----------

const T_MOTION_S: f64 = 1.7;
const N_INTERVALS: usize = 51;
const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];
const INTERIOR_S: (f64, f64) = (0.2, 1.5);

/// q'' of q = π(35x⁴ − 84x⁵ + 70x⁶ − 20x⁷), x = t/T.
fn true_acceleration(t_s: f64) -> f64 {
    let x = t_s / T_MOTION_S;
    std::f64::consts::PI
        * (420.0 * x * x - 1680.0 * x.powi(3) + 2100.0 * x.powi(4) - 840.0 * x.powi(5))
        / T_MOTION_S.powi(2)
}

/// q'''' of the same motion.
fn true_snap(t_s: f64) -> f64 {
    let x = t_s / T_MOTION_S;
    std::f64::consts::PI * (840.0 - 10080.0 * x + 25200.0 * x * x - 16800.0 * x.powi(3))
        / T_MOTION_S.powi(4)
}

fn peak_abs(f: impl Fn(f64) -> f64) -> f64 {
    (0..=10_000)
        .map(|i| f(T_MOTION_S * i as f64 / 10_000.0).abs())
        .fold(0.0, f64::max)
}

struct Benchmark {
    knots_s: Vec<f64>,
    sigma: f64,
    noisy: Vec<Vec<f64>>,
    peak_snap: f64,
}

fn benchmark() -> Benchmark {
    let knots_s: Vec<f64> = (0..=N_INTERVALS)
        .map(|i| T_MOTION_S * i as f64 / N_INTERVALS as f64)
        .collect();
    let sigma = 0.005 * peak_abs(true_acceleration);
    let noisy = SEEDS
        .iter()
        .map(|&seed| {
            let mut rng = SplitMix64(seed.wrapping_mul(0x2545_F491_4F6C_DD1D));
            knots_s
                .iter()
                .map(|&t| true_acceleration(t) + sigma * rng.gaussian())
                .collect()
        })
        .collect();
    Benchmark {
        knots_s,
        sigma,
        noisy,
        peak_snap: peak_abs(true_snap),
    }
}

/// rms over [0.2 s, 1.5 s] (dense) of (snap − true snap) / peak |true snap|, snap linear
/// between knot values.
fn snap_rms_error(bench: &Benchmark, knot_snaps: &[f64]) -> f64 {
    let samples = 2000;
    let mut acc = 0.0;
    for i in 0..=samples {
        let t = INTERIOR_S.0 + (INTERIOR_S.1 - INTERIOR_S.0) * i as f64 / samples as f64;
        let snap = eval_cubic(
            &bench.knots_s,
            &vec![0.0; knot_snaps.len()],
            knot_snaps,
            2,
            t,
        )
        .unwrap();
        acc += (snap - true_snap(t)).powi(2);
    }
    (acc / (samples + 1) as f64).sqrt() / bench.peak_snap
}

/// Reference (test-only): second derivatives of the natural interpolating cubic spline
/// (tridiagonal, Thomas algorithm).
fn natural_interpolant_second_derivatives(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let rows = n - 2;
    let (mut c, mut r) = (vec![0.0; rows], vec![0.0; rows]);
    for j in 0..rows {
        let i = j + 1;
        let diag = (h[i - 1] + h[i]) / 3.0;
        let rhs = (y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1];
        let (sub, sup) = (h[i - 1] / 6.0, h[i] / 6.0);
        let denom = if j == 0 { diag } else { diag - sub * c[j - 1] };
        c[j] = sup / denom;
        r[j] = if j == 0 {
            rhs / denom
        } else {
            (rhs - sub * r[j - 1]) / denom
        };
    }
    for j in (0..rows).rev() {
        m[j + 1] = if j + 1 < rows {
            r[j] - c[j] * m[j + 2]
        } else {
            r[j]
        };
    }
    m
}

fn snaps_with_lambda(knots_s: &[f64], y: &[f64], lambda: f64) -> Vec<f64> {
    ReinschFactor::new(knots_s, None, lambda)
        .unwrap()
        .solve(y)
        .unwrap()
        .second_derivatives
}

/// dt before sample i (0 for the first), as a streaming producer sends it.
fn interval_before(knots_s: &[f64], i: usize) -> f64 {
    if i == 0 {
        0.0
    } else {
        knots_s[i] - knots_s[i - 1]
    }
}

struct SeedRow {
    exact: f64,
    true_sigma: f64,
    auto: f64,
    auto_sigma_ratio: f64,
    auto_order: usize,
    gcv: f64,
    best_fixed: f64,
    best_rho: f64,
}

fn benchmark_rows(bench: &Benchmark) -> Vec<SeedRow> {
    let h3 = (bench.knots_s[1] - bench.knots_s[0]).powi(3);
    bench
        .noisy
        .iter()
        .map(|y| {
            let err = |mode: Smoothing| {
                let joint = smooth_joint(&bench.knots_s, y, mode).unwrap();
                snap_rms_error(bench, &joint.solution.second_derivatives)
            };
            let estimate = estimate_noise_sigma(&bench.knots_s, y).unwrap();
            // Best fixed weight: scan ρ = λ/h³ over 1e-2..1e8 in 0.05-decade steps.
            let (best_rho, best_fixed) = (0..=200)
                .map(|i| {
                    let rho = 10f64.powf(-2.0 + 0.05 * i as f64);
                    (
                        rho,
                        snap_rms_error(bench, &snaps_with_lambda(&bench.knots_s, y, rho * h3)),
                    )
                })
                .fold((0.0, f64::INFINITY), |best, cand| {
                    if cand.1 < best.1 { cand } else { best }
                });
            SeedRow {
                exact: snap_rms_error(
                    bench,
                    &natural_interpolant_second_derivatives(&bench.knots_s, y),
                ),
                true_sigma: err(Smoothing::NoiseSigma(bench.sigma)),
                auto: err(Smoothing::Auto),
                auto_sigma_ratio: estimate.sigma / bench.sigma,
                auto_order: estimate.order,
                gcv: err(Smoothing::Gcv),
                best_fixed,
                best_rho,
            }
        })
        .collect()
}

/// The smoothing bounds: true σ ≤ 8 %, automatic ≤ 15 % and ≥ 3× better than exact interpolation,
/// for every seed. GCV and the best fixed weight are reported, not asserted.
#[test]
fn benchmark_snap_error_per_seed() {
    let bench = benchmark();
    let rows = benchmark_rows(&bench);
    println!(
        "noise sigma = {:.5} (0.5 % of peak |q''|), peak |snap| = {:.3}",
        bench.sigma, bench.peak_snap
    );
    println!(
        "seed | exact  | true sigma | auto (sigma_hat/sigma, order) | gcv    | best fixed (rho=lambda/h^3)"
    );
    for (seed, r) in SEEDS.iter().zip(&rows) {
        println!(
            "{seed:4} | {:5.1}% | {:9.2}% | {:5.2}% ({:.3}, {}) | {:5.1}% | {:.2}% ({:.2})",
            100.0 * r.exact,
            100.0 * r.true_sigma,
            100.0 * r.auto,
            r.auto_sigma_ratio,
            r.auto_order,
            100.0 * r.gcv,
            100.0 * r.best_fixed,
            r.best_rho
        );
    }
    for (seed, r) in SEEDS.iter().zip(&rows) {
        assert!(
            r.true_sigma <= 0.08,
            "seed {seed}: true-sigma snap error {:.4} > 8 %",
            r.true_sigma
        );
        assert!(
            r.auto <= 0.15,
            "seed {seed}: automatic snap error {:.4} > 15 %",
            r.auto
        );
        assert!(
            3.0 * r.auto <= r.exact,
            "seed {seed}: automatic {:.4} not 3x better than exact interpolation {:.4}",
            r.auto,
            r.exact
        );
    }
}

/// λ chosen for streaming on an initial block (the first 0.9 s, 28 samples) with the true σ,
/// then the whole run streamed and finished: the snap must meet the true-σ bound (8 %) too.
#[test]
fn streaming_lambda_from_initial_block_meets_true_sigma_bound() {
    let bench = benchmark();
    let block = 28;
    let h3 = (bench.knots_s[1] - bench.knots_s[0]).powi(3);
    for (seed, y) in SEEDS.iter().zip(&bench.noisy) {
        let lambdas = lambda_from_initial_block(
            &bench.knots_s[..block],
            &[&y[..block]],
            Smoothing::NoiseSigma(bench.sigma),
        )
        .unwrap();
        let mut stream = StreamingSmoother::new(1, lambdas[0], 1e-10, 64).unwrap();
        for (i, &v) in y.iter().enumerate() {
            stream
                .push(interval_before(&bench.knots_s, i), &[v])
                .unwrap();
        }
        stream.finish();
        let snaps: Vec<f64> = (0..y.len() as u64)
            .map(|k| stream.knot(k, 0).unwrap().1)
            .collect();
        let err = snap_rms_error(&bench, &snaps);
        let full = smooth_joint(&bench.knots_s, y, Smoothing::NoiseSigma(bench.sigma))
            .unwrap()
            .lambda;
        println!(
            "seed {seed}: block rho = {:.3}, full-record rho = {:.3}, streamed snap error {:.2}%",
            lambdas[0] / h3,
            full / h3,
            100.0 * err
        );
        assert!(
            err <= 0.08,
            "seed {seed}: streaming snap error {err:.4} > 8 %"
        );
    }
}

/// Leading-edge bias: the snap of the knot `lag` samples behind the newest, as published at
/// that moment, against the truth over the interior. Natural newest end: large at lag 0,
/// shrinking with lag (reported; asserted only to halve from lag 0 to lag 10).
#[test]
fn streaming_leading_edge_bias_falls_with_lag() {
    let bench = benchmark();
    let lags = [0usize, 1, 2, 5, 10];
    for (seed, y) in SEEDS.iter().zip(&bench.noisy) {
        let lambda = smooth_joint(&bench.knots_s, y, Smoothing::Auto)
            .unwrap()
            .lambda;
        let mut sq = [0.0; 5];
        let mut counts = [0usize; 5];
        let mut stream = StreamingSmoother::new(1, lambda, 1e-10, 64).unwrap();
        for (i, &v) in y.iter().enumerate() {
            stream
                .push(interval_before(&bench.knots_s, i), &[v])
                .unwrap();
            for (l, &lag) in lags.iter().enumerate() {
                if i >= lag {
                    let k = i - lag;
                    let t = bench.knots_s[k];
                    if (INTERIOR_S.0..=INTERIOR_S.1).contains(&t) {
                        sq[l] += (stream.knot(k as u64, 0).unwrap().1 - true_snap(t)).powi(2);
                        counts[l] += 1;
                    }
                }
            }
        }
        let errs: Vec<f64> = (0..5)
            .map(|l| (sq[l] / counts[l] as f64).sqrt() / bench.peak_snap)
            .collect();
        let line: Vec<String> = lags
            .iter()
            .zip(&errs)
            .map(|(lag, e)| format!("lag {lag}: {:.1}%", 100.0 * e))
            .collect();
        println!(
            "seed {seed}: knot snap rms error at publication, {}",
            line.join(", ")
        );
        assert!(
            errs[4] < 0.5 * errs[0],
            "seed {seed}: lag 10 error {} not below half of lag 0 error {}",
            errs[4],
            errs[0]
        );
    }
}

fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want}, tolerance {tol}"
    );
}

fn scale_of(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |a, x| a.max(x.abs()))
}

fn random_knots_and_data(rng: &mut SplitMix64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut t = vec![0.0];
    for _ in 1..n {
        let last = *t.last().unwrap();
        t.push(last + 0.01 * (0.5 + 1.5 * rng.uniform()));
    }
    let y = t
        .iter()
        .map(|&ti| (7.0 * ti).sin() + 0.3 * rng.gaussian())
        .collect();
    (t, y)
}

/// λ → 0 is the natural interpolating cubic spline (reference in this file): γ to 1e-9 of its
/// scale, g = y to 1e-9 (λ = 1e-18 makes λM ~1e-12 of R here).
#[test]
fn lambda_to_zero_is_natural_interpolant() {
    let mut rng = SplitMix64(11);
    for n in [3usize, 4, 5, 17, 80] {
        let (t, y) = random_knots_and_data(&mut rng, n);
        let reference = natural_interpolant_second_derivatives(&t, &y);
        let scale = scale_of(&reference);
        for lambda in [0.0, 1e-18] {
            let sol = ReinschFactor::new(&t, None, lambda)
                .unwrap()
                .solve(&y)
                .unwrap();
            for i in 0..n {
                assert_close(
                    &format!("n={n} lambda={lambda} gamma[{i}]"),
                    sol.second_derivatives[i],
                    reference[i],
                    1e-9 * scale,
                );
                assert_close(
                    &format!("n={n} lambda={lambda} g[{i}]"),
                    sol.values[i],
                    y[i],
                    1e-9,
                );
            }
        }
    }
}

/// λ → ∞ tends to the least-squares straight line. The departure from the line falls like 1/λ;
/// at ρ = λ/h̄³ = 1e14 with n = 60 it is below 1e-6 of the data scale.
#[test]
fn lambda_to_infinity_is_least_squares_line() {
    let mut rng = SplitMix64(12);
    let (t, y) = random_knots_and_data(&mut rng, 60);
    let n = t.len() as f64;
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let slope = t
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - mt) * (b - my))
        .sum::<f64>()
        / t.iter().map(|a| (a - mt).powi(2)).sum::<f64>();
    let h_mean = (t[59] - t[0]) / 59.0;
    let factor = ReinschFactor::new(&t, None, 1e14 * h_mean.powi(3)).unwrap();
    let sol = factor.solve(&y).unwrap();
    for (i, &ti) in t.iter().enumerate() {
        assert_close(
            &format!("g[{i}]"),
            sol.values[i],
            my + slope * (ti - mt),
            1e-6,
        );
        assert!(
            sol.second_derivatives[i].abs() <= 1e-6,
            "gamma[{i}] = {}",
            sol.second_derivatives[i]
        );
    }
    // A straight line has 2 degrees of freedom.
    assert_close("trace", factor.influence_trace(), 2.0, 1e-6);
}

/// The O(n) Hutchinson–de Hoog trace equals the trace of the influence matrix built column by
/// column (A e_i), for random non-uniform knots and weights; rounding only, so 1e-9.
#[test]
fn influence_trace_matches_dense() {
    let mut rng = SplitMix64(13);
    for n in [3usize, 4, 7, 40] {
        let (t, _) = random_knots_and_data(&mut rng, n);
        let w: Vec<f64> = (0..n).map(|_| 0.2 + rng.uniform()).collect();
        for rho in [1e-2, 1.0, 1e3] {
            let factor = ReinschFactor::new(&t, Some(&w), rho * 1e-6).unwrap();
            let dense: f64 = (0..n)
                .map(|i| {
                    let mut e = vec![0.0; n];
                    e[i] = 1.0;
                    factor.solve(&e).unwrap().values[i]
                })
                .sum();
            assert_close(
                &format!("n={n} rho={rho} trace"),
                factor.influence_trace(),
                dense,
                1e-9 * n as f64,
            );
        }
    }
}

/// The weighted solution satisfies the Reinsch equations it was derived from: γ are the
/// natural spline second derivatives through g (Rγ = Qᵀg), and g = y − λW⁻¹Qγ; 1e-9 of scale.
#[test]
fn weighted_solution_satisfies_reinsch_equations() {
    let mut rng = SplitMix64(14);
    let (t, y) = random_knots_and_data(&mut rng, 30);
    let n = t.len();
    let w: Vec<f64> = (0..n).map(|_| 0.2 + rng.uniform()).collect();
    let lambda = 3e-6;
    let sol = ReinschFactor::new(&t, Some(&w), lambda)
        .unwrap()
        .solve(&y)
        .unwrap();
    let h: Vec<f64> = t.windows(2).map(|p| p[1] - p[0]).collect();
    let gamma = &sol.second_derivatives;
    let through_g = natural_interpolant_second_derivatives(&t, &sol.values);
    let scale = scale_of(gamma);
    for i in 0..n {
        assert_close(&format!("gamma[{i}]"), gamma[i], through_g[i], 1e-9 * scale);
        let mut q_gamma = 0.0;
        if i >= 1 {
            q_gamma += (gamma[i - 1] - gamma[i]) / h[i - 1];
        }
        if i + 1 < n {
            q_gamma += (gamma[i + 1] - gamma[i]) / h[i];
        }
        assert_close(
            &format!("g[{i}]"),
            sol.values[i],
            y[i] - lambda * q_gamma / w[i],
            1e-9,
        );
    }
}

/// Equivalent low-pass cutoff: smoothing a long sinusoid at 0.25 f_c, f_c and 4 f_c
/// (f_s = 30 Hz, f_c = 1.5 Hz, so 4 f_c = 0.2 f_s). The gain is measured by projection on
/// sin/cos over whole cycles in the middle of a 60 s record, 20 s from either end, where the end
/// transients (decaying like e^(−ω_c t/√2), e^(−133) here) are gone: so the measured gain equals
/// the exact discrete response to rounding (asserted 1e-6 relative). The continuous formula
/// 1/(1 + λhω⁴) differs from it by O(θ⁴) in the penalty, 0.5 % at 0.2 f_s: asserted within 1 %
/// relative, and the gain at f_c within 1 % of 1/2.
#[test]
fn cutoff_frequency_matches_formula() {
    let fs_hz = 30.0;
    let h = 1.0 / fs_hz;
    let fc_hz = 1.5;
    let lambda = lambda_for_cutoff(fc_hz, h);
    assert_close(
        "cutoff round trip",
        cutoff_frequency_hz(lambda, h),
        fc_hz,
        1e-12,
    );
    let n = (60.0 * fs_hz) as usize + 1;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
    let factor = ReinschFactor::new(&t, None, lambda).unwrap();
    for f_hz in [0.25 * fc_hz, fc_hz, 4.0 * fc_hz] {
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| (2.0 * std::f64::consts::PI * f_hz * ti + 0.3).sin())
            .collect();
        let g = factor.solve(&y).unwrap().values;
        // Window: 20 s (a whole number of cycles for these f) starting at 20 s.
        let start = (20.0 * fs_hz) as usize;
        let len = (20.0 * fs_hz) as usize;
        let (mut s_in, mut c_in, mut s_out, mut c_out) = (0.0, 0.0, 0.0, 0.0);
        for i in start..start + len {
            let phase = 2.0 * std::f64::consts::PI * f_hz * t[i];
            s_in += y[i] * phase.sin();
            c_in += y[i] * phase.cos();
            s_out += g[i] * phase.sin();
            c_out += g[i] * phase.cos();
        }
        let gain = s_out.hypot(c_out) / s_in.hypot(c_in);
        let exact = discrete_gain(lambda, h, f_hz);
        let approx = continuous_gain(lambda, h, f_hz);
        println!(
            "f = {f_hz:5.3} Hz: measured gain {gain:.6}, discrete {exact:.6}, 1/(1+lambda h w^4) {approx:.6}"
        );
        assert!(
            (gain / exact - 1.0).abs() <= 1e-6,
            "f={f_hz}: measured {gain} vs discrete {exact}"
        );
        assert!(
            (gain / approx - 1.0).abs() <= 0.01,
            "f={f_hz}: measured {gain} vs continuous {approx}"
        );
        if f_hz == fc_hz {
            assert!((gain / 0.5 - 1.0).abs() <= 0.01, "gain at f_c: {gain}");
        }
    }
}

#[test]
fn smoothing_parses_cli_spelling() {
    assert_eq!("off".parse::<Smoothing>().unwrap(), Smoothing::Off);
    assert_eq!("AUTO".parse::<Smoothing>().unwrap(), Smoothing::Auto);
    assert_eq!("gcv".parse::<Smoothing>().unwrap(), Smoothing::Gcv);
    assert_eq!(
        "0.05".parse::<Smoothing>().unwrap(),
        Smoothing::NoiseSigma(0.05)
    );
    assert_eq!(
        "lambda=1e-4".parse::<Smoothing>().unwrap(),
        Smoothing::Lambda(1e-4)
    );
    for bad in [
        "",
        "smooth",
        "-0.1",
        "0",
        "nan",
        "inf",
        "lambda=-1",
        "lambda=x",
    ] {
        assert!(bad.parse::<Smoothing>().is_err(), "'{bad}' parsed");
    }
    assert!(matches!(
        "-0.1".parse::<Smoothing>(),
        Err(SmoothingError::InvalidSigma { .. })
    ));
    let err = "smooth".parse::<Smoothing>().unwrap_err().to_string();
    assert!(
        err.contains("'smooth'") && err.contains("off, auto, gcv"),
        "{err}"
    );
    for mode in [
        Smoothing::Off,
        Smoothing::Auto,
        Smoothing::Gcv,
        Smoothing::NoiseSigma(0.25),
        Smoothing::Lambda(2e-3),
    ] {
        assert_eq!(mode.to_string().parse::<Smoothing>().unwrap(), mode);
    }
}

#[test]
fn errors_name_what_and_where() {
    let err = smooth_joint(&[0.0, 0.1, 0.1, 0.3], &[1.0; 4], Smoothing::Auto).unwrap_err();
    assert_eq!(
        err,
        SmoothingError::NonIncreasingKnots {
            index: 2,
            previous: 0.1,
            current: 0.1
        }
    );
    assert!(
        err.to_string().contains("t[2]") && err.to_string().contains("t[1]"),
        "{err}"
    );
    let err = smooth_joint(&[0.0, 0.1, 0.2], &[1.0; 2], Smoothing::Off).unwrap_err();
    assert!(
        matches!(
            err,
            SmoothingError::LengthMismatch {
                expected: 3,
                got: 2,
                ..
            }
        ),
        "{err}"
    );
    let err = smooth_joint(
        &[0.0, 0.1, 0.2],
        &[1.0, f64::NAN, 0.0],
        Smoothing::Lambda(1.0),
    )
    .unwrap_err();
    assert!(
        matches!(err, SmoothingError::NonFinite { index: 1, .. }),
        "{err}"
    );
    let mut stream = StreamingSmoother::new(2, 1e-5, 1e-10, 16).unwrap();
    stream.push(0.0, &[0.0, 1.0]).unwrap();
    assert!(matches!(
        stream.push(-0.01, &[0.0, 1.0]),
        Err(SmoothingError::InvalidInterval { sample: 1, .. })
    ));
    assert!(matches!(
        stream.push(0.01, &[0.0]),
        Err(SmoothingError::LengthMismatch {
            expected: 2,
            got: 1,
            ..
        })
    ));
    assert!(matches!(
        stream.push(0.01, &[0.0, f64::INFINITY]),
        Err(SmoothingError::NonFiniteSample { joint: 1, .. })
    ));
    assert!(matches!(
        stream.knot(5, 0),
        Err(SmoothingError::KnotNotHeld { knot: 5, .. })
    ));
    assert!(matches!(
        stream.knot(0, 2),
        Err(SmoothingError::JointOutOfRange { joint: 2, .. })
    ));
    let fit = smooth_joints(
        &[0.0, 0.1, 0.2],
        &[[1.0, 2.0, 0.0]],
        Smoothing::Lambda(1e-3),
    )
    .unwrap();
    assert!(matches!(
        fit.eval(1, 0, 0.05),
        Err(SmoothingError::JointOutOfRange {
            joint: 1,
            n_joints: 1
        })
    ));
    assert!(matches!(
        eval_cubic(&[0.0, 0.1, 0.2], &[1.0; 3], &[0.0; 2], 0, 0.05),
        Err(SmoothingError::LengthMismatch {
            expected: 3,
            got: 2,
            ..
        })
    ));
    assert!(StreamingSmoother::new(1, -1.0, 1e-10, 16).is_err());
    assert!(StreamingSmoother::new(1, 1.0, 0.0, 16).is_err());
}

/// The difference-based σ estimate on non-uniform knots: smooth signal plus noise, n = 400.
/// Its standard error is about sqrt(Σρ²/(2m)) ≤ sqrt(3.2/800) ≈ 6 % (ρ the correlation of
/// overlapping differences); 15 % is 2.4 of those (and the RNG seeds are fixed). A noise-free cubic
/// on non-uniform knots gives σ ≈ 0: its third and higher divided differences vanish.
#[test]
fn noise_estimate_on_non_uniform_knots() {
    for seed in 0..5 {
        let mut rng = SplitMix64(100 + seed);
        let mut t = vec![0.0];
        for _ in 1..400 {
            let last = *t.last().unwrap();
            t.push(last + 0.005 * (0.5 + 1.5 * rng.uniform()));
        }
        let sigma = 0.02;
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| 2.0 * (3.0 * ti).sin() + ti * ti + sigma * rng.gaussian())
            .collect();
        let est = estimate_noise_sigma(&t, &y).unwrap();
        println!(
            "seed {seed}: sigma_hat/sigma = {:.3} at order {}",
            est.sigma / sigma,
            est.order
        );
        assert!(
            (est.sigma / sigma - 1.0).abs() <= 0.15,
            "seed {seed}: {est:?}"
        );
    }
    let t: Vec<f64> = (0..50)
        .map(|i| 0.02 * i as f64 + 0.003 * ((i * 7) % 5) as f64)
        .collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&ti| 1.0 + ti - 2.0 * ti * ti + 0.5 * ti.powi(3))
        .collect();
    let est = estimate_noise_sigma(&t, &y).unwrap();
    assert!(est.sigma <= 1e-9, "noise-free cubic: {est:?}");
}

/// Several joints share the knots; each gets its own λ.
#[test]
fn joints_are_smoothed_independently() {
    let bench = benchmark();
    let joints = [
        bench.noisy[0].clone(),
        bench.noisy[1].iter().map(|v| 3.0 * v).collect::<Vec<_>>(),
    ];
    let all = smooth_joints(&bench.knots_s, &joints, Smoothing::Auto).unwrap();
    for (j, samples) in joints.iter().enumerate() {
        let single = smooth_joint(&bench.knots_s, samples, Smoothing::Auto).unwrap();
        assert_eq!(all.joints[j], single);
    }
    // Scaling the data by 3 scales the estimated σ by 3 and leaves λ (nearly) unchanged.
    let one = smooth_joint(&bench.knots_s, &bench.noisy[1], Smoothing::Auto).unwrap();
    assert!(
        (all.joints[1].lambda / one.lambda - 1.0).abs() < 1e-6,
        "{} vs {}",
        all.joints[1].lambda,
        one.lambda
    );
    // eval: g'' at a knot is the knot snap; g at a knot the knot value.
    let k = 20;
    let sol = &all.joints[0].solution;
    assert_close(
        "g''",
        all.eval(0, 2, bench.knots_s[k]).unwrap(),
        sol.second_derivatives[k],
        1e-9 * scale_of(&sol.second_derivatives),
    );
    assert_close(
        "g",
        all.eval(0, 0, bench.knots_s[k]).unwrap(),
        sol.values[k],
        1e-12,
    );
}

/// g, g', g'', g''' from `eval_cubic` are consistent (central differences), and C2 at knots.
#[test]
fn eval_cubic_derivatives_are_consistent() {
    let mut rng = SplitMix64(15);
    let (t, y) = random_knots_and_data(&mut rng, 20);
    let sol = ReinschFactor::new(&t, None, 1e-6)
        .unwrap()
        .solve(&y)
        .unwrap();
    let (g, m) = (&sol.values, &sol.second_derivatives);
    let scale = 1.0 + scale_of(m);
    let e = 1e-5;
    for i in 0..200 {
        let x = t[0] + (t[19] - t[0]) * (i as f64 + 0.5) / 200.0;
        let fd = |order: usize| {
            (eval_cubic(&t, g, m, order, x + e).unwrap()
                - eval_cubic(&t, g, m, order, x - e).unwrap())
                / (2.0 * e)
        };
        // Central-difference error ~ e²·(next derivative) ≤ 1e-10·scale/h: 1e-4·scale is loose
        // but still catches a wrong coefficient (errors of order scale).
        assert_close(
            "g'",
            eval_cubic(&t, g, m, 1, x).unwrap(),
            fd(0),
            1e-4 * scale,
        );
        assert_close(
            "g''",
            eval_cubic(&t, g, m, 2, x).unwrap(),
            fd(1),
            1e-4 * scale,
        );
        if !t.iter().any(|&k| (k - x).abs() < e) {
            assert_close(
                "g'''",
                eval_cubic(&t, g, m, 3, x).unwrap(),
                fd(2),
                1e-4 * scale,
            );
        }
    }
    for k in 1..19 {
        for order in 0..=2 {
            let left = eval_cubic(&t[..=k], &g[..=k], &m[..=k], order, t[k]).unwrap();
            let right = eval_cubic(&t[k..], &g[k..], &m[k..], order, t[k]).unwrap();
            assert_close(&format!("C{order} at knot {k}"), left, right, 1e-9 * scale);
        }
    }
}

/// Runs the stream over `t` and `joints` (per joint), taking and releasing settled knots as a
/// consumer would; returns the taken (value, snap) per knot and joint, and the smoother.
fn stream_and_collect(
    t: &[f64],
    joints: &[Vec<f64>],
    lambdas: &[f64],
    max_unsettled: usize,
    settled_capacity: usize,
) -> (Vec<Vec<(f64, f64)>>, StreamingSmoother) {
    let mut stream =
        StreamingSmoother::with_lambdas(lambdas, 1e-10, max_unsettled, settled_capacity).unwrap();
    let mut taken: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut sample = vec![0.0; joints.len()];
    for i in 0..t.len() {
        for (p, j) in joints.iter().enumerate() {
            sample[p] = j[i];
        }
        let dt = if i == 0 { 0.0 } else { t[i] - t[i - 1] };
        stream.push(dt, &sample).unwrap();
        let settled = stream.settled_count();
        while (taken.len() as u64) < settled {
            let k = taken.len() as u64;
            taken.push(
                (0..joints.len())
                    .map(|p| stream.knot(k, p).unwrap())
                    .collect(),
            );
        }
        stream.release_settled(settled);
    }
    (taken, stream)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, .. ProptestConfig::default() })]

    /// Streaming equals the batch smoother of the whole history on settled knots, to 1e-9
    /// relative (values relative to max |g|, snaps to max |γ|), for random non-uniform knots,
    /// data and per-joint λ; settled knots are taken and released as they settle, through a
    /// small ring (wrap-around exercised).
    #[test]
    fn streaming_equals_batch_on_settled_knots(
        seed in any::<u64>(),
        n in 150usize..320,
        log_rho in proptest::collection::vec(-2.0f64..2.0, 1..4),
        spread in 0.0f64..0.9,
    ) {
        let mut rng = SplitMix64(seed);
        let h0 = 0.01;
        let mut t = vec![0.0];
        for _ in 1..n {
            let last = *t.last().unwrap();
            t.push(last + h0 * (1.0 + spread * (2.0 * rng.uniform() - 1.0)));
        }
        let joints: Vec<Vec<f64>> = log_rho
            .iter()
            .map(|_| {
                let (a, f) = (rng.gaussian(), 1.0 + 5.0 * rng.uniform());
                t.iter().map(|&ti| a * (f * ti).sin() + 0.1 * rng.gaussian()).collect()
            })
            .collect();
        let lambdas: Vec<f64> = log_rho.iter().map(|lr| 10f64.powf(*lr) * h0.powi(3)).collect();
        let (taken, stream) = stream_and_collect(&t, &joints, &lambdas, 400, 8);
        prop_assert_eq!(stream.forced_settles().0, 0);
        prop_assert!(!taken.is_empty(), "nothing settled (n = {})", n);
        for (p, samples) in joints.iter().enumerate() {
            let batch = ReinschFactor::new(&t, None, lambdas[p]).unwrap().solve(samples).unwrap();
            let g_scale = scale_of(&batch.values);
            let m_scale = scale_of(&batch.second_derivatives);
            for (k, knot) in taken.iter().enumerate() {
                let (g, m) = knot[p];
                prop_assert!((g - batch.values[k]).abs() <= 1e-9 * g_scale,
                    "joint {} knot {}: value {} vs batch {}", p, k, g, batch.values[k]);
                prop_assert!((m - batch.second_derivatives[k]).abs() <= 1e-9 * m_scale,
                    "joint {} knot {}: snap {} vs batch {}", p, k, m, batch.second_derivatives[k]);
            }
        }
    }
}

/// After `finish` every knot equals the batch solution (the natural end is then the true end):
/// knots settled before `finish` to the settled bound (1e-9 relative, as above), the others
/// exactly up to rounding (1e-12).
#[test]
fn streaming_finish_equals_batch_everywhere() {
    let mut rng = SplitMix64(16);
    let (t, y) = random_knots_and_data(&mut rng, 90);
    let lambda = 2e-6;
    let mut stream = StreamingSmoother::new(1, lambda, 1e-10, 200).unwrap();
    for i in 0..t.len() {
        stream
            .push(if i == 0 { 0.0 } else { t[i] - t[i - 1] }, &[y[i]])
            .unwrap();
    }
    let settled_before = stream.settled_count();
    assert!(
        settled_before > 0 && settled_before < 90,
        "settled before finish: {settled_before}"
    );
    stream.finish();
    assert_eq!(stream.settled_count(), 90);
    let batch = ReinschFactor::new(&t, None, lambda)
        .unwrap()
        .solve(&y)
        .unwrap();
    for k in 0..90 {
        let (g, m) = stream.knot(k as u64, 0).unwrap();
        let tol = if (k as u64) < settled_before {
            1e-9
        } else {
            1e-12
        };
        assert_close(
            &format!("g[{k}]"),
            g,
            batch.values[k],
            tol * scale_of(&batch.values),
        );
        assert_close(
            &format!("gamma[{k}]"),
            m,
            batch.second_derivatives[k],
            tol * scale_of(&batch.second_derivatives),
        );
    }
    assert!(matches!(
        stream.push(0.01, &[0.0]),
        Err(SmoothingError::Finished { .. })
    ));
}

/// Bounded lookback: with a heavy λ and a small `max_unsettled`, knots are force-settled and
/// counted; a consumer that never releases settled knots gets BufferFull, not a panic or growth.
#[test]
fn streaming_lookback_and_buffer_are_bounded() {
    let mut stream = StreamingSmoother::with_lambdas(&[1e3 * 1e-6], 1e-10, 8, 4).unwrap();
    let mut full = None;
    for i in 0..100 {
        if let Err(e) = stream.push(0.01, &[(i as f64 * 0.1).sin()]) {
            full = Some((i, e));
            break;
        }
        assert!(stream.knot_count() - stream.settled_count() <= 8);
    }
    let (forced, worst) = stream.forced_settles();
    assert!(
        forced > 0 && worst > 1e-10,
        "forced {forced}, worst gain {worst}"
    );
    let (i, e) = full.expect("a consumer that never releases must hit BufferFull");
    assert!(matches!(e, SmoothingError::BufferFull { .. }), "{e}");
    assert!(i <= 8 + 4 + 3, "buffer full at sample {i}");
    // Releasing makes room again.
    stream.release_settled(stream.settled_count());
    stream.push(0.01, &[0.0]).unwrap();
}

/// Bounded lookback over a long run: 20 000 noisy samples at ρ = λ/h³ = 1, releasing settled
/// knots as they come, with a lookback bound far above need. The decay bound alone keeps the
/// unsettled window small (K ≈ 36 at ρ = 1, measured; asserted ≤ 60) and never forces a settle,
/// so per-sample work stays O(K) whatever the history length.
#[test]
fn streaming_window_stays_bounded_on_long_runs() {
    let h = 0.002;
    let mut stream = StreamingSmoother::new(2, h * h * h, 1e-10, 400).unwrap();
    let mut rng = SplitMix64(17);
    let mut widest = 0;
    for i in 0..20_000 {
        let t = i as f64 * h;
        stream
            .push(
                h,
                &[
                    (3.0 * t).sin() + 0.01 * rng.gaussian(),
                    (0.5 * t).cos() + 0.01 * rng.gaussian(),
                ],
            )
            .unwrap();
        widest = widest.max(stream.knot_count() - stream.settled_count());
        stream.release_settled(stream.settled_count());
    }
    println!("widest unsettled window over 20000 samples: {widest}");
    assert_eq!(stream.forced_settles().0, 0);
    assert!(widest <= 60, "unsettled window grew to {widest}");
    assert!(stream.settled_count() >= 20_000 - 60);
}
