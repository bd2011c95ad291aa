//! The binary starts, prints help and rejects unknown subcommands with clap's usage error.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use std::process::Command;

fn hodyn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hodyn"))
}

#[test]
fn help_lists_the_program() {
    let out = hodyn().arg("--help").output().expect("run hodyn");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("hodyn"), "help text: {text}");
}

#[test]
fn unknown_subcommand_is_a_usage_error() {
    let out = hodyn().arg("no-such-command").output().expect("run hodyn");
    assert_eq!(out.status.code(), Some(2));
}
