//! `hodyn dynamics`: the JSON contract of docs/interfaces.md and the exit-2 cases.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

const TWO_TR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/two_tr.urdf");
// Parameters stated in robots/two_tr.urdf.
const M23: f64 = 6.5 + 3.2;

fn temp_file(name: &str, contents: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let path = std::env::temp_dir().join(format!(
        "hodyn-cli-dynamics-{}-{n}-{name}",
        std::process::id()
    ));
    std::fs::write(&path, contents).unwrap();
    path
}

fn run(urdf: &str, state: &str, extra: &[&str]) -> Output {
    let state = temp_file("state.json", state);
    let out = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .arg("dynamics")
        .arg("--urdf")
        .arg(urdf)
        .arg("--state")
        .arg(&state)
        .args(extra)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(state);
    out
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Exit status 2, one stderr line that contains every needle, no panic.
fn expect_error(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(out.stdout.is_empty(), "nothing on stdout on error");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "{stderr:?} should contain {needle:?}"
        );
    }
}

const STATE: &str = r#"{"name":["q3","q1","q2"],"q":[0.7,0.2,0.1],"qd":[1.5,0.3,-0.2],
  "qdd":[-2.0,1.0,0.5],"qddd":[4.0,-1.0,2.0],"qdddd":[3.0,0.5,-6.0]}"#;

#[test]
fn prints_the_contract_in_model_order() {
    let v = json(&run(TWO_TR, STATE, &[]));
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    for key in [
        "name",
        "effort",
        "effort_first_derivative",
        "effort_second_derivative",
        "energy",
        "energy_per_link",
    ] {
        assert!(keys.contains(&key), "missing {key}");
    }
    assert_eq!(keys.len(), 6);
    assert_eq!(v["name"], serde_json::json!(["q1", "q2", "q3"]));
    let effort = floats(&v["effort"]);
    // Q2 = (M2 + M3)(q2'' + g), q2'' = 0.5 (mapped by name from the shuffled state).
    let want = M23 * (0.5 + 9.81);
    assert!((effort[1] - want).abs() <= 1e-12 * want, "{effort:?}");
    assert!((floats(&v["effort_first_derivative"])[1] - M23 * 2.0).abs() < 1e-12);
    assert!((floats(&v["effort_second_derivative"])[1] - M23 * -6.0).abs() < 1e-12);
    let energy = floats(&v["energy"]);
    assert_eq!(energy.len(), 4);
    let per_link = v["energy_per_link"].as_object().unwrap();
    let links: Vec<&str> = per_link.keys().map(|k| k.as_str()).collect();
    assert_eq!(links.len(), 3);
    for link in ["carriage_x", "slider_z", "arm"] {
        assert!(links.contains(&link), "{links:?}");
    }
    for (p, total) in energy.iter().enumerate() {
        let sum: f64 = per_link.values().map(|e| floats(e)[p]).sum();
        assert!((sum - total).abs() <= 1e-12 * total.abs().max(1.0));
    }
}

#[test]
fn options_gravity_joints_lock_and_missing_derivatives() {
    // Only q and qdd given: the rest default to zero.
    let state = r#"{"name":["q2","q1","q3"],"q":[0.1,0.2,0.3],"qdd":[0.5,0.0,0.0]}"#;
    let v = json(&run(TWO_TR, state, &["--gravity", "0,0,0"]));
    let effort = floats(&v["effort"]);
    assert!((effort[1] - M23 * 0.5).abs() < 1e-12, "{effort:?}");
    assert_eq!(floats(&v["effort_first_derivative"]), [0.0, 0.0, 0.0]);
    assert_eq!(floats(&v["energy"])[0], 0.0);

    // One coordinate; q1 locked at 0.3, q2 unlisted → locked at 0.
    let state = r#"{"name":["q3"],"q":[0.4],"qd":[2.0]}"#;
    let v = json(&run(TWO_TR, state, &["--joints", "q3", "--lock", "q1=0.3"]));
    assert_eq!(v["name"], serde_json::json!(["q3"]));
    let links: Vec<String> = v["energy_per_link"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    assert_eq!(links, ["arm"]);
    // E0 = ½ (M3 a2² + I_z) q3'² for the arm alone.
    let e0 = floats(&v["energy"])[0];
    let want = 0.5 * (3.2 * 0.28 * 0.28 + 0.045) * 4.0;
    assert!((e0 - want).abs() < 1e-12, "{e0} vs {want}");

    // An external force on the arm, straight down: Q2 gains (M2+M3)g-like support of 10 N.
    let v = json(&run(TWO_TR, STATE, &["--wrench", "arm=0,0,-10,0,0,0"]));
    let effort = floats(&v["effort"]);
    let want = M23 * (0.5 + 9.81) + 10.0;
    assert!((effort[1] - want).abs() <= 1e-12 * want, "{effort:?}");
}

#[test]
fn input_errors_exit_2_with_one_line_naming_the_problem() {
    // Wrong array length.
    let state = r#"{"name":["q1","q2","q3"],"q":[0,0,0],"qd":[1,2]}"#;
    expect_error(
        &run(TWO_TR, state, &[]),
        &["state.json", "\"qd\"", "2 values", "3 joints", "q1, q2, q3"],
    );
    // Bad JSON (with position).
    expect_error(&run(TWO_TR, "{\"name\": [", &[]), &["state.json", "line"]);
    // Unknown joint in the state, missing joint, duplicate.
    let state = r#"{"name":["q1","q2","elbow"],"q":[0,0,0]}"#;
    expect_error(&run(TWO_TR, state, &[]), &["\"name\"", "elbow"]);
    let state = r#"{"name":["q1","q2"],"q":[0,0]}"#;
    expect_error(&run(TWO_TR, state, &[]), &["\"name\"", "q3"]);
    let state = r#"{"name":["q1","q2","q2"],"q":[0,0,0]}"#;
    expect_error(&run(TWO_TR, state, &[]), &["q2", "twice"]);
    // A typo'd field is not silently zero; an out-of-range number is not infinity.
    let state = r#"{"name":["q1","q2","q3"],"q":[0,0,0],"qdd ":[1,1,1]}"#;
    expect_error(&run(TWO_TR, state, &[]), &["qdd "]);
    let state = r#"{"name":["q1","q2","q3"],"q":[0,1e999,0]}"#;
    expect_error(&run(TWO_TR, state, &[]), &["state.json"]);
    let state = r#"{"name":["q1","q2","q3"]}"#;
    expect_error(&run(TWO_TR, state, &[]), &["q"]);
}

#[test]
fn model_and_option_errors_exit_2() {
    let state = r#"{"name":["q1","q2","q3"],"q":[0,0,0]}"#;
    expect_error(
        &run("/nonexistent/robot.urdf", state, &[]),
        &["/nonexistent/robot.urdf"],
    );
    let broken = temp_file("broken.urdf", "<robot name=\"x\"><link name=\"a\"></robot>");
    expect_error(
        &run(broken.to_str().unwrap(), state, &[]),
        &["broken.urdf", "URDF"],
    );
    let _ = std::fs::remove_file(broken);
    expect_error(
        &run(TWO_TR, state, &["--joints", "q1,wrist"]),
        &["two_tr.urdf", "wrist", "q1, q2, q3"],
    );
    expect_error(&run(TWO_TR, state, &["--lock", "q9=1"]), &["q9"]);
    expect_error(&run(TWO_TR, state, &["--lock", "q1"]), &["--lock"]);
    expect_error(&run(TWO_TR, state, &["--gravity", "0,0"]), &["--gravity"]);
    expect_error(&run(TWO_TR, state, &["--gravity", "0,x,1"]), &["--gravity"]);
    expect_error(
        &run(TWO_TR, state, &["--wrench", "hand=1,2,3,4,5,6"]),
        &["hand"],
    );
}
