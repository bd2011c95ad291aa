//! Shared by the demo tests: run `hodyn demo` in a scratch folder, read its summary, and run
//! the replay command it prints.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `hodyn demo ARGS --record DIR/demo.mcap` in a new scratch DIR named after `name`, with
/// `env` set (and ROS_DOMAIN_ID removed unless `env` sets it, so the demo picks a private
/// domain); it must succeed. Returns DIR, the recording and the demo's stdout.
pub fn run_demo_with_env(
    name: &str,
    args: &[&str],
    env: &[(&str, &str)],
) -> (PathBuf, PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let record = dir.join("demo.mcap");
    let mut command = Command::new(env!("CARGO_BIN_EXE_hodyn"));
    command
        .arg("demo")
        .args(args)
        .arg("--record")
        .arg(&record)
        .env_remove("ROS_DOMAIN_ID")
        .env_remove("RMW_IMPLEMENTATION");
    for (key, value) in env {
        command.env(key, value);
    }
    let out = command.output().expect("hodyn demo runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (dir, record, stdout)
}

pub fn run_demo(name: &str, args: &[&str]) -> (PathBuf, PathBuf, String) {
    run_demo_with_env(name, args, &[])
}

/// The numbers on the summary line that starts with `prefix` (e.g. "samples:").
pub fn summary_numbers(stdout: &str, prefix: &str) -> Vec<f64> {
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with(prefix))
        .unwrap_or_else(|| panic!("no {prefix} line in {stdout}"));
    line.split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|t| t.parse().ok())
        .collect()
}

/// Runs the replay command the demo's summary prints ("replay it from the repository root with
/// `hodyn replay REC --config FILE --out replay.mcap --expect REC`"), writing into `dir`: it
/// must reproduce the recording exactly.
pub fn replay_as_the_demo_says(stdout: &str, record: &Path, dir: &Path) {
    let hint = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("recording:"))
        .and_then(|l| l.split('`').nth(1))
        .unwrap_or_else(|| panic!("no replay command in {stdout}"));
    let words: Vec<&str> = hint.split_whitespace().collect();
    let config = words
        .iter()
        .position(|w| *w == "--config")
        .and_then(|i| words.get(i + 1))
        .unwrap_or_else(|| panic!("no --config in `{hint}`"));
    assert_eq!(
        words[..3],
        ["hodyn", "replay", &record.display().to_string()],
        "{hint}"
    );
    let replay = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("replay")
        .arg(record)
        .args(["--config", config, "--out"])
        .arg(dir.join("replay.mcap"))
        .arg("--expect")
        .arg(record)
        .output()
        .expect("hodyn replay runs");
    assert!(
        replay.status.success(),
        "live demo recording differs from its replay with {config}:\n{}",
        String::from_utf8_lossy(&replay.stderr)
    );
}
