//! Service requests at the pipeline level (docs/reliability.md): `~/evaluate` with 0, 1, the
//! maximum, 10^4 and 10^7 stamps, stamps outside the buffered range, unsorted and invalid ones;
//! `~/get_segments` over huge ranges; `~/reset` with mismatched arrays. Expected: every reply
//! within `MAX_REPLY_BYTES` of CDR, larger requests refused with `success = false` and a message
//! saying the limit, no panic, and a refused request changes nothing.
//!
//! The DDS half (the same requests from rclpy to `hodyn serve`) is
//! `tests/interop/test_reliability_services.py`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod pipeline_support;

use std::time::Instant;

use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::encode_cdr;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::hodyn_msgs::srv::{Evaluate_Request, GetSegments_Request, Reset_Request};
use hodyn::pipeline::{MAX_REPLY_BYTES, Output, Pipeline};
use hodyn::synth::START_STAMP_NS;
use pipeline_support::{config, message, model, without_diagnostics};

const ARM7: &str = "tests/fixtures/dynamics/arm7.urdf";
/// 1 kHz for 1.5 s: more intervals than `spline.window` (1024) keeps, so the oldest are gone.
const SAMPLES: i64 = 1_500;
const PERIOD_NS: i64 = 1_000_000;

fn stamp(i: i64) -> Time {
    Time::from_nanos(START_STAMP_NS + i * PERIOD_NS)
}

/// Smooth 7-joint samples (a different sinusoid per joint).
fn arm_samples(names: &[String], range: std::ops::Range<i64>) -> Vec<JointAccelerations> {
    range
        .map(|i| {
            let t = (i * PERIOD_NS) as f64 * 1e-9;
            let a: Vec<f64> = (0..names.len())
                .map(|j| (1.0 + j as f64) * (t * (2.0 + j as f64)).sin())
                .collect();
            message(START_STAMP_NS + i * PERIOD_NS, names, &a)
        })
        .collect()
}

fn arm_pipeline() -> (Pipeline, Vec<String>) {
    let pipeline = Pipeline::new(&config(&[]), Some(model(ARM7))).unwrap();
    let names = pipeline.joint_names().to_vec();
    assert_eq!(names.len(), 7);
    (pipeline, names)
}

fn feed(pipeline: &mut Pipeline, inputs: &[JointAccelerations]) -> Vec<Output> {
    let mut out = Vec::new();
    for m in inputs {
        pipeline.process(m, &mut out).unwrap();
    }
    out
}

fn evaluate(
    pipeline: &Pipeline,
    stamps: Vec<Time>,
) -> hodyn::msgs::hodyn_msgs::srv::Evaluate_Response {
    pipeline.evaluate(&Evaluate_Request { stamps })
}

#[test]
fn evaluate_is_bounded_for_any_number_and_kind_of_stamps() {
    let (mut pipeline, names) = arm_pipeline();
    // Before any sample: refused with a reason, for any count.
    for n in [0, 1, 10_000] {
        let reply = evaluate(&pipeline, vec![stamp(0); n]);
        assert!(
            !reply.success && !reply.message.is_empty(),
            "{n}: {reply:?}"
        );
    }
    feed(&mut pipeline, &arm_samples(&names, 0..SAMPLES));
    let limits = pipeline.reply_limits();
    eprintln!("7-joint arm with dynamics: {limits:?}");
    assert!(limits.max_evaluate_stamps >= 10, "{limits:?}");

    let empty = evaluate(&pipeline, vec![]);
    assert!(empty.success && empty.derivatives.is_empty() && empty.torques.is_empty());
    let one = evaluate(&pipeline, vec![stamp(SAMPLES - 3)]);
    assert!(one.success, "{}", one.message);
    assert_eq!(
        (one.derivatives.len(), one.energies.len(), one.torques.len()),
        (1, 1, 1)
    );

    // The documented maximum: answered, and its CDR within MAX_REPLY_BYTES.
    let in_range: Vec<Time> = (0..limits.max_evaluate_stamps as i64)
        .map(|k| stamp(SAMPLES - 2 - k))
        .collect();
    let max = evaluate(&pipeline, in_range.clone());
    assert!(max.success, "{}", max.message);
    let bytes = encode_cdr(&max).unwrap().len();
    assert!(bytes <= MAX_REPLY_BYTES, "{bytes} B");
    eprintln!(
        "largest evaluate reply: {} stamps, {bytes} B",
        in_range.len()
    );

    // One more, 10^4 and 10^7: refused whole, saying the limit, at once (the size is checked
    // before any evaluation).
    for n in [limits.max_evaluate_stamps + 1, 10_000, 10_000_000] {
        let stamps = vec![stamp(SAMPLES - 2); n];
        let started = Instant::now();
        let reply = evaluate(&pipeline, stamps);
        let took = started.elapsed();
        assert!(!reply.success, "{n}");
        assert!(
            reply
                .message
                .contains(&format!("at most {}", limits.max_evaluate_stamps)),
            "{n}: {}",
            reply.message
        );
        assert!(reply.derivatives.is_empty() && reply.energies.is_empty());
        assert!(took.as_millis() < 200, "{n} stamps refused in {took:?}");
    }

    // Unsorted and repeated stamps: answered in the order asked, each equal to its own request.
    let unsorted = vec![
        stamp(1_400),
        stamp(900),
        stamp(1_499),
        stamp(900),
        stamp(1_200),
    ];
    let reply = evaluate(&pipeline, unsorted.clone());
    assert!(reply.success, "{}", reply.message);
    for (k, t) in unsorted.iter().enumerate() {
        let alone = evaluate(&pipeline, vec![t.clone()]);
        assert_eq!(reply.derivatives[k], alone.derivatives[0]);
        assert_eq!(reply.torques[k], alone.torques[0]);
        assert_eq!(reply.energies[k], alone.energies[0]);
    }
    // Between knots too (the spline is continuous in time).
    let between = Time::from_nanos(START_STAMP_NS + 1_300 * PERIOD_NS + 123_457);
    assert!(evaluate(&pipeline, vec![between]).success);

    // Outside the buffered range (the window keeps 1024 intervals: sample 0 is gone; after the
    // newest sample), invalid stamps: refused, naming the offending index.
    let (start_ns, end_ns) = (START_STAMP_NS, START_STAMP_NS + (SAMPLES - 1) * PERIOD_NS);
    for (bad, needle) in [
        (stamp(0), "outside the buffered range"),
        (Time::from_nanos(end_ns + 1), "outside the buffered range"),
        (
            Time::from_nanos(start_ns - 3_600_000_000_000),
            "outside the buffered range",
        ),
        (
            Time {
                sec: i32::MAX,
                nanosec: 999_999_999,
            },
            "outside the buffered range",
        ),
        (Time { sec: 0, nanosec: 0 }, "outside the buffered range"),
        (
            Time {
                sec: 5,
                nanosec: 1_000_000_000,
            },
            "invalid stamp",
        ),
        (
            Time {
                sec: -1,
                nanosec: 0,
            },
            "invalid stamp",
        ),
    ] {
        let reply = evaluate(&pipeline, vec![stamp(1_400), bad.clone()]);
        assert!(!reply.success, "{bad:?}");
        assert!(
            reply.message.contains("stamps[1]") && reply.message.contains(needle),
            "{bad:?}: {}",
            reply.message
        );
        assert!(reply.derivatives.is_empty(), "refused whole");
    }
}

#[test]
fn get_segments_over_huge_ranges_is_refused_with_the_limit_and_short_ranges_fit() {
    let (mut pipeline, names) = arm_pipeline();
    let all_time = |joints: Vec<String>| GetSegments_Request {
        joints,
        start: Time { sec: 0, nanosec: 0 },
        end: Time {
            sec: i32::MAX,
            nanosec: 999_999_999,
        },
    };
    let before = pipeline.get_segments(&all_time(vec![]));
    assert!(before.success && before.segments.is_empty(), "{before:?}");
    feed(&mut pipeline, &arm_samples(&names, 0..SAMPLES));
    let limit = pipeline.reply_limits().max_segments;
    // The whole time axis: ~1024 settled intervals × 7 joints > limit → refused, saying so.
    for joints in [vec![], vec![names[0].clone()]] {
        let reply = pipeline.get_segments(&all_time(joints.clone()));
        assert!(!reply.success, "{joints:?}");
        assert!(
            reply.message.contains(&format!("at most {limit}"))
                && reply.message.contains("shorter range"),
            "{}",
            reply.message
        );
        assert!(reply.segments.is_empty());
    }
    // A range holding exactly `limit / 7` intervals: answered, within MAX_REPLY_BYTES.
    let intervals = (limit / names.len()) as i64;
    let first = 600;
    let fits = pipeline.get_segments(&GetSegments_Request {
        joints: vec![],
        start: stamp(first),
        // Segments touching [start, end]: those ending at start and starting at end count too.
        end: stamp(first + intervals - 2),
    });
    assert!(fits.success, "{}", fits.message);
    assert_eq!(fits.segments.len(), intervals as usize * names.len());
    let bytes = encode_cdr(&fits).unwrap().len();
    assert!(bytes <= MAX_REPLY_BYTES, "{bytes} B");
    eprintln!(
        "largest get_segments reply: {} segments, {bytes} B (limit {limit})",
        fits.segments.len()
    );
    // Ranges entirely before the window or in the future: nothing there, success.
    for (start, end) in [
        (Time { sec: 0, nanosec: 0 }, stamp(-1)),
        (
            Time::from_nanos(START_STAMP_NS + 10 * SAMPLES * PERIOD_NS),
            Time {
                sec: i32::MAX,
                nanosec: 0,
            },
        ),
    ] {
        let reply = pipeline.get_segments(&GetSegments_Request {
            joints: vec![],
            start,
            end,
        });
        assert!(
            reply.success && reply.segments.is_empty(),
            "{}",
            reply.message
        );
    }
    // Bad requests: reversed range, invalid stamps, unknown or repeated joints.
    for (request, needle) in [
        (
            GetSegments_Request {
                joints: vec![],
                start: stamp(10),
                end: stamp(5),
            },
            "before start",
        ),
        (
            GetSegments_Request {
                joints: vec![],
                start: Time {
                    sec: 1,
                    nanosec: 2_000_000_000,
                },
                end: stamp(5),
            },
            "start",
        ),
        (
            GetSegments_Request {
                joints: vec![],
                start: stamp(5),
                end: Time {
                    sec: -5,
                    nanosec: 0,
                },
            },
            "end",
        ),
        (
            GetSegments_Request {
                joints: vec!["nope".into()],
                start: stamp(600),
                end: stamp(601),
            },
            "unknown joint",
        ),
        (
            GetSegments_Request {
                joints: vec![names[1].clone(), names[1].clone()],
                start: stamp(600),
                end: stamp(601),
            },
            "twice",
        ),
    ] {
        let reply = pipeline.get_segments(&request);
        assert!(
            !reply.success && reply.message.contains(needle),
            "{request:?}: {}",
            reply.message
        );
    }
}

#[test]
fn refused_resets_change_nothing_and_a_good_one_restarts() {
    let (mut reference, names) = arm_pipeline();
    let first = arm_samples(&names, 0..300);
    let second = arm_samples(&names, 300..600);
    let mut expected = feed(&mut reference, &first);
    expected.extend(feed(&mut reference, &second));

    let (mut pipeline, _) = arm_pipeline();
    let mut out = feed(&mut pipeline, &first);
    let n = |k: usize| names[..k].to_vec();
    for (request, needle) in [
        (
            Reset_Request {
                name: n(2),
                position: vec![0.0],
                velocity: vec![],
            },
            "2 names but 1 positions",
        ),
        (
            Reset_Request {
                name: n(1),
                position: vec![0.0, 1.0],
                velocity: vec![],
            },
            "1 names but 2 positions",
        ),
        (
            Reset_Request {
                name: n(2),
                position: vec![0.0; 2],
                velocity: vec![1.0],
            },
            "velocities",
        ),
        (
            Reset_Request {
                name: vec![],
                position: vec![1.0],
                velocity: vec![],
            },
            "0 names but 1 positions",
        ),
        (
            Reset_Request {
                name: vec![],
                position: vec![],
                velocity: vec![0.0; 7],
            },
            "velocities",
        ),
        (
            Reset_Request {
                name: vec!["nope".into()],
                position: vec![0.0],
                velocity: vec![],
            },
            "unknown joint",
        ),
        (
            Reset_Request {
                name: vec![names[3].clone(), names[3].clone()],
                position: vec![0.0; 2],
                velocity: vec![],
            },
            "twice",
        ),
        (
            Reset_Request {
                name: n(1),
                position: vec![f64::NAN],
                velocity: vec![],
            },
            "finite",
        ),
        (
            Reset_Request {
                name: n(1),
                position: vec![0.0],
                velocity: vec![f64::INFINITY],
            },
            "finite",
        ),
        (
            Reset_Request {
                name: n(7),
                position: vec![0.0; 10_000_000],
                velocity: vec![],
            },
            "7 names but 10000000 positions",
        ),
    ] {
        let reply = pipeline.reset(&request);
        assert!(!reply.success, "{needle}");
        assert!(
            reply.message.contains(needle),
            "{needle}: {}",
            reply.message
        );
    }
    assert_eq!(pipeline.counters().resets, 0);
    assert!(pipeline.pending_outputs().is_empty());
    out.extend(feed(&mut pipeline, &second));
    assert_eq!(
        without_diagnostics(&out),
        without_diagnostics(&expected),
        "refused resets changed the outputs"
    );
    // A good one (all joints, an empty velocity = zeros) restarts.
    let ok = pipeline.reset(&Reset_Request {
        name: n(7),
        position: vec![0.5; 7],
        velocity: vec![],
    });
    assert!(ok.success, "{}", ok.message);
    assert_eq!(pipeline.counters().resets, 1);
}

/// Many joints without a model: not even one stamp fits a reply; the request is refused with
/// the limit (0), never answered oversize.
#[test]
fn with_a_thousand_joints_the_limits_shrink_to_what_fits() {
    let names: Vec<String> = (0..1_000).map(|j| format!("joint_{j:04}")).collect();
    let mut pipeline = Pipeline::new(&config(&[]), None).unwrap();
    let samples: Vec<JointAccelerations> = (0..40)
        .map(|i| {
            message(
                START_STAMP_NS + i * PERIOD_NS,
                &names,
                &vec![0.1 * i as f64; names.len()],
            )
        })
        .collect();
    feed(&mut pipeline, &samples);
    let limits = pipeline.reply_limits();
    assert_eq!(limits.max_evaluate_stamps, 0, "{limits:?}");
    let reply = evaluate(&pipeline, vec![stamp(20)]);
    assert!(
        !reply.success && reply.message.contains("at most 0"),
        "{}",
        reply.message
    );
    let segments = pipeline.get_segments(&GetSegments_Request {
        joints: vec![],
        start: stamp(0),
        end: stamp(40),
    });
    assert!(!segments.success, "{} segments", segments.segments.len());
    let one_joint = pipeline.get_segments(&GetSegments_Request {
        joints: vec![names[7].clone()],
        start: stamp(0),
        end: stamp(40),
    });
    assert!(one_joint.success, "{}", one_joint.message);
    assert!(encode_cdr(&one_joint).unwrap().len() <= MAX_REPLY_BYTES);
}
