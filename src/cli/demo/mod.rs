//! `hodyn demo [--seconds N] [--robot fanuc|two-tr] [--input joint-accelerations|joint-states]`:
//! the live node plus a simulated sensor (its own DDS participant, or Zenoh session with
//! `RMW_IMPLEMENTATION=rmw_zenoh_cpp`) publishing a synthetic motion at real time — joint accelerations at the scenario's rate, or a robot's
//! `sensor_msgs/JointState` at 1 kHz with 20-bit encoder positions — both on loopback only,
//! with a one-line live status, a recording and a closing summary. Needs no ROS installation.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use hodyn::config::ParameterValue;
use hodyn::ros::dds::{DdsEnvironment, DiscoveryRange};
use hodyn::ros::node::{self, NodeOptionsHodyn};
use hodyn::ros::ros_args::RosArgs;
use hodyn::ros::transport::Rmw;

mod peer;
mod sensor;
mod status;

use peer::DemoPeer;

use sensor::{SensorMotion, SensorPublisher, peak_of};
use status::{Status, Watch, status_line};

const FANUC_URDF: &str = include_str!("../../../robots/fanuc_arm.urdf");
const TWO_TR_URDF: &str = include_str!("../../../robots/two_tr.urdf");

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
With RMW_IMPLEMENTATION=rmw_zenoh_cpp (a build with the `zenoh` feature) it runs on Zenoh, through
the router the session connects to (tcp/localhost:7447 unless ZENOH_CONFIG_OVERRIDE or
ZENOH_SESSION_CONFIG_URI say otherwise), starting its own router there when none answers.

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

/// The middleware the demo runs on, as `RMW_IMPLEMENTATION` chooses it for the node.
enum DemoTransport {
    Dds,
    /// The sensor's session config (the node's own, from the same environment) and the
    /// router both use, kept until the demo ends.
    #[cfg(feature = "zenoh")]
    Zenoh {
        config: Box<zenoh::Config>,
        router: Option<hodyn::ros::zenoh_router::DemoRouter>,
    },
}

impl DemoTransport {
    fn from_env() -> anyhow::Result<Self> {
        match Rmw::from_env()? {
            Rmw::Dds => Ok(Self::Dds),
            #[cfg(feature = "zenoh")]
            Rmw::Zenoh => {
                let config =
                    hodyn::ros::zenoh_node::session_config_from_vars(|v| std::env::var(v).ok())?;
                let router = hodyn::ros::zenoh_router::router_for_demo(&config)?;
                Ok(Self::Zenoh {
                    config: Box::new(config),
                    router,
                })
            }
        }
    }

    fn describe(&self) -> String {
        match self {
            Self::Dds => "on DDS (RustDDS), discovery on loopback only".into(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh { router, .. } => match router {
                Some(router) => format!("on Zenoh through {}", router.describe()),
                None => "on Zenoh, routed as the session config says".into(),
            },
        }
    }

    /// The sensor-and-watch node on this middleware.
    fn peer(&self, dds: &DdsEnvironment) -> anyhow::Result<DemoPeer> {
        match self {
            Self::Dds => DemoPeer::dds(dds),
            #[cfg(feature = "zenoh")]
            Self::Zenoh { config, .. } => DemoPeer::zenoh(dds.domain_id, (**config).clone()),
        }
    }
}

pub fn run(args: DemoArgs) -> anyhow::Result<ExitCode> {
    if !(args.seconds > 0.0 && args.seconds.is_finite()) {
        anyhow::bail!("--seconds {}: must be a positive number", args.seconds);
    }
    let dds = demo_dds()?;
    let transport = DemoTransport::from_env()?;
    let motion = SensorMotion::new(args.robot, args.input);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    println!(
        "hodyn demo: node /hodyn + simulated {} {} at {:.0} Hz on loopback, ROS_DOMAIN_ID={}, \
         {} s, recording {}",
        match args.robot {
            DemoRobot::Fanuc => "Fanuc (fanuc-rotation)",
            DemoRobot::TwoTr => "2TR",
        },
        match args.input {
            DemoInput::JointAccelerations => "acceleration sensor",
            DemoInput::JointStates => "joint states (20-bit encoders)",
        },
        1.0 / motion.period_s,
        dds.domain_id,
        args.seconds,
        args.record.display()
    );
    println!("hodyn demo: {}", transport.describe());
    let (summary, sent, status) =
        runtime.block_on(run_node_and_sensor(&args, dds, &transport, &motion))?;
    runtime.shutdown_timeout(Duration::from_millis(500));
    print_summary(&args, &motion, &summary, sent, &status);
    Ok(ExitCode::SUCCESS)
}

/// The node's parameters beyond the defaults: the robot, the recording and the input.
fn node_parameters(args: &DemoArgs) -> Vec<(String, ParameterValue)> {
    let urdf = match args.robot {
        DemoRobot::Fanuc => FANUC_URDF,
        DemoRobot::TwoTr => TWO_TR_URDF,
    };
    let mut parameters = vec![
        (
            "robot_description".to_owned(),
            ParameterValue::String(urdf.to_owned()),
        ),
        (
            "record.path".to_owned(),
            ParameterValue::String(args.record.display().to_string()),
        ),
    ];
    if args.input == DemoInput::JointStates {
        parameters.extend([
            (
                "input.type".to_owned(),
                ParameterValue::String("joint_states".into()),
            ),
            (
                "position.resolution_bits".to_owned(),
                ParameterValue::Integer(i64::from(ENCODER_BITS)),
            ),
        ]);
    }
    parameters
}

/// Starts the node, then the sensor; publishes for `--seconds` (or until Ctrl-C); stops both.
/// Returns the node's summary, the samples sent and the last status.
async fn run_node_and_sensor(
    args: &DemoArgs,
    dds: DdsEnvironment,
    transport: &DemoTransport,
    motion: &SensorMotion,
) -> anyhow::Result<(node::RunSummary, u64, Status)> {
    let (stop_node_tx, stop_node_rx) = tokio::sync::oneshot::channel::<()>();
    let mut sensor = transport.peer(&dds)?;
    let node_task = tokio::spawn(node::run(
        NodeOptionsHodyn {
            ros_args: RosArgs::default(),
            config_files: Vec::new(),
            dds,
            extra_parameters: node_parameters(args),
        },
        hodyn::driver::pipeline_factory(),
        Box::pin(async move {
            let _ = stop_node_rx.await;
        }),
    ));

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
    let sent = publish_for(args.seconds, motion, &publisher, &watch, &mut status).await;

    // Let the last samples arrive, then stop the node (it finishes the recording).
    tokio::time::sleep(Duration::from_millis(200)).await;
    watch.update(&mut status);
    drop(watch);
    drop(publisher);
    sensor.stop().await;
    let _ = stop_node_tx.send(());
    let summary = tokio::time::timeout(Duration::from_secs(10), node_task)
        .await
        .context("the node did not stop within 10 s")?
        .context("the node task failed")??;
    Ok((summary, sent, status))
}

/// Publishes the motion in real time for `seconds` (or until Ctrl-C), redrawing the status line
/// (4 Hz on a terminal, once a second into a pipe). Returns the samples sent.
async fn publish_for(
    seconds: f64,
    motion: &SensorMotion,
    publisher: &SensorPublisher,
    watch: &Watch,
    status: &mut Status,
) -> u64 {
    let terminal = std::io::stdout().is_terminal();
    let started = Instant::now();
    let mut ticker = tokio::time::interval(Duration::from_secs_f64(motion.period_s));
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
        if motion.publish(publisher, sent) {
            sent += 1;
        }
        if last_status.elapsed() >= status_every {
            last_status = Instant::now();
            watch.update(status);
            let line = status_line(status);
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
    sent
}

fn print_summary(
    args: &DemoArgs,
    motion: &SensorMotion,
    summary: &node::RunSummary,
    sent: u64,
    status: &Status,
) {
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
        peak_of(motion.scenario, 3),
        peak_of(motion.scenario, 4)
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
}

async fn serve_signal() {
    super::serve::termination_signal().await;
}
