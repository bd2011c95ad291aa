//! Property tests: C4 continuity, interpolation, streaming = batch of the history.
//!
//! "Relative" here: a difference in derivative k of one joint is compared with the scale of
//! that derivative over the fit, S_k = max over knots (both one-sided values) of |q^(k)|;
//! |difference| ≤ 1e-9 · S_k (plus the smallest positive f64, so all-zero data compares).
//!
//! Streaming vs batch: the settle tolerance is relative in *snap* (a settled knot snap moves
//! by ≤ tol · X, X the leading-edge change, itself of the snap scale S_4). Lower derivatives
//! inherit it through integration, so there the scale also counts what the snap scale
//! produces: S'_3 = max(S_3, S_4·h_max), S'_2 = max(S_2, S_4·h_max²) (across the longest
//! interval), and q', q integrate over the run of length T: S'_1 = max(S_1, S'_2·T),
//! S'_0 = max(S_0, S'_1·T). (Otherwise data that is zero except at the far end, with a long
//! first interval, has a tiny S_2 while the 1e-10 snap change still moves q'' by h²·δM.)
//! The settle guarantee itself is checked exactly in
//! `settled_snaps_move_at_most_tolerance_times_the_leading_edge_change`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hodyn::spline::segment::evaluate_local;
use hodyn::spline::{BatchConfig, EndCondition, QuinticSpline, QuinticStream, StreamConfig};
use proptest::collection::vec;
use proptest::prelude::*;

const RELATIVE: f64 = 1e-9;

#[derive(Debug, Clone)]
struct Case {
    joints: usize,
    /// Spacing between knots, ns (non-uniform: ratios up to 100 between neighbours).
    spacing_ns: Vec<i64>,
    /// Accelerations, knot-major: `knot · joints + joint`.
    accelerations: Vec<f64>,
    q0: Vec<f64>,
    v0: Vec<f64>,
    start: EndCondition,
    end: EndCondition,
    epoch_ns: i64,
}

fn end_condition() -> impl Strategy<Value = EndCondition> {
    prop_oneof![
        (-5.0f64..5.0).prop_map(EndCondition::Jerk),
        (-5.0f64..5.0).prop_map(EndCondition::Snap),
        Just(EndCondition::NotAKnot),
    ]
}

fn case(max_knots: usize) -> impl Strategy<Value = Case> {
    (1usize..=4, 4usize..=max_knots).prop_flat_map(|(joints, knots)| {
        (
            vec(-1.0f64..1.0, knots - 1),
            -3.0f64..0.0,
            vec(-10.0f64..10.0, knots * joints),
            vec(-1.0f64..1.0, joints),
            vec(-1.0f64..1.0, joints),
            end_condition(),
            end_condition(),
            0i64..1_800_000_000_000_000_000,
        )
            .prop_map(
                move |(ratios, base, accelerations, q0, v0, start, end, epoch_ns)| Case {
                    joints,
                    spacing_ns: ratios
                        .iter()
                        .map(|r| (10f64.powf(base + r) * 1e9).round().max(1000.0) as i64)
                        .collect(),
                    accelerations,
                    q0,
                    v0,
                    start,
                    end,
                    epoch_ns,
                },
            )
    })
}

impl Case {
    fn knots(&self) -> usize {
        self.spacing_ns.len() + 1
    }

    /// Knot times in seconds since the first knot (the batch fit's time base).
    fn times(&self) -> Vec<f64> {
        let mut t = vec![0.0];
        let mut ns = 0i64;
        for &h in &self.spacing_ns {
            ns += h;
            t.push(ns as f64 * 1e-9);
        }
        t
    }

    fn columns(&self) -> Vec<Vec<f64>> {
        (0..self.joints)
            .map(|j| {
                (0..self.knots())
                    .map(|k| self.accelerations[k * self.joints + j])
                    .collect()
            })
            .collect()
    }

    fn batch(&self) -> QuinticSpline {
        let mut config = BatchConfig::new(self.joints);
        config.start = self.start;
        config.end = self.end;
        config.initial_position = self.q0.clone();
        config.initial_velocity = self.v0.clone();
        QuinticSpline::fit(&self.times(), &self.columns(), &config).expect("batch fit")
    }
}

/// S_k per derivative for one joint: max over knots of both one-sided values.
fn scales(fit: &QuinticSpline, joint: usize) -> [f64; 6] {
    let mut scale = [0.0f64; 6];
    let knots = fit.knots();
    for i in 0..fit.segment_count() {
        let c = fit.local_coefficients(joint, i);
        for d in [
            evaluate_local(c, 0.0),
            evaluate_local(c, knots[i + 1] - knots[i]),
        ] {
            for k in 0..6 {
                scale[k] = scale[k].max(d[k].abs());
            }
        }
    }
    scale
}

/// The streaming comparison scales S'_k (module docs).
fn integrated_scales(fit: &QuinticSpline, joint: usize) -> [f64; 6] {
    let mut scale = scales(fit, joint);
    let knots = fit.knots();
    let h_max = knots.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    let duration = knots[knots.len() - 1] - knots[0];
    scale[3] = scale[3].max(scale[4] * h_max);
    scale[2] = scale[2].max(scale[4] * h_max * h_max);
    scale[1] = scale[1].max(scale[2] * duration);
    scale[0] = scale[0].max(scale[1] * duration);
    scale
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= RELATIVE * scale + f64::MIN_POSITIVE
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// Derivatives 0..4 agree across every interior knot (C4).
    #[test]
    fn c4_continuity_at_every_knot(case in case(80)) {
        let fit = case.batch();
        let knots = fit.knots();
        for j in 0..case.joints {
            let scale = scales(&fit, j);
            for i in 1..fit.segment_count() {
                let left = evaluate_local(fit.local_coefficients(j, i - 1), knots[i] - knots[i - 1]);
                let right = evaluate_local(fit.local_coefficients(j, i), 0.0);
                for k in 0..5 {
                    prop_assert!(close(left[k], right[k], scale[k]),
                        "joint {j} knot {i} derivative {k}: left {} right {} (scale {})", left[k], right[k], scale[k]);
                }
            }
        }
    }

    /// q''(t_i) = a_i at every knot, from both sides; the end conditions hold.
    #[test]
    fn interpolates_every_sample_and_meets_the_end_conditions(case in case(80)) {
        let fit = case.batch();
        let knots = fit.knots();
        let n = fit.segment_count();
        for j in 0..case.joints {
            let scale = scales(&fit, j);
            for i in 0..=n {
                let a = case.accelerations[i * case.joints + j];
                if i < n {
                    let right = evaluate_local(fit.local_coefficients(j, i), 0.0);
                    prop_assert!(close(right[2], a, scale[2]), "joint {j} knot {i}: {} vs {a}", right[2]);
                }
                if i > 0 {
                    let left = evaluate_local(fit.local_coefficients(j, i - 1), knots[i] - knots[i - 1]);
                    prop_assert!(close(left[2], a, scale[2]), "joint {j} knot {i} (left): {} vs {a}", left[2]);
                }
            }
            let first = evaluate_local(fit.local_coefficients(j, 0), 0.0);
            let last = evaluate_local(fit.local_coefficients(j, n - 1), knots[n] - knots[n - 1]);
            prop_assert!(close(first[0], case.q0[j], scale[0]) && close(first[1], case.v0[j], scale[1]));
            for (condition, d, crackle_neighbour) in [
                (case.start, first, evaluate_local(fit.local_coefficients(j, 1), 0.0)[5]),
                (case.end, last, evaluate_local(fit.local_coefficients(j, n.saturating_sub(2)), 0.0)[5]),
            ] {
                match condition {
                    EndCondition::Jerk(v) => prop_assert!(close(d[3], v, scale[3].max(v.abs())), "jerk {} vs {v}", d[3]),
                    EndCondition::Snap(v) => prop_assert!(close(d[4], v, scale[4].max(v.abs())), "snap {} vs {v}", d[4]),
                    EndCondition::NotAKnot => prop_assert!(close(d[5], crackle_neighbour, scale[5]),
                        "not-a-knot: crackle {} vs neighbour {}", d[5], crackle_neighbour),
                }
            }
        }
    }

    /// Streaming with the same start and leading edge equals the batch fit of the whole
    /// history (that leading edge as its end condition) to 1e-9 relative, on every segment
    /// settled while streaming and on everything after `finish`. Leading edges not-a-knot
    /// (the default) and snap=V: their leading-edge changes X are of the data's snap scale.
    #[test]
    fn streaming_equals_batch_of_the_history(case in case(150), natural in any::<bool>(), snap in -5.0f64..5.0) {
        let mut case = case;
        case.end = if natural { EndCondition::Snap(snap) } else { EndCondition::NotAKnot };
        let run = stream_case(&case);
        let fit = case.batch();
        prop_assert_eq!(run.forced, 0);
        prop_assert_eq!(run.all.len(), fit.segment_count());
        let all_scales: Vec<[f64; 6]> = (0..case.joints).map(|j| integrated_scales(&fit, j)).collect();
        for (i, (duration_ns, coefficients)) in run.all.iter().enumerate() {
            let h = *duration_ns as f64 * 1e-9;
            for j in 0..case.joints {
                let batch_c = fit.local_coefficients(j, i);
                for s in [0.0, h] {
                    let (from_stream, from_batch) = (evaluate_local(&coefficients[j], s), evaluate_local(batch_c, s));
                    for k in 0..6 {
                        prop_assert!(close(from_stream[k], from_batch[k], all_scales[j][k]),
                            "segment {i} (settled while streaming: {}) joint {j} derivative {k} at s={s}: stream {} batch {} scale {}",
                            i < run.settled.len(), from_stream[k], from_batch[k], all_scales[j][k]);
                    }
                }
            }
        }
    }

    /// The settle guarantee itself, for every leading edge (jerk=V too, whose leading-edge
    /// snap can be far from the data's scale): a knot snap settled while streaming differs
    /// from the batch fit's by at most settle_tolerance · X, X the largest difference between
    /// a provisional newest snap and its final (batch) value.
    #[test]
    fn settled_snaps_move_at_most_tolerance_times_the_leading_edge_change(case in case(150)) {
        let run = stream_case(&case);
        let fit = case.batch();
        let tolerance = StreamConfig::new(1).settle_tolerance;
        for j in 0..case.joints {
            let batch_snaps: Vec<f64> = (0..fit.segment_count()).map(|i| fit.local_coefficients(j, i)[4] * 24.0).collect();
            let x = run.newest_snap.iter().enumerate().map(|(k, m)| {
                let final_snap = if k < batch_snaps.len() { batch_snaps[k] } else { fit.evaluate(j, fit.knots()[k]).unwrap()[4] };
                (m[j] - final_snap).abs()
            }).fold(0.0, f64::max);
            let scale = scales(&fit, j)[4];
            for (i, (_, coefficients)) in run.settled.iter().enumerate() {
                let difference = (coefficients[j][4] * 24.0 - batch_snaps[i]).abs();
                // Rounding allowance: 1e-12 of the snap scale.
                prop_assert!(difference <= tolerance * x * (1.0 + 1e-9) + 1e-12 * scale + f64::MIN_POSITIVE,
                    "joint {j} knot {i}: |ΔM| = {difference}, tolerance·X = {}", tolerance * x);
            }
        }
    }
}

/// What a streaming run over a case produced.
struct StreamRun {
    /// Segments settled while streaming (duration, per-joint coefficients).
    settled: Vec<(i64, Vec<[f64; 6]>)>,
    /// Every segment after `finish`.
    all: Vec<(i64, Vec<[f64; 6]>)>,
    /// Provisional snap of the newest knot right after its push (per knot, per joint).
    newest_snap: Vec<Vec<f64>>,
    forced: u64,
}

fn stream_case(case: &Case) -> StreamRun {
    use hodyn::spline::AccelerationSpline;
    let mut config = StreamConfig::new(case.joints);
    config.start = case.start;
    config.leading_edge = case.end;
    config.initial_position = case.q0.clone();
    config.initial_velocity = case.v0.clone();
    config.window = case.knots();
    let mut stream = QuinticStream::new(case.joints, config).expect("stream");
    let mut stamp = case.epoch_ns;
    let mut newest_snap = Vec::new();
    for k in 0..case.knots() {
        if k > 0 {
            stamp += case.spacing_ns[k - 1];
        }
        let outcome = stream
            .push(
                stamp,
                &case.accelerations[k * case.joints..(k + 1) * case.joints],
            )
            .expect("push");
        newest_snap.push(if outcome.ready {
            (0..case.joints)
                .map(|j| stream.solver().snap(k, j))
                .collect()
        } else {
            vec![f64::NAN; case.joints]
        });
    }
    let copy = |stream: &QuinticStream| -> Vec<(i64, Vec<[f64; 6]>)> {
        stream
            .settled_segments()
            .map(|s| (s.duration_ns, s.coefficients.to_vec()))
            .collect()
    };
    let settled = copy(&stream);
    let forced = stream.forced_settle_count();
    stream.finish();
    StreamRun {
        settled,
        all: copy(&stream),
        newest_snap,
        forced,
    }
}
