//! `hodyn synth SCENARIO --out FILE.mcap`: a synthetic JointAccelerations recording
//! (`/joint_accelerations`, ros2 profile, sensor-data QoS in the channel metadata) from
//! [`hodyn::synth`]. Deterministic: the same scenario gives the same bytes.

use std::path::PathBuf;
use std::process::ExitCode;

use hodyn::bag::{BagWriter, QosProfile};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::synth::Scenario;

/// The input topic of the node (namespace `/`).
pub const INPUT_TOPIC: &str = "/joint_accelerations";

/// Arguments of `hodyn synth`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Deterministic: the same scenario gives the same bytes. bags/manifest.txt lists each scenario's
params file for `hodyn replay --config`.

Examples:
  hodyn synth fanuc-rotation --out fanuc-rotation.mcap
  hodyn synth two-tr --out two-tr.mcap && hodyn replay two-tr.mcap --config launch-configs/two_tr.params.yaml --out two-tr.out.mcap")]
pub struct SynthArgs {
    /// Which motion.
    #[arg(value_enum)]
    pub scenario: Scenario,
    /// The MCAP file to write.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &SynthArgs) -> anyhow::Result<ExitCode> {
    let synthesis = args.scenario.generate();
    let mut writer = BagWriter::create(&args.out)?;
    writer.add_topic::<JointAccelerations>(INPUT_TOPIC, &QosProfile::SENSOR_DATA)?;
    for sample in &synthesis.samples {
        let message = JointAccelerations {
            header: Header {
                stamp: Time::from_nanos(sample.stamp_ns),
                frame_id: String::new(),
            },
            name: synthesis.joint_names.clone(),
            acceleration: sample.acceleration.clone(),
        };
        // Stamps are after 1970 by construction.
        writer.write(INPUT_TOPIC, &message, sample.stamp_ns.max(0) as u64)?;
    }
    writer.finish()?;
    eprintln!(
        "hodyn synth: {} samples of {} joints on {INPUT_TOPIC} → {}",
        synthesis.samples.len(),
        synthesis.joint_names.len(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
