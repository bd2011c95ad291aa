//! Batch and streaming behaviour beyond the property tests: end position, bases, lag
//! output, ring bound and hand-out order, not-a-knot crackle, reset, forced settling,
//! evaluation ranges.
#![allow(clippy::unwrap_used, clippy::expect_used)]
// Parallel arrays (stamps, columns) indexed by knot read clearer with an index.
#![allow(clippy::needless_range_loop)]

use hodyn::spline::stream::SegmentStatus;
use hodyn::spline::{
    Basis, BatchConfig, EndCondition, QuinticSpline, QuinticStream, SplineError, StreamConfig,
    StreamError,
};

/// A smooth-ish multi-joint test signal with non-uniform stamps (ns) and relative times (s).
fn signal(knots: usize, joints: usize) -> (Vec<i64>, Vec<f64>, Vec<Vec<f64>>) {
    let epoch = 1_700_000_000_000_000_000i64;
    let mut stamps = Vec::new();
    let mut ns = 0i64;
    for k in 0..knots {
        // 30 Hz with ±30 % jitter, deterministic.
        let jitter = ((k as f64 * 1.7).sin() * 0.3 + 1.0) * 33_333_333.0;
        if k > 0 {
            ns += jitter as i64;
        }
        stamps.push(epoch + ns);
    }
    let times: Vec<f64> = stamps.iter().map(|s| (s - epoch) as f64 * 1e-9).collect();
    let columns = (0..joints)
        .map(|j| {
            times
                .iter()
                .map(|&t| (3.0 * t + j as f64).sin() * (1.0 + j as f64) + 0.3 * (11.0 * t).cos())
                .collect()
        })
        .collect();
    (stamps, times, columns)
}

fn row(columns: &[Vec<f64>], k: usize) -> Vec<f64> {
    columns.iter().map(|c| c[k]).collect()
}

#[test]
fn end_position_solves_for_the_initial_velocity() {
    let (_, times, columns) = signal(40, 3);
    let mut config = BatchConfig::new(3);
    config.initial_position = vec![0.1, -0.2, 0.3];
    config.end_position = Some(vec![1.0, 2.0, -3.0]);
    let fit = QuinticSpline::fit(&times, &columns, &config).unwrap();
    let t_end = *times.last().unwrap();
    for (j, target) in [1.0, 2.0, -3.0].into_iter().enumerate() {
        let end = fit.evaluate(j, t_end).unwrap();
        assert!(
            (end[0] - target).abs() < 1e-10,
            "joint {j}: q(tn) = {}",
            end[0]
        );
        // Refit with the solved velocity as given initial velocity: the same spline.
        let v0 = fit.evaluate(j, 0.0).unwrap()[1];
        let mut plain = BatchConfig::new(3);
        plain.initial_position = config.initial_position.clone();
        plain.initial_velocity = vec![v0; 3];
        let refit = QuinticSpline::fit(&times, &columns, &plain).unwrap();
        assert!((refit.evaluate(j, t_end).unwrap()[0] - target).abs() < 1e-10);
    }
}

#[test]
fn global_and_local_bases_agree_when_evaluated() {
    let (_, times, columns) = signal(30, 2);
    let fit = QuinticSpline::fit(&times, &columns, &BatchConfig::new(2)).unwrap();
    for j in 0..2 {
        for i in 0..fit.segment_count() {
            let (local, global) = (
                fit.segment(j, i, Basis::Local),
                fit.segment(j, i, Basis::Global),
            );
            for f in [0.0, 0.3, 0.7, 1.0] {
                let t = local.start + f * (local.end - local.start);
                let (a, b) = (local.evaluate(t), global.evaluate(t));
                for k in 0..6 {
                    // The global basis cancels terms of size |c_k|·t^k (t ≤ 1 s here, |c| ≤ 1e4):
                    // 1e-9 absolute is far above that rounding and far below the values.
                    assert!(
                        (a[k] - b[k]).abs() <= 1e-9 * (1.0 + a[k].abs()),
                        "joint {j} seg {i} k {k}: {} vs {}",
                        a[k],
                        b[k]
                    );
                }
            }
        }
    }
}

#[test]
fn evaluation_forms_agree_and_refuse_outside_the_range() {
    let (_, times, columns) = signal(20, 2);
    let fit = QuinticSpline::fit(&times, &columns, &BatchConfig::new(2)).unwrap();
    let t_end = *times.last().unwrap();
    let grid: Vec<f64> = (0..=200).map(|i| t_end * i as f64 / 200.0).collect();
    let mut sorted = vec![[0.0; 6]; grid.len()];
    fit.evaluate_sorted(1, &grid, &mut sorted).unwrap();
    let mut all = vec![[0.0; 6]; 2];
    for (&t, d) in grid.iter().zip(&sorted) {
        assert_eq!(*d, fit.evaluate(1, t).unwrap());
        fit.evaluate_joints(t, &mut all).unwrap();
        assert_eq!(all[1], *d);
    }
    assert!(matches!(
        fit.evaluate(0, -1e-9),
        Err(SplineError::OutOfRange { .. })
    ));
    assert!(matches!(
        fit.evaluate(0, t_end + 1e-9),
        Err(SplineError::OutOfRange { .. })
    ));
    assert!(matches!(
        fit.evaluate(2, 0.0),
        Err(SplineError::NoSuchJoint { .. })
    ));
    // Knot convention: the segment starting at an interior knot.
    assert_eq!(fit.segment_index(times[3]).unwrap(), 3);
    assert_eq!(fit.segment_index(t_end).unwrap(), fit.segment_count() - 1);
}

#[test]
fn single_interval_with_jerk_and_snap_ends() {
    let config = BatchConfig {
        start: EndCondition::Jerk(1.0),
        end: EndCondition::Snap(2.0),
        ..BatchConfig::new(1)
    };
    let fit = QuinticSpline::fit(&[0.0, 0.5], &[vec![1.0, -1.0]], &config).unwrap();
    let (start, end) = (fit.evaluate(0, 0.0).unwrap(), fit.evaluate(0, 0.5).unwrap());
    assert!((start[3] - 1.0).abs() < 1e-12 && (end[4] - 2.0).abs() < 1e-12);
    assert!((start[2] - 1.0).abs() < 1e-12 && (end[2] + 1.0).abs() < 1e-12);
    let both_jerk = BatchConfig {
        end: EndCondition::Jerk(-3.0),
        ..config.clone()
    };
    let fit = QuinticSpline::fit(&[0.0, 0.5], &[vec![1.0, -1.0]], &both_jerk).unwrap();
    assert!((fit.evaluate(0, 0.5).unwrap()[3] + 3.0).abs() < 1e-12);
    // Not-a-knot needs one more interval per end.
    let nak = BatchConfig {
        end: EndCondition::NotAKnot,
        ..config
    };
    assert!(matches!(
        QuinticSpline::fit(&[0.0, 0.5], &[vec![1.0, -1.0]], &nak),
        Err(SplineError::TooFewKnots { needed: 3, .. })
    ));
}

#[test]
fn bad_batch_input_is_refused() {
    let config = BatchConfig::new(1);
    let a = vec![vec![0.0, 1.0, 2.0]];
    assert!(matches!(
        QuinticSpline::fit(&[0.0, 0.1, 0.1], &a, &config),
        Err(SplineError::NonIncreasingKnot { index: 2, .. })
    ));
    assert!(matches!(
        QuinticSpline::fit(&[0.0, f64::NAN, 0.2], &a, &config),
        Err(SplineError::NonFiniteKnot { index: 1, .. })
    ));
    assert!(matches!(
        QuinticSpline::fit(&[0.0, 0.1, 0.2], &[vec![0.0, f64::INFINITY, 0.0]], &config),
        Err(SplineError::NonFiniteSample {
            joint: 0,
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        QuinticSpline::fit(&[0.0, 0.1], &a, &config),
        Err(SplineError::LengthMismatch { .. })
    ));
}

#[test]
fn not_a_knot_has_continuous_crackle() {
    let (_, times, columns) = signal(12, 1);
    let config = BatchConfig {
        start: EndCondition::NotAKnot,
        end: EndCondition::NotAKnot,
        ..BatchConfig::new(1)
    };
    let fit = QuinticSpline::fit(&times, &columns, &config).unwrap();
    let crackle = |i: usize| fit.local_coefficients(0, i)[5] * 120.0;
    let n = fit.segment_count();
    let scale = (0..n).map(|i| crackle(i).abs()).fold(0.0, f64::max);
    assert!(
        (crackle(0) - crackle(1)).abs() <= 1e-9 * scale,
        "{} vs {}",
        crackle(0),
        crackle(1)
    );
    assert!((crackle(n - 1) - crackle(n - 2)).abs() <= 1e-9 * scale);
    // …and it is a real condition: an interior knot generally has a crackle jump.
    assert!((crackle(4) - crackle(5)).abs() > 1e-6 * scale);
    // The minimum: 3 intervals for both ends not-a-knot (then one cubic of q'').
    let fit = QuinticSpline::fit(&times[..4], &[columns[0][..4].to_vec()], &config).unwrap();
    let c: Vec<f64> = (0..3).map(|i| fit.local_coefficients(0, i)[5]).collect();
    assert!(
        (c[0] - c[1]).abs() <= 1e-9 * c[0].abs().max(1.0)
            && (c[1] - c[2]).abs() <= 1e-9 * c[1].abs().max(1.0)
    );
}

#[test]
fn lag_output_equals_the_batch_fit_of_the_history() {
    let (stamps, times, columns) = signal(60, 3);
    // Scale of each derivative per joint over the whole record (the relative measure of the
    // property tests): max |q^(k)| at the knots of the full batch fit.
    let full = QuinticSpline::fit(&times, &columns, &BatchConfig::new(3)).unwrap();
    let scale: Vec<[f64; 6]> = (0..3)
        .map(|j| {
            let mut s = [0.0f64; 6];
            for &t in &times {
                let d = full.evaluate(j, t).unwrap();
                for k in 0..6 {
                    s[k] = s[k].max(d[k].abs());
                }
            }
            s
        })
        .collect();
    for lag in [0usize, 1, 3] {
        let mut config = StreamConfig::new(3);
        config.lag_samples = lag;
        let mut stream = QuinticStream::new(3, config).unwrap();
        let mut outputs = 0;
        for k in 0..stamps.len() {
            stream.push(stamps[k], &row(&columns, k)).unwrap();
            let Some((stamp, derivatives)) = stream.lagged() else {
                continue;
            };
            outputs += 1;
            let knot = k - lag;
            assert_eq!(stamp, stamps[knot]);
            // The batch fit of the history so far, the leading edge as its end condition.
            let history: Vec<Vec<f64>> = columns.iter().map(|c| c[..=k].to_vec()).collect();
            let fit = QuinticSpline::fit(&times[..=k], &history, &BatchConfig::new(3)).unwrap();
            for (j, d) in derivatives.iter().enumerate() {
                let expected = fit.evaluate(j, times[knot]).unwrap();
                for order in 0..6 {
                    // Settled parts within 1e-9 relative; the provisional tail is the
                    // same arithmetic as the batch (rounding only).
                    assert!(
                        (d[order] - expected[order]).abs() <= 1e-9 * scale[j][order],
                        "lag {lag} knot {knot} joint {j} order {order}: stream {} batch {}",
                        d[order],
                        expected[order]
                    );
                }
            }
        }
        // Ready from the third knot (jerk start + not-a-knot leading edge), and k ≥ lag.
        assert_eq!(outputs, stamps.len() - lag.max(2), "lag {lag}");
    }
}

#[test]
fn ring_capacity_holds_and_dropped_segments_come_out_in_order() {
    let (stamps, _, columns) = signal(200, 2);
    let mut config = StreamConfig::new(2);
    config.window = 7;
    let mut stream = QuinticStream::new(2, config).unwrap();
    let mut handed_out: Vec<(i64, i64)> = Vec::new();
    for k in 0..stamps.len() {
        let outcome = stream.push(stamps[k], &row(&columns, k)).unwrap();
        assert!(stream.settled_segments().len() <= 7);
        assert_eq!(outcome.dropped, stream.dropped_segments().len());
        handed_out.extend(
            stream
                .dropped_segments()
                .map(|s| (s.start_ns, s.duration_ns)),
        );
    }
    stream.finish();
    handed_out.extend(
        stream
            .dropped_segments()
            .map(|s| (s.start_ns, s.duration_ns)),
    );
    let kept: Vec<(i64, i64)> = stream
        .settled_segments()
        .map(|s| (s.start_ns, s.duration_ns))
        .collect();
    assert_eq!(kept.len(), 7);
    handed_out.extend(kept);
    // Every segment exactly once, in time order, contiguous.
    assert_eq!(handed_out.len(), stamps.len() - 1);
    for (i, (start, duration)) in handed_out.iter().enumerate() {
        assert_eq!(*start, stamps[i]);
        assert_eq!(start + duration, stamps[i + 1]);
    }
    assert_eq!(stream.dropped_count(), (stamps.len() - 1 - 7) as u64);
}

#[test]
fn settled_and_provisional_evaluation_ranges() {
    let (stamps, _, columns) = signal(80, 1);
    let mut stream = QuinticStream::new(1, StreamConfig::new(1)).unwrap();
    for k in 0..stamps.len() {
        stream.push(stamps[k], &row(&columns, k)).unwrap();
    }
    let (settled_start, settled_end) = stream.settled_range_ns().unwrap();
    let (provisional_start, newest) = stream.provisional_range_ns().unwrap();
    assert_eq!(settled_end, provisional_start);
    assert_eq!(newest, *stamps.last().unwrap());
    assert_eq!(settled_start, stamps[0]);
    // ~18 knots stay unsettled at 0.27 per knot and 1e-10 (jittered spacing: allow 12..=30).
    let unsettled = stream.knot_count() - stream.settled_knot_count();
    assert!(
        (12..=30).contains(&unsettled),
        "unsettled knots: {unsettled}"
    );
    let mut out = [[0.0; 6]; 1];
    assert_eq!(
        stream.evaluate(settled_start + 1000, &mut out).unwrap(),
        SegmentStatus::Settled
    );
    assert_eq!(
        stream.evaluate(provisional_start + 1000, &mut out).unwrap(),
        SegmentStatus::Provisional
    );
    assert_eq!(
        stream.evaluate(newest, &mut out).unwrap(),
        SegmentStatus::Provisional
    );
    assert!(matches!(
        stream.evaluate(newest + 1, &mut out),
        Err(StreamError::OutOfRange { .. })
    ));
    assert!(matches!(
        stream.evaluate(settled_start - 1, &mut out),
        Err(StreamError::OutOfRange { .. })
    ));
    // Continuity across the settled/provisional boundary (C4: orders 0..4).
    let mut before = [[0.0; 6]; 1];
    stream.evaluate(provisional_start - 1, &mut before).unwrap();
    stream.evaluate(provisional_start, &mut out).unwrap();
    for order in 0..5 {
        let scale = 1.0 + out[0][order].abs();
        // 1 ns apart: the derivative changes by at most |next order|·1e-9 s.
        assert!(
            (out[0][order] - before[0][order]).abs() <= 1e-9 * scale * 1e3,
            "order {order}"
        );
    }
    let mut visited = 0;
    stream.visit_provisional(|start_ns, duration_ns, _, _| {
        assert!(start_ns >= provisional_start && start_ns + duration_ns <= newest);
        visited += 1;
    });
    assert_eq!(visited, unsettled);
}

#[test]
fn bad_samples_are_refused_without_changing_the_fit() {
    let mut stream = QuinticStream::new(2, StreamConfig::new(2)).unwrap();
    stream.push(10, &[0.0, 0.0]).unwrap();
    assert!(matches!(
        stream.push(10, &[0.0, 0.0]),
        Err(StreamError::NonIncreasingStamp { .. })
    ));
    assert!(matches!(
        stream.push(5, &[0.0, 0.0]),
        Err(StreamError::NonIncreasingStamp { .. })
    ));
    assert!(matches!(
        stream.push(20, &[0.0]),
        Err(StreamError::WrongJointCount {
            expected: 2,
            found: 1
        })
    ));
    assert!(matches!(
        stream.push(20, &[0.0, f64::NAN]),
        Err(StreamError::NonFiniteSample { joint: 1, .. })
    ));
    assert_eq!(stream.knot_count(), 1);
    let outcome = stream.push(20, &[1.0, 1.0]).unwrap();
    assert!(
        !outcome.ready,
        "2 knots are too few for jerk start + not-a-knot leading edge"
    );
    assert!(stream.push(30, &[1.0, 1.0]).unwrap().ready);
}

#[test]
fn forced_settling_bounds_the_unsettled_knots() {
    let (stamps, _, columns) = signal(100, 2);
    let mut config = StreamConfig::new(2);
    config.settle_tolerance = 0.0; // never settles by tolerance
    config.max_unsettled = 8;
    let mut stream = QuinticStream::new(2, config).unwrap();
    for k in 0..stamps.len() {
        stream.push(stamps[k], &row(&columns, k)).unwrap();
        assert!(stream.knot_count() - stream.settled_knot_count() <= 8);
    }
    assert_eq!(stream.forced_settle_count(), (stamps.len() - 8) as u64);
}

#[test]
fn reset_restarts_from_the_given_state_and_keeps_the_ring() {
    let (stamps, _, columns) = signal(60, 1);
    let mut stream = QuinticStream::new(1, StreamConfig::new(1)).unwrap();
    for k in 0..30 {
        stream.push(stamps[k], &row(&columns, k)).unwrap();
    }
    let mut last = [[0.0; 6]; 1];
    stream.evaluate(stamps[29], &mut last).unwrap();
    let settled = stream.reset(&[last[0][0]], &[last[0][1]]).unwrap();
    assert!(settled > 0);
    assert_eq!(
        stream.settled_segments().len(),
        29,
        "the whole first run is settled and kept"
    );
    assert_eq!(stream.knot_count(), 0);
    // A gap, then a new run starting at the old end state.
    for k in 31..60 {
        stream.push(stamps[k], &row(&columns, k)).unwrap();
    }
    let mut first = [[0.0; 6]; 1];
    assert_eq!(
        stream.evaluate(stamps[31], &mut first).unwrap(),
        SegmentStatus::Settled
    );
    assert_eq!(first[0][0], last[0][0]);
    assert_eq!(first[0][1], last[0][1]);
    assert!(
        (first[0][3]).abs() < 1e-12,
        "jerk start condition after reset"
    );
    // Inside the gap nothing is defined.
    assert!(
        stream
            .evaluate((stamps[29] + stamps[31]) / 2, &mut first)
            .is_err()
    );
    assert!(matches!(
        stream.push(stamps[40], &[0.0]),
        Err(StreamError::NonIncreasingStamp { .. })
    ));
}

#[test]
fn quintic_from_a_given_acceleration_spline_reproduces_the_fit() {
    // The smoothing path: knot values and knot snaps of a cubic of q'' → the quintic.
    let (_, times, columns) = signal(25, 2);
    let mut config = BatchConfig::new(2);
    config.initial_position = vec![0.5, -0.5];
    config.initial_velocity = vec![0.1, 0.2];
    let fit = QuinticSpline::fit(&times, &columns, &config).unwrap();
    let snaps: Vec<Vec<f64>> = (0..2)
        .map(|j| {
            times
                .iter()
                .map(|&t| fit.evaluate(j, t).unwrap()[4])
                .collect()
        })
        .collect();
    let rebuilt = QuinticSpline::from_acceleration_spline(
        &times,
        &columns,
        &snaps,
        &config.initial_position,
        &config.initial_velocity,
        None,
    )
    .unwrap();
    for j in 0..2 {
        for i in 0..fit.segment_count() {
            let (a, b) = (
                fit.local_coefficients(j, i),
                rebuilt.local_coefficients(j, i),
            );
            for k in 0..6 {
                // Snaps read back through evaluation: rounding of a few ulps of the scale.
                assert!(
                    (a[k] - b[k]).abs() <= 1e-9 * (1.0 + a[k].abs()),
                    "joint {j} segment {i} c{k}"
                );
            }
        }
    }
    // Mismatched lengths are refused.
    assert!(
        QuinticSpline::from_acceleration_spline(
            &times,
            &columns,
            &snaps[..1],
            &[0.0; 2],
            &[0.0; 2],
            None
        )
        .is_err()
    );
}

#[test]
fn finished_streams_refuse_pushes_until_reset_and_bad_parameters_are_refused() {
    let mut stream = QuinticStream::new(1, StreamConfig::new(1)).unwrap();
    for k in 0..5 {
        stream.push(k * 1000, &[k as f64]).unwrap();
    }
    assert_eq!(stream.finish(), 4);
    assert!(matches!(
        stream.push(10_000, &[0.0]),
        Err(StreamError::Finished)
    ));
    stream.reset(&[0.0], &[0.0]).unwrap();
    stream.push(10_000, &[0.0]).unwrap();
    for (window, max_unsettled, lag) in [
        (0, 64, 1),
        (16, 1, 1),
        (16, 64, 1 << 20),
        (usize::MAX, 64, 1),
    ] {
        let mut config = StreamConfig::new(1);
        config.window = window;
        config.max_unsettled = max_unsettled;
        config.lag_samples = lag;
        assert!(
            matches!(
                QuinticStream::new(1, config),
                Err(StreamError::BadParameter { .. }) | Err(StreamError::Spline(_))
            ),
            "window {window}, max_unsettled {max_unsettled}, lag {lag}"
        );
    }
    let mut config = StreamConfig::new(1);
    config.settle_tolerance = 1.0;
    assert!(QuinticStream::new(1, config).is_err());
    assert!(QuinticStream::new(0, StreamConfig::new(0)).is_err());
}
