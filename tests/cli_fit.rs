//! `hodyn fit` end to end: the interpolation paper's Table 1 through the binary, and every
//! bad input of a CSV → exit status 2 with one stderr line naming file, line and column.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::{Command, Output};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/fit")
        .join(name)
}

fn fit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .arg("fit")
        .args(args)
        .output()
        .expect("run hodyn")
}

/// The paper's printed Table 1 (both joints), highest power first.
const PRINTED: [[[f64; 6]; 4]; 2] = [
    [
        [0.7681, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-2.3045, 2.3045, -0.6913, 0.1037, -0.0077, 0.0002],
        [2.3045, -4.609, 3.4567, -1.1407, 0.1788, -0.0109],
        [-0.7681, 2.3045, -2.7654, 1.6592, -0.4511, 0.0457],
    ],
    [
        [1.0973, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-3.2921, 3.2921, -0.9876, 0.1481, -0.0111, 0.0003],
        [3.2921, -6.5843, 4.9382, -1.6296, 0.2555, -0.0156],
        [-1.0973, 3.2921, -3.9506, 2.3703, -0.6444, 0.0653],
    ],
];

#[test]
fn table1_through_the_binary() {
    let file = fixture("table1.csv");
    let out = fit(&[
        file.to_str().unwrap(),
        "--start",
        "jerk=0",
        "--end",
        "snap=0",
        "--json",
        "--basis",
        "global",
    ]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON output");
    let joints = json["joints"].as_array().expect("joints array");
    assert_eq!(joints.len(), 2);
    for (j, joint) in joints.iter().enumerate() {
        assert_eq!(joint["name"], ["j1", "j2"][j]);
        let segments = joint["segments"].as_array().unwrap();
        assert_eq!(segments.len(), 4);
        for (i, segment) in segments.iter().enumerate() {
            let t0 = segment["t0"].as_f64().unwrap();
            assert!((t0 - 0.15 * i as f64).abs() < 1e-12);
            let coeffs: Vec<f64> = segment["coeffs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_f64().unwrap())
                .collect();
            assert_eq!(coeffs.len(), 6);
            for k in 0..6 {
                // Within 6e-4 of the printed values (ascending in JSON).
                let expected = PRINTED[j][i][5 - k];
                assert!(
                    (coeffs[k] - expected).abs() <= 6e-4,
                    "joint {j} segment {i} tau^{k}: {} vs printed {expected}",
                    coeffs[k]
                );
            }
        }
    }
}

#[test]
fn local_basis_and_table_output() {
    let file = fixture("table1.csv");
    let out = fit(&[file.to_str().unwrap(), "--end", "snap=0", "--json"]);
    assert!(out.status.success());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // Local basis: c0 of segment 1 is q(0.15) = 0.7681·0.15⁵ (segment 0 is 0.7681·t⁵).
    let c0 = json["joints"][0]["segments"][1]["coeffs"][0]
        .as_f64()
        .unwrap();
    assert!(
        (c0 - 0.7681 * 0.15f64.powi(5)).abs() < 1e-12,
        "q(0.15) = {c0}"
    );
    let table = fit(&[file.to_str().unwrap()]);
    assert!(table.status.success());
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(
        text.contains("joint j1") && text.contains("joint j2"),
        "{text}"
    );
}

#[test]
fn end_position_and_initial_state_options() {
    let file = fixture("table1.csv");
    let out = fit(&[
        file.to_str().unwrap(),
        "--q0",
        "1,-2",
        "--end-position",
        "3,4",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for (j, (q0, qn)) in [(1.0, 3.0), (-2.0, 4.0)].into_iter().enumerate() {
        let segments = json["joints"][j]["segments"].as_array().unwrap();
        let first: Vec<f64> = segments[0]["coeffs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_f64().unwrap())
            .collect();
        assert!((first[0] - q0).abs() < 1e-12);
        let last = segments.last().unwrap();
        let h = last["t1"].as_f64().unwrap() - last["t0"].as_f64().unwrap();
        let end: f64 = last["coeffs"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
            .map(|(k, c)| c.as_f64().unwrap() * h.powi(k as i32))
            .sum();
        assert!(
            (end - qn).abs() < 1e-9,
            "joint {j}: q(tn) = {end}, wanted {qn}"
        );
    }
}

/// Exit 2, exactly one stderr line, containing every `needle`.
fn assert_bad(args: &[&str], needles: &[&str]) {
    let out = fit(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "args {args:?}: stderr {stderr}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "one line expected: {stderr}"
    );
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "args {args:?}: {stderr:?} lacks {needle:?}"
        );
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
}

fn assert_bad_file(name: &str, position: &str, extra: &str) {
    let file = fixture(name);
    let path = file.to_str().unwrap();
    assert_bad(&[path], &[&format!("{name}:{position}:"), extra]);
}

#[test]
fn non_increasing_t() {
    assert_bad_file("non_increasing.csv", "4:1", "strictly increase");
}

#[test]
fn duplicate_t() {
    assert_bad_file("duplicate_t.csv", "4:1", "duplicates");
}

#[test]
fn nan_sample() {
    assert_bad_file("nan.csv", "3:3", "acceleration of joint \"j2\" is NaN");
}

#[test]
fn infinite_sample() {
    assert_bad_file("inf.csv", "3:2", "infinite");
}

#[test]
fn ragged_row() {
    assert_bad_file("ragged.csv", "3:3", "2 fields");
}

#[test]
fn header_without_joints() {
    assert_bad_file("no_joints.csv", "1:2", "no joint columns");
}

#[test]
fn header_without_t() {
    assert_bad_file("bad_header.csv", "1:1", "\"t\"");
}

#[test]
fn unparsable_number() {
    assert_bad_file("unparsable.csv", "4:2", "\"abc\" is not a number");
}

#[test]
fn too_few_rows_for_the_end_conditions() {
    // 2 samples: jerk=0 start and not-a-knot end need 3.
    assert_bad_file("too_few.csv", "3:1", "at least 3");
    // The same file is enough for jerk/snap ends (1 interval).
    let file = fixture("too_few.csv");
    let ok = fit(&[file.to_str().unwrap(), "--end", "snap=0"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}

#[test]
fn missing_file() {
    assert_bad(&["no-such-file.csv"], &["no-such-file.csv", "cannot read"]);
}

#[test]
fn bad_option_values() {
    let file = fixture("table1.csv");
    let path = file.to_str().unwrap();
    assert_bad(&[path, "--start", "clamped"], &["--start", "jerk=V"]);
    assert_bad(&[path, "--end", "snap=x"], &["--end", "\"x\""]);
    assert_bad(&[path, "--q0", "1,2,3"], &["--q0", "3 values for 2 joints"]);
    assert_bad(&[path, "--v0", "1,zz"], &["--v0", "item 2"]);
    assert_bad(&[path, "--basis", "chebyshev"], &["--basis"]);
    assert_bad(
        &[path, "--smoothing", "auto"],
        &["table1.csv", "at least 10"],
    );
    assert_bad(
        &[path, "--smoothing", "0.01", "--start", "jerk=0"],
        &["--start/--end do not apply"],
    );
    assert_bad(&[path, "--smoothing", "lots"], &["--smoothing"]);
}

#[test]
fn unknown_option() {
    let file = fixture("table1.csv");
    assert_bad(
        &[file.to_str().unwrap(), "--frobnicate"],
        &["--frobnicate", "hodyn fit --help"],
    );
}

/// `--smoothing auto` through the CLI on the noisy benchmark motion (the `noisy` scenario: 0.5 %
/// noise): knot snaps 24·c4 against the true snap on the interior [0.2 s, 1.5 s], rms relative
/// to the peak. The bound for the automatic mode is 15 % and 3× better than exact
/// interpolation (the batch-level tests check the same on five RNG seeds).
#[test]
fn smoothing_auto_beats_exact_interpolation_on_noisy_samples() {
    use hodyn::synth::{START_STAMP_NS, Scenario};
    let noisy = Scenario::Noisy.generate();
    let mut csv = String::from("t,j3\n");
    for s in &noisy.samples {
        csv += &format!(
            "{:?},{:?}\n",
            (s.stamp_ns - START_STAMP_NS) as f64 * 1e-9,
            s.acceleration[0]
        );
    }
    let dir = std::env::temp_dir().join(format!("hodyn-cli-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("noisy.csv");
    std::fs::write(&path, csv).unwrap();
    let snap_error = |extra: &[&str]| -> f64 {
        let mut args = vec![path.to_str().unwrap(), "--json"];
        args.extend_from_slice(extra);
        let out = fit(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let segments = json["joints"][0]["segments"].as_array().unwrap();
        let peak = (0..=1000)
            .map(|i| Scenario::FanucRotation.motion(1.7 * i as f64 / 1000.0)[0][4].abs())
            .fold(0.0, f64::max);
        let (mut sum, mut count) = (0.0, 0);
        for seg in segments {
            let t0 = seg["t0"].as_f64().unwrap();
            if (0.2..=1.5).contains(&t0) {
                let snap = 24.0 * seg["coeffs"][4].as_f64().unwrap();
                sum += (snap - Scenario::FanucRotation.motion(t0)[0][4]).powi(2);
                count += 1;
            }
        }
        (sum / count as f64).sqrt() / peak
    };
    let smoothed = snap_error(&["--smoothing", "auto"]);
    let exact = snap_error(&["--smoothing", "off"]);
    assert!(smoothed <= 0.15, "auto smoothing snap rms error {smoothed}");
    assert!(
        exact >= 3.0 * smoothed,
        "exact {exact} vs smoothed {smoothed}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
