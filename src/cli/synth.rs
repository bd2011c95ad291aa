//! `hodyn synth SCENARIO --out FILE.mcap`: a synthetic recording (ros2 profile, sensor-data
//! QoS in the channel metadata) from [`hodyn::synth`]: JointAccelerations on
//! `/joint_accelerations`, or with `--as joint-states` quantised encoder positions (and
//! optionally noisy velocities) as `sensor_msgs/JointState` on `/joint_states`.
//! Deterministic: the same arguments give the same bytes.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use hodyn::bag::{BagWriter, QosProfile};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::synth::{EncoderOptions, Scenario};

/// The input topic of the node (namespace `/`).
pub const INPUT_TOPIC: &str = "/joint_accelerations";

/// The topic of `--as joint-states`, as robot drivers publish it.
pub const JOINT_STATES_TOPIC: &str = "/joint_states";

/// What the recording holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SynthInput {
    /// hodyn_msgs/JointAccelerations at the scenario's own rate.
    JointAccelerations,
    /// sensor_msgs/JointState: encoder positions (and velocities with --velocity-noise).
    JointStates,
}

/// Arguments of `hodyn synth`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Deterministic: the same arguments give the same bytes. bags/manifest.txt lists each sample
bag's params file for `hodyn replay --config`.

Examples:
  hodyn synth fanuc-rotation --out fanuc-rotation.mcap
  hodyn synth two-tr --out two-tr.mcap && hodyn replay two-tr.mcap --config launch-configs/two_tr.params.yaml --out two-tr.out.mcap
  hodyn synth fanuc-rotation --as joint-states --resolution-bits 20 --out encoder.mcap
  hodyn synth two-tr --as joint-states --resolution-bits 16 --velocity-noise 1e-3 --jitter 0.2 --out encoder.mcap")]
pub struct SynthArgs {
    /// Which motion.
    #[arg(value_enum)]
    pub scenario: Scenario,
    /// The MCAP file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// The message type.
    #[arg(long = "as", value_enum, default_value = "joint-accelerations")]
    pub input: SynthInput,
    /// joint-states: encoder resolution, bits (positions rounded to 2π / 2^bits).
    #[arg(long, default_value_t = 20)]
    pub resolution_bits: u32,
    /// joint-states: add a velocity channel with this Gaussian noise σ (rad/s or m/s).
    #[arg(long)]
    pub velocity_noise: Option<f64>,
    /// joint-states: sample rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// joint-states: stamp jitter, ± this fraction of the period (uniform, fixed seed).
    #[arg(long, default_value_t = 0.0)]
    pub jitter: f64,
}

pub fn run(args: &SynthArgs) -> anyhow::Result<ExitCode> {
    let names = args.scenario.joint_names();
    let mut writer = BagWriter::create(&args.out)?;
    let (topic, count) = match args.input {
        SynthInput::JointAccelerations => {
            let synthesis = args.scenario.generate();
            writer.add_topic::<JointAccelerations>(INPUT_TOPIC, &QosProfile::SENSOR_DATA)?;
            for sample in &synthesis.samples {
                let message = JointAccelerations {
                    header: header(sample.stamp_ns),
                    name: names.clone(),
                    acceleration: sample.acceleration.clone(),
                };
                // Stamps are after 1970 by construction.
                writer.write(INPUT_TOPIC, &message, sample.stamp_ns.max(0) as u64)?;
            }
            (INPUT_TOPIC, synthesis.samples.len())
        }
        SynthInput::JointStates => {
            let options = EncoderOptions {
                rate_hz: args.rate_hz,
                resolution_bits: args.resolution_bits,
                velocity_noise: args.velocity_noise,
                jitter: args.jitter,
            };
            let Some(samples) = args.scenario.joint_states(&options) else {
                bail!(
                    "--rate-hz must be positive, --jitter in [0, 0.5), --resolution-bits in 1 ..= 48 \
                     and --velocity-noise ≥ 0 (got {}, {}, {}, {:?})",
                    args.rate_hz,
                    args.jitter,
                    args.resolution_bits,
                    args.velocity_noise
                );
            };
            writer.add_topic::<JointState>(JOINT_STATES_TOPIC, &QosProfile::SENSOR_DATA)?;
            for sample in &samples {
                let message = JointState {
                    header: header(sample.stamp_ns),
                    name: names.clone(),
                    position: sample.position.clone(),
                    velocity: sample.velocity.clone(),
                    effort: Vec::new(),
                };
                writer.write(JOINT_STATES_TOPIC, &message, sample.stamp_ns.max(0) as u64)?;
            }
            (JOINT_STATES_TOPIC, samples.len())
        }
    };
    writer.finish()?;
    eprintln!(
        "hodyn synth: {count} samples of {} joints on {topic} → {}",
        names.len(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn header(stamp_ns: i64) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: String::new(),
    }
}
