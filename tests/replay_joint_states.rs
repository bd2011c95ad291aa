//! `hodyn replay` on `sensor_msgs/JointState` recordings: a file written by the Python
//! `mcap-ros2-support` writer with a `/joint_states` channel (rosbag2's schema text, ros2msg,
//! CDR; tests/fixtures/bag/make_joint_states_fixture.py) replays with no flag; hodyn's own
//! JointState output topic is never input; with both input kinds present the rule picks the
//! accelerations and names the flag for the joint states.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod cli_support;

use std::path::{Path, PathBuf};

use cli_support::hodyn;
use hodyn::bag::{BagReader, BagWriter, QosProfile};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};
use hodyn::msgs::std_msgs::msg::Header;

const FIXTURE: &str = "tests/fixtures/bag/joint_states_mcap_ros2.mcap";
const CONFIG: &str = "launch-configs/two_tr.params.yaml";

fn tmp(name: &str) -> PathBuf {
    cli_support::tmp("replay-joint-states", name)
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The fixture's motion: q_j = 0.2 sin(2π 0.8 t) + 0.1 sin(2π 1.3 t + j), its jerk.
fn jerk(j: usize, t: f64) -> f64 {
    let (w1, w2) = (
        2.0 * std::f64::consts::PI * 0.8,
        2.0 * std::f64::consts::PI * 1.3,
    );
    -0.2 * w1.powi(3) * (w1 * t).cos() - 0.1 * w2.powi(3) * (w2 * t + j as f64).cos()
}

#[test]
fn a_ros2_bag_of_joint_states_replays_with_no_flag() {
    let out = tmp("fixture.out.mcap");
    let done = hodyn(&["replay", FIXTURE, "--config", CONFIG, "--out", path(&out)]);
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("sensor_msgs/msg/JointState on /joint_states"),
        "{stderr}"
    );
    // The gripper finger is not in the model: ignored, said once.
    assert_eq!(
        stderr.matches("gripper_finger_joint").count(),
        1,
        "{stderr}"
    );
    assert!(
        stderr.contains("501 samples in, 501 accepted, 0 rejected"),
        "{stderr}"
    );

    // The derivatives follow the motion (20-bit positions at 500 Hz, f_c 16 Hz, lag auto).
    let reader = BagReader::open(&out).unwrap();
    let derivatives: Vec<JointHigherDerivatives> = reader
        .messages()
        .map(|m| m.unwrap())
        .filter(|m| m.topic() == "/joint_higher_derivatives")
        .map(|m| m.decode().unwrap())
        .collect();
    assert_eq!(derivatives.len(), 501);
    let t0 = 1_767_225_600i64 * 1_000_000_000;
    let (mut sum, mut n, mut peak) = (0.0, 0, 0.0f64);
    for d in &derivatives {
        let t = (d.header.stamp.as_nanos() - t0) as f64 * 1e-9;
        assert_eq!(d.name, ["q1", "q2", "q3"]);
        if !(0.2..=0.8).contains(&t) {
            continue;
        }
        for (k, name) in d.name.iter().enumerate() {
            let j: usize = name[1..].parse().unwrap();
            sum += (d.jerk[k] - jerk(j, t)).powi(2);
            peak = peak.max(jerk(j, t).abs());
            n += 1;
        }
    }
    let rms = (sum / n as f64).sqrt() / peak;
    eprintln!("fixture: jerk rms {rms:.4} of peak");
    assert!(rms < 0.015, "jerk rms {rms}");

    // OUT holds the input and hodyn's own JointState output (/estimated_joint_states): replaying
    // OUT takes only /joint_states, so it reproduces itself.
    let again = tmp("fixture.again.mcap");
    let done = hodyn(&[
        "replay",
        path(&out),
        "--config",
        CONFIG,
        "--out",
        path(&again),
        "--expect",
        path(&out),
    ]);
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("501 samples in"), "{stderr}");
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
}

/// A recording with both kinds: accelerations by default (and a note naming the flag), the
/// joint states with `--input-type joint-states` or `--input-topic /joint_states`.
#[test]
fn with_both_kinds_the_rule_and_the_flags() {
    let both = tmp("both.mcap");
    {
        let mut writer = BagWriter::create(&both).unwrap();
        writer
            .add_topic::<JointAccelerations>("/joint_accelerations", &QosProfile::SENSOR_DATA)
            .unwrap();
        for i in 0..100i64 {
            let stamp_ns = 1_767_225_600_000_000_000 + i * 10_000_000;
            let message = JointAccelerations {
                header: Header {
                    stamp: Time::from_nanos(stamp_ns),
                    frame_id: String::new(),
                },
                name: vec!["q1".into(), "q2".into(), "q3".into()],
                acceleration: vec![0.1, 0.2, 0.3],
            };
            writer
                .write("/joint_accelerations", &message, stamp_ns as u64)
                .unwrap();
        }
        // The fixture's joint states, copied as they are.
        let reader =
            BagReader::open(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(FIXTURE)).unwrap();
        let mut declared = false;
        for m in reader.messages() {
            let m = m.unwrap();
            if !declared {
                let schema = m.channel.schema.as_ref().unwrap();
                writer
                    .add_topic_raw(
                        "/joint_states",
                        &schema.name,
                        &String::from_utf8_lossy(&schema.data),
                        &m.channel.metadata,
                    )
                    .unwrap();
                declared = true;
            }
            writer
                .write_cdr("/joint_states", &m.data, m.log_time_ns)
                .unwrap();
        }
        writer.finish().unwrap();
    }
    let run = |extra: &[&str]| {
        let out = tmp("both.out.mcap");
        let mut args = vec![
            "replay",
            path(&both),
            "--config",
            CONFIG,
            "--out",
            path(&out),
        ];
        args.extend_from_slice(extra);
        let done = hodyn(&args);
        let stderr = String::from_utf8_lossy(&done.stderr).into_owned();
        assert_eq!(done.status.code(), Some(0), "{stderr}");
        stderr
    };
    let default = run(&[]);
    assert!(default.contains("100 samples in"), "{default}");
    assert!(default.contains("--input-type joint-states"), "{default}");
    let by_type = run(&["--input-type", "joint-states"]);
    assert!(
        by_type.contains("501 samples in, 501 accepted"),
        "{by_type}"
    );
    let by_topic = run(&["--input-topic", "/joint_states"]);
    assert!(
        by_topic.contains("501 samples in, 501 accepted"),
        "{by_topic}"
    );
}
