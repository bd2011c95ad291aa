//! `hodyn synth`: every scenario writes a readable ros2-profile recording of its samples.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hodyn::bag::BagReader;
use hodyn::msgs::RosMessage;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::synth::Scenario;

#[test]
fn every_scenario_writes_its_samples() {
    let dir = std::env::temp_dir().join(format!("hodyn-cli-synth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, scenario) in [
        ("fanuc-rotation", Scenario::FanucRotation),
        ("fanuc-sudden-stop", Scenario::FanucSuddenStop),
        ("two-tr", Scenario::TwoTr),
        ("noisy", Scenario::Noisy),
    ] {
        let out = dir.join(format!("{name}.mcap"));
        let done = std::process::Command::new(env!("CARGO_BIN_EXE_hodyn"))
            .args(["synth", name, "--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(
            done.status.success(),
            "{}",
            String::from_utf8_lossy(&done.stderr)
        );
        let reader = BagReader::open(&out).unwrap();
        assert_eq!(reader.profile(), "ros2");
        let synthesis = scenario.generate();
        let messages: Vec<_> = reader.messages().map(|m| m.unwrap()).collect();
        assert_eq!(messages.len(), synthesis.samples.len(), "{name}");
        for (m, sample) in messages.iter().zip(&synthesis.samples) {
            assert_eq!(m.topic(), "/joint_accelerations");
            assert_eq!(m.schema_name(), JointAccelerations::TYPE_NAME);
            assert_eq!(m.log_time_ns, sample.stamp_ns as u64);
            let decoded: JointAccelerations = m.decode().unwrap();
            assert_eq!(decoded.header.stamp.as_nanos(), sample.stamp_ns);
            assert_eq!(decoded.name, synthesis.joint_names);
            assert_eq!(decoded.acceleration, sample.acceleration);
        }
        let qos = &messages[0].channel.metadata["offered_qos_profiles"];
        assert!(qos.contains("best_effort"), "sensor-data QoS: {qos}");
    }
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .args([
            "synth",
            "moonwalk",
            "--out",
            dir.join("x.mcap").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}
