//! The streaming position estimator against the full smoother: convergence with lag (the
//! measured table), exactness of the final pass, consistent segments and their seams, the
//! velocity-only and position+velocity variants, restarts, and rejected input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod spline_position_support;

use hodyn::spline::position::{
    Measured, PositionConfig, PositionError, PositionEstimator, Start, StartKind, smooth_joint,
};
use spline_position_support::{
    Emitted, Motion, encoder_positions, knot_derivatives, run_stream, seconds, stamps_ns,
};

const RATE_HZ: f64 = 1000.0;

fn config(bits: u32, bandwidth_hz: f64, lag_samples: usize) -> PositionConfig {
    let mut config = PositionConfig::new(1, 1.0 / RATE_HZ);
    config.position_sigma = vec![hodyn::spline::position::revolute_encoder_sigma(bits)];
    config.bandwidth_hz = bandwidth_hz;
    config.lag_samples = lag_samples;
    config.window = 1 << 16;
    config
}

/// How streamed and full-smoother estimates differ at the emitted knots.
struct Comparison {
    /// max |streamed − full| in derivative d (q … snap), relative to the peak |derivative d|
    /// of the full estimate.
    error: [f64; 5],
    /// The largest seam jump (next segment's start − this one's end), relative likewise.
    seam: [f64; 5],
    /// Jerk and snap differences as multiples of their rounding floor.
    rounding_multiple: f64,
    /// Jerk and snap seam jumps as multiples of their rounding floor.
    seam_multiple: [f64; 2],
}

/// Jerk and snap come from the quintic Hermite of two knot states, whose coefficients weigh
/// the position difference by 60/h³ and 360/h⁴: rounding of q (a few ulps of |q|, different in
/// two algorithms) moves them by that much, whatever the algorithm. The floor allowed here:
/// 64 ulps of max |q| at both knots of a segment of length h.
fn rounding_floor(q_max: f64, h: f64) -> [f64; 2] {
    let dq = 64.0 * f64::EPSILON * q_max;
    [2.0 * dq * 60.0 / h.powi(3), 2.0 * dq * 360.0 / h.powi(4)]
}

fn compare(emitted: &[Emitted], stamps: &[i64], full: &[[f64; 6]]) -> Comparison {
    let index_of = |stamp: i64| stamps.binary_search(&stamp).expect("emitted at a stamp");
    let mut peak = [0.0f64; 5];
    for f in full {
        for d in 0..5 {
            peak[d] = peak[d].max(f[d].abs());
        }
    }
    let mut c = Comparison {
        error: [0.0; 5],
        seam: [0.0; 5],
        rounding_multiple: 0.0,
        seam_multiple: [0.0; 2],
    };
    for (i, e) in emitted.iter().enumerate() {
        let k = index_of(e.end_ns);
        let h = seconds(e.end_ns - e.start_ns);
        let floor = rounding_floor(peak[0], h);
        for d in 0..5 {
            let error = (e.at_end[d] - full[k][d]).abs();
            c.error[d] = c.error[d].max(error / peak[d]);
            if d >= 3 {
                c.rounding_multiple = c.rounding_multiple.max(error / floor[d - 3]);
            }
            if let Some(next) = emitted.get(i + 1) {
                let jump = (next.at_start[d] - e.at_end[d]).abs();
                c.seam[d] = c.seam[d].max(jump / peak[d]);
                if d >= 3 {
                    c.seam_multiple[d - 3] = c.seam_multiple[d - 3].max(jump / floor[d - 3]);
                }
            }
        }
    }
    c
}

fn two_sines_record(jitter: bool) -> (Vec<i64>, Vec<f64>) {
    let stamps = stamps_ns(Motion::TwoSines.duration_s(), RATE_HZ, jitter, 7);
    let positions = encoder_positions(Motion::TwoSines, &stamps, 20);
    (stamps, positions)
}

#[test]
fn long_lag_equals_the_full_smoother_and_the_difference_decays_with_lag() {
    let (stamps, positions) = two_sines_record(true);
    println!(
        "fixed-lag estimate vs full smoother, two sines, 20-bit encoder, 1 kHz, ±20 % jitter:"
    );
    println!(
        "max |difference| / peak at the emitted knots (and the largest seam jump between segments)"
    );
    println!("| f_c | lag | q | q' | q'' | jerk | snap | seam jerk | seam snap |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for bandwidth_hz in [8.0, 16.0] {
        let model = config(20, bandwidth_hz, 1).model(0);
        let states = smooth_joint(&model, StartKind::Diffuse, &stamps, &positions, &[]).unwrap();
        let full = knot_derivatives(&stamps, &states);
        let mut previous = f64::INFINITY;
        for lag_ms in [20usize, 40, 80, 160, 320, 640, 1280, 2000] {
            let lag = lag_ms; // 1 kHz: one sample per ms
            let (_, emitted) = run_stream(
                config(20, bandwidth_hz, lag),
                &stamps,
                &positions,
                &[],
                false,
            );
            assert_eq!(
                emitted.len(),
                stamps.len() - 1 - lag,
                "every knot up to the lag"
            );
            let Comparison {
                error,
                seam,
                rounding_multiple,
                seam_multiple,
            } = compare(&emitted, &stamps, &full);
            println!(
                "| {bandwidth_hz} Hz | {lag_ms} ms | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {:.1e} |",
                error[0], error[1], error[2], error[3], error[4], seam[3], seam[4]
            );
            // The estimate is the state (q, q', q''). Its difference is the influence of the
            // samples beyond the lag: it shrinks with the lag until it reaches rounding.
            let worst = error[..3].iter().copied().fold(0.0, f64::max);
            assert!(
                worst < previous.max(1e-10),
                "f_c {bandwidth_hz} Hz, lag {lag_ms} ms: {worst:e} after {previous:e}"
            );
            previous = worst;
            if lag_ms >= 1280 {
                assert!(
                    worst <= 1e-9,
                    "f_c {bandwidth_hz}, lag {lag_ms} ms: {error:?}"
                );
                assert!(
                    rounding_multiple <= 1.0,
                    "jerk/snap beyond their rounding floor: ×{rounding_multiple}, {error:?}"
                );
                // Position samples: the smoothing spline is C4, so the seams close too.
                for d in 0..3 {
                    assert!(seam[d] <= 1e-9, "seam d{d} at lag {lag_ms} ms: {seam:?}");
                }
                assert!(
                    seam_multiple.iter().all(|&m| m <= 2.0),
                    "jerk/snap seams ×{seam_multiple:?} their rounding floor"
                );
            }
        }
    }
}

#[test]
fn the_final_pass_equals_the_full_smoother_at_any_lag() {
    let (stamps, positions) = two_sines_record(true);
    let stamps = &stamps[..1500];
    let positions = &positions[..1500];
    let lag = 60;
    let model = config(20, 16.0, lag).model(0);
    let states = smooth_joint(&model, StartKind::Diffuse, stamps, positions, &[]).unwrap();
    let (mut estimator, _) = run_stream(config(20, 16.0, lag), stamps, positions, &[], false);
    let peak: Vec<f64> = (0..3)
        .map(|d| states.iter().map(|s| s[d].abs()).fold(0.0, f64::max))
        .collect();
    for back in 0..lag + 2 {
        let streamed = estimator.state_at_lag(0, back).expect("held");
        let exact = states[stamps.len() - 1 - back];
        for d in 0..3 {
            let rel = (streamed[d] - exact[d]).abs() / peak[d];
            assert!(rel <= 1e-9, "{back} back, d{d}: {rel:e}");
        }
    }
    assert!(
        estimator.state_at_lag(0, lag + 2).is_none(),
        "beyond the ring"
    );
    // finish emits the rest from that pass: the last segments are the full smoother's.
    let emitted = estimator.finish();
    assert_eq!(emitted, lag);
    let full = knot_derivatives(stamps, &states);
    for span in estimator.newly_emitted() {
        let k = stamps
            .binary_search(&(span.start_ns + span.duration_ns))
            .unwrap();
        let end = span.segment(0).evaluate(seconds(stamps[k]));
        let jerk_peak = full.iter().map(|f| f[3].abs()).fold(0.0, f64::max);
        // Evaluated through the f64-seconds segment: stamp rounding limits this to ~1e-9.
        assert!(
            (end[3] - full[k][3]).abs() <= 1e-6 * jerk_peak,
            "jerk at knot {k}: {} vs {}",
            end[3],
            full[k][3]
        );
    }
    assert!(matches!(
        estimator.push(stamps[stamps.len() - 1] + 1_000_000, &[0.0], &[]),
        Err(PositionError::Finished)
    ));
}

#[test]
fn emitted_segments_never_change_and_keep_their_stamps() {
    let (stamps, positions) = two_sines_record(true);
    let stamps = &stamps[..800];
    let mut cfg = config(20, 16.0, 40);
    cfg.window = 2000;
    let mut estimator = PositionEstimator::new(cfg).unwrap();
    let mut copies = Vec::new();
    for (k, (&t, &p)) in stamps.iter().zip(&positions[..800]).enumerate() {
        let outcome = estimator.push(t, &[p], &[]).unwrap();
        assert_eq!(
            outcome.ready,
            k >= 2,
            "a diffuse start needs three positions"
        );
        assert_eq!(outcome.emitted, usize::from(k >= 41), "knot {k}");
        for span in estimator.newly_emitted() {
            copies.push((span.start_ns, span.duration_ns, span.coefficients[0]));
        }
        if let Some((stamp, _)) = estimator.lagged() {
            assert_eq!(
                stamp,
                stamps[k - 40],
                "the lagged output is 40 samples back"
            );
        }
    }
    let held: Vec<_> = estimator
        .segments()
        .map(|s| (s.start_ns, s.duration_ns, s.coefficients[0]))
        .collect();
    assert_eq!(held, copies, "segments unchanged since emission");
    for (i, (start, duration, _)) in held.iter().enumerate() {
        assert_eq!(*start, stamps[i]);
        assert_eq!(start + duration, stamps[i + 1]);
    }
}

#[test]
fn velocity_only_and_position_velocity_match_their_full_smoothers() {
    let stamps = stamps_ns(3.0, RATE_HZ, true, 11);
    let positions = encoder_positions(Motion::TwoSines, &stamps, 18);
    // Velocity readings with a deterministic pseudo-noise of about 1e-3 rad/s.
    let velocities: Vec<f64> = stamps
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            Motion::TwoSines.derivatives(seconds(t))[1]
                + 1e-3 * ((k * 7919 % 1000) as f64 / 500.0 - 1.0)
        })
        .collect();
    for measured in [Measured::Velocity, Measured::PositionVelocity] {
        let mut cfg = config(18, 10.0, 1000);
        cfg.measured = measured;
        cfg.velocity_sigma = vec![1e-3 / 3f64.sqrt()];
        let p: &[f64] = if measured.position() { &positions } else { &[] };
        let model = cfg.model(0);
        let states = smooth_joint(&model, StartKind::Diffuse, &stamps, p, &velocities).unwrap();
        if measured == Measured::Velocity {
            assert_eq!(states[0][0], 0.0, "velocity-only starts at position 0");
        }
        let full = knot_derivatives(&stamps, &states);
        let (_, emitted) = run_stream(cfg, &stamps, p, &velocities, false);
        assert_eq!(emitted.len(), stamps.len() - 1 - 1000);
        let Comparison {
            error,
            seam,
            rounding_multiple,
            seam_multiple,
        } = compare(&emitted, &stamps, &full);
        println!("{measured:?}, lag 1 s: error {error:?}, seams {seam:?}");
        for d in 0..3 {
            assert!(error[d] <= 1e-9, "{measured:?} d{d}: {error:?}");
            assert!(seam[d] <= 1e-9, "{measured:?} seam d{d}: {seam:?}");
        }
        assert!(
            rounding_multiple <= 1.0,
            "{measured:?}: jerk/snap ×{rounding_multiple} the rounding floor"
        );
        // With velocity samples the smoothing spline is C3 (each velocity sample puts a jump
        // into the snap), so only the jerk seam closes.
        assert!(
            seam_multiple[0] <= 2.0,
            "{measured:?} jerk seam ×{seam_multiple:?} the floor"
        );
        // The estimate follows the motion (velocity from velocities, position up to the
        // velocity-only start at 0).
        let true_v = |k: usize| Motion::TwoSines.derivatives(seconds(stamps[k]))[1];
        let v_error = (500..2500)
            .map(|k| (states[k][1] - true_v(k)).abs())
            .fold(0.0, f64::max);
        // The cutoff's own attenuation of the 1.9 Hz part: (1.9/10)⁴ · 0.3 · 2π · 1.9 ≈ 4.7e-3
        // rad/s with velocities alone (fourth order), (1.9/10)⁶ · … ≈ 1.7e-4 with positions.
        let bound = if measured.position() { 1e-3 } else { 1e-2 };
        assert!(v_error < bound, "{measured:?}: velocity error {v_error}");
    }
}

#[test]
fn a_known_start_state_is_kept_and_a_restart_begins_afresh() {
    let (stamps, positions) = two_sines_record(false);
    let truth = Motion::TwoSines.derivatives(0.0);
    let known = [truth[0], truth[1], truth[2]];
    let cfg = config(20, 16.0, 30);
    let model = cfg.model(0);
    let states = smooth_joint(
        &model,
        StartKind::Known(known),
        &stamps[..600],
        &positions[..600],
        &[],
    )
    .unwrap();
    assert_eq!(states[0], known, "a known state is not moved by the data");
    let mut estimator = PositionEstimator::new(cfg.clone()).unwrap();
    estimator.restart(Start::Known(&[known])).unwrap();
    let first = estimator.push(stamps[0], &[positions[0]], &[]).unwrap();
    assert!(first.ready, "a known start is ready at once");
    for k in 1..600 {
        estimator.push(stamps[k], &[positions[k]], &[]).unwrap();
    }
    estimator.finish();
    let streamed = estimator.state_at_lag(0, 10).unwrap();
    let exact = states[599 - 10];
    for d in 0..3 {
        assert!(
            (streamed[d] - exact[d]).abs() <= 1e-9 * (1.0 + exact[d].abs()),
            "d{d}: {streamed:?} vs {exact:?}"
        );
    }
    // A gap: restart diffuse; the first segments after it start at the new stamps.
    estimator.restart(Start::Diffuse).unwrap();
    let gap_start = stamps[599] + 500_000_000;
    for (k, &position) in positions.iter().enumerate().take(100) {
        let stamp = gap_start + k as i64 * 1_000_000;
        let outcome = estimator.push(stamp, &[position], &[]).unwrap();
        assert_eq!(outcome.ready, k >= 2);
    }
    let newest = estimator.segments().next_back().unwrap();
    assert_eq!(
        newest.start_ns + newest.duration_ns,
        gap_start + (99 - 30) * 1_000_000
    );
    assert!(
        estimator
            .segments()
            .all(|s| s.start_ns >= gap_start || s.start_ns + s.duration_ns <= stamps[599]),
        "no segment spans the gap"
    );
    assert!(matches!(
        estimator.restart(Start::Known(&[])),
        Err(PositionError::WrongCount { .. })
    ));
    assert!(matches!(
        estimator.restart(Start::Known(&[[f64::NAN, 0.0, 0.0]])),
        Err(PositionError::NonFiniteStart { joint: 0, .. })
    ));
}
