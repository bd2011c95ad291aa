//! Synthetic encoder data for the position estimator tests: the two test motions, stamps
//! (uniform or with ±20 % jitter, deterministic), quantisation, error metrics.
#![allow(dead_code)]

use hodyn::spline::position::{PositionConfig, PositionEstimator, State};
use hodyn::spline::segment::{Derivatives, evaluate_local};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A test motion: derivatives 0..5 at t seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// q = π(35x⁴ − 84x⁵ + 70x⁶ − 20x⁷), x = t/1.7 s: rest to rest, 0 → π in 1.7 s.
    Septic,
    /// q = 0.8 sin(2π 0.7 t) + 0.3 sin(2π 1.9 t + 0.4).
    TwoSines,
}

pub const SEPTIC_DURATION_S: f64 = 1.7;

impl Motion {
    pub fn name(self) -> &'static str {
        match self {
            Self::Septic => "septic 0→π in 1.7 s",
            Self::TwoSines => "two sines 0.7 + 1.9 Hz",
        }
    }

    /// Record length, s.
    pub fn duration_s(self) -> f64 {
        match self {
            Self::Septic => SEPTIC_DURATION_S,
            Self::TwoSines => 4.0,
        }
    }

    pub fn derivatives(self, t: f64) -> Derivatives {
        match self {
            Self::Septic => {
                let big_t = SEPTIC_DURATION_S;
                // Coefficients of π(35x⁴ − 84x⁵ + 70x⁶ − 20x⁷) in powers of x.
                let mut c = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];
                for v in &mut c {
                    *v *= std::f64::consts::PI;
                }
                let x = t / big_t;
                let mut out = [0.0; 6];
                for (d, o) in out.iter_mut().enumerate() {
                    let mut sum = 0.0;
                    for (k, &ck) in c.iter().enumerate().skip(d) {
                        let falling: f64 = (k - d + 1..=k).map(|f| f as f64).product();
                        sum += ck * falling * x.powi((k - d) as i32);
                    }
                    *o = sum / big_t.powi(d as i32);
                }
                out
            }
            Self::TwoSines => {
                let parts = [
                    (0.8, std::f64::consts::TAU * 0.7, 0.0),
                    (0.3, std::f64::consts::TAU * 1.9, 0.4),
                ];
                let mut out = [0.0; 6];
                for (a, w, phase) in parts {
                    let theta = w * t + phase;
                    let (s, c) = theta.sin_cos();
                    let values = [s, c, -s, -c, s, c];
                    for (d, o) in out.iter_mut().enumerate() {
                        *o += a * w.powi(d as i32) * values[d];
                    }
                }
                out
            }
        }
    }
}

/// Stamps at `rate_hz` over `duration_s` (inclusive of 0), optionally each displaced by a
/// uniform ±20 % of the interval (deterministic seed).
pub fn stamps_ns(duration_s: f64, rate_hz: f64, jitter: bool, seed: u64) -> Vec<i64> {
    let interval_ns = 1e9 / rate_hz;
    let count = (duration_s * rate_hz).round() as i64 + 1;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|k| {
            let offset = if jitter && k > 0 {
                rng.random_range(-0.2..0.2) * interval_ns
            } else {
                0.0
            };
            (k as f64 * interval_ns + offset).round() as i64
        })
        .collect()
}

/// Encoder reading: the position rounded to the quantum 2π/2^bits.
pub fn quantize(q: f64, bits: u32) -> f64 {
    let quantum = std::f64::consts::TAU / 2f64.powi(bits as i32);
    (q / quantum).round() * quantum
}

pub fn seconds(stamp_ns: i64) -> f64 {
    stamp_ns as f64 * 1e-9
}

/// Encoder positions of `motion` at `stamps`.
pub fn encoder_positions(motion: Motion, stamps: &[i64], bits: u32) -> Vec<f64> {
    stamps
        .iter()
        .map(|&t| quantize(motion.derivatives(seconds(t))[0], bits))
        .collect()
}

/// Peak |derivative d| of `motion` over its record (fine grid).
pub fn peak(motion: Motion, d: usize) -> f64 {
    let n = 20_000;
    (0..=n)
        .map(|i| motion.derivatives(motion.duration_s() * i as f64 / n as f64)[d].abs())
        .fold(0.0, f64::max)
}

/// One emitted knot: stamp and the derivatives at the end of its segment, plus the
/// derivatives at the start of that segment (for seams).
#[derive(Debug, Clone, Copy)]
pub struct Emitted {
    pub start_ns: i64,
    pub end_ns: i64,
    pub at_start: Derivatives,
    pub at_end: Derivatives,
}

/// Runs a single-joint estimator over a record and collects every emitted segment (including
/// those `finish` emits when `finish` is set).
pub fn run_stream(
    config: PositionConfig,
    stamps: &[i64],
    positions: &[f64],
    velocities: &[f64],
    finish: bool,
) -> (PositionEstimator, Vec<Emitted>) {
    let mut estimator = PositionEstimator::new(config).expect("valid config");
    let mut emitted = Vec::new();
    let collect = |estimator: &PositionEstimator, emitted: &mut Vec<Emitted>| {
        for span in estimator.newly_emitted() {
            let h = span.duration_ns as f64 * 1e-9;
            emitted.push(Emitted {
                start_ns: span.start_ns,
                end_ns: span.start_ns + span.duration_ns,
                at_start: evaluate_local(&span.coefficients[0], 0.0),
                at_end: evaluate_local(&span.coefficients[0], h),
            });
        }
    };
    for k in 0..stamps.len() {
        let p = if positions.is_empty() {
            &[][..]
        } else {
            &positions[k..=k]
        };
        let v = if velocities.is_empty() {
            &[][..]
        } else {
            &velocities[k..=k]
        };
        estimator.push(stamps[k], p, v).expect("valid sample");
        collect(&estimator, &mut emitted);
    }
    if finish {
        estimator.finish();
        collect(&estimator, &mut emitted);
    }
    (estimator, emitted)
}

/// Derivatives 0..5 at each knot of full-smoother states (from the Hermite segment ending at
/// that knot; knot 0 from the first segment's start).
pub fn knot_derivatives(stamps: &[i64], states: &[State]) -> Vec<Derivatives> {
    let segments = hodyn::spline::position::hermite_segments(stamps, states);
    let mut out = Vec::with_capacity(stamps.len());
    out.push(evaluate_local(&segments[0].coefficients, 0.0));
    for s in &segments {
        out.push(evaluate_local(&s.coefficients, s.end - s.start));
    }
    out
}
