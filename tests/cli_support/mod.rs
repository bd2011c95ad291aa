//! What the tests that run the `hodyn` binary share: running it from the repository root, and a
//! scratch directory per test binary and process.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// `hodyn ARGS…` run from the repository root (relative paths as in README), waited for.
pub fn hodyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run hodyn")
}

/// `name` inside this process's scratch directory for `suite` (created if needed), under the
/// system's temporary directory.
pub fn tmp(suite: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hodyn-{suite}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(name)
}
