//! Accuracy of the position estimator on synthetic encoder data: the septic 0 → π in 1.7 s
//! and two sines (0.7 + 1.9 Hz), 1 kHz, uniform and ±20 % jittered stamps, positions
//! quantised to the encoder. rms error over the interior (more than 0.2 s from either end)
//! relative to the motion's peak, lag 160 ms (and the full smoother). Prints the table.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod spline_position_support;

use hodyn::spline::position::{PositionConfig, StartKind, revolute_encoder_sigma, smooth_joint};
use spline_position_support::{
    Motion, encoder_positions, knot_derivatives, peak, run_stream, seconds, stamps_ns,
};

const RATE_HZ: f64 = 1000.0;
const EDGE_S: f64 = 0.2;

fn config(bits: u32, bandwidth_hz: f64, lag_samples: usize) -> PositionConfig {
    let mut config = PositionConfig::new(1, 1.0 / RATE_HZ);
    config.position_sigma = vec![revolute_encoder_sigma(bits)];
    config.bandwidth_hz = bandwidth_hz;
    config.lag_samples = lag_samples;
    config.window = 1 << 16;
    config
}

/// rms (jerk, snap) error over the interior knots, relative to the peak.
fn rms(motion: Motion, estimates: &[(i64, [f64; 6])]) -> [f64; 2] {
    let mut out = [0.0; 2];
    for (slot, d) in [3usize, 4].into_iter().enumerate() {
        let interior: Vec<f64> = estimates
            .iter()
            .filter(|(t, _)| {
                let t = seconds(*t);
                t >= EDGE_S && t <= motion.duration_s() - EDGE_S
            })
            .map(|(t, e)| e[d] - motion.derivatives(seconds(*t))[d])
            .collect();
        assert!(
            interior.len() > 1000,
            "interior samples: {}",
            interior.len()
        );
        let mean_square = interior.iter().map(|e| e * e).sum::<f64>() / interior.len() as f64;
        out[slot] = mean_square.sqrt() / peak(motion, d);
    }
    out
}

fn streamed(motion: Motion, bits: u32, bandwidth_hz: f64, lag_ms: usize, jitter: bool) -> [f64; 2] {
    let stamps = stamps_ns(motion.duration_s(), RATE_HZ, jitter, 21);
    let positions = encoder_positions(motion, &stamps, bits);
    let (_, emitted) = run_stream(
        config(bits, bandwidth_hz, lag_ms),
        &stamps,
        &positions,
        &[],
        false,
    );
    let estimates: Vec<(i64, [f64; 6])> = emitted.iter().map(|e| (e.end_ns, e.at_end)).collect();
    rms(motion, &estimates)
}

fn full(motion: Motion, bits: u32, bandwidth_hz: f64, jitter: bool) -> [f64; 2] {
    let stamps = stamps_ns(motion.duration_s(), RATE_HZ, jitter, 21);
    let positions = encoder_positions(motion, &stamps, bits);
    let model = config(bits, bandwidth_hz, 1).model(0);
    let states = smooth_joint(&model, StartKind::Diffuse, &stamps, &positions, &[]).unwrap();
    let derivatives = knot_derivatives(&stamps, &states);
    let estimates: Vec<(i64, [f64; 6])> = stamps.iter().copied().zip(derivatives).collect();
    rms(motion, &estimates)
}

#[test]
fn accuracy_on_encoder_data_meets_the_bounds() {
    println!("rms error over the interior / peak, 1 kHz (jerk, snap):");
    println!(
        "| motion | stamps | encoder | f_c | lag 40 ms | lag 80 ms | lag 160 ms | full smoother |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for motion in [Motion::Septic, Motion::TwoSines] {
        for jitter in [false, true] {
            for (bits, bandwidth_hz) in [(20u32, 8.0), (20, 16.0), (16, 8.0), (16, 16.0)] {
                let at = |lag| streamed(motion, bits, bandwidth_hz, lag, jitter);
                let (l40, l80, l160) = (at(40), at(80), at(160));
                let whole = full(motion, bits, bandwidth_hz, jitter);
                let pct = |v: [f64; 2]| format!("{:.2} %, {:.2} %", 100.0 * v[0], 100.0 * v[1]);
                println!(
                    "| {} | {} | {bits} bit | {bandwidth_hz} Hz | {} | {} | {} | {} |",
                    motion.name(),
                    if jitter { "±20 % jitter" } else { "uniform" },
                    pct(l40),
                    pct(l80),
                    pct(l160),
                    pct(whole)
                );
                let label = format!("{motion:?} {bits} bit {bandwidth_hz} Hz jitter {jitter}");
                match (bits, bandwidth_hz as u32) {
                    (20, 16) => {
                        assert!(l160[0] <= 0.015, "{label}: jerk {l160:?}");
                        assert!(l160[1] <= 0.10, "{label}: snap {l160:?}");
                    }
                    (16, 8) => {
                        assert!(l160[0] <= 0.025, "{label}: jerk {l160:?}");
                        assert!(l160[1] <= 0.10, "{label}: snap {l160:?}");
                    }
                    (20, 8) => assert!(whole[0] <= 0.001, "{label}: full smoother jerk {whole:?}"),
                    _ => {}
                }
            }
        }
    }
}
