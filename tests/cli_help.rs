//! The command line's own documentation and manners:
//! - every subcommand's `--help` has an example, and every example line runs (from a scratch
//!   directory that sees the repository's data directories; the live ones, `serve` and `demo`, run
//!   for a few seconds and are then stopped with SIGINT, which they must survive with status 0);
//! - `RUST_LOG` is honoured by every subcommand, and log lines carry no colour codes off a terminal;
//! - errors are one line, exit status 2, and name what is wrong and what to give instead.
//!
//! DDS: `serve` and `demo` run with `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` on a private domain
//! (loopback only, as the rest of the suite).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const SUBCOMMANDS: [&str; 8] = [
    "fit", "dynamics", "recover", "replay", "synth", "plot", "serve", "demo",
];

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The binary under test: `HODYN_BIN` if set (a private copy named `hodyn`, for a target
/// directory shared with other checkouts whose builds may replace it), else cargo's.
fn hodyn_bin() -> PathBuf {
    std::env::var_os("HODYN_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_hodyn")))
}

fn domain_id() -> String {
    (20 + std::process::id() % 80).to_string()
}

/// A command with the test's environment: `hodyn` on PATH, loopback-only DDS, private domain.
fn shell(line: &str, dir: &Path) -> Command {
    let bin_dir = hodyn_bin()
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut command = Command::new("sh");
    command
        .arg("-c")
        .arg(line)
        .current_dir(dir)
        .env("PATH", path)
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("ROS_DOMAIN_ID", domain_id())
        .env_remove("RUST_LOG");
    command
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn help_of(subcommand: &str) -> String {
    let out = Command::new(hodyn_bin())
        .args([subcommand, "--help"])
        .output()
        .expect("run hodyn --help");
    assert!(out.status.success(), "hodyn {subcommand} --help failed");
    text(&out.stdout)
}

/// The `hodyn …` lines of the help's "Example(s)" paragraph, comments removed.
fn example_lines(help: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut in_examples = false;
    for line in help.lines() {
        if line.starts_with("Example") {
            in_examples = true;
            continue;
        }
        if in_examples && line.trim().is_empty() {
            in_examples = false;
        }
        if in_examples {
            let command = line.split(" #").next().unwrap_or("").trim();
            if command.starts_with("hodyn ") {
                lines.push(command.to_owned());
            }
        }
    }
    lines
}

/// A scratch directory that sees the repository's data through symlinks, so the examples' own
/// outputs (relative paths) land here, never in the checkout.
fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hodyn-cli-help-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    for entry in ["bags", "robots", "launch-configs", "tests", "examples"] {
        std::os::unix::fs::symlink(repo().join(entry), dir.join(entry)).expect("symlink");
    }
    dir
}

fn wait_with_timeout(child: &mut Child, timeout: Duration) -> Option<std::process::ExitStatus> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Ok(Some(status)) = child.try_wait() {
            return Some(status);
        }
        if Instant::now() >= deadline {
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn finish(mut child: Child, line: &str) -> Output {
    let _ = child.kill();
    let out = child.wait_with_output().expect("collect output");
    panic!(
        "`{line}` did not stop within its time: {}\n{}",
        text(&out.stdout),
        text(&out.stderr)
    );
}

/// Runs one example line. A live command (serve, demo) that is still running after 3 s has parsed
/// its arguments and started; it then gets SIGINT and must stop with status 0 within 15 s.
fn run_example(line: &str, dir: &Path) {
    let live = line.starts_with("hodyn serve") || line.starts_with("hodyn demo");
    let mut child = shell(&format!("exec {line}"), dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn sh");
    let first_wait = if live {
        Duration::from_secs(3)
    } else {
        Duration::from_secs(60)
    };
    if wait_with_timeout(&mut child, first_wait).is_none() {
        if !live {
            finish(child, line);
            return;
        }
        let interrupted = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .expect("run kill");
        assert!(interrupted.success(), "kill -INT failed");
        if wait_with_timeout(&mut child, Duration::from_secs(15)).is_none() {
            finish(child, line);
            return;
        }
    }
    let out = child.wait_with_output().expect("collect output");
    assert!(
        out.status.success(),
        "help example `{line}` failed ({}):\n{}\n{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    );
    // Not a terminal: no progress bar or status-line redraws (carriage returns), no colours.
    for (stream, bytes) in [("stdout", &out.stdout), ("stderr", &out.stderr)] {
        assert!(
            !bytes.contains(&b'\r') && !bytes.contains(&0x1b),
            "`{line}`: terminal control characters on {stream} although it is a pipe:\n{:?}",
            text(bytes)
        );
    }
}

#[test]
fn every_subcommand_help_has_examples_that_run() {
    let started = Instant::now();
    let mut ran = 0;
    for subcommand in SUBCOMMANDS {
        let help = help_of(subcommand);
        assert!(
            help.contains("Example"),
            "hodyn {subcommand} --help has no example:\n{help}"
        );
        let examples = example_lines(&help);
        assert!(
            !examples.is_empty(),
            "hodyn {subcommand} --help: no `hodyn …` line under Example:\n{help}"
        );
        let dir = scratch_dir(subcommand);
        if subcommand == "recover" {
            // The example's live.mcap: a recording cut short (60 % of a complete file).
            let whole = std::fs::read(repo().join("bags/fanuc-rotation.expected.mcap"))
                .expect("read sample bag");
            std::fs::write(dir.join("live.mcap"), &whole[..whole.len() * 3 / 5])
                .expect("write live.mcap");
        }
        for line in &examples {
            run_example(line, &dir);
            ran += 1;
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    // Also the top-level help's examples (the walkthrough in brief).
    let top = Command::new(hodyn_bin())
        .arg("--help")
        .output()
        .expect("run hodyn --help");
    let top_examples = example_lines(&text(&top.stdout));
    assert!(
        top_examples.len() >= 5,
        "hodyn --help examples: {top_examples:?}"
    );
    let dir = scratch_dir("top");
    for line in &top_examples {
        run_example(line, &dir);
        ran += 1;
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "cli_help: {ran} help examples ran in {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

/// Arguments for each subcommand that parse and then fail fast on a missing file, so the run
/// reaches the subcommand (and its logging) without doing real work.
fn quick_failing_args(subcommand: &str) -> Vec<&'static str> {
    match subcommand {
        "fit" => vec!["fit", "missing.csv"],
        "dynamics" => vec![
            "dynamics",
            "--urdf",
            "missing.urdf",
            "--state",
            "missing.json",
        ],
        "recover" => vec!["recover", "missing.mcap", "out.mcap"],
        "replay" => vec!["replay", "missing.mcap", "--out", "out.mcap"],
        "synth" => vec!["synth", "two-tr", "--out", "missing-dir/x.mcap"],
        "plot" => vec!["plot", "missing.mcap", "--out", "figures"],
        "serve" => vec!["serve", "--config", "missing.yaml"],
        "demo" => vec![
            "demo",
            "--seconds",
            "0.2",
            "--record",
            "missing-dir/demo.mcap",
        ],
        other => unreachable!("no arguments for {other}"),
    }
}

#[test]
fn rust_log_is_honoured_by_every_subcommand_without_colour_codes() {
    let dir = scratch_dir("rust-log");
    for subcommand in SUBCOMMANDS {
        let args = quick_failing_args(subcommand);
        let run = |rust_log: Option<&str>| {
            let mut command = Command::new(hodyn_bin());
            command
                .args(&args)
                .current_dir(&dir)
                .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
                .env("ROS_DOMAIN_ID", domain_id())
                .env_remove("RUST_LOG");
            if let Some(filter) = rust_log {
                command.env("RUST_LOG", filter);
            }
            command.output().expect("run hodyn")
        };
        let marker = format!("hodyn {subcommand}: starting");
        let debug = text(&run(Some("hodyn=debug")).stderr);
        assert!(
            debug.contains(&marker) && debug.contains("DEBUG"),
            "RUST_LOG=hodyn=debug hodyn {args:?}: no debug line:\n{debug}"
        );
        assert!(
            !debug.contains('\u{1b}'),
            "colour codes in a log that is not a terminal:\n{debug:?}"
        );
        let quiet = text(&run(None).stderr);
        assert!(
            !quiet.contains(&marker),
            "without RUST_LOG the debug line shows:\n{quiet}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs hodyn from the repository root; returns (exit code, stderr).
fn fails(args: &[&str]) -> (Option<i32>, String) {
    // Loopback and a private domain in case a failing run gets as far as DDS (docs/testing.md).
    let out = Command::new(hodyn_bin())
        .args(args)
        .current_dir(repo())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("ROS_DOMAIN_ID", domain_id())
        .output()
        .expect("run hodyn");
    (out.status.code(), text(&out.stderr))
}

#[test]
fn errors_are_one_line_and_say_what_to_do() {
    let scratch = scratch_dir("errors");
    let bad_urdf = scratch.join("bad.urdf");
    std::fs::write(&bad_urdf, "this is not xml").expect("write bad urdf");
    let bad_urdf = bad_urdf.to_string_lossy().into_owned();
    let out = scratch.join("out.mcap").to_string_lossy().into_owned();
    let figures = scratch.join("figures").to_string_lossy().into_owned();
    // (arguments, what the message must contain: the culprit, and the remedy or the rule)
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["fit", "missing.csv"],
            vec!["missing.csv", "No such file"],
        ),
        (
            vec!["replay", "missing.mcap", "--out", &out],
            vec!["missing.mcap", "No such file"],
        ),
        (
            vec![
                "replay",
                "bags/two-tr.mcap",
                "--out",
                &out,
                "--config",
                "missing.yaml",
            ],
            vec!["missing.yaml", "cannot read"],
        ),
        (
            vec![
                "dynamics",
                "--urdf",
                &bad_urdf,
                "--state",
                "examples/two_tr_state.json",
            ],
            vec!["bad.urdf", "URDF"],
        ),
        (
            vec![
                "plot",
                "bags/two-tr.expected.mcap",
                "--out",
                &figures,
                "--urdf",
                &bad_urdf,
            ],
            vec!["--urdf", "bad.urdf", "give the robot's URDF file"],
        ),
        (
            vec![
                "replay",
                "bags/two-tr.mcap",
                "--out",
                &out,
                "--expect",
                "bags/two-tr.expected.mcap",
                "--tol",
                "-1",
            ],
            vec!["--tol", "-1", "finite number ≥ 0", "hodyn replay --help"],
        ),
        (
            vec![
                "replay",
                "bags/two-tr.mcap",
                "--out",
                &out,
                "--expect",
                "bags/two-tr.expected.mcap",
                "--tol",
                "abc",
            ],
            vec!["--tol", "abc", "≥ 0"],
        ),
        (
            vec!["replay", "bags/two-tr.mcap", "--out", &out, "--tol", "0.1"],
            vec!["--expect", "not provided"],
        ),
        (
            vec!["replay", "bags/two-tr.mcap", "--oot", &out],
            vec!["--oot", "a similar argument exists: '--out'"],
        ),
        (
            vec!["fit", "tests/fixtures/fit/table1.csv", "--smoothing", "bad"],
            vec!["--smoothing", "bad", "auto"],
        ),
        (vec!["demo", "--seconds", "0"], vec!["--seconds", "> 0"]),
    ];
    for (args, wanted) in cases {
        let (code, stderr) = fails(&args);
        assert_eq!(
            code,
            Some(2),
            "hodyn {args:?}: exit {code:?}, stderr {stderr}"
        );
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "hodyn {args:?}: not one line:\n{stderr}"
        );
        for piece in wanted {
            assert!(
                stderr.contains(piece),
                "hodyn {args:?}: {piece:?} missing from {stderr:?}"
            );
        }
        // No cause printed twice (library errors often quote their source).
        let line = stderr.trim_end();
        if let Some(os) = line.find("(os error") {
            assert!(
                !line[os + 1..].contains("(os error"),
                "repeated cause: {line}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
}
