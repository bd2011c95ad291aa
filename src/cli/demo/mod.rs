//! `hodyn demo [--seconds N] [--robot fanuc|two-tr] [--input joint-accelerations|joint-states]`:
//! the live node plus a simulated sensor (its own DDS participant) publishing a synthetic
//! motion at real time — joint accelerations at the scenario's rate, or a robot's
//! `sensor_msgs/JointState` at 1 kHz with 20-bit encoder positions — both on loopback only,
//! with a one-line live status, a recording and a closing summary. Needs no ROS installation.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use hodyn::config::ParameterValue;
use hodyn::msgs::RosMessage;
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives,
};
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::pipeline::OutputKind;
use hodyn::ros::dds::{self, DdsEnvironment, DiscoveryRange};
use hodyn::ros::node::{self, NodeOptionsHodyn};
use hodyn::ros::ros_args::RosArgs;
use hodyn::synth::{self, Scenario};
use ros2_client::{Name, Node, NodeName, NodeOptions, Subscription};

const FANUC_URDF: &str = include_str!("../../robots/fanuc_arm.urdf");
const TWO_TR_URDF: &str = include_str!("../../robots/two_tr.urdf");

/// Which simulated robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DemoRobot {
    /// The Fanuc arm turning one joint 0 → π in 1.7 s, sampled at 30 Hz (the interpolation paper's experiment).
    Fanuc,
    /// The 2TR robot (two prismatic joints and a revolute one), 50 Hz.
    TwoTr,
}

/// The parameter file in launch-configs/ that gives replay the demo node's settings for this
/// robot and input (checked by tests/ros_demo.rs).
fn replay_parameters(robot: DemoRobot, input: DemoInput) -> &'static str {
    match (robot, input) {
        (DemoRobot::Fanuc, DemoInput::JointAccelerations) => "launch-configs/fanuc.params.yaml",
        (DemoRobot::TwoTr, DemoInput::JointAccelerations) => "launch-configs/two_tr.params.yaml",
        (DemoRobot::Fanuc, DemoInput::JointStates) => {
            "launch-configs/fanuc_joint_states.params.yaml"
        }
        (DemoRobot::TwoTr, DemoInput::JointStates) => {
            "launch-configs/two_tr_joint_states.params.yaml"
        }
    }
}

/// What the simulated sensor publishes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DemoInput {
    /// `hodyn_msgs/JointAccelerations` on `joint_accelerations`, at the scenario's rate.
    JointAccelerations,
    /// `sensor_msgs/JointState` on `/joint_states` at 1 kHz: positions of a 20-bit encoder
    /// (as a robot's joint_state_broadcaster publishes them), fitted by the position estimator.
    JointStates,
}

/// The joint-state sensor: rate and encoder resolution.
const JOINT_STATE_RATE_HZ: f64 = 1000.0;
const ENCODER_BITS: u32 = 20;

/// Arguments of `hodyn demo`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Loopback only, on a private DDS domain unless ROS_DOMAIN_ID is set (then other ROS 2 tools on that
domain see /hodyn's topics). Ctrl-C ends it early, with the summary and a complete recording.

Examples:
  hodyn demo                                                  # 10 s, Fanuc arm, records demo.mcap
  hodyn demo --seconds 30 --robot two-tr --record two-tr-demo.mcap
  hodyn replay demo.mcap --config launch-configs/fanuc.params.yaml --out replay.mcap --expect demo.mcap
  hodyn demo --input joint-states --record js-demo.mcap       # a robot's /joint_states, 1 kHz
  hodyn replay js-demo.mcap --config launch-configs/fanuc_joint_states.params.yaml --out replay.mcap --expect js-demo.mcap")]
pub struct DemoArgs {
    /// How long to run (wall clock).
    #[arg(long, default_value_t = 10.0, value_name = "N", allow_negative_numbers = true,
          value_parser = super::values::positive_seconds)]
    pub seconds: f64,
    /// The simulated robot.
    #[arg(long, value_enum, default_value_t = DemoRobot::Fanuc)]
    pub robot: DemoRobot,
    /// What the simulated sensor publishes.
    #[arg(long, value_enum, default_value_t = DemoInput::JointAccelerations)]
    pub input: DemoInput,
    /// Where to record inputs and outputs.
    #[arg(long, default_value = "demo.mcap", value_name = "FILE.mcap")]
    pub record: PathBuf,
}

/// The DDS domain: ROS_DOMAIN_ID if set, else a private one (so the demo does not meet a robot
/// on domain 0), always with loopback-only discovery.
fn demo_dds() -> anyhow::Result<DdsEnvironment> {
    let from_env = DdsEnvironment::from_env()?;
    let domain_id = match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if !v.trim().is_empty() => from_env.domain_id,
        _ => 150 + (std::process::id() % 80) as u16,
    };
    Ok(DdsEnvironment {
        domain_id,
        discovery: DiscoveryRange::Localhost,
    })
}

fn format_opt(value: Option<f64>, unit: &str) -> String {
    match value {
        Some(v) => format!("{v:>9.3} {unit}"),
        None => format!("{:>9} {unit}", "—"),
    }
}

/// What the status line shows, from the node's own topics (the demo subscribes like any
/// other ROS 2 tool would).
#[derive(Clone, Debug, Default)]
struct Status {
    input_rate_hz: f64,
    latest_jerk: Option<f64>,
    latest_snap: Option<f64>,
    latest_e1: Option<f64>,
    latest_q_dot: Option<f64>,
    /// Largest |jerk| and |snap| of the first joint so far.
    peak_jerk: f64,
    peak_snap: f64,
    processing_p50_us: f64,
    processing_p99_us: f64,
}

/// The demo's subscriptions to the node's outputs.
struct Watch {
    derivatives: Subscription<JointHigherDerivatives>,
    energies: Subscription<AccelerationEnergies>,
    torques: Subscription<HigherOrderTorques>,
    diagnostics: Subscription<DiagnosticArray>,
}

fn subscribe<T: RosMessage + ros2_client::Message>(
    node: &mut Node,
    kind: OutputKind,
) -> anyhow::Result<Subscription<T>> {
    let qos = hodyn::ros::output_qos(kind.spec().qos);
    let name = Name::parse(kind.recorded_topic()).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let topic = node
        .create_topic(&name, dds::message_type_name::<T>(), &qos)
        .map_err(|e| anyhow::anyhow!("topic {}: {e:?}", kind.recorded_topic()))?;
    node.create_subscription::<T>(&topic, Some(qos))
        .map_err(|e| anyhow::anyhow!("subscribing to {}: {e:?}", kind.recorded_topic()))
}

impl Watch {
    fn new(node: &mut Node) -> anyhow::Result<Self> {
        Ok(Self {
            derivatives: subscribe(node, OutputKind::Derivatives)?,
            energies: subscribe(node, OutputKind::Energies)?,
            torques: subscribe(node, OutputKind::Torques)?,
            diagnostics: subscribe(node, OutputKind::Diagnostics)?,
        })
    }

    /// Takes everything that arrived since the last call into `s`.
    fn update(&self, s: &mut Status) {
        while let Ok(Some((d, _))) = self.derivatives.take() {
            s.latest_jerk = d.jerk.first().copied();
            s.latest_snap = d.snap.first().copied();
            s.peak_jerk = s.peak_jerk.max(s.latest_jerk.unwrap_or(0.0).abs());
            s.peak_snap = s.peak_snap.max(s.latest_snap.unwrap_or(0.0).abs());
        }
        while let Ok(Some((e, _))) = self.energies.take() {
            s.latest_e1 = Some(e.first_order);
        }
        while let Ok(Some((t, _))) = self.torques.take() {
            s.latest_q_dot = t.effort_first_derivative.first().copied();
        }
        while let Ok(Some((array, _))) = self.diagnostics.take() {
            let node_status = array
                .status
                .iter()
                .find(|st| st.name.starts_with("hodyn: node"));
            for kv in node_status.into_iter().flat_map(|st| &st.values) {
                let value = kv.value.parse().unwrap_or(0.0);
                match kv.key.as_str() {
                    "input_rate_hz" => s.input_rate_hz = value,
                    "processing_p50_us" => s.processing_p50_us = value,
                    "processing_p99_us" => s.processing_p99_us = value,
                    _ => {}
                }
            }
        }
    }
}

fn status_line(s: &Status) -> String {
    format!(
        "in {:>5.1} Hz | jerk {} | snap {} | E1 {} | Q' {} | processing p50 {:>6.1} µs, p99 {:>6.1} µs",
        s.input_rate_hz,
        format_opt(s.latest_jerk, "rad/s³"),
        format_opt(s.latest_snap, "rad/s⁴"),
        format_opt(s.latest_e1, "W"),
        format_opt(s.latest_q_dot, "N·m/s"),
        s.processing_p50_us,
        s.processing_p99_us,
    )
}

pub fn run(args: DemoArgs) -> anyhow::Result<ExitCode> {
    if !(args.seconds > 0.0 && args.seconds.is_finite()) {
        anyhow::bail!("--seconds {}: must be a positive number", args.seconds);
    }
    if hodyn::ros::transport::Rmw::from_env()? != hodyn::ros::transport::Rmw::Dds {
        anyhow::bail!(
            "RMW_IMPLEMENTATION={}: the demo runs on DDS only for now (its simulated sensor is \
             a DDS participant); `hodyn serve` runs on Zenoh (docs/zenoh.md)",
            hodyn::ros::transport::Rmw::ZENOH_NAME
        );
    }
    let dds = demo_dds()?;
    let (scenario, urdf, joint_names) = match args.robot {
        // The Fanuc model's joint is `j3`; the scenario's single joint is that one.
        DemoRobot::Fanuc => (Scenario::FanucRotation, FANUC_URDF, vec!["j3".to_owned()]),
        DemoRobot::TwoTr => (Scenario::TwoTr, TWO_TR_URDF, Scenario::TwoTr.joint_names()),
    };
    let synthesis = scenario.generate();
    // One loop of the motion without its last sample (equal to the first: rest).
    let cycle: Vec<Vec<f64>> = synthesis.samples[..synthesis.samples.len() - 1]
        .iter()
        .map(|s| s.acceleration.clone())
        .collect();
    let period_ns = synthesis.samples[1].stamp_ns - synthesis.samples[0].stamp_ns;
    let acceleration_period_s = match scenario {
        Scenario::TwoTr => 0.02,
        _ => synth::FANUC_DURATION_S / synth::FANUC_INTERVALS as f64,
    };
    let _ = period_ns;
    let cycle_s = cycle.len() as f64 * acceleration_period_s;
    let (period_s, input_parameters) = match args.input {
        DemoInput::JointAccelerations => (acceleration_period_s, Vec::new()),
        DemoInput::JointStates => (
            1.0 / JOINT_STATE_RATE_HZ,
            vec![
                (
                    "input.type".to_owned(),
                    ParameterValue::String("joint_states".into()),
                ),
                (
                    "position.resolution_bits".to_owned(),
                    ParameterValue::Integer(i64::from(ENCODER_BITS)),
                ),
            ],
        ),
    };

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    let record = args.record.clone();
    let seconds = args.seconds;
    println!(
        "hodyn demo: node /hodyn + simulated {} {} at {:.0} Hz on loopback, ROS_DOMAIN_ID={}, \
         {seconds} s, recording {}",
        match args.robot {
            DemoRobot::Fanuc => "Fanuc (fanuc-rotation)",
            DemoRobot::TwoTr => "2TR",
        },
        match args.input {
            DemoInput::JointAccelerations => "acceleration sensor",
            DemoInput::JointStates => "joint states (20-bit encoders)",
        },
        1.0 / period_s,
        dds.domain_id,
        record.display()
    );
    let result: anyhow::Result<(node::RunSummary, u64, Status)> = runtime.block_on(async {
        let (stop_node_tx, stop_node_rx) = tokio::sync::oneshot::channel::<()>();
        let node_task = tokio::spawn(node::run(
            NodeOptionsHodyn {
                ros_args: RosArgs::default(),
                config_files: Vec::new(),
                dds,
                extra_parameters: [
                    (
                        "robot_description".to_owned(),
                        ParameterValue::String(urdf.to_owned()),
                    ),
                    (
                        "record.path".to_owned(),
                        ParameterValue::String(record.display().to_string()),
                    ),
                ]
                .into_iter()
                .chain(input_parameters)
                .collect(),
            },
            hodyn::driver::pipeline_factory(),
            Box::pin(async move {
                let _ = stop_node_rx.await;
            }),
        ));

        // The simulated sensor: its own participant and node.
        let context = dds.new_context()?;
        let mut sensor = context
            .new_node(
                NodeName::new("/", "hodyn_demo_sensor").map_err(|e| anyhow::anyhow!("{e:?}"))?,
                NodeOptions::new().enable_rosout(false),
            )
            .map_err(|e| anyhow::anyhow!("creating the sensor node: {e:?}"))?;
        let spinner = sensor
            .spinner()
            .map_err(|e| anyhow::anyhow!("sensor spinner: {e:?}"))?;
        let sensor_spinner = tokio::spawn(spinner.spin());
        let watch = Watch::new(&mut sensor)?;
        let mut status = Status::default();
        let publisher = SensorPublisher::new(&mut sensor, args.input)?;
        // Start once the node listens (bounded wait), so the run begins with the motion's start.
        // Each wait is short and made anew: ros2-client 0.12.1's wait_for_subscription can miss
        // its wake-up (tests/ros_discovery.rs), but it checks the match table when created
        // (get_subscription_count would log an error per call until the first match).
        let listening_by = Instant::now() + Duration::from_secs(5);
        while Instant::now() < listening_by {
            if publisher
                .wait_for_subscription(&sensor, Duration::from_millis(50))
                .await
            {
                break;
            }
        }

        let terminal = std::io::stdout().is_terminal();
        let started = Instant::now();
        let mut ticker = tokio::time::interval(Duration::from_secs_f64(period_s));
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
        let mut last_status = Instant::now();
        let status_every = if terminal {
            Duration::from_millis(250)
        } else {
            Duration::from_secs(1)
        };
        let mut sent: u64 = 0;
        let interrupted = serve_signal();
        tokio::pin!(interrupted);
        while started.elapsed().as_secs_f64() < seconds {
            tokio::select! {
                _ = &mut interrupted => break,
                _ = ticker.tick() => {}
            }
            let t_s = sent as f64 * period_s;
            let stamp_ns = synth::START_STAMP_NS + (t_s * 1e9).round() as i64;
            let header = Header {
                stamp: Time::from_nanos(stamp_ns),
                frame_id: String::new(),
            };
            let published = match &publisher {
                SensorPublisher::Accelerations(p) => p
                    .publish(JointAccelerations {
                        header,
                        name: joint_names.clone(),
                        acceleration: cycle[sent as usize % cycle.len()].clone(),
                    })
                    .is_ok(),
                SensorPublisher::JointStates(p) => p
                    .publish(JointState {
                        header,
                        name: joint_names.clone(),
                        position: encoder_positions(scenario, cycle_s, t_s),
                        velocity: Vec::new(),
                        effort: Vec::new(),
                    })
                    .is_ok(),
            };
            if published {
                sent += 1;
            }
            if last_status.elapsed() >= status_every {
                last_status = Instant::now();
                watch.update(&mut status);
                let line = status_line(&status);
                if terminal {
                    print!("\r\x1b[2K{line}");
                } else {
                    println!("{line}");
                }
                let _ = std::io::stdout().flush();
            }
        }
        if terminal {
            println!();
        }
        // Let the last samples arrive, then stop the node (it finishes the recording).
        tokio::time::sleep(Duration::from_millis(200)).await;
        watch.update(&mut status);
        drop(watch);
        drop(publisher);
        drop(sensor);
        let _ = tokio::time::timeout(Duration::from_millis(500), sensor_spinner).await;
        let _ = stop_node_tx.send(());
        let summary = tokio::time::timeout(Duration::from_secs(10), node_task)
            .await
            .context("the node did not stop within 10 s")?
            .context("the node task failed")??;
        Ok((summary, sent, status))
    });
    let (summary, sent, status) = result?;
    runtime.shutdown_timeout(Duration::from_millis(500));
    println!("hodyn demo: summary");
    println!(
        "  samples: {sent} published by the sensor, {} received by the node, {} rejected",
        summary.received, summary.rejected
    );
    println!(
        "  outputs: {} messages published; processing per sample p50 {:.1} µs, p99 {:.1} µs",
        summary.published, summary.processing_p50_us, summary.processing_p99_us
    );
    println!(
        "  peak |jerk| {:.3} rad/s³, peak |snap| {:.3} rad/s⁴ (fanuc-rotation's exact peaks: \
         jerk {:.3}, snap {:.3})",
        status.peak_jerk,
        status.peak_snap,
        peak_of(scenario, 3),
        peak_of(scenario, 4)
    );
    if let Some(r) = &summary.recording {
        println!(
            "  recording: {} messages in {} ({} dropped); replay it from the repository root \
             with `hodyn replay {} --config {} --out replay.mcap --expect {}`",
            r.written,
            r.path.display(),
            r.dropped,
            r.path.display(),
            replay_parameters(args.robot, args.input),
            r.path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The simulated sensor's publisher, by `--input`.
enum SensorPublisher {
    Accelerations(ros2_client::Publisher<JointAccelerations>),
    JointStates(ros2_client::Publisher<JointState>),
}

impl SensorPublisher {
    fn new(sensor: &mut Node, input: DemoInput) -> anyhow::Result<Self> {
        let qos = dds::sensor_data_qos();
        let name = match input {
            DemoInput::JointAccelerations => "/joint_accelerations",
            DemoInput::JointStates => "/joint_states",
        };
        let name = Name::parse(name).map_err(|e| anyhow::anyhow!("{e:?}"))?;
        let type_name = match input {
            DemoInput::JointAccelerations => dds::message_type_name::<JointAccelerations>(),
            DemoInput::JointStates => dds::message_type_name::<JointState>(),
        };
        let topic = sensor
            .create_topic(&name, type_name, &qos)
            .map_err(|e| anyhow::anyhow!("sensor topic: {e:?}"))?;
        let failed = |e| anyhow::anyhow!("sensor publisher: {e:?}");
        Ok(match input {
            DemoInput::JointAccelerations => {
                Self::Accelerations(sensor.create_publisher(&topic, Some(qos)).map_err(failed)?)
            }
            DemoInput::JointStates => {
                Self::JointStates(sensor.create_publisher(&topic, Some(qos)).map_err(failed)?)
            }
        })
    }

    /// Whether the node's reader matched within `timeout`.
    async fn wait_for_subscription(&self, sensor: &Node, timeout: Duration) -> bool {
        match self {
            Self::Accelerations(p) => {
                tokio::time::timeout(timeout, p.wait_for_subscription(sensor))
                    .await
                    .is_ok()
            }
            Self::JointStates(p) => tokio::time::timeout(timeout, p.wait_for_subscription(sensor))
                .await
                .is_ok(),
        }
    }
}

/// The scenario's joint positions at `t_s`, the motion repeated every `cycle_s` from where the
/// last repetition ended (so positions stay continuous), read by a 20-bit encoder.
fn encoder_positions(scenario: Scenario, cycle_s: f64, t_s: f64) -> Vec<f64> {
    let repetitions = (t_s / cycle_s).floor();
    let (start, end) = (scenario.motion(0.0), scenario.motion(cycle_s));
    let quantum = std::f64::consts::TAU / 2f64.powi(ENCODER_BITS as i32);
    scenario
        .motion(t_s - repetitions * cycle_s)
        .iter()
        .zip(start.iter().zip(&end))
        .map(|(now, (first, last))| {
            let q = now[0] + repetitions * (last[0] - first[0]);
            (q / quantum).round() * quantum
        })
        .collect()
}

/// The largest |derivative `order`| of the scenario's first joint over one motion (dense scan).
fn peak_of(scenario: Scenario, order: usize) -> f64 {
    let duration = match scenario {
        Scenario::TwoTr => 2.0,
        _ => synth::FANUC_DURATION_S,
    };
    (0..=10_000)
        .map(|i| scenario.motion(duration * i as f64 / 10_000.0)[0][order].abs())
        .fold(0.0, f64::max)
}

async fn serve_signal() {
    super::serve::termination_signal().await;
}
