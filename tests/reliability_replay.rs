//! The bad-input catalogue (docs/reliability.md) through `hodyn replay`: every kind of bad sample,
//! inside an MCAP, between the valid samples of a clean stream (the 2TR motion with a real gap
//! restart). Expected: each bad one rejected and counted by reason (closing summary and the
//! `/diagnostics` written to OUT), the valid outputs identical to the clean stream's
//! (`--expect`, tolerance 0: bit for bit), no panic, a bounded log, bounded memory.
//!
//! The live-node half of the catalogue is `tests/interop/test_reliability_dds.py`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod cli_support;

mod pipeline_support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use hodyn::bag::{BagReader, BagWriter, QosProfile};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};
use hodyn::msgs::{RosMessage, encode_cdr};
use hodyn::pipeline::{Output, Pipeline, Rejection};
use hodyn::synth::{START_STAMP_NS, Scenario};
use pipeline_support::{config, message, model};

const TOPIC: &str = "/joint_accelerations";
const CONFIG: &str = "launch-configs/two_tr.params.yaml";
/// The clean stream's real gap: samples from this index on are shifted by GAP_SHIFT_NS
/// (2.02 s between samples 59 and 60 > input.max_gap 0.5 s).
const GAP_AT: usize = 60;
const GAP_SHIFT_NS: i64 = 2_000_000_000;

fn tmp(name: &str) -> PathBuf {
    cli_support::tmp("reliability-replay", name)
}

/// The clean stream: the 2TR motion (101 samples, 50 Hz) with a real 2 s gap.
fn clean_stream() -> Vec<JointAccelerations> {
    let synthesis = Scenario::TwoTr.generate();
    synthesis
        .samples
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let shift = if i >= GAP_AT { GAP_SHIFT_NS } else { 0 };
            message(s.stamp_ns + shift, &synthesis.joint_names, &s.acceleration)
        })
        .collect()
}

/// One bad input: a message or raw bytes, and the reason it must be counted under.
#[derive(Clone)]
enum Bad {
    Message(JointAccelerations),
    Raw(Vec<u8>),
}

/// Every catalogue case built around valid sample `good` (previous valid stamp `previous_ns`),
/// with the expected reason. `outliers`: include the far-future stamps (at most one of them
/// may sit between two valid samples: two identical jumps in a row confirm each other).
fn catalogue(
    good: &JointAccelerations,
    previous_ns: i64,
    outliers: bool,
) -> Vec<(Bad, &'static str)> {
    let m = |f: &dyn Fn(&mut JointAccelerations)| {
        let mut bad = good.clone();
        f(&mut bad);
        Bad::Message(bad)
    };
    let mut cases = vec![
        (m(&|b| b.acceleration[0] = f64::NAN), "non_finite"),
        (m(&|b| b.acceleration[1] = f64::INFINITY), "non_finite"),
        (m(&|b| b.acceleration[2] = f64::NEG_INFINITY), "non_finite"),
        // Finite but absurd: the fuzzing finding (their derivatives overflowed to ±inf).
        (m(&|b| b.acceleration[0] = f64::MAX), "out_of_range"),
        (m(&|b| b.acceleration[1] = -1e300), "out_of_range"),
        (m(&|b| b.acceleration[2] = 2e6), "out_of_range"),
        (
            m(&|b| {
                b.acceleration.pop();
            }),
            "length_mismatch",
        ),
        (m(&|b| b.acceleration.push(1.0)), "length_mismatch"),
        (m(&|b| b.name.clear()), "length_mismatch"),
        (
            m(&|b| {
                b.name.clear();
                b.acceleration.clear();
            }),
            "empty",
        ),
        (
            m(&|b| b.name[1] = "elbow_of_another_robot".into()),
            "unknown_joint",
        ),
        (
            m(&|b| {
                b.name.push("extra".into());
                b.acceleration.push(0.0);
            }),
            "unknown_joint",
        ),
        (
            m(&|b| {
                b.name.remove(1);
                b.acceleration.remove(1);
            }),
            "missing_joint",
        ),
        (m(&|b| b.name[2] = b.name[0].clone()), "duplicate_joint"),
        (
            m(&|b| b.header.stamp = Time::from_nanos(previous_ns - 5_000_000)),
            "stamp_not_increasing",
        ),
        (
            m(&|b| {
                b.header.stamp = Time::from_nanos(previous_ns);
                b.acceleration[0] += 1.0;
            }),
            "stamp_not_increasing",
        ),
        (
            m(&|b| {
                b.header.stamp = Time {
                    sec: 5,
                    nanosec: 1_000_000_000,
                }
            }),
            "invalid_stamp",
        ),
    ];
    let good_cdr = encode_cdr(good).unwrap();
    let mut wrong_encapsulation = good_cdr.clone();
    wrong_encapsulation[1] = 0x07;
    let mut huge_length = good_cdr.clone();
    // The header's frame_id length (after encapsulation 4 + stamp 8): claim 2^31 bytes.
    huge_length[12..16].copy_from_slice(&0x8000_0000u32.to_le_bytes());
    for raw in [
        good_cdr[..good_cdr.len() / 2].to_vec(),
        good_cdr[..3].to_vec(),
        Vec::new(),
        wrong_encapsulation,
        huge_length,
        (0..200u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect(),
    ] {
        cases.push((Bad::Raw(raw), "malformed_cdr"));
    }
    if outliers {
        // Far in the future (1 h ahead; the largest ROS stamp, 2038): held, then the next valid
        // sample continues the old stream → stamp_outlier. Last, so nothing bad follows it.
        let far = if previous_ns % 2 == 0 {
            Time::from_nanos(previous_ns + 3_600_000_000_000)
        } else {
            Time {
                sec: i32::MAX,
                nanosec: 999_999_999,
            }
        };
        cases.push((m(&|b| b.header.stamp = far.clone()), "stamp_outlier"));
    }
    cases
}

/// Where the catalogue goes: before these valid samples (away from the gap at 59/60/61).
const CATALOGUE_BEFORE: [usize; 6] = [1, 20, 40, 58, 70, 95];
/// And a flood of bad samples (no outliers) before this one, to check that the log stays short.
const FLOOD_BEFORE: usize = 30;
const FLOOD_ROUNDS: usize = 120;

struct Dirty {
    inputs: Vec<(Bad, u64)>,
    /// Expected reason of every bad input, with its log time.
    expected: Vec<(&'static str, u64)>,
}

/// The clean stream with the catalogue inserted, the valid samples at their own log times
/// (= stamps); `reorder`: every third valid sample with its joints in another order (valid).
fn dirty_stream(clean: &[JointAccelerations]) -> Dirty {
    let mut inputs = Vec::new();
    let mut expected = Vec::new();
    for (i, good) in clean.iter().enumerate() {
        let stamp = good.header.stamp.as_nanos();
        let previous = if i > 0 {
            clean[i - 1].header.stamp.as_nanos()
        } else {
            stamp - 20_000_000
        };
        let mut bad = Vec::new();
        if CATALOGUE_BEFORE.contains(&i) {
            bad.extend(catalogue(good, previous, true));
        }
        if i == FLOOD_BEFORE {
            for _ in 0..FLOOD_ROUNDS {
                bad.extend(catalogue(good, previous, false));
            }
        }
        // Log times strictly between the previous valid sample and this one, in order.
        let n = bad.len() as u64;
        for (k, (input, reason)) in bad.into_iter().enumerate() {
            let log_time = stamp as u64 - (n - k as u64);
            inputs.push((input, log_time));
            expected.push((reason, log_time));
        }
        let mut valid = good.clone();
        if i % 3 == 2 {
            // Same samples, joints in another order: must give the same outputs.
            valid.name.reverse();
            valid.acceleration.reverse();
        }
        inputs.push((Bad::Message(valid), stamp as u64));
    }
    Dirty { inputs, expected }
}

fn write_bag(path: &Path, inputs: &[(Bad, u64)]) {
    let mut writer = BagWriter::create(path).unwrap();
    writer
        .add_topic::<JointAccelerations>(TOPIC, &QosProfile::SENSOR_DATA)
        .unwrap();
    for (input, log_time) in inputs {
        match input {
            Bad::Message(m) => writer.write(TOPIC, m, *log_time).unwrap(),
            Bad::Raw(bytes) => writer.write_cdr(TOPIC, bytes, *log_time).unwrap(),
        }
    }
    writer.finish().unwrap();
}

/// `hodyn replay` run from the repository root; peak RSS (VmHWM, kB) sampled from /proc.
struct Replayed {
    status: std::process::ExitStatus,
    stderr: String,
    peak_rss_kb: u64,
    seconds: f64,
}

fn replay(args: &[&str]) -> Replayed {
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .arg("replay")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status_path = format!("/proc/{}/status", child.id());
    let mut peak_rss_kb = 0;
    let status = loop {
        // VmHWM is the peak so far: the last read before exit is (nearly) the run's peak.
        if let Ok(text) = std::fs::read_to_string(&status_path) {
            for line in text.lines() {
                if let Some(v) = line.strip_prefix("VmHWM:") {
                    let kb = v.trim().trim_end_matches("kB").trim().parse().unwrap_or(0);
                    peak_rss_kb = peak_rss_kb.max(kb);
                }
            }
        }
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut stderr = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    Replayed {
        status,
        stderr,
        peak_rss_kb,
        seconds: started.elapsed().as_secs_f64(),
    }
}

/// `hodyn replay IN --config two_tr.params.yaml --out OUT EXTRA…`.
fn replay_two_tr(input: &Path, out: &Path, extra: &[&str]) -> Replayed {
    let mut args = vec![
        input.to_str().unwrap(),
        "--config",
        CONFIG,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    replay(&args)
}

/// The closing summary's counts: "N samples in, A accepted, R rejected (reason n, …), G gap
/// restarts".
struct Summary {
    samples_in: u64,
    accepted: u64,
    rejected: BTreeMap<String, u64>,
    gap_restarts: u64,
}

fn summary(stderr: &str) -> Summary {
    let line = stderr
        .lines()
        .find(|l| l.contains(" samples in, "))
        .unwrap_or_else(|| panic!("no summary line in:\n{stderr}"));
    let number = |before: &str| -> u64 {
        let end = line
            .find(before)
            .unwrap_or_else(|| panic!("`{before}` in {line}"));
        line[..end]
            .rsplit(|c: char| !c.is_ascii_digit())
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let mut rejected = BTreeMap::new();
    if let Some(start) = line.find(" rejected (") {
        let rest = &line[start + " rejected (".len()..];
        for item in rest[..rest.find(')').unwrap()].split(", ") {
            let (reason, n) = item.rsplit_once(' ').unwrap();
            rejected.insert(reason.to_owned(), n.parse().unwrap());
        }
    }
    Summary {
        samples_in: number(" samples in"),
        accepted: number(" accepted"),
        rejected,
        gap_restarts: number(" gap restarts"),
    }
}

fn messages_on<T: RosMessage>(path: &Path, topic: &str) -> Vec<(u64, T)> {
    BagReader::open(path)
        .unwrap()
        .messages()
        .map(|m| m.unwrap())
        .filter(|m| m.topic() == topic)
        .map(|m| (m.log_time_ns, m.decode::<T>().unwrap()))
        .collect()
}

fn diagnostic_value(d: &DiagnosticArray, key: &str) -> u64 {
    d.status[0]
        .values
        .iter()
        .find(|v| v.key == key)
        .unwrap_or_else(|| panic!("no `{key}` in the diagnostics"))
        .value
        .parse()
        .unwrap()
}

fn derivatives_finite(d: &JointHigherDerivatives) -> bool {
    [
        &d.position,
        &d.velocity,
        &d.acceleration,
        &d.jerk,
        &d.snap,
        &d.crackle,
    ]
    .iter()
    .all(|v| v.iter().all(|x| x.is_finite()))
}

#[test]
fn every_bad_input_in_a_bag_is_counted_and_the_valid_outputs_equal_the_clean_stream() {
    let clean = clean_stream();
    let dirty = dirty_stream(&clean);
    let (clean_bag, dirty_bag) = (tmp("clean.mcap"), tmp("dirty.mcap"));
    let clean_inputs: Vec<(Bad, u64)> = clean
        .iter()
        .map(|m| (Bad::Message(m.clone()), m.header.stamp.as_nanos() as u64))
        .collect();
    write_bag(&clean_bag, &clean_inputs);
    write_bag(&dirty_bag, &dirty.inputs);
    let (clean_out, dirty_out) = (tmp("clean.out.mcap"), tmp("dirty.out.mcap"));

    let done = replay_two_tr(&clean_bag, &clean_out, &[]);
    assert!(done.status.success(), "{}", done.stderr);
    let clean_summary = summary(&done.stderr);
    assert_eq!(clean_summary.accepted, clean.len() as u64);
    assert!(clean_summary.rejected.is_empty(), "{}", done.stderr);
    assert_eq!(clean_summary.gap_restarts, 1);

    // The dirty bag: outputs bit for bit those of the clean one (every output topic, in order,
    // with their log times), exit 0 (no panic).
    let done = replay_two_tr(
        &dirty_bag,
        &dirty_out,
        &["--expect", clean_out.to_str().unwrap()],
    );
    assert_eq!(done.status.code(), Some(0), "{}", done.stderr);
    assert!(done.stderr.contains("matches"), "{}", done.stderr);
    eprintln!("dirty replay's stderr:\n{}", done.stderr);
    let s = summary(&done.stderr);
    assert_eq!(s.samples_in, dirty.inputs.len() as u64);
    assert_eq!(s.accepted, clean.len() as u64);
    assert_eq!(s.gap_restarts, 1, "the real gap, and only it");
    let mut want: BTreeMap<String, u64> = BTreeMap::new();
    for (reason, _) in &dirty.expected {
        *want.entry((*reason).to_owned()).or_default() += 1;
    }
    assert_eq!(s.rejected, want, "{}", done.stderr);
    // Every reason of the catalogue appears (the table in README lists them). The JointState
    // reasons cannot arise from JointAccelerations input: tests/pipeline_joint_states.rs
    // exercises them (wrong_input_type: a core fed the other type, not reachable by replay).
    let joint_state_only = [
        "wrong_input_type",
        "array_length",
        "missing_field",
        "zero_stamp",
        "outlier",
    ];
    for reason in Rejection::REASONS {
        if reason != "fit_error" && !joint_state_only.contains(&reason) {
            assert!(want.contains_key(reason), "{reason} not exercised");
        }
    }
    // The log: a handful of lines for 2 900 bad inputs (the summary, the match), not one a sample.
    assert!(dirty.expected.len() > 2_500);
    assert!(done.stderr.lines().count() <= 4, "{}", done.stderr);

    // /diagnostics in OUT: each report counts, by reason, exactly the bad inputs logged before it.
    let diagnostics = messages_on::<DiagnosticArray>(&dirty_out, "/diagnostics");
    assert!(diagnostics.len() >= 3, "{}", diagnostics.len());
    for (log_time, d) in &diagnostics {
        for reason in Rejection::REASONS {
            let before = dirty
                .expected
                .iter()
                .filter(|(r, t)| *r == reason && t < log_time)
                .count() as u64;
            // A held far-future stamp is counted when the next valid sample resolves it: at
            // that sample's log time, so "before" holds for it too.
            assert_eq!(
                diagnostic_value(d, &format!("rejected.{reason}")),
                before,
                "{reason} at {log_time}"
            );
        }
    }
    let last = &diagnostics.last().unwrap().1;
    assert_eq!(
        diagnostic_value(last, "gap_restarts"),
        1,
        "the restart is said in /diagnostics"
    );

    // The gap restart carried q and q' of the old fit's last knot into the new fit.
    let derivatives =
        messages_on::<JointHigherDerivatives>(&dirty_out, "/joint_higher_derivatives");
    assert_eq!(derivatives.len(), clean.len());
    let (before, after) = (&derivatives[GAP_AT - 1].1, &derivatives[GAP_AT].1);
    assert_eq!(after.header.stamp, clean[GAP_AT].header.stamp);
    assert_eq!(after.position, before.position);
    assert_eq!(after.velocity, before.velocity);
    assert!(
        before.velocity.iter().any(|v| v.abs() > 0.1),
        "mid-motion: {:?}",
        before.velocity
    );
    // Everything published is finite.
    for (_, d) in &derivatives {
        assert!(derivatives_finite(d), "{d:?}");
    }
    eprintln!(
        "catalogue replay: {} inputs ({} bad) in {:.2} s, peak RSS {} kB",
        dirty.inputs.len(),
        dirty.expected.len(),
        done.seconds,
        done.peak_rss_kb
    );
}

/// 100 000 valid samples within one second of stamps (10 µs apart), against 10 000: the replay
/// keeps every one and its memory does not grow with the count.
#[test]
fn a_burst_of_100k_samples_in_one_second_replays_in_bounded_memory() {
    let names = Scenario::TwoTr.joint_names();
    let burst = |count: usize, path: &Path| {
        let mut writer = BagWriter::create(path).unwrap();
        writer
            .add_topic::<JointAccelerations>(TOPIC, &QosProfile::SENSOR_DATA)
            .unwrap();
        let spacing_ns = 1_000_000_000 / count as i64;
        for i in 0..count as i64 {
            let stamp = START_STAMP_NS + i * spacing_ns;
            let t_s = i as f64 / count as f64;
            let a: Vec<f64> = Scenario::TwoTr.motion(t_s).iter().map(|d| d[2]).collect();
            writer
                .write(TOPIC, &message(stamp, &names, &a), stamp as u64)
                .unwrap();
        }
        writer.finish().unwrap();
    };
    let mut peaks = Vec::new();
    for count in [10_000, 100_000] {
        let (input, out) = (
            tmp(&format!("burst{count}.mcap")),
            tmp(&format!("burst{count}.out.mcap")),
        );
        burst(count, &input);
        let done = replay_two_tr(&input, &out, &[]);
        assert!(done.status.success(), "{}", done.stderr);
        let s = summary(&done.stderr);
        assert_eq!(
            (s.samples_in, s.accepted),
            (count as u64, count as u64),
            "{}",
            done.stderr
        );
        assert!(
            s.rejected.is_empty() && s.gap_restarts == 0,
            "{}",
            done.stderr
        );
        eprintln!(
            "burst replay: {count} samples in {:.2} s, peak RSS {} kB",
            done.seconds, done.peak_rss_kb
        );
        peaks.push(done.peak_rss_kb);
        let _ = std::fs::remove_file(&input);
        let _ = std::fs::remove_file(&out);
    }
    // Bounded: if anything were kept per sample, the 90 000 extra samples (each ≥ 1.3 KB of
    // output) would add ≥ 117 MB. 16 MB covers allocator and MCAP chunk-buffer noise.
    assert!(
        peaks[1] <= peaks[0] + 16_384,
        "peak RSS {} kB for 100k vs {} kB for 10k",
        peaks[1],
        peaks[0]
    );
}

/// Samples at the acceleration bound, with the most hostile spacing the stamps allow (1 ns next
/// to 0.49 s, just under max_gap) and alternating signs: every output stays finite and every
/// sample gets its full output group (energies and torques too: none silently dropped).
#[test]
fn accelerations_at_the_bound_with_hostile_spacing_give_finite_outputs() {
    let cfg = config(&[]);
    let limit = cfg.input_max_abs_acceleration;
    assert_eq!(limit, 1e6, "the documented default");
    let names = Scenario::TwoTr.joint_names();
    let mut pipeline = Pipeline::new(&cfg, Some(model("robots/two_tr.urdf"))).unwrap();
    let mut out = Vec::new();
    let mut stamp = START_STAMP_NS;
    let count = 400;
    for i in 0..count {
        stamp += match i % 4 {
            0 => 1,
            1 => 490_000_000,
            2 => 1,
            _ => 7_000,
        };
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let a = [sign * limit, -sign * limit, sign * limit * 0.5];
        pipeline
            .process(&message(stamp, &names, &a), &mut out)
            .unwrap();
    }
    // Just beyond the bound: rejected, counted.
    let over = message(stamp + 1_000, &names, &[limit * 1.000_001, 0.0, 0.0]);
    assert_eq!(
        pipeline.process(&over, &mut out).map_err(|r| r.reason()),
        Err("out_of_range")
    );
    pipeline.finish(&mut out);
    let c = pipeline.counters();
    assert_eq!(
        (c.accepted, c.rejected_total(), c.gap_restarts),
        (count, 1, 0)
    );
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let mut groups = [0usize; 4];
    for o in &out {
        match o {
            Output::Derivatives(d) => {
                groups[0] += 1;
                assert!(derivatives_finite(d), "{d:?}");
            }
            Output::Energies(e) => {
                groups[1] += 1;
                assert!(
                    finite(&[e.kinetic, e.first_order, e.second_order, e.third_order]),
                    "{e:?}"
                );
            }
            Output::Torques(t) => {
                groups[2] += 1;
                assert!(
                    finite(&t.effort)
                        && finite(&t.effort_first_derivative)
                        && finite(&t.effort_second_derivative)
                );
            }
            Output::JointState(j) => {
                groups[3] += 1;
                assert!(finite(&j.position) && finite(&j.velocity) && finite(&j.effort));
            }
            Output::Segments(s) => {
                for seg in &s.segments {
                    assert!(finite(&seg.coefficients), "{seg:?}");
                }
            }
            Output::Diagnostics(_) => {}
        }
    }
    assert_eq!(
        groups, [count as usize; 4],
        "one full output group per sample"
    );
}

/// With the bound raised out of the way (input.max_abs_acceleration 1e308), absurd samples
/// (±1e300) overflow the fit: nothing non-finite is published anyway, and what is held back is
/// counted (`non_finite_outputs`, in /diagnostics too); `~/evaluate` refuses those stamps.
#[test]
fn non_finite_results_are_never_published_and_are_counted() {
    use hodyn::config::ParameterValue;
    use hodyn::msgs::hodyn_msgs::srv::Evaluate_Request;
    let cfg = config(&[("input.max_abs_acceleration", ParameterValue::Double(1e308))]);
    let names = Scenario::TwoTr.joint_names();
    let mut pipeline = Pipeline::new(&cfg, Some(model("robots/two_tr.urdf"))).unwrap();
    let mut out = Vec::new();
    let count = 60;
    for i in 0..count {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let stamp = START_STAMP_NS + i * 1_000;
        pipeline
            .process(&message(stamp, &names, &[sign * 1e300, 0.0, 1.0]), &mut out)
            .unwrap();
    }
    let probe = Evaluate_Request {
        stamps: vec![Time::from_nanos(START_STAMP_NS + 30 * 1_000)],
    };
    let reply = pipeline.evaluate(&probe);
    assert!(!reply.success, "{reply:?}");
    assert!(
        reply.message.contains("not finite") || reply.message.contains("dynamics"),
        "{}",
        reply.message
    );
    pipeline.finish(&mut out);
    let held_back = pipeline.counters().non_finite_outputs;
    assert!(held_back > 0, "the overflow happened and was counted");
    let status = pipeline.diagnostic_status();
    assert!(
        status
            .values
            .iter()
            .any(|v| v.key == "non_finite_outputs" && v.value == held_back.to_string())
    );
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    for o in &out {
        match o {
            Output::Derivatives(d) => assert!(derivatives_finite(d), "{d:?}"),
            Output::Energies(e) => assert!(finite(&[
                e.kinetic,
                e.first_order,
                e.second_order,
                e.third_order
            ])),
            Output::Torques(t) => assert!(
                finite(&t.effort)
                    && finite(&t.effort_first_derivative)
                    && finite(&t.effort_second_derivative)
            ),
            Output::JointState(j) => {
                assert!(finite(&j.position) && finite(&j.velocity) && finite(&j.effort))
            }
            _ => {}
        }
    }
    // Accounted for: each accepted sample's group was published in full, in part (no
    // dynamics) or not at all — and each partial or missing one counted.
    let groups = out
        .iter()
        .filter(|o| matches!(o, Output::JointState(_)))
        .count() as u64;
    let full = out
        .iter()
        .filter(|o| matches!(o, Output::Torques(_)))
        .count() as u64;
    let missing = count as u64 - groups;
    assert_eq!(
        missing + (groups - full),
        held_back,
        "{groups} groups, {full} full"
    );
}
