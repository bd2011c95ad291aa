//! The pipeline: output timing, joint order, the rejection catalogue, gaps, the grid, services,
//! spline-only mode, determinism and a CDR + MCAP round trip of every output.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod pipeline_support;

use hodyn::config::ParameterValue as P;
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::srv::{Evaluate_Request, GetSegments_Request, Reset_Request};
use hodyn::pipeline::{Output, Pipeline, Rejection};
use hodyn::spline::{QuinticStream, StreamConfig};
use hodyn::synth::{START_STAMP_NS, Scenario};
use pipeline_support::*;

fn derivs(outputs: &[Output]) -> Vec<&hodyn::msgs::hodyn_msgs::msg::JointHigherDerivatives> {
    outputs
        .iter()
        .filter_map(|o| match o {
            Output::Derivatives(d) => Some(d),
            _ => None,
        })
        .collect()
}

#[test]
fn one_output_per_sample_at_its_knot_equal_to_the_stream() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let mut pipeline = Pipeline::new(&config(&[]), None).unwrap();
    let mut out = Vec::new();
    let mut stream = QuinticStream::new(1, StreamConfig::new(1)).unwrap();
    for (i, input) in inputs.iter().enumerate() {
        out.clear();
        pipeline.process(input, &mut out).unwrap();
        let stamp = input.header.stamp.as_nanos();
        stream.push(stamp, &input.acceleration).unwrap();
        let d = derivs(&out);
        // Default lag 1: from the third sample on (not-a-knot needs 3 knots), the knot one
        // behind the newest — and at the third, the first two knots at once.
        let expected = match i {
            0 | 1 => 0,
            2 => 2,
            _ => 1,
        };
        assert_eq!(d.len(), expected, "sample {i}");
        if let Some((lag_stamp, lagged)) = stream.lagged() {
            let last = d.last().unwrap();
            assert_eq!(last.header.stamp.as_nanos(), lag_stamp);
            assert_eq!(last.header.frame_id, "base_link");
            // Same arithmetic as the stream itself: identical values.
            assert_eq!(last.snap[0], lagged[0][4]);
            assert_eq!(last.position[0], lagged[0][0]);
        }
        assert_eq!(
            of_kind(&out, 3).len(),
            d.len(),
            "one JointState per derivatives"
        );
    }
    out.clear();
    pipeline.finish(&mut out);
    assert_eq!(derivs(&out).len(), 1, "finish emits the held-back knot");
    assert_eq!(
        derivs(&out)[0].header.stamp.as_nanos(),
        inputs.last().unwrap().header.stamp.as_nanos()
    );
    let c = pipeline.counters();
    assert_eq!(c.accepted, inputs.len() as u64);
    assert_eq!(c.rejected_total(), 0);
    // 2 per sample (derivatives + JointState) + segment arrays + diagnostics (1.7 s: one).
    assert!(c.outputs >= 2 * inputs.len() as u64);
}

#[test]
fn joint_order_in_messages_does_not_matter() {
    let synthesis = Scenario::TwoTr.generate();
    let clean = messages(&synthesis);
    let permuted: Vec<_> = synthesis
        .samples
        .iter()
        .enumerate()
        .map(|(i, s)| {
            // A different permutation per sample.
            let perm: [usize; 3] = match i % 3 {
                0 => [2, 0, 1],
                1 => [1, 2, 0],
                _ => [0, 1, 2],
            };
            let names: Vec<String> = perm
                .iter()
                .map(|&k| synthesis.joint_names[k].clone())
                .collect();
            let values: Vec<f64> = perm.iter().map(|&k| s.acceleration[k]).collect();
            message(s.stamp_ns, &names, &values)
        })
        .collect();
    let model_config = || config(&[]);
    let a = run(
        &mut Pipeline::new(&model_config(), Some(model("robots/two_tr.urdf"))).unwrap(),
        &clean,
    );
    let b = run(
        &mut Pipeline::new(&model_config(), Some(model("robots/two_tr.urdf"))).unwrap(),
        &permuted,
    );
    assert!(!a.is_empty());
    assert_eq!(a, b);
    // The message order is the tracked (model) order.
    assert_eq!(derivs(&a)[0].name, ["q1", "q2", "q3"]);
}

/// One bad sample of every kind, inserted between valid ones.
fn with_bad_samples(
    clean: &[hodyn::msgs::hodyn_msgs::msg::JointAccelerations],
) -> (
    Vec<hodyn::msgs::hodyn_msgs::msg::JointAccelerations>,
    Vec<&'static str>,
) {
    let names = clean[0].name.clone();
    let mut out = Vec::new();
    let mut expected = Vec::new();
    for (i, good) in clean.iter().enumerate() {
        let stamp = good.header.stamp.as_nanos();
        let previous = if i > 0 {
            clean[i - 1].header.stamp.as_nanos()
        } else {
            stamp - 1_000
        };
        let mut bad = good.clone();
        let reason = match i {
            5 => {
                bad.acceleration[0] = f64::NAN;
                Some("non_finite")
            }
            7 => {
                bad.acceleration[1] = f64::INFINITY;
                Some("non_finite")
            }
            9 => {
                bad.acceleration[2] = f64::NEG_INFINITY;
                Some("non_finite")
            }
            11 => {
                bad.acceleration.pop();
                Some("length_mismatch")
            }
            13 => {
                bad.name.clear();
                bad.acceleration.clear();
                Some("empty")
            }
            15 => {
                bad.name[1] = bad.name[0].clone();
                Some("duplicate_joint")
            }
            17 => {
                bad.name[1] = "elbow".into();
                Some("unknown_joint")
            }
            19 => {
                bad.name.pop();
                bad.acceleration.pop();
                Some("missing_joint")
            }
            21 => {
                bad.header.stamp = Time::from_nanos(previous);
                Some("stamp_not_increasing")
            }
            23 => {
                bad.header.stamp = Time::from_nanos(previous - 5_000_000);
                Some("stamp_not_increasing")
            }
            25 => {
                bad.header.stamp = Time {
                    sec: 5,
                    nanosec: 1_000_000_000,
                };
                Some("invalid_stamp")
            }
            27 => {
                bad.header.stamp = Time {
                    sec: -3,
                    nanosec: 0,
                };
                Some("invalid_stamp")
            }
            // A stamp 1 h in the future; the next valid sample continues the old stream.
            29 => {
                bad.header.stamp = Time::from_nanos(previous + 3_600_000_000_000);
                Some("stamp_outlier")
            }
            _ => None,
        };
        if let Some(reason) = reason {
            // The bad one replaces nothing: it comes before the good sample of this index.
            let _ = names.len();
            out.push(bad);
            expected.push(reason);
        }
        out.push(good.clone());
    }
    (out, expected)
}

#[test]
fn every_rejection_is_counted_and_changes_nothing() {
    let clean = scenario_messages(Scenario::TwoTr);
    let (dirty, reasons) = with_bad_samples(&clean);
    let cfg = config(&[]);
    let mut reference = Pipeline::new(&cfg, Some(model("robots/two_tr.urdf"))).unwrap();
    let clean_out = run(&mut reference, &clean);
    let mut pipeline = Pipeline::new(&cfg, Some(model("robots/two_tr.urdf"))).unwrap();
    let mut out = Vec::new();
    let mut returned = Vec::new();
    for input in &dirty {
        if let Err(r) = pipeline.process(input, &mut out) {
            returned.push(r.reason());
        }
        if let Some(r) = pipeline.take_deferred_rejection() {
            returned.push(r.reason());
        }
    }
    let malformed = pipeline.reject_malformed("truncated payload");
    assert_eq!(malformed.reason(), "malformed_cdr");
    pipeline.finish(&mut out);
    assert_eq!(without_diagnostics(&out), without_diagnostics(&clean_out));
    // Diagnostics come at the same stamps (their counters differ).
    let stamps = |o: &[Output]| {
        of_kind(o, 5)
            .iter()
            .map(|d| d.stamp_ns())
            .collect::<Vec<_>>()
    };
    assert_eq!(stamps(&out), stamps(&clean_out));
    assert!(!stamps(&out).is_empty());
    assert_eq!(returned, reasons);
    let c = pipeline.counters();
    for reason in Rejection::REASONS {
        let expected = reasons.iter().filter(|r| **r == reason).count() as u64
            + u64::from(reason == "malformed_cdr");
        assert_eq!(c.rejected_by(reason), expected, "{reason}");
    }
    assert_eq!(c.accepted, clean.len() as u64);
    assert_eq!(c.gap_restarts, 0);
    // The counters reach the diagnostics by reason.
    let status = pipeline.diagnostic_status();
    assert_eq!(status.name, "hodyn: pipeline");
    let value = |k: &str| {
        status
            .values
            .iter()
            .find(|v| v.key == k)
            .map(|v| v.value.clone())
    };
    assert_eq!(value("rejected.non_finite").as_deref(), Some("3"));
    assert_eq!(value("rejected.stamp_outlier").as_deref(), Some("1"));
}

#[test]
fn gap_restarts_the_fit_carrying_position_and_velocity() {
    let synthesis = Scenario::FanucRotation.generate();
    let mut inputs = messages(&synthesis);
    // Shift the second half 2 s later: a gap of 2.033 s > max_gap 0.5 s.
    let shift = 2_000_000_000;
    for m in inputs.iter_mut().skip(26) {
        m.header.stamp = Time::from_nanos(m.header.stamp.as_nanos() + shift);
    }
    let mut pipeline = Pipeline::new(&config(&[]), None).unwrap();
    let out = run(&mut pipeline, &inputs);
    assert_eq!(pipeline.counters().gap_restarts, 1);
    assert_eq!(pipeline.counters().rejected_total(), 0);
    let d = derivs(&out);
    // Every sample still gets exactly one output, in stamp order.
    assert_eq!(d.len(), inputs.len());
    for (msg, input) in d.iter().zip(&inputs) {
        assert_eq!(msg.header.stamp, input.header.stamp);
    }
    // The new fit starts at the old fit's last q, q'; the old fit's last knot is its end.
    let (before, after) = (d[25], d[26]);
    assert_eq!(after.position[0], before.position[0]);
    assert_eq!(after.velocity[0], before.velocity[0]);
    // Sanity: mid-motion, so the carried velocity is far from 0 and q matches the truth.
    let t = synthesis.truth(synthesis.samples[25].stamp_ns)[0];
    assert!(before.velocity[0] > 1.0);
    assert!(
        (before.position[0] - t[0]).abs() < 1e-3,
        "{} vs {}",
        before.position[0],
        t[0]
    );
}

#[test]
fn a_confirmed_jump_is_a_gap_restart_and_a_final_jump_too() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let mut jumped = inputs[..10].to_vec();
    let mut last = jumped.last().unwrap().clone();
    last.header.stamp = Time::from_nanos(last.header.stamp.as_nanos() + 10_000_000_000);
    jumped.push(last);
    let mut pipeline = Pipeline::new(&config(&[]), None).unwrap();
    let mut out = Vec::new();
    for m in &jumped {
        pipeline.process(m, &mut out).unwrap();
    }
    assert_eq!(pipeline.counters().accepted, 10, "the jump is held");
    pipeline.finish(&mut out);
    assert_eq!(pipeline.counters().accepted, 11);
    assert_eq!(pipeline.counters().gap_restarts, 1);
    // A one-knot fit cannot be evaluated: it gives no output and is counted.
    assert_eq!(pipeline.counters().unfitted_samples, 1);
    assert_eq!(derivs(&out).len(), 10);
}

#[test]
fn grid_output_is_on_multiples_of_the_period_and_matches_evaluate() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let cfg = config(&[("output.rate_hz", P::Double(1000.0))]);
    let mut pipeline = Pipeline::new(&cfg, None).unwrap();
    let out = run(&mut pipeline, &inputs);
    let d = derivs(&out);
    let first = inputs[0].header.stamp.as_nanos();
    let last = inputs.last().unwrap().header.stamp.as_nanos();
    let stamps: Vec<i64> = d.iter().map(|m| m.header.stamp.as_nanos()).collect();
    assert!(stamps.iter().all(|s| s % 1_000_000 == 0));
    assert!(
        stamps.windows(2).all(|w| w[1] - w[0] == 1_000_000),
        "each grid time once, none skipped"
    );
    assert_eq!(
        stamps[0],
        first.div_euclid(1_000_000) * 1_000_000
            + if first % 1_000_000 == 0 { 0 } else { 1_000_000 }
    );
    assert!(*stamps.last().unwrap() <= last && last - stamps.last().unwrap() < 1_000_000);
    assert_eq!(of_kind(&out, 3).len(), d.len());
    // Deterministic.
    let again = run(&mut Pipeline::new(&cfg, None).unwrap(), &inputs);
    assert_eq!(again, out);
}

#[test]
fn grid_output_is_emitted_as_soon_as_the_lagged_knot_passes_it() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let cfg = config(&[("output.rate_hz", P::Double(1000.0))]);
    let mut pipeline = Pipeline::new(&cfg, None).unwrap();
    let mut out = Vec::new();
    for (i, input) in inputs.iter().enumerate() {
        out.clear();
        pipeline.process(input, &mut out).unwrap();
        if i >= 3 {
            let lagged = inputs[i - 1].header.stamp.as_nanos();
            let d = derivs(&out);
            assert!(!d.is_empty(), "sample {i}");
            let newest = d.last().unwrap().header.stamp.as_nanos();
            assert!(
                newest <= lagged && lagged - newest < 1_000_000,
                "sample {i}"
            );
            // What was emitted is what ~/evaluate gives at that moment (between knots too).
            let request = Evaluate_Request {
                stamps: d
                    .iter()
                    .step_by(7)
                    .map(|m| m.header.stamp.clone())
                    .collect(),
            };
            let reply = pipeline.evaluate(&request);
            assert!(reply.success, "{}", reply.message);
            for (got, want) in reply.derivatives.iter().zip(d.iter().step_by(7)) {
                assert_eq!(got, *want);
            }
        }
    }
}

#[test]
fn spline_only_and_with_model() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let spline_only = run(&mut Pipeline::new(&config(&[]), None).unwrap(), &inputs);
    assert!(of_kind(&spline_only, 1).is_empty() && of_kind(&spline_only, 2).is_empty());
    for o in of_kind(&spline_only, 3) {
        let Output::JointState(js) = o else {
            unreachable!()
        };
        assert!(js.effort.is_empty());
        assert_eq!(js.name, ["j3"]);
    }
    let full = run(
        &mut Pipeline::new(&config(&[]), Some(model("robots/fanuc_arm.urdf"))).unwrap(),
        &inputs,
    );
    let states = of_kind(&full, 3);
    let torques = of_kind(&full, 2);
    assert_eq!(states.len(), inputs.len());
    assert_eq!(torques.len(), inputs.len());
    assert_eq!(of_kind(&full, 1).len(), inputs.len());
    for (s, t) in states.iter().zip(&torques) {
        let (Output::JointState(s), Output::Torques(t)) = (s, t) else {
            unreachable!()
        };
        assert_eq!(s.effort, t.effort);
        assert_eq!(s.header, t.header);
    }
    // Spline outputs are the same with and without the model.
    assert_eq!(
        derivs(&spline_only)
            .into_iter()
            .cloned()
            .collect::<Vec<_>>(),
        derivs(&full).into_iter().cloned().collect::<Vec<_>>()
    );
}

#[test]
fn configured_joints_must_match_the_model() {
    let cfg = config(&[("joints", P::StringArray(vec!["q3".into(), "q1".into()]))]);
    let err = Pipeline::new(&cfg, Some(model("robots/two_tr.urdf")))
        .err()
        .unwrap();
    assert!(err.to_string().contains("q3"), "{err}");
    let cfg = config(&[(
        "joints",
        P::StringArray(vec!["q3".into(), "q1".into(), "q2".into()]),
    )]);
    let pipeline = Pipeline::new(&cfg, Some(model("robots/two_tr.urdf"))).unwrap();
    assert_eq!(pipeline.joint_names(), ["q3", "q1", "q2"]);
    let cfg = config(&[("initial.position", P::DoubleArray(vec![1.0]))]);
    assert!(
        Pipeline::new(&cfg, None).is_err(),
        "initial state without a joint order"
    );
}

#[test]
fn service_requests_are_bounded() {
    let inputs = scenario_messages(Scenario::TwoTr);
    let mut pipeline = Pipeline::new(&config(&[]), Some(model("robots/two_tr.urdf"))).unwrap();
    // Before any sample.
    assert!(
        !pipeline
            .evaluate(&Evaluate_Request {
                stamps: vec![Time::from_nanos(START_STAMP_NS)]
            })
            .success
    );
    let mut out = Vec::new();
    for m in &inputs {
        pipeline.process(m, &mut out).unwrap();
    }
    let limits = pipeline.reply_limits();
    assert!(
        limits.max_evaluate_stamps >= 10 && limits.max_segments >= 100,
        "{limits:?}"
    );
    let at = |i: usize| inputs[i].header.stamp.clone();
    let empty = pipeline.evaluate(&Evaluate_Request { stamps: vec![] });
    assert!(empty.success && empty.derivatives.is_empty());
    let one = pipeline.evaluate(&Evaluate_Request {
        stamps: vec![at(40)],
    });
    assert!(one.success);
    assert_eq!(
        (one.derivatives.len(), one.energies.len(), one.torques.len()),
        (1, 1, 1)
    );
    let unsorted = pipeline.evaluate(&Evaluate_Request {
        stamps: vec![at(50), at(10), at(30)],
    });
    assert!(unsorted.success);
    assert_eq!(unsorted.derivatives[1].header.stamp, at(10));
    // The reply fits the bound it promises.
    let max = pipeline.evaluate(&Evaluate_Request {
        stamps: vec![at(20); limits.max_evaluate_stamps],
    });
    assert!(max.success, "{}", max.message);
    assert!(hodyn::msgs::encode_cdr(&max).unwrap().len() <= hodyn::pipeline::MAX_REPLY_BYTES);
    for n in [10_000, 10_000_000] {
        let reply = pipeline.evaluate(&Evaluate_Request {
            stamps: vec![at(20); n],
        });
        assert!(
            !reply.success && reply.message.contains("at most"),
            "{n}: {}",
            reply.message
        );
    }
    let outside = pipeline.evaluate(&Evaluate_Request {
        stamps: vec![at(3), Time::from_nanos(at(100).as_nanos() + 1)],
    });
    assert!(
        !outside.success && outside.message.contains("stamps[1]"),
        "{}",
        outside.message
    );

    // Segments: settled ones only, bounded, joints by name.
    let all = pipeline.get_segments(&GetSegments_Request {
        joints: vec![],
        start: Time { sec: 0, nanosec: 0 },
        end: Time {
            sec: i32::MAX,
            nanosec: 0,
        },
    });
    assert!(all.success, "{}", all.message);
    assert!(!all.segments.is_empty() && all.segments.len().is_multiple_of(3));
    let q3 = pipeline.get_segments(&GetSegments_Request {
        joints: vec!["q3".into()],
        start: at(10),
        end: at(12),
    });
    assert!(q3.success);
    assert!(q3.segments.iter().all(|s| s.joint == "q3"));
    assert_eq!(
        q3.segments.len(),
        4,
        "segments touching [t10, t12]: ends at t10 and t12 included"
    );
    for bad in [
        GetSegments_Request {
            joints: vec!["nope".into()],
            start: at(1),
            end: at(2),
        },
        GetSegments_Request {
            joints: vec![],
            start: at(5),
            end: at(2),
        },
        GetSegments_Request {
            joints: vec!["q1".into(), "q1".into()],
            start: at(1),
            end: at(2),
        },
    ] {
        assert!(!pipeline.get_segments(&bad).success);
    }
    // Reset: mismatched arrays, unknown joints are refused; a good one restarts the fit.
    for bad in [
        Reset_Request {
            name: vec!["q1".into()],
            position: vec![],
            velocity: vec![],
        },
        Reset_Request {
            name: vec!["q1".into()],
            position: vec![0.0],
            velocity: vec![0.0, 1.0],
        },
        Reset_Request {
            name: vec!["zz".into()],
            position: vec![0.0],
            velocity: vec![],
        },
        Reset_Request {
            name: vec!["q1".into()],
            position: vec![f64::NAN],
            velocity: vec![],
        },
    ] {
        assert!(!pipeline.reset(&bad).success);
    }
    assert_eq!(pipeline.counters().resets, 0);
    let ok = pipeline.reset(&Reset_Request {
        name: vec!["q2".into()],
        position: vec![0.75],
        velocity: vec![],
    });
    assert!(ok.success, "{}", ok.message);
    // The held-back output of the ended fit comes with the next call.
    let last_q1 = {
        let held = derivs(pipeline.pending_outputs());
        assert_eq!(held.len(), 1);
        held[0].position[0]
    };
    let mut next = Vec::new();
    let later = message(
        at(100).as_nanos() + 20_000_000,
        &inputs[0].name,
        &[0.0, 0.0, 0.0],
    );
    pipeline.process(&later, &mut next).unwrap();
    assert_eq!(derivs(&next).len(), 1);
    for i in 1..4 {
        let m = message(
            at(100).as_nanos() + 20_000_000 * (i + 1),
            &inputs[0].name,
            &[0.0, 0.0, 0.0],
        );
        pipeline.process(&m, &mut next).unwrap();
    }
    let d = derivs(&next);
    assert_eq!(d[1].position[1], 0.75, "q2 from the reset");
    assert_eq!(d[1].velocity[1], 0.0);
    assert_eq!(d[1].position[0], last_q1, "q1 carried");
}

#[test]
fn replaying_twice_gives_identical_outputs() {
    for scenario in [Scenario::FanucSuddenStop, Scenario::TwoTr, Scenario::Noisy] {
        let inputs = scenario_messages(scenario);
        let cfg = config(&[]);
        let a = run(&mut Pipeline::new(&cfg, None).unwrap(), &inputs);
        let b = run(&mut Pipeline::new(&cfg, None).unwrap(), &inputs);
        assert_eq!(a, b, "{scenario:?}");
    }
}

#[test]
fn outputs_round_trip_through_cdr_and_mcap() {
    use hodyn::bag::{BagReader, BagWriter};
    use hodyn::msgs::{decode_cdr, encode_cdr};
    let inputs = scenario_messages(Scenario::TwoTr);
    let out = run(
        &mut Pipeline::new(&config(&[]), Some(model("robots/two_tr.urdf"))).unwrap(),
        &inputs,
    );
    let mut writer = BagWriter::new(std::io::Cursor::new(Vec::new())).unwrap();
    for o in &out {
        let t = o.stamp_ns() as u64;
        let topic = format!("/{}", o.topic().trim_start_matches('/'));
        match o {
            Output::Derivatives(m) => writer.write(&topic, m, t),
            Output::Energies(m) => writer.write(&topic, m, t),
            Output::Torques(m) => writer.write(&topic, m, t),
            Output::JointState(m) => writer.write(&topic, m, t),
            Output::Segments(m) => writer.write(&topic, m, t),
            Output::Diagnostics(m) => writer.write(&topic, m, t),
        }
        .unwrap();
        // CDR alone.
        match o {
            Output::Derivatives(m) => assert_eq!(
                &decode_cdr::<hodyn::msgs::hodyn_msgs::msg::JointHigherDerivatives>(
                    &encode_cdr(m).unwrap()
                )
                .unwrap(),
                m
            ),
            Output::Segments(m) => assert_eq!(
                &decode_cdr::<hodyn::msgs::hodyn_msgs::msg::SegmentArray>(&encode_cdr(m).unwrap())
                    .unwrap(),
                m
            ),
            _ => {}
        }
    }
    let bytes = writer.finish().unwrap().into_inner();
    let reader = BagReader::from_bytes(bytes, "round trip").unwrap();
    assert!(reader.truncation().is_none());
    let mut read = Vec::new();
    for m in reader.messages() {
        let m = m.unwrap();
        read.push(match m.topic() {
            "/joint_higher_derivatives" => Output::Derivatives(m.decode().unwrap()),
            "/acceleration_energies" => Output::Energies(m.decode().unwrap()),
            "/higher_order_torques" => Output::Torques(m.decode().unwrap()),
            "/estimated_joint_states" => Output::JointState(m.decode().unwrap()),
            "/segments" => Output::Segments(m.decode().unwrap()),
            "/diagnostics" => Output::Diagnostics(m.decode().unwrap()),
            other => panic!("unexpected topic {other}"),
        });
    }
    // Log time = header stamp; messages of equal log time keep write order. Compare per topic.
    for kind in 0..6 {
        let a: Vec<_> = of_kind(&out, kind);
        let b: Vec<_> = of_kind(&read, kind);
        assert_eq!(
            a,
            b,
            "topic {}",
            hodyn::pipeline::OutputKind::ALL[kind].topic()
        );
    }
    assert!(of_kind(&out, 4).len() > 5 && !of_kind(&out, 5).is_empty());
}

/// rms snap error over [0.2 s, 1.5 s] relative to the peak snap of the true motion.
fn snap_error(outputs: &[Output], synthesis: &hodyn::synth::Synthesis) -> f64 {
    let (mut sum, mut n, mut peak) = (0.0, 0, 0.0f64);
    for d in derivs(outputs) {
        let stamp = d.header.stamp.as_nanos();
        let t = (stamp - START_STAMP_NS) as f64 * 1e-9;
        let truth = synthesis.truth(stamp)[0];
        peak = peak.max(truth[4].abs());
        if (0.2..=1.5).contains(&t) {
            sum += (d.snap[0] - truth[4]).powi(2);
            n += 1;
        }
    }
    (sum / n as f64).sqrt() / peak
}

#[test]
fn smoothing_mode_smooths_noisy_samples() {
    let synthesis = Scenario::Noisy.generate();
    let inputs = messages(&synthesis);
    let lag = P::Integer(5);
    let smooth_cfg = config(&[
        ("spline.smoothing", P::String("auto".into())),
        ("spline.lag_samples", lag.clone()),
    ]);
    let exact_cfg = config(&[("spline.lag_samples", lag)]);
    let mut pipeline = Pipeline::new(&smooth_cfg, None).unwrap();
    let mut out = Vec::new();
    for (i, m) in inputs.iter().enumerate() {
        let before = out.len();
        pipeline.process(m, &mut out).unwrap();
        // The λ block holds the first 32 samples back, then releases them at once.
        if i + 1 < hodyn::pipeline::fit::SMOOTHING_BLOCK_SAMPLES {
            assert!(derivs(&out[before..]).is_empty(), "sample {i}");
        }
    }
    pipeline.finish(&mut out);
    let c = pipeline.counters();
    assert_eq!(c.smoothing_lambdas.len(), 1);
    assert!(c.smoothing_lambdas[0] > 0.0, "{:?}", c.smoothing_lambdas);
    assert!(c.fit_residual_rms.is_some_and(|r| r > 0.0));
    assert_eq!(derivs(&out).len(), inputs.len());
    let smoothed = snap_error(&out, &synthesis);
    let exact = snap_error(
        &run(&mut Pipeline::new(&exact_cfg, None).unwrap(), &inputs),
        &synthesis,
    );
    eprintln!("snap rms error / peak: smoothed {smoothed:.4}, exact {exact:.4}");
    // The smoothing figures for automatic λ (docs/design.md#smoothing): ≤ 15 % of peak and ≥ 3× better than interpolation.
    assert!(smoothed <= 0.15, "smoothed {smoothed}");
    assert!(
        exact >= 3.0 * smoothed,
        "exact {exact} vs smoothed {smoothed}"
    );
}

#[test]
fn max_gap_can_change_while_running() {
    let inputs = scenario_messages(Scenario::FanucRotation);
    let mut pipeline = Pipeline::new(&config(&[]), None).unwrap();
    let mut out = Vec::new();
    for m in &inputs[..10] {
        pipeline.process(m, &mut out).unwrap();
    }
    assert!(pipeline.set_max_gap(0.0).is_err() && pipeline.set_max_gap(f64::NAN).is_err());
    // 1/30 s spacing is now a gap: the next two samples are a confirmed jump → one restart.
    pipeline.set_max_gap(0.01).unwrap();
    for m in &inputs[10..12] {
        pipeline.process(m, &mut out).unwrap();
    }
    assert_eq!(pipeline.counters().gap_restarts, 1);
    assert_eq!(pipeline.config().input_max_gap_s, 0.01);
}

#[test]
fn the_first_message_names_the_joints_and_must_be_valid() {
    let names = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect::<Vec<String>>();
    let mut pipeline = Pipeline::new(&config(&[]), None).unwrap();
    let mut out = Vec::new();
    let dup = message(START_STAMP_NS, &names(&["a", "a"]), &[1.0, 2.0]);
    assert_eq!(
        pipeline.process(&dup, &mut out).unwrap_err().reason(),
        "duplicate_joint"
    );
    let nan = message(START_STAMP_NS, &names(&["a", "b"]), &[1.0, f64::NAN]);
    assert_eq!(
        pipeline.process(&nan, &mut out).unwrap_err().reason(),
        "non_finite"
    );
    assert!(pipeline.joint_names().is_empty());
    let good = message(START_STAMP_NS, &names(&["b", "a"]), &[1.0, 2.0]);
    pipeline.process(&good, &mut out).unwrap();
    assert_eq!(pipeline.joint_names(), ["b", "a"]);
    let other = message(
        START_STAMP_NS + 10_000_000,
        &names(&["a", "c"]),
        &[1.0, 2.0],
    );
    assert_eq!(
        pipeline.process(&other, &mut out).unwrap_err().reason(),
        "unknown_joint"
    );
}

#[test]
fn pipeline_is_send_and_reply_limits_for_a_7_joint_arm() {
    fn assert_send<T: Send>() {}
    assert_send::<Pipeline>();
    let pipeline = Pipeline::new(
        &config(&[]),
        Some(model("tests/fixtures/dynamics/arm7.urdf")),
    )
    .unwrap();
    let limits = pipeline.reply_limits();
    eprintln!("7-joint arm with dynamics: {limits:?}");
    assert!(limits.max_evaluate_stamps >= 10, "{limits:?}");
    assert!(limits.max_segments >= 100, "{limits:?}");
}
