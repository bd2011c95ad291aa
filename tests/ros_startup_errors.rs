//! `hodyn serve` stops at start-up on a robot model it cannot use — a file it cannot read, a
//! URDF it cannot build a model from — with one line that names the file and the reason (exit
//! 2), before any DDS entity exists: nothing else on stderr, even at RUST_LOG=warn (before, the
//! participant's creation and shutdown warnings and errors came first).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod cli_support;
mod ros_support;

use std::process::Command;

use ros_support::loopback_env;

fn serve_with_model_file(path: &str) -> (Option<i32>, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .args([
            "serve",
            "--ros-args",
            "-p",
            &format!("robot_description_file:={path}"),
        ])
        .env("RUST_LOG", "warn")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("ROS_DOMAIN_ID", loopback_env(50).domain_id.to_string())
        .output()
        .expect("hodyn serve runs");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn an_unreadable_model_file_is_one_line_naming_it() {
    let missing = cli_support::tmp("ros-startup-errors", "no_such_robot.urdf");
    let (code, stderr) = serve_with_model_file(&missing.to_string_lossy());
    assert_eq!(code, Some(2), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].starts_with(&format!(
            "hodyn: error: robot model: {}: cannot read:",
            missing.display()
        )),
        "{stderr}"
    );
}

#[test]
fn a_urdf_without_a_model_is_one_line_naming_file_and_joint() {
    let path = cli_support::tmp("ros-startup-errors", "dangling_child.urdf");
    std::fs::write(
        &path,
        r#"<robot name="r"><link name="base"/><joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint></robot>"#,
    )
    .expect("write the URDF");
    let (code, stderr) = serve_with_model_file(&path.to_string_lossy());
    assert_eq!(code, Some(2), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].starts_with(&format!("hodyn: error: robot model: {}:", path.display()))
            && lines[0].contains("j1"),
        "{stderr}"
    );
}
