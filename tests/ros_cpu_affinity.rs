//! `cpu_affinity` (a latency knob, as ros2_control's): the real `hodyn serve` binary
//! with the parameter set runs every one of its threads — the tokio workers, RustDDS's event
//! loop, the input thread — on exactly the CPU asked for, and still processes every sample; a CPU
//! the process may not use stops it at start-up with a message that names the CPU (exit 2).
//! Loopback only, private domain (docs/testing.md, the network rule), bounded: ~5 s.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod ros_support;

use ros_support::*;

const SAMPLES: i64 = 200;

/// (thread name, its `Cpus_allowed_list`) for every thread of `pid`.
fn thread_affinities(pid: u32) -> Vec<(String, String)> {
    let Ok(dir) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return Vec::new();
    };
    dir.flatten()
        .map(|task| {
            let name = std::fs::read_to_string(task.path().join("comm"))
                .unwrap_or_default()
                .trim()
                .to_owned();
            let allowed = std::fs::read_to_string(task.path().join("status"))
                .unwrap_or_default()
                .lines()
                .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
                .unwrap_or("?")
                .trim()
                .to_owned();
            (name, allowed)
        })
        .collect()
}

#[test]
fn every_thread_runs_on_the_cpu_asked_for_and_nothing_is_lost() {
    run_with_node(run());
}

async fn run() {
    // The last CPU this test may use: a real restriction whenever there are two or more.
    let allowed = hodyn::ros::affinity::allowed_cpus().expect("this process's CPUs");
    let cpu = *allowed.last().expect("at least one CPU");
    let dds = loopback_env(80);
    let names = joint_names();
    let node = spawn_node_with(
        &dds,
        "/pinned",
        None,
        &[],
        &[&format!("cpu_affinity:=[{cpu}]")],
    );
    let pid = node.id();
    let sensor = matched_sensor(&dds, "/pinned", "pinned_sensor").await;

    // All threads exist once the node has matched (DDS event loop, input thread, workers).
    let threads = thread_affinities(pid);
    assert!(
        threads.iter().any(|(name, _)| name == "hodyn-input"),
        "no input thread among {threads:?}"
    );
    assert!(
        threads.len() >= 4,
        "too few threads to be the node: {threads:?}"
    );
    let expected = cpu.to_string();
    let elsewhere: Vec<_> = threads.iter().filter(|(_, a)| *a != expected).collect();
    assert!(
        elsewhere.is_empty(),
        "cpu_affinity:=[{cpu}], but these threads may run elsewhere: {elsewhere:?}"
    );

    let count =
        stream_and_count_states(&sensor.input, sensor.states, &names, SAMPLES, 1000.0).await;
    let report = stop_node(node);
    assert_every_sample_processed(&count, &report, SAMPLES);
}

#[test]
fn a_cpu_the_process_may_not_use_stops_the_start_with_its_number() {
    let allowed = hodyn::ros::affinity::allowed_cpus().expect("this process's CPUs");
    let missing = (0..1024)
        .find(|c| !allowed.contains(c))
        .expect("a CPU not allowed");
    // The cargo-built binary itself: the other test removes the private copy when it ends.
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .args([
            "serve",
            "--ros-args",
            "-p",
            &format!("cpu_affinity:=[{missing}]"),
        ])
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
        .env("ROS_DOMAIN_ID", loopback_env(80).domain_id.to_string())
        .output()
        .expect("hodyn serve runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "cpu_affinity [{missing}]: CPU {missing} is not available"
        )),
        "{stderr}"
    );
}
