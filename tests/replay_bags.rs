//! The sample bags: each input is what `hodyn synth` writes today, each replays to its expected
//! output (`--expect`, identical), replays are byte-identical, `--expect` reports differences,
//! and the expected outputs agree with the synthetic truth (the spline error bounds of docs/design.md#the-leading-edge,
//! the 2TR closed forms of docs/design.md#torques-and-their-derivatives).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod cli_support;

use cli_support::hodyn;
use std::path::{Path, PathBuf};

use hodyn::bag::BagReader;
use hodyn::msgs::hodyn_msgs::msg::{HigherOrderTorques, JointHigherDerivatives};
use hodyn::synth::{Derivatives, Scenario};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// (name, params file, `hodyn synth` arguments) from bags/manifest.txt; the arguments default
/// to the name as the scenario.
fn manifest() -> Vec<(String, String, Vec<String>)> {
    let text = std::fs::read_to_string(repo().join("bags/manifest.txt")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut parts = l.split_whitespace();
            let name = parts.next().unwrap().to_owned();
            let params = parts.next().unwrap().to_owned();
            let mut synth: Vec<String> = parts.map(str::to_owned).collect();
            if synth.is_empty() {
                synth.push(name.clone());
            }
            (name, params, synth)
        })
        .collect()
}

fn tmp(name: &str) -> PathBuf {
    cli_support::tmp("replay-bags", name)
}

fn replay(input: &str, config: &str, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "replay",
        input,
        "--config",
        config,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    hodyn(&args)
}

#[test]
fn bags_are_current_and_replay_to_their_expected_outputs() {
    let entries = manifest();
    assert_eq!(entries.len(), 6);
    let mut total_bytes = 0;
    for (scenario, config, synth) in &entries {
        let input = format!("bags/{scenario}.mcap");
        let expected = format!("bags/{scenario}.expected.mcap");
        // The committed input is what synth writes now.
        let fresh = tmp(&format!("{scenario}.mcap"));
        let mut args = vec!["synth"];
        args.extend(synth.iter().map(String::as_str));
        args.extend(["--out", fresh.to_str().unwrap()]);
        let done = hodyn(&args);
        assert!(
            done.status.success(),
            "{}",
            String::from_utf8_lossy(&done.stderr)
        );
        assert_eq!(
            std::fs::read(&fresh).unwrap(),
            std::fs::read(repo().join(&input)).unwrap(),
            "{input} is stale: run bags/regenerate.sh"
        );
        let out = tmp(&format!("{scenario}.out.mcap"));
        let done = replay(&input, config, &out, &["--expect", &expected]);
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(0), "{scenario}: {stderr}");
        assert!(stderr.contains("matches"), "{stderr}");
        // The expected file is itself a replay: byte-identical.
        assert_eq!(
            std::fs::read(&out).unwrap(),
            std::fs::read(repo().join(&expected)).unwrap(),
            "{scenario}: replay is not byte-identical to the committed expected output"
        );
        // Twice → byte-identical.
        let again = tmp(&format!("{scenario}.again.mcap"));
        assert!(replay(&input, config, &again, &[]).status.success());
        assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
        total_bytes += std::fs::metadata(repo().join(&input)).unwrap().len()
            + std::fs::metadata(repo().join(&expected)).unwrap().len();
    }
    assert!(
        total_bytes <= 2 * 1024 * 1024,
        "bags/ holds {total_bytes} bytes"
    );
}

#[test]
fn expect_reports_differences_and_honours_the_tolerance() {
    // Gravity 9.8100001 instead of 9.81 changes the torques by ~1e-8 relative, nothing else.
    let config = tmp("tight.params.yaml");
    std::fs::write(
        &config,
        "/**:\n  ros__parameters:\n    robot_description_file: robots/fanuc_arm.urdf\n    gravity: [0.0, 0.0, -9.8100001]\n",
    )
    .unwrap();
    let out = tmp("tight.mcap");
    let expected = "bags/fanuc-rotation.expected.mcap";
    let exact = replay(
        "bags/fanuc-rotation.mcap",
        config.to_str().unwrap(),
        &out,
        &["--expect", expected],
    );
    let stderr = String::from_utf8_lossy(&exact.stderr);
    assert_eq!(exact.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("differs from"), "{stderr}");
    // A readable first difference: topic[index], log time, field, values.
    assert!(
        stderr.lines().any(|l| l.contains("/")
            && l.contains("[")
            && l.contains("log time")
            && l.contains("vs expected")),
        "{stderr}"
    );
    let loose = replay(
        "bags/fanuc-rotation.mcap",
        config.to_str().unwrap(),
        &out,
        &["--expect", expected, "--tol", "1e-6"],
    );
    assert_eq!(
        loose.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&loose.stderr)
    );
    // Another lag: different stamps and message counts are reported, never a crash.
    std::fs::write(
        &config,
        "/**:\n  ros__parameters:\n    spline:\n      lag_samples: 3\n",
    )
    .unwrap();
    let other = replay(
        "bags/two-tr.mcap",
        config.to_str().unwrap(),
        &out,
        &["--expect", "bags/two-tr.expected.mcap"],
    );
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert_eq!(other.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("spline-only"), "said once: {stderr}");
    assert!(
        stderr.contains("/higher_order_torques: 0 messages, expected 101"),
        "{stderr}"
    );
}

#[test]
fn replay_errors_exit_2_with_one_line() {
    let out = tmp("err.mcap");
    for args in [
        vec![
            "replay",
            "bags/no-such.mcap",
            "--out",
            out.to_str().unwrap(),
        ],
        vec![
            "replay",
            "bags/manifest.txt",
            "--out",
            out.to_str().unwrap(),
        ],
        vec!["replay", "bags/two-tr.mcap", "--out", "bags/two-tr.mcap"],
        vec![
            "replay",
            "bags/two-tr.mcap",
            "--out",
            out.to_str().unwrap(),
            "--config",
            "bags/manifest.txt",
        ],
    ] {
        let done = hodyn(&args);
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
    }
}

fn read_topic<T: hodyn::msgs::RosMessage>(path: &str, topic: &str) -> Vec<T> {
    let reader = BagReader::open(&repo().join(path)).unwrap();
    reader
        .messages()
        .map(|m| m.unwrap())
        .filter(|m| m.topic() == topic)
        .map(|m| m.decode::<T>().unwrap())
        .collect()
}

fn truth_at(scenario: Scenario, stamp_ns: i64) -> Vec<Derivatives> {
    scenario.generate().truth(stamp_ns)
}

#[test]
fn fanuc_rotation_derivatives_meet_the_spline_error_bounds() {
    let derivatives: Vec<JointHigherDerivatives> = read_topic(
        "bags/fanuc-rotation.expected.mcap",
        "/joint_higher_derivatives",
    );
    assert_eq!(derivatives.len(), 52);
    let stamps: Vec<i64> = derivatives
        .iter()
        .map(|d| d.header.stamp.as_nanos())
        .collect();
    // The exact law at each stamp, clamped to [0, T]: the last stamp, 1.7 s, is 1.7000000000000002
    // after the float conversion, where the scenario's law already reads "at rest" (snap 0).
    let law = |t: f64| hodyn::synth::rest_to_rest(std::f64::consts::PI, 1.7, t.clamp(0.0, 1.7));
    let truth: Vec<Derivatives> = stamps
        .iter()
        .map(|&s| law((s - hodyn::synth::START_STAMP_NS) as f64 * 1e-9))
        .collect();
    let peak = |k: usize| {
        (0..=1000)
            .map(|i| {
                hodyn::synth::rest_to_rest(std::f64::consts::PI, 1.7, 1.7 * i as f64 / 1000.0)[k]
                    .abs()
            })
            .fold(0.0, f64::max)
    };
    let (jerk_peak, snap_peak) = (peak(3), peak(4));
    let mut jerk_interior = 0.0f64;
    let mut snap_all = 0.0f64;
    for (i, d) in derivatives.iter().enumerate() {
        let t = (stamps[i] - hodyn::synth::START_STAMP_NS) as f64 * 1e-9;
        // At the knots q'' is the sample itself.
        // (The truth is taken at the ns-rounded stamp: up to 0.5 ns · |jerk| off the sample.)
        assert!(
            (d.acceleration[0] - truth[i][2]).abs() <= 1e-12 * peak(2) + 0.5e-9 * jerk_peak,
            "knot {i}"
        );
        if (0.2..=1.5).contains(&t) {
            jerk_interior = jerk_interior.max((d.jerk[0] - truth[i][3]).abs());
        }
        let snap_error = (d.snap[0] - truth[i][4]).abs();
        if i > 0 && i + 1 < derivatives.len() {
            snap_all = snap_all.max(snap_error);
        } else {
            // The ends are not lag-1 outputs. The last knot has no later sample: finish() emits
            // it at lag 0, where docs/design.md#the-leading-edge allows 2 % of peak with the not-a-knot edge. The first
            // knot's snap is fixed by the jerk-0 start condition (measured 0.38 %); the stream's
            // own lagged() never reports it and has no separate figure: the lag-0 bound.
            assert!(
                snap_error <= 0.02 * peak(4),
                "knot {i}: snap error {snap_error}"
            );
        }
    }
    eprintln!(
        "fanuc-rotation at lag 1: jerk error {:.2e} of peak on [0.2, 1.5] s, snap error {:.2e} of peak over the run (knots 1..n−1)",
        jerk_interior / jerk_peak,
        snap_all / snap_peak
    );
    // docs/design.md#the-leading-edge: snap at lag 1 within 0.3 % of peak over the whole run (the lag-1 outputs).
    assert!(snap_all <= 3e-3 * snap_peak);
    // Jerk: docs/design.md#the-leading-edge bounds the batch fit (1e-4 of peak on [0.2, 1.5] s); at a lag the knot jerk
    // b = (a_(i+1) − a_i)/h − h·(2M_i + M_(i+1))/6 adds at most h/2 · (snap error) to it.
    let h = 1.7 / 51.0;
    assert!(
        jerk_interior <= 1e-4 * jerk_peak + h / 2.0 * snap_all,
        "jerk {jerk_interior} > {} + {}",
        1e-4 * jerk_peak,
        h / 2.0 * snap_all
    );
}

/// The 2TR closed forms (docs/design.md#torques-and-their-derivatives): [Q1, Q2, Q3, Q1', Q2', Q3'] from the derivatives
/// x[joint][order] (orders 0..=3 used).
fn two_tr_closed_form(x: &[[f64; 6]]) -> [f64; 6] {
    let (m1, m2, m3, a2, iz, g) = (12.0, 6.5, 3.2, 0.28, 0.045, 9.81);
    let (q1, q2, q3) = (x[0], x[1], x[2]);
    let (s, c) = q3[0].sin_cos();
    let m = m1 + m2 + m3;
    let j = m3 * a2 * a2 + iz;
    [
        m * q1[2] - m3 * a2 * s * q3[2] - m3 * a2 * c * q3[1].powi(2),
        (m2 + m3) * (q2[2] + g),
        j * q3[2] - m3 * a2 * s * q1[2],
        m * q1[3] - m3 * a2 * s * q3[3] - 3.0 * m3 * a2 * c * q3[1] * q3[2]
            + m3 * a2 * s * q3[1].powi(3),
        (m2 + m3) * q2[3],
        j * q3[3] - m3 * a2 * s * q1[3] - m3 * a2 * c * q3[1] * q1[2],
    ]
}

#[test]
fn two_tr_torques_match_the_closed_forms_within_the_spline_error() {
    let derivatives: Vec<JointHigherDerivatives> =
        read_topic("bags/two-tr.expected.mcap", "/joint_higher_derivatives");
    let torques: Vec<HigherOrderTorques> =
        read_topic("bags/two-tr.expected.mcap", "/higher_order_torques");
    assert_eq!(derivatives.len(), 101);
    assert_eq!(torques.len(), 101);
    let mut worst_ratio = 0.0f64;
    for (d, q) in derivatives.iter().zip(&torques) {
        assert_eq!(d.header, q.header);
        assert_eq!(q.name, ["q1", "q2", "q3"]);
        let stamp = d.header.stamp.as_nanos();
        let truth = truth_at(Scenario::TwoTr, stamp);
        let truth: Vec<[f64; 6]> = truth.clone();
        let fitted: Vec<[f64; 6]> = (0..3)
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
            .collect();
        let exact = two_tr_closed_form(&truth);
        // Tolerance from the spline error: first-order propagation of the fitted derivatives'
        // errors through the closed forms, Σ |∂f/∂x| |x_fit − x_true| (partials by central
        // differences), doubled for the second-order terms, plus rounding.
        let mut bound = [0.0; 6];
        for j in 0..3 {
            for k in 0..4 {
                let err = (fitted[j][k] - truth[j][k]).abs();
                let h = 1e-6 * truth[j][k].abs().max(1e-3);
                let (mut up, mut down) = (truth.clone(), truth.clone());
                up[j][k] += h;
                down[j][k] -= h;
                let (fu, fd) = (two_tr_closed_form(&up), two_tr_closed_form(&down));
                for (b, (u, v)) in bound.iter_mut().zip(fu.iter().zip(&fd)) {
                    *b += ((u - v) / (2.0 * h)).abs() * err;
                }
            }
        }
        let got = [
            q.effort[0],
            q.effort[1],
            q.effort[2],
            q.effort_first_derivative[0],
            q.effort_first_derivative[1],
            q.effort_first_derivative[2],
        ];
        for i in 0..6 {
            let tol = 2.0 * bound[i] + 1e-9 * exact[i].abs().max(1.0);
            let error = (got[i] - exact[i]).abs();
            assert!(
                error <= tol,
                "t = {stamp}: component {i}: {} vs closed form {} (tol {tol})",
                got[i],
                exact[i]
            );
            if i < 3 {
                // Q needs only q, q', q'': q'' is the sample at a knot and q, q' are its exact
                // integrals up to the (tiny) position/velocity error of the quintic.
                let ratio = error / exact[i].abs().max(1.0);
                assert!(
                    ratio <= 1e-6,
                    "t = {stamp}: Q{} {} vs {}",
                    i + 1,
                    got[i],
                    exact[i]
                );
                worst_ratio = worst_ratio.max(ratio);
            }
        }
    }
    eprintln!(
        "2TR at the knots: worst |Q − closed form| / max(1, |closed form|) = {worst_ratio:.2e}"
    );
}

#[test]
fn noisy_bag_is_smoothed() {
    let derivatives: Vec<JointHigherDerivatives> =
        read_topic("bags/noisy.expected.mcap", "/joint_higher_derivatives");
    assert_eq!(derivatives.len(), 52);
    let law = |t: f64| hodyn::synth::rest_to_rest(std::f64::consts::PI, 1.7, t.clamp(0.0, 1.7));
    let snap_peak = (0..=1000)
        .map(|i| law(1.7 * i as f64 / 1000.0)[4].abs())
        .fold(0.0, f64::max);
    let (mut sum, mut n) = (0.0, 0);
    for d in &derivatives {
        let t = (d.header.stamp.as_nanos() - hodyn::synth::START_STAMP_NS) as f64 * 1e-9;
        if (0.2..=1.5).contains(&t) {
            sum += (d.snap[0] - law(t)[4]).powi(2);
            n += 1;
        }
    }
    let rms = (sum / n as f64).sqrt() / snap_peak;
    eprintln!("noisy bag (smoothing auto, lag 5): snap rms error {rms:.3} of peak on [0.2, 1.5] s");
    // docs/design.md#smoothing, automatic λ: ≤ 15 % of peak (exact interpolation gives 50–95 %).
    assert!(rms <= 0.15, "{rms}");
    // The smoothing diagnostics say so.
    let diagnostics: Vec<hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray> =
        read_topic("bags/noisy.expected.mcap", "/diagnostics");
    let mode = diagnostics[0].status[0]
        .values
        .iter()
        .find(|v| v.key == "mode")
        .map(|v| v.value.clone())
        .unwrap();
    assert!(mode.starts_with("smoothing auto"), "{mode}");
}

/// The encoder bag's expected output against the motion: 20-bit positions at 1 kHz through
/// the position estimator (f_c 16 Hz, lag 160 ms), jerk and snap rms over the interior (more
/// than 0.2 s from either end) relative to the peak.
#[test]
fn encoder_bag_follows_the_motion() {
    let derivatives: Vec<JointHigherDerivatives> = read_topic(
        "bags/fanuc-rotation-encoder.expected.mcap",
        "/joint_higher_derivatives",
    );
    assert_eq!(derivatives.len(), 1701);
    let scenario = Scenario::FanucRotation;
    let mut errors = [0.0f64; 2];
    let mut n = 0;
    for d in &derivatives {
        let t = (d.header.stamp.as_nanos() - hodyn::synth::START_STAMP_NS) as f64 * 1e-9;
        if !(0.2..=1.5).contains(&t) {
            continue;
        }
        let truth = scenario.motion(t);
        errors[0] += (d.jerk[0] - truth[0][3]).powi(2);
        errors[1] += (d.snap[0] - truth[0][4]).powi(2);
        n += 1;
    }
    let peak = |k: usize| {
        (0..=1000)
            .map(|i| scenario.motion(1.7 * i as f64 / 1000.0)[0][k].abs())
            .fold(0.0, f64::max)
    };
    let jerk = (errors[0] / n as f64).sqrt() / peak(3);
    let snap = (errors[1] / n as f64).sqrt() / peak(4);
    eprintln!("fanuc-rotation-encoder: jerk rms {jerk:.4}, snap rms {snap:.4} of peak");
    assert!(jerk <= 0.015, "jerk {jerk}");
    assert!(snap <= 0.10, "snap {snap}");
}
