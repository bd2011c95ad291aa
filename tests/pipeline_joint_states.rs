//! The pipeline on `sensor_msgs/JointState` input (docs/design.md#the-joint-state-estimator,
//! docs/design.md#gaps-and-validation): its outputs are the position estimator's (wiring),
//! accurate on synthetic encoder data through the whole pipeline, and every bad message is a
//! named rejection that changes nothing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hodyn::config::{HodynConfig, ParameterValue};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::srv::{Evaluate_Request, GetSegments_Request};
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::pipeline::{Output, OutputKind, Pipeline};
use hodyn::spline::position::{PositionConfig, PositionEstimator, revolute_encoder_sigma};
use hodyn::synth::{EncoderOptions, Scenario};

fn config(pairs: &[(&str, ParameterValue)]) -> HodynConfig {
    let mut all = vec![("input.type", ParameterValue::String("joint_states".into()))];
    all.extend(pairs.iter().cloned());
    HodynConfig::from_parameters(all.iter().map(|(n, v)| (*n, v))).unwrap()
}

fn s(text: &str) -> ParameterValue {
    ParameterValue::String(text.into())
}

fn message(stamp_ns: i64, names: &[String], position: &[f64], velocity: &[f64]) -> JointState {
    JointState {
        header: Header {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: "base".into(),
        },
        name: names.to_vec(),
        position: position.to_vec(),
        velocity: velocity.to_vec(),
        effort: Vec::new(),
    }
}

fn encoder_messages(scenario: Scenario, options: &EncoderOptions) -> Vec<JointState> {
    let names = scenario.joint_names();
    scenario
        .joint_states(options)
        .unwrap()
        .iter()
        .map(|s| message(s.stamp_ns, &names, &s.position, &s.velocity))
        .collect()
}

/// Every output of the run except diagnostics (their counters differ by design), encoded.
fn run(pipeline: &mut Pipeline, messages: &[JointState]) -> Vec<(OutputKind, Vec<u8>)> {
    let mut out = Vec::new();
    for m in messages {
        let _ = pipeline.process_joint_state(m, None, &mut out);
    }
    pipeline.finish(&mut out);
    out.iter()
        .filter(|o| o.kind() != OutputKind::Diagnostics)
        .map(|o| {
            let mut bytes = Vec::new();
            o.encode_cdr_into(&mut bytes).unwrap();
            (o.kind(), bytes)
        })
        .collect()
}

fn derivatives(outputs: &[Output]) -> Vec<(i64, Vec<[f64; 6]>)> {
    outputs
        .iter()
        .filter_map(|o| match o {
            Output::Derivatives(d) => Some((
                d.header.stamp.as_nanos(),
                (0..d.name.len())
                    .map(|j| {
                        [
                            d.position[j],
                            d.velocity[j],
                            d.acceleration[j],
                            d.jerk[j],
                            d.snap[j],
                            d.crackle[j],
                        ]
                    })
                    .collect(),
            )),
            _ => None,
        })
        .collect()
}

/// The pipeline's derivatives at the lag are the estimator's own, bit for bit, one group per
/// sample in the end.
#[test]
fn outputs_are_the_estimators() {
    let options = EncoderOptions::default();
    let messages = encoder_messages(Scenario::FanucRotation, &options);
    let cfg = config(&[
        ("position.resolution_bits", ParameterValue::Integer(20)),
        ("position.lag", s("160 samples")),
    ]);
    let mut pipeline = Pipeline::new(&cfg, None).unwrap();
    let mut out = Vec::new();
    for m in &messages {
        pipeline.process_joint_state(m, None, &mut out).unwrap();
    }
    let streamed = derivatives(&out);
    let mut estimator_config = PositionConfig::new(1, 1_000_000f64 * 1e-9);
    estimator_config.position_sigma = vec![revolute_encoder_sigma(20)];
    estimator_config.lag_samples = 160;
    let mut estimator = PositionEstimator::new(estimator_config).unwrap();
    let mut expected = Vec::new();
    for m in &messages {
        let outcome = estimator
            .push(m.header.stamp.as_nanos(), &m.position, &[])
            .unwrap();
        if outcome.emitted > 0 {
            let (stamp, d) = estimator.lagged().unwrap();
            expected.push((stamp, d.to_vec()));
        }
    }
    // The first output is the first segment's start knot; then one per emitted segment end.
    assert_eq!(streamed.len(), expected.len() + 1);
    assert_eq!(streamed[0].0, messages[0].header.stamp.as_nanos());
    for (got, want) in streamed[1..].iter().zip(&expected) {
        assert_eq!(got.0, want.0);
        for (g, w) in got.1[0].iter().zip(&want.1[0]) {
            assert_eq!(g.to_bits(), w.to_bits(), "at {}", got.0);
        }
    }
    pipeline.finish(&mut out);
    assert_eq!(derivatives(&out).len(), messages.len());
    let counters = pipeline.counters();
    assert_eq!(counters.accepted, messages.len() as u64);
    assert_eq!(counters.lag_samples, 160);
    assert_eq!(counters.rejected_total(), 0);

    // The segment window serves the services.
    // The window keeps the newest `spline.window` (1024) segments.
    let (first, last) = (
        &messages[messages.len() - 1025],
        &messages[messages.len() - 1],
    );
    let segments = pipeline.get_segments(&GetSegments_Request {
        joints: Vec::new(),
        start: Time::from_nanos(last.header.stamp.as_nanos() - 99_999_999),
        end: last.header.stamp.clone(),
    });
    assert!(segments.success, "{}", segments.message);
    assert_eq!(segments.segments.len(), 100);
    let oldest = pipeline.get_segments(&GetSegments_Request {
        joints: vec!["j3".into()],
        start: Time::from_nanos(0),
        end: first.header.stamp.clone(),
    });
    assert_eq!(oldest.segments.len(), 1, "{}", oldest.message);
    let middle = messages[800].header.stamp.clone();
    let evaluated = pipeline.evaluate(&Evaluate_Request {
        stamps: vec![middle.clone()],
    });
    assert!(evaluated.success, "{}", evaluated.message);
    let at = derivatives(&out)
        .into_iter()
        .find(|(t, _)| *t == middle.as_nanos())
        .unwrap();
    let jerk = evaluated.derivatives[0].jerk[0];
    assert!(
        (jerk - at.1[0][3]).abs() <= 1e-9 * jerk.abs().max(1.0),
        "{jerk}"
    );
}

/// rms of the error of derivative `order` over the interior (more than 0.2 s from either end,
/// as the estimator's own accuracy test), relative to the motion's peak.
fn relative_rms(scenario: Scenario, outputs: &[(i64, Vec<[f64; 6]>)], order: usize) -> f64 {
    let start = hodyn::synth::START_STAMP_NS;
    let duration_s = scenario.duration_s();
    let mut sum = 0.0;
    let mut n = 0usize;
    for (t, d) in outputs {
        let t_s = (t - start) as f64 * 1e-9;
        if !(0.2..=duration_s - 0.2).contains(&t_s) {
            continue;
        }
        for (joint, exact) in d.iter().zip(scenario.motion(t_s)) {
            sum += (joint[order] - exact[order]).powi(2);
            n += 1;
        }
    }
    assert!(n > 1000, "{n} interior values");
    let peak = (0..=20_000)
        .flat_map(|i| scenario.motion(duration_s * i as f64 / 20_000.0))
        .map(|d| d[order].abs())
        .fold(0.0, f64::max);
    (sum / n as f64).sqrt() / peak
}

/// Through the whole pipeline, 20-bit encoders at 1 kHz, f_c 16 Hz, lag 160 ms: jerk ≤ 1.5 %,
/// snap ≤ 10 % rms of the peak, with and without ±20 % stamp jitter (the estimator's own test
/// checks the same bounds on the pure core; this checks the pipeline around it).
#[test]
fn accurate_on_encoder_data() {
    for jitter in [0.0, 0.2] {
        {
            // The septic 0 → π in 1.7 s (the bounds' motion; two-tr's joints stop inside the
            // record, a snap step no smoother follows).
            let scenario = Scenario::FanucRotation;
            let options = EncoderOptions {
                jitter,
                ..EncoderOptions::default()
            };
            let messages = encoder_messages(scenario, &options);
            let cfg = config(&[
                ("position.resolution_bits", ParameterValue::Integer(20)),
                ("position.lag", s("160 ms")),
            ]);
            let mut pipeline = Pipeline::new(&cfg, None).unwrap();
            let mut out = Vec::new();
            for m in &messages {
                pipeline.process_joint_state(m, None, &mut out).unwrap();
            }
            pipeline.finish(&mut out);
            let d = derivatives(&out);
            let (jerk, snap) = (relative_rms(scenario, &d, 3), relative_rms(scenario, &d, 4));
            println!("{scenario:?} jitter {jitter}: jerk {jerk:.4}, snap {snap:.4}");
            assert!(jerk <= 0.015, "{scenario:?} jitter {jitter}: jerk {jerk}");
            assert!(snap <= 0.10, "{scenario:?} jitter {jitter}: snap {snap}");
        }
    }
}

/// Every kind of bad JointState is a named rejection, and the outputs equal those of the
/// stream without it; untracked joints in another order change nothing either.
#[test]
fn bad_messages_are_named_rejections_that_change_nothing() {
    let options = EncoderOptions {
        rate_hz: 500.0,
        ..EncoderOptions::default()
    };
    let clean = encoder_messages(Scenario::TwoTr, &options);
    // The joints as a robot model would name them (without a model or `joints`, the first
    // message's names are tracked, fingers included).
    let joints = ParameterValue::StringArray(Scenario::TwoTr.joint_names());
    let cfg = config(&[
        ("joints", joints),
        ("position.noise", s("1e-5")),
        ("position.lag", s("0.1")),
    ]);
    let reference = run(&mut Pipeline::new(&cfg, None).unwrap(), &clean);
    // Spline-only: derivatives, joint state and a segment array per sample.
    assert!(reference.len() > 2 * clean.len(), "{}", reference.len());

    let names = clean[0].name.clone();
    let mut dirty = Vec::new();
    let mut expected: Vec<(&str, u64)> = Vec::new();
    let mut bad = |reason: &'static str, m: JointState, dirty: &mut Vec<JointState>| {
        dirty.push(m);
        match expected.iter_mut().find(|(r, _)| *r == reason) {
            Some((_, n)) => *n += 1,
            None => expected.push((reason, 1)),
        }
    };
    for (i, m) in clean.iter().enumerate() {
        // A robot's /joint_states: the tracked joints reordered among gripper fingers.
        let mut shuffled = m.clone();
        shuffled.name = vec![
            "finger_1".into(),
            names[2].clone(),
            names[0].clone(),
            "finger_2".into(),
            names[1].clone(),
        ];
        shuffled.position = vec![0.01, m.position[2], m.position[0], f64::NAN, m.position[1]];
        dirty.push(shuffled);
        let t = m.header.stamp.as_nanos();
        if i % 97 != 50 {
            continue;
        }
        let with = |f: &dyn Fn(&mut JointState)| {
            let mut copy = m.clone();
            f(&mut copy);
            copy.header.stamp = Time::from_nanos(t + 1);
            copy
        };
        match (i / 97) % 9 {
            0 => bad(
                "non_finite",
                with(&|c| c.position[1] = f64::NAN),
                &mut dirty,
            ),
            1 => bad(
                "duplicate_joint",
                with(&|c| c.name[2] = c.name[0].clone()),
                &mut dirty,
            ),
            2 => bad(
                "array_length",
                with(&|c| {
                    c.position.pop();
                }),
                &mut dirty,
            ),
            3 => bad(
                "missing_joint",
                with(&|c| {
                    c.name.remove(1);
                    c.position.remove(1);
                }),
                &mut dirty,
            ),
            4 => bad(
                "zero_stamp",
                {
                    let mut c = m.clone();
                    c.header.stamp = Time::from_nanos(0);
                    c
                },
                &mut dirty,
            ),
            5 => bad(
                "stamp_not_increasing",
                {
                    let mut c = m.clone();
                    c.header.stamp = Time::from_nanos(t - 1_000_000);
                    c
                },
                &mut dirty,
            ),
            6 => bad("stamp_not_increasing", m.clone(), &mut dirty),
            7 => bad(
                "outlier",
                with(&|c| c.position[0] = 100.0 * c.position[0] + 1.0),
                &mut dirty,
            ),
            _ => bad("missing_field", with(&|c| c.position.clear()), &mut dirty),
        }
    }
    assert!(expected.len() >= 8, "{expected:?}");
    let mut pipeline = Pipeline::new(&cfg, None).unwrap();
    let outputs = run(&mut pipeline, &dirty);
    assert_eq!(outputs.len(), reference.len());
    assert!(
        outputs == reference,
        "outputs differ from the clean stream's"
    );
    let counters = pipeline.counters();
    for (reason, n) in &expected {
        assert_eq!(counters.rejected_by(reason), *n, "{reason}");
    }
    assert_eq!(
        counters.rejected_total(),
        expected.iter().map(|(_, n)| n).sum::<u64>()
    );
    assert_eq!(counters.accepted, clean.len() as u64);
    assert_eq!(counters.ignored_joints, 2);
    // The fingers are noticed once.
    let notice = pipeline.take_notice().map(|n| n.to_string());
    assert!(
        notice
            .as_deref()
            .is_some_and(|n| n.contains("finger_1, finger_2")),
        "{notice:?}"
    );
    assert_eq!(pipeline.take_notice(), None);
}

/// How close valid data comes to the outlier gate: the largest innovation of accepted samples
/// in standard deviations of their prediction, over every synthetic motion at 16 and 20 bits,
/// 30 Hz … 1 kHz, with velocities and jitter. The sudden stop's snap steps reach ~900 σ at 20
/// bits (the model expects white jerk, not a step in snap): the gate (10⁴ σ) keeps a factor 10.
#[test]
fn valid_motions_stay_far_inside_the_outlier_gate() {
    let mut largest = 0.0f64;
    for scenario in [
        Scenario::FanucRotation,
        Scenario::FanucSuddenStop,
        Scenario::TwoTr,
    ] {
        for (bits, rate_hz, velocity_noise, jitter) in [
            (20, 1000.0, None, 0.0),
            (20, 1000.0, None, 0.2),
            (16, 1000.0, None, 0.2),
            (20, 100.0, None, 0.0),
            (16, 30.0, None, 0.0),
            (20, 1000.0, Some(1e-3), 0.2),
        ] {
            let options = EncoderOptions {
                rate_hz,
                resolution_bits: bits,
                velocity_noise,
                jitter,
            };
            let messages = encoder_messages(scenario, &options);
            let cfg = config(&[(
                "position.resolution_bits",
                ParameterValue::Integer(bits.into()),
            )]);
            let mut pipeline = Pipeline::new(&cfg, None).unwrap();
            let mut out = Vec::new();
            for m in &messages {
                pipeline.process_joint_state(m, None, &mut out).unwrap();
            }
            let c = pipeline.counters();
            assert_eq!(c.rejected_total(), 0);
            println!(
                "{scenario:?} {bits} bit {rate_hz} Hz velocity {velocity_noise:?} jitter {jitter}: {:.1} σ",
                c.max_innovation_sigmas
            );
            largest = largest.max(c.max_innovation_sigmas);
        }
    }
    println!("largest: {largest:.1} σ");
    assert!(largest > 0.5, "the gate saw no innovations: {largest}");
    assert!(largest < 1000.0, "{largest} σ");
}

/// Velocities only (an empty `position` array): the estimator measures velocities, the
/// position is their integral; and zero stamps with `input.stamp_fallback` take the receive
/// time, said once.
#[test]
fn velocity_only_and_the_stamp_fallback() {
    let options = EncoderOptions {
        velocity_noise: Some(1e-3),
        ..EncoderOptions::default()
    };
    let mut messages = encoder_messages(Scenario::FanucRotation, &options);
    for m in &mut messages {
        m.position.clear();
    }
    let mut pipeline = Pipeline::new(&config(&[]), None).unwrap();
    let mut out = Vec::new();
    for m in &messages {
        pipeline.process_joint_state(m, None, &mut out).unwrap();
    }
    pipeline.finish(&mut out);
    let d = derivatives(&out);
    assert_eq!(d.len(), messages.len());
    // The velocity follows the motion's (σ 1e-3 rad/s noise, peak ~3.5 rad/s).
    let start = hodyn::synth::START_STAMP_NS;
    for (t, x) in d.iter().filter(|(t, _)| (t - start) % 100_000_000 == 0) {
        let truth = Scenario::FanucRotation.motion((t - start) as f64 * 1e-9);
        assert!((x[0][1] - truth[0][1]).abs() < 0.01, "at {t}: {:?}", x[0]);
    }

    let fallback = config(&[("input.stamp_fallback", ParameterValue::Bool(true))]);
    let mut pipeline = Pipeline::new(&fallback, None).unwrap();
    let mut out = Vec::new();
    let clean = encoder_messages(Scenario::FanucRotation, &EncoderOptions::default());
    for m in &clean[..100] {
        let mut unstamped = m.clone();
        unstamped.header.stamp = Time::from_nanos(0);
        let received = m.header.stamp.as_nanos() as u64;
        pipeline
            .process_joint_state(&unstamped, Some(received), &mut out)
            .unwrap();
    }
    assert_eq!(pipeline.counters().stamp_fallbacks, 100);
    let notice = pipeline.take_notice().map(|n| n.to_string()).unwrap();
    assert!(notice.contains("input.stamp_fallback"), "{notice}");
    assert_eq!(pipeline.take_notice(), None);
    // Without a receive time a zero stamp is still refused.
    let mut unstamped = clean[100].clone();
    unstamped.header.stamp = Time::from_nanos(0);
    let refused = pipeline.process_joint_state(&unstamped, None, &mut out);
    assert_eq!(refused.map_err(|r| r.reason()), Err("zero_stamp"));

    // A pipeline configured for accelerations refuses a JointState by name.
    let mut accelerations = Pipeline::new(&HodynConfig::default(), None).unwrap();
    let refused = accelerations.process_joint_state(&clean[0], None, &mut out);
    assert_eq!(refused.map_err(|r| r.reason()), Err("wrong_input_type"));
}

/// `position.noise: auto` on 20-bit encoder data of seven joints (two sines each, as
/// benches/write_input_bag.py writes them), one of which is almost at rest during the samples σ
/// is estimated from: every sample is accepted, and no joint's σ comes out below the encoder's
/// rounding noise Δ/√12 (the difference estimate alone gave 2.5e-18 for that joint, and then
/// rejected a third of all samples as outliers).
#[test]
fn automatic_noise_on_a_joint_at_rest_is_the_encoder_rounding() {
    let names: Vec<String> = (1..=7).map(|j| format!("j{j}")).collect();
    let step = 2.0 * std::f64::consts::PI / f64::from(1u32 << 20);
    let messages: Vec<JointState> = (0..5000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let position: Vec<f64> = (0..7)
                .map(|j| {
                    let w1 = 2.0 * std::f64::consts::PI * (0.3 + 0.1 * j as f64);
                    let w2 = 2.0 * std::f64::consts::PI * (1.1 + 0.2 * j as f64);
                    let q = 0.4 * (w1 * t).sin() + 0.05 * (w2 * t + j as f64).sin();
                    (q / step).round() * step
                })
                .collect();
            message(1_000_000_000 + k * 1_000_000, &names, &position, &[])
        })
        .collect();
    let cfg = config(&[("position.noise", s("auto"))]);
    let mut pipeline = Pipeline::new(&cfg, None).unwrap();
    let mut out = Vec::new();
    for m in &messages {
        pipeline.process_joint_state(m, None, &mut out).unwrap();
        out.clear();
    }
    let c = pipeline.counters();
    assert_eq!(c.rejected_total(), 0);
    let rounding = revolute_encoder_sigma(20);
    for (j, sigma) in c.position_sigma.iter().enumerate() {
        assert!(
            *sigma >= rounding * (1.0 - 1e-9) && *sigma < 3.0 * rounding,
            "j{}: σ {sigma:e} vs Δ/√12 {rounding:e}",
            j + 1
        );
    }
}
