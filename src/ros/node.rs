//! The live node: one DDS participant, the subscription to `joint_accelerations`, a publisher
//! per output topic, the three hodyn services, the parameter services, `/diagnostics` at 1 Hz
//! wall clock and the optional recording.
//!
//! The input samples are handled on their own OS thread, which blocks on the DDS reader (mio)
//! and processes and publishes each sample itself: no async runtime between the RustDDS event
//! loop and the core (the tokio wake-up was the largest stage of the node's latency). Services,
//! parameters, the robot description and diagnostics stay in one tokio task (a `select!`
//! loop). Both sides share the core under one lock ([`Processing`]), so a service call or a
//! model change lands between two samples. The core is behind [`Core`] so the transport can be
//! tested on its own.

use std::future::Future;
use std::path::PathBuf;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::qos::History;
use ros2_client::{
    Node, NodeOptions, Publisher, ServiceMapping, ServiceTypeName, log::LogLevel, rosout,
};

use super::affinity;
use super::dds::{self, DdsEnvironment, NameResolver};
use super::input::InputHandle;
pub use super::input::InputPath;
use super::params::{Change, ParameterSet};
use super::recorder::{Recorder, RecordingSummary};
use super::ros_args::RosArgs;
use crate::bag::schema::QosProfile as BagQos;
use crate::config::{HodynConfig, InputQos, ParameterValue, params_file};
use crate::dynamics::{Model, ModelConfig};
use crate::msgs::builtin_interfaces::msg::Time;
use crate::msgs::diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives,
    SegmentArray,
};
use crate::msgs::hodyn_msgs::srv::{
    Evaluate_Request, Evaluate_Response, GetSegments_Request, GetSegments_Response, Reset_Request,
    Reset_Response,
};
use crate::msgs::sensor_msgs::msg::JointState;
use crate::msgs::std_msgs::msg::{Header, String as RosString};
use crate::msgs::{self, RosMessage};

/// Topic names, relative to the node's namespace (DESIGN.md §4).
pub mod topics {
    pub const INPUT: &str = "joint_accelerations";
    pub const DERIVATIVES: &str = "joint_higher_derivatives";
    pub const ENERGIES: &str = "acceleration_energies";
    pub const TORQUES: &str = "higher_order_torques";
    pub const JOINT_STATE: &str = "estimated_joint_states";
    pub const SEGMENTS: &str = "segments";
    pub const DIAGNOSTICS: &str = "/diagnostics";
    /// Relative, as robot_state_publisher publishes it: `/arm1/robot_description` in
    /// namespace `/arm1` (remappable with `-r robot_description:=...`).
    pub const ROBOT_DESCRIPTION: &str = "robot_description";
}

/// One output message of the core (the pipeline's output type).
pub use crate::pipeline::Output as Published;

/// The processing core as the node uses it (the pipeline in the binary; a stand-in in tests).
pub trait Core: Send {
    /// Processes one sample; on rejection returns the reason (the core counts it).
    fn process(
        &mut self,
        input: &JointAccelerations,
        out: &mut Vec<Published>,
    ) -> Result<(), String>;
    /// Emits what is still pending at the end of the input.
    fn finish(&mut self, out: &mut Vec<Published>);
    fn reset(&mut self, request: &Reset_Request) -> Reset_Response;
    fn evaluate(&self, request: &Evaluate_Request) -> Evaluate_Response;
    fn get_segments(&self, request: &GetSegments_Request) -> GetSegments_Response;
    /// The core's counters as a diagnostic status.
    fn diagnostic_status(&self) -> DiagnosticStatus;
    /// A new `input.max_gap` (s) while running.
    fn set_max_gap(&mut self, max_gap_s: f64) -> Result<(), String>;
    /// Counts an input sample that could not be decoded.
    fn reject_malformed(&mut self, _message: &str) {}
    /// A new robot model while running, applied from the next sample on; on error (e.g. other
    /// joints) the old model stays and the error is the reason.
    fn set_model(&mut self, _model: Model) -> Result<(), String> {
        Err("this processing core cannot change its robot model while running".into())
    }
}

/// Builds the core once the configuration and the robot model (if any) are known.
pub type CoreFactory =
    Box<dyn Fn(&HodynConfig, Option<Model>) -> Result<Box<dyn Core>, String> + Send + Sync>;

/// Why the node could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Dds(#[from] dds::DdsError),
    #[error(transparent)]
    Params(#[from] params_file::ParamsFileError),
    #[error(transparent)]
    Parameter(#[from] crate::config::ParameterError),
    #[error("robot model: {0}")]
    Model(String),
    #[error("processing core: {0}")]
    Core(String),
    #[error("recording: {0}")]
    Recording(#[from] crate::bag::BagError),
    #[error("creating {what}: {message}")]
    Create { what: String, message: String },
    #[error(transparent)]
    Affinity(#[from] affinity::AffinityError),
}

fn create_err(what: impl Into<String>) -> impl FnOnce(ros2_client::CreateError) -> NodeError {
    let what = what.into();
    move |e| NodeError::Create {
        what,
        message: format!("{e:?}"),
    }
}

/// Start-up options of [`run`].
pub struct NodeOptionsHodyn {
    pub ros_args: RosArgs,
    /// `--config` files, applied before `--params-file` files.
    pub config_files: Vec<PathBuf>,
    pub dds: DdsEnvironment,
    /// Shared live figures (for `hodyn demo`'s status line).
    pub live: Option<Arc<Mutex<LiveStatus>>>,
    /// Lets a caller see the effective configuration before the core exists (demo).
    pub extra_parameters: Vec<(String, ParameterValue)>,
}

/// The latest values, for a status line.
#[derive(Clone, Debug, Default)]
pub struct LiveStatus {
    pub received: u64,
    pub rejected: u64,
    pub input_rate_hz: f64,
    pub latest_jerk: Option<f64>,
    pub latest_snap: Option<f64>,
    pub latest_e1: Option<f64>,
    pub latest_q_dot: Option<f64>,
    /// Largest |jerk| and |snap| of the first joint so far.
    pub peak_jerk: f64,
    pub peak_snap: f64,
    /// Receive → all outputs published, last sample (µs).
    pub latest_latency_us: Option<f64>,
    pub processing_p50_us: f64,
    pub processing_p99_us: f64,
    pub recorded: u64,
    pub spline_only: Option<bool>,
}

/// What a finished run did.
#[derive(Clone, Debug, Default)]
pub struct RunSummary {
    pub received: u64,
    pub rejected: u64,
    pub published: u64,
    pub publish_errors: u64,
    /// Service requests (any of the node's services) that could not be decoded.
    pub undecodable_requests: u64,
    pub recording: Option<RecordingSummary>,
    pub processing_p50_us: f64,
    pub processing_p99_us: f64,
    /// Where an input sample's time goes, p50/p99 (µs) per stage, in order: see [`Stages`].
    pub stages: Vec<StageSummary>,
}

/// One stage of an input sample's way through the node.
#[derive(Clone, Debug, PartialEq)]
pub struct StageSummary {
    pub name: &'static str,
    pub p50_us: f64,
    pub p99_us: f64,
}

/// Per-sample stage times (ns) of the input path, for the closing summary and benchmarks.
/// `dds_receive`: the publisher's source timestamp → RustDDS's event loop takes up the DATA
/// message (its receive timestamp; wall clock, both on this machine); `wake`: → the input path
/// has the sample (the cache insert, the reader's notification, the thread wake-up, `take`);
/// `process`: the core; `publish`: every output handed to DDS.
struct Stages {
    rings: [TimingRing; 4],
}

impl Stages {
    const NAMES: [&'static str; 4] = ["dds_receive", "wake", "process", "publish"];

    fn new() -> Self {
        Self {
            rings: std::array::from_fn(|_| TimingRing::new()),
        }
    }

    fn summary(&mut self) -> Vec<StageSummary> {
        Self::NAMES
            .iter()
            .zip(&mut self.rings)
            .map(|(name, ring)| {
                let (p50_us, p99_us) = ring.percentiles_us();
                StageSummary {
                    name,
                    p50_us,
                    p99_us,
                }
            })
            .collect()
    }
}

/// Wall clock, ns since the Unix epoch (RustDDS's timestamps are on this clock).
pub(super) fn wall_clock_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

/// Node name, namespace and the merged parameter values from params files and `-p`.
pub fn startup_parameters(
    ros_args: &RosArgs,
    config_files: &[PathBuf],
    extra: &[(String, ParameterValue)],
) -> Result<(NameResolver, Vec<(String, ParameterValue)>), NodeError> {
    let node_name = ros_args.node_name.clone().unwrap_or_else(|| "hodyn".into());
    let namespace = ros_args.namespace.clone().unwrap_or_else(|| "/".into());
    let resolver = NameResolver::new(&namespace, &node_name, &ros_args.remaps);
    let fqn = resolver.node_fqn();
    let mut values: Vec<(String, ParameterValue)> = extra.to_vec();
    for file in config_files.iter().chain(&ros_args.params_files) {
        values.extend(params_file::read(file, &fqn)?);
    }
    values.extend(ros_args.parameters.iter().cloned());
    Ok((resolver, values))
}

/// The service wire format: the parameter, else RMW_IMPLEMENTATION.
pub fn service_mapping(parameter: &str, rmw_implementation: Option<&str>) -> ServiceMapping {
    match parameter {
        "enhanced" => ServiceMapping::Enhanced,
        "cyclone" => ServiceMapping::Cyclone,
        _ if rmw_implementation.is_some_and(|r| r.trim() == "rmw_cyclonedds_cpp") => {
            ServiceMapping::Cyclone
        }
        _ => ServiceMapping::Enhanced,
    }
}

/// The robot model's (source, URDF text) from `robot_description_file` or the
/// `robot_description` parameter; None when neither is set (the latched topic may bring one).
fn startup_model_text(config: &HodynConfig) -> Result<Option<(String, String)>, NodeError> {
    if !config.robot_description_file.is_empty() {
        let text = std::fs::read_to_string(&config.robot_description_file).map_err(|e| {
            NodeError::Model(format!(
                "{}: cannot read: {e}",
                config.robot_description_file
            ))
        })?;
        Ok(Some((config.robot_description_file.clone(), text)))
    } else if !config.robot_description.is_empty() {
        Ok(Some((
            "parameter robot_description".into(),
            config.robot_description.clone(),
        )))
    } else {
        Ok(None)
    }
}

/// The processing core for the configuration, on the model from (source, URDF text) if any.
fn build_core(
    factory: &CoreFactory,
    config: &HodynConfig,
    text: Option<&(String, String)>,
) -> Result<Box<dyn Core>, NodeError> {
    let model = match text {
        Some((source, urdf)) => Some(
            model_from_urdf(urdf, config)
                .map_err(|e| NodeError::Model(format!("{source}: {e}")))?,
        ),
        None => None,
    };
    factory(config, model).map_err(NodeError::Core)
}

/// Builds the robot model from URDF text with the configuration's joints and gravity.
pub fn model_from_urdf(urdf: &str, config: &HodynConfig) -> Result<Model, String> {
    let model_config = ModelConfig {
        joints: (!config.joints.is_empty()).then(|| config.joints.clone()),
        gravity: config.gravity,
        ..ModelConfig::default()
    };
    Model::from_urdf_str(urdf, &model_config).map_err(|e| e.to_string())
}

/// The output publishers, indexed by [`Published::kind`]. Each message is encoded once: the
/// same bytes are published and (with a recorder) recorded.
struct Outputs {
    writers: [Publisher<dds::EncodedCdr>; 6],
    /// Recording topic names, in the order of [`Published::TOPICS`]: `/<topic>` whatever the
    /// node's namespace, as `hodyn replay` writes its outputs, so `hodyn replay live.mcap
    /// --expect live.mcap` compares like with like.
    names: [String; 6],
    /// The encoding buffer, reused while nothing keeps the bytes (RustDDS copies them during
    /// `publish`, so the Arc is unique again when it returns).
    scratch: Arc<Vec<u8>>,
    errors: u64,
    count: u64,
}

impl Outputs {
    /// Encodes and publishes `p`; with `keep`, returns the encoded bytes (for the recorder).
    fn publish(&mut self, p: &Published, keep: bool) -> Option<Vec<u8>> {
        let buffer = Arc::make_mut(&mut self.scratch);
        buffer.clear();
        let encoded = match p {
            Published::Derivatives(m) => msgs::encode_cdr_into(m, buffer),
            Published::Energies(m) => msgs::encode_cdr_into(m, buffer),
            Published::Torques(m) => msgs::encode_cdr_into(m, buffer),
            Published::JointState(m) => msgs::encode_cdr_into(m, buffer),
            Published::Segments(m) => msgs::encode_cdr_into(m, buffer),
            Published::Diagnostics(m) => msgs::encode_cdr_into(m, buffer),
        };
        self.count += 1;
        if encoded.is_err() {
            self.errors += 1;
            return None;
        }
        let payload = dds::EncodedCdr(Arc::clone(&self.scratch));
        if self.writers[p.kind()].publish(payload).is_err() {
            self.errors += 1;
        }
        keep.then(|| std::mem::take(Arc::make_mut(&mut self.scratch)))
    }
}

/// Processing times of the recent samples (ns), for p50/p99.
struct TimingRing {
    values: Vec<u64>,
    next: usize,
    scratch: Vec<u64>,
}

impl TimingRing {
    const CAPACITY: usize = 8192;

    fn new() -> Self {
        Self {
            values: Vec::with_capacity(Self::CAPACITY),
            next: 0,
            scratch: Vec::with_capacity(Self::CAPACITY),
        }
    }

    fn push(&mut self, ns: u64) {
        if self.values.len() < Self::CAPACITY {
            self.values.push(ns);
        } else {
            self.values[self.next] = ns;
        }
        self.next = (self.next + 1) % Self::CAPACITY;
    }

    /// (p50, p99) in µs.
    fn percentiles_us(&mut self) -> (f64, f64) {
        if self.values.is_empty() {
            return (0.0, 0.0);
        }
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.values);
        self.scratch.sort_unstable();
        let at = |q: f64| {
            let i = ((self.scratch.len() - 1) as f64 * q).round() as usize;
            self.scratch[i] as f64 / 1e3
        };
        (at(0.5), at(0.99))
    }
}

/// The demo's status line: the latest derivatives, E1 and Q' of the first joint.
fn update_live_outputs(live: &Mutex<LiveStatus>, out: &[Published]) {
    let Ok(mut l) = live.lock() else { return };
    for p in out {
        match p {
            Published::Derivatives(d) => {
                l.latest_jerk = d.jerk.first().copied();
                l.latest_snap = d.snap.first().copied();
                l.peak_jerk = l.peak_jerk.max(l.latest_jerk.unwrap_or(0.0).abs());
                l.peak_snap = l.peak_snap.max(l.latest_snap.unwrap_or(0.0).abs());
            }
            Published::Energies(e) => l.latest_e1 = Some(e.first_order),
            Published::Torques(t) => {
                l.latest_q_dot = t.effort_first_derivative.first().copied();
            }
            _ => {}
        }
    }
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: value.to_string(),
    }
}

/// Runs the node until `shutdown` completes, then finishes the core's pending outputs and the
/// recording.
pub async fn run(
    options: NodeOptionsHodyn,
    factory: CoreFactory,
    shutdown: Pin<Box<dyn Future<Output = ()> + Send>>,
) -> Result<RunSummary, NodeError> {
    let (resolver, values) = startup_parameters(
        &options.ros_args,
        &options.config_files,
        &options.extra_parameters,
    )?;
    let (mut parameters, config) = ParameterSet::new(&values)?;
    let mapping_parameter = match parameters.get("services.mapping") {
        Some(ParameterValue::String(s)) => s.clone(),
        _ => "auto".into(),
    };
    let mapping = service_mapping(
        &mapping_parameter,
        std::env::var("RMW_IMPLEMENTATION").ok().as_deref(),
    );
    let use_sim_time = matches!(
        parameters.get("use_sim_time"),
        Some(ParameterValue::Bool(true))
    );

    // Before the participant exists, so that its threads inherit the affinity.
    let cpu_affinity = parameters.cpu_affinity()?;
    affinity::pin_process_threads(&cpu_affinity)?;
    if !cpu_affinity.is_empty() {
        tracing::info!("cpu_affinity: the node's threads run on CPUs {cpu_affinity:?}");
    }

    // The robot model from the file or the parameter, and the core built on it, before any DDS
    // entity exists: a bad path or URDF is then one clear error, not one after the
    // participant's shutdown messages.
    let model_text = startup_model_text(&config)?;
    let core = match &model_text {
        Some(text) => Some(build_core(&factory, &config, Some(text))?),
        None => None, // built at the first sample or request, on a model from the topic if any
    };
    let model_source = model_text.as_ref().map(|(source, _)| source.clone());

    let context = options.dds.new_context()?;
    let mut node: Node = context
        .new_node(
            resolver.ros_node_name()?,
            NodeOptions::new()
                .enable_rosout(true)
                .start_parameter_services(false),
        )
        .map_err(|e| NodeError::Create {
            what: format!("node {}", resolver.node_fqn()),
            message: format!("{e:?}"),
        })?;
    if use_sim_time {
        node.set_parameter("use_sim_time", ros2_client::ParameterValue::Boolean(true))
            .map_err(|message| NodeError::Create {
                what: "use_sim_time".into(),
                message,
            })?;
    }
    let spinner = node.spinner().map_err(create_err("the node's spinner"))?;
    let spinner_task = tokio::spawn(spinner.spin());

    let reliable = dds::reliable_qos();
    let input_qos = match config.input_qos {
        InputQos::SensorData => dds::sensor_data_qos(),
        // A deeper reader history than the outputs' 10 (see RELIABLE_INPUT_DEPTH).
        InputQos::Reliable => reliable.clone().history(History::KeepLast {
            depth: dds::RELIABLE_INPUT_DEPTH,
        }),
    };

    // Topics.
    macro_rules! topic {
        ($name:expr, $t:ty, $qos:expr) => {{
            let resolved = resolver.ros_name($name)?;
            node.create_topic(&resolved, dds::message_type_name::<$t>(), $qos)
                .map_err(create_err(format!("topic {}", resolver.resolve($name))))?
        }};
    }
    let input_topic = topic!(topics::INPUT, JointAccelerations, &input_qos);
    let input = node
        .create_subscription::<JointAccelerations>(&input_topic, Some(input_qos.clone()))
        .map_err(create_err("the input subscription"))?;
    macro_rules! out {
        ($name:expr, $t:ty) => {{
            let t = topic!($name, $t, &reliable);
            node.create_publisher::<dds::EncodedCdr>(&t, Some(reliable.clone()))
                .map_err(create_err(format!("publisher {}", resolver.resolve($name))))?
        }};
    }
    // In the order of Published::TOPICS (kind()).
    let outputs = Outputs {
        writers: [
            out!(topics::DERIVATIVES, JointHigherDerivatives),
            out!(topics::ENERGIES, AccelerationEnergies),
            out!(topics::TORQUES, HigherOrderTorques),
            out!(topics::JOINT_STATE, JointState),
            out!(topics::SEGMENTS, SegmentArray),
            out!(topics::DIAGNOSTICS, DiagnosticArray),
        ],
        names: Published::TOPICS.map(|n| format!("/{}", n.trim_start_matches('/'))),
        scratch: Arc::new(Vec::with_capacity(4096)),
        errors: 0,
        count: 0,
    };

    // Services.
    macro_rules! server {
        ($name:expr, $pkg:expr, $srv:expr, $req:ty, $resp:ty) => {{
            let resolved = resolver.ros_name($name)?;
            node.create_server::<$req, $resp>(
                mapping,
                &resolved,
                &ServiceTypeName::new($pkg, $srv),
                super::qos::service_request_qos(),
                reliable.clone(),
            )
            .map_err(create_err(format!("service {}", resolver.resolve($name))))?
        }};
    }
    let evaluate = server!(
        "~/evaluate",
        "hodyn_msgs",
        "Evaluate",
        Evaluate_Request,
        Evaluate_Response
    );
    let get_segments = server!(
        "~/get_segments",
        "hodyn_msgs",
        "GetSegments",
        GetSegments_Request,
        GetSegments_Response
    );
    let reset = server!(
        "~/reset",
        "hodyn_msgs",
        "Reset",
        Reset_Request,
        Reset_Response
    );
    use ros2_client::rcl_interfaces as rcl;
    let p_list = server!(
        "~/list_parameters",
        "rcl_interfaces",
        "ListParameters",
        rcl::ListParametersRequest,
        rcl::ListParametersResponse
    );
    let p_get = server!(
        "~/get_parameters",
        "rcl_interfaces",
        "GetParameters",
        rcl::GetParametersRequest,
        rcl::GetParametersResponse
    );
    let p_types = server!(
        "~/get_parameter_types",
        "rcl_interfaces",
        "GetParameterTypes",
        rcl::GetParameterTypesRequest,
        rcl::GetParameterTypesResponse
    );
    let p_set = server!(
        "~/set_parameters",
        "rcl_interfaces",
        "SetParameters",
        rcl::SetParametersRequest,
        rcl::SetParametersResponse
    );
    let p_set_atomic = server!(
        "~/set_parameters_atomically",
        "rcl_interfaces",
        "SetParametersAtomically",
        rcl::SetParametersRequest,
        rcl::SetParametersAtomicallyResponse
    );
    let p_describe = server!(
        "~/describe_parameters",
        "rcl_interfaces",
        "DescribeParameters",
        rcl::DescribeParametersRequest,
        rcl::DescribeParametersResponse
    );

    // Without a model from the file or the parameter: the latched topic (whichever comes first:
    // a description that arrives after the first sample is too late for this run).
    let description_topic = resolver.resolve(topics::ROBOT_DESCRIPTION);
    let description_sub = if model_text.is_none() {
        let t = topic!(topics::ROBOT_DESCRIPTION, RosString, &dds::latched_qos());
        Some(
            node.create_subscription::<RosString>(&t, Some(dds::latched_qos()))
                .map_err(create_err(format!("the {description_topic} subscription")))?,
        )
    } else {
        None
    };

    // Recording.
    let recorder = if config.record_path.is_empty() {
        None
    } else {
        // A path that cannot be written stops the recording, not the node (see recorder.rs).
        let rec = Recorder::start(std::path::Path::new(&config.record_path));
        let input_bag_qos = match config.input_qos {
            InputQos::SensorData => BagQos::SENSOR_DATA,
            InputQos::Reliable => BagQos::RELIABLE,
        };
        rec.add_topic::<JointAccelerations>(&resolver.resolve(topics::INPUT), input_bag_qos);
        rec.add_topic::<JointHigherDerivatives>(&outputs.names[0], BagQos::RELIABLE);
        rec.add_topic::<AccelerationEnergies>(&outputs.names[1], BagQos::RELIABLE);
        rec.add_topic::<HigherOrderTorques>(&outputs.names[2], BagQos::RELIABLE);
        rec.add_topic::<JointState>(&outputs.names[3], BagQos::RELIABLE);
        rec.add_topic::<SegmentArray>(&outputs.names[4], BagQos::RELIABLE);
        rec.add_topic::<DiagnosticArray>(&outputs.names[5], BagQos::RELIABLE);
        match rec.stats().failure() {
            None => rosout!(node, LogLevel::Info, "recording to {}", config.record_path),
            Some(failure) => rosout!(
                node,
                LogLevel::Error,
                "recording stopped, outputs continue: {failure}"
            ),
        }
        Some(rec)
    };
    let input_topic_name = resolver.resolve(topics::INPUT);
    let input_path = InputPath::choose(config.input_wait);

    rosout!(
        node,
        LogLevel::Info,
        "{} ready: input {} ({}, {}), services {} ({:?} mapping), domain {}",
        resolver.node_fqn(),
        input_topic_name,
        match config.input_qos {
            InputQos::SensorData => "sensor_data",
            InputQos::Reliable => "reliable",
        },
        input_path.describe(),
        resolver.resolve("~/evaluate"),
        mapping,
        options.dds.domain_id
    );

    // Said at start-up when the file could not be created.
    let mut said_recording_failure = recorder
        .as_ref()
        .is_some_and(|r| r.stats().failure().is_some());
    let (to_node, mut from_input) = tokio::sync::mpsc::unbounded_channel::<FromInput>();
    let state = Arc::new(Mutex::new(Processing {
        core,
        config,
        model_text,
        factory,
        outputs,
        recorder,
        out: Vec::with_capacity(16),
        to_record: Vec::with_capacity(16),
        timing: TimingRing::new(),
        stages: Stages::new(),
        received: 0,
        rejected: 0,
        last_input_log_ns: 0,
        said_spline_only: false,
        live: options.live.clone(),
        input_topic_name: input_topic_name.clone(),
        to_node: to_node.clone(),
    }));
    if let Some(source) = model_source {
        rosout!(node, LogLevel::Info, "robot model from {source}");
    }
    let input_handle = InputHandle::start(input_path, input, Arc::clone(&state), to_node)?;

    let mut shutdown = shutdown;
    let mut evaluate_stream = evaluate.receive_request_stream();
    let mut get_segments_stream = get_segments.receive_request_stream();
    let mut reset_stream = reset.receive_request_stream();
    let mut p_list_stream = p_list.receive_request_stream();
    let mut p_get_stream = p_get.receive_request_stream();
    let mut p_types_stream = p_types.receive_request_stream();
    let mut p_set_stream = p_set.receive_request_stream();
    let mut p_set_atomic_stream = p_set_atomic.receive_request_stream();
    let mut p_describe_stream = p_describe.receive_request_stream();
    let mut description_stream = description_sub.as_ref().map(|s| Box::pin(s.async_stream()));
    let mut diagnostics_timer = tokio::time::interval(Duration::from_secs(1));
    diagnostics_timer.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);

    let mut received_at_last_report: u64 = 0;
    let mut last_report = Instant::now();
    // Robot descriptions applied after the first (on the topic) and the last one refused.
    let mut model_changes: u64 = 0;
    let mut undecodable = UndecodableRequests::default();
    let mut model_rejection: Option<String> = None;
    // An error that stops the node (from the input path or a core that cannot be built); the
    // input path is stopped before it is returned.
    let mut fatal: Option<NodeError> = None;

    async fn next_opt<S: futures::Stream + Unpin>(s: &mut Option<S>) -> Option<S::Item> {
        match s {
            Some(s) => s.next().await,
            None => std::future::pending().await,
        }
    }

    // Services, parameters, the robot description and diagnostics; the samples are handled
    // by the input path (see InputHandle), both under the one lock of `state`.
    loop {
        tokio::select! {
            biased;
            () = &mut shutdown => break,
            message = from_input.recv() => match message {
                Some(FromInput::Log(level, text)) => rosout!(node, level, "{text}"),
                Some(FromInput::Failed(e)) => {
                    fatal = Some(e);
                    break;
                }
                None => break,
            },
            req = evaluate_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/evaluate", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    // The lock ends with this statement, before the reply is sent.
                    let answered = lock(&state).ensure_core().map(|c| c.evaluate(&req));
                    match answered {
                        Ok(resp) => {
                            if let Err(e) = evaluate.send_response(id, resp) {
                                rosout!(node, LogLevel::Warn, "~/evaluate: reply failed: {e:?}");
                            }
                        }
                        Err(e) => {
                            fatal = Some(e);
                            break;
                        }
                    }
                }
            }
            req = get_segments_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/get_segments", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    // The lock ends with this statement, before the reply is sent.
                    let answered = lock(&state).ensure_core().map(|c| c.get_segments(&req));
                    match answered {
                        Ok(resp) => {
                            if let Err(e) = get_segments.send_response(id, resp) {
                                rosout!(node, LogLevel::Warn, "~/get_segments: reply failed: {e:?}");
                            }
                        }
                        Err(e) => {
                            fatal = Some(e);
                            break;
                        }
                    }
                }
            }
            req = reset_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/reset", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    // The lock ends with this statement, before the reply is sent.
                    let answered = lock(&state).ensure_core().map(|c| c.reset(&req));
                    match answered {
                        Ok(resp) => {
                            rosout!(node, LogLevel::Info, "~/reset: {}", if resp.success { "done" } else { resp.message.as_str() });
                            if let Err(e) = reset.send_response(id, resp) {
                                rosout!(node, LogLevel::Warn, "~/reset: reply failed: {e:?}");
                            }
                        }
                        Err(e) => {
                            fatal = Some(e);
                            break;
                        }
                    }
                }
            }
            req = p_list_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/list_parameters", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    let _ = p_list.send_response(id, parameters.handle_list(&req));
                }
            }
            req = p_get_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/get_parameters", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    let _ = p_get.send_response(id, parameters.handle_get(&req));
                }
            }
            req = p_types_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/get_parameter_types", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    let _ = p_types.send_response(id, parameters.handle_get_types(&req));
                }
            }
            req = p_describe_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/describe_parameters", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    let _ = p_describe.send_response(id, parameters.handle_describe(&req));
                }
            }
            req = p_set_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/set_parameters", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    let (mut resp, changes) = parameters.handle_set(req);
                    {
                        let mut guard = lock(&state);
                        let st = &mut *guard;
                        for change in &changes {
                            if let Err(reason) = apply_change(&node, change, &mut st.config, st.core.as_deref_mut()) {
                                parameters.restore(&change.name, change.old.clone());
                                if let Some(r) = resp.results.get_mut(change.index) {
                                    r.successful = false;
                                    r.reason = reason;
                                }
                            }
                        }
                    }
                    let _ = p_set.send_response(id, resp);
                }
            }
            req = p_set_atomic_stream.next() => {
                if let Some((id, req)) = undecodable.request("~/set_parameters_atomically", req, |text| rosout!(node, LogLevel::Warn, "{text}")) {
                    let (mut result, changes) = parameters.handle_set_atomically(req);
                    {
                        let mut guard = lock(&state);
                        let st = &mut *guard;
                        let mut failed = None;
                        for change in &changes {
                            if let Err(reason) = apply_change(&node, change, &mut st.config, st.core.as_deref_mut()) {
                                failed = Some(reason);
                                break;
                            }
                        }
                        if let Some(reason) = failed {
                            for change in &changes {
                                parameters.restore(&change.name, change.old.clone());
                                let _ = apply_change(&node, &Change { value: change.old.clone(), ..change.clone() }, &mut st.config, st.core.as_deref_mut());
                            }
                            result.successful = false;
                            result.reason = reason;
                        }
                    }
                    let _ = p_set_atomic.send_response(id, rcl::SetParametersAtomicallyResponse { result });
                }
            }
            description = next_opt(&mut description_stream) => {
                if let Some(Ok((msg, _))) = description {
                    // Under the lock, so a new model takes effect at a sample boundary.
                    let mut st = lock(&state);
                    // Latched: a late joiner or a republish delivers the same text again.
                    let unchanged = st.model_text.as_ref().is_some_and(|(_, text)| *text == msg.data);
                    if !unchanged {
                        match st.apply_description(&description_topic, &msg.data) {
                            Ok(()) => {
                                let first = st.model_text.is_none();
                                st.model_text = Some((description_topic.clone(), msg.data));
                                model_rejection = None;
                                if first && st.received == 0 {
                                    rosout!(node, LogLevel::Info, "robot model from {description_topic}");
                                } else {
                                    model_changes += 1;
                                    rosout!(node, LogLevel::Info, "robot model changed ({description_topic}): applied from the next sample on (the last one applied to the old model was stamped {} ns)", st.last_input_log_ns);
                                }
                            }
                            Err(reason) => {
                                rosout!(node, LogLevel::Error, "{description_topic} rejected, {}: {reason}", if st.model_text.is_some() { "the old model stays" } else { "no model" });
                                model_rejection = Some(reason);
                            }
                        }
                    }
                }
            }
            _ = diagnostics_timer.tick() => {
                let mut guard = lock(&state);
                let st = &mut *guard;
                let elapsed = last_report.elapsed().as_secs_f64();
                let rate = if elapsed > 0.0 { (st.received - received_at_last_report) as f64 / elapsed } else { 0.0 };
                received_at_last_report = st.received;
                last_report = Instant::now();
                let (p50, p99) = st.timing.percentiles_us();
                let mut status = Vec::with_capacity(2);
                if let Some(c) = st.core.as_ref() {
                    status.push(c.diagnostic_status());
                }
                let mut values = vec![
                    kv("input_topic", &input_topic_name),
                    kv("input_rate_hz", format!("{rate:.1}")),
                    kv("received", st.received),
                    kv("rejected", st.rejected),
                    kv("processing_p50_us", format!("{p50:.1}")),
                    kv("processing_p99_us", format!("{p99:.1}")),
                    kv("published", st.outputs.count),
                    kv("publish_errors", st.outputs.errors),
                    kv("undecodable_requests", undecodable.count),
                    kv("model", if st.core.is_none() { "pending".to_owned() } else if st.model_text.is_some() { "loaded".to_owned() } else { "spline-only".to_owned() }),
                ];
                if let Some((source, _)) = &st.model_text {
                    values.push(kv("model_source", source));
                }
                values.push(kv("model_changes", model_changes));
                if let Some(reason) = &model_rejection {
                    values.push(kv("model_rejected", reason));
                }
                let mut recording_failure = None;
                match &st.recorder {
                    Some(rec) => {
                        let s = rec.stats();
                        values.push(kv("recording", rec.path().display()));
                        values.push(kv("recorded", s.written.load(std::sync::atomic::Ordering::Relaxed)));
                        values.push(kv("recording_dropped", s.dropped.load(std::sync::atomic::Ordering::Relaxed)));
                        if let Some(failure) = s.failure() {
                            values.push(kv("recording_error", failure));
                            if !said_recording_failure {
                                said_recording_failure = true;
                                rosout!(node, LogLevel::Error, "recording stopped, outputs continue: {failure}");
                            }
                            recording_failure = Some(failure.to_owned());
                        }
                    }
                    None => values.push(kv("recording", "off")),
                }
                let state_text = if st.received == 0 { "waiting for samples" } else { "running" };
                status.push(DiagnosticStatus {
                    // ERROR while the recording is stopped by an error (the outputs still flow).
                    level: if recording_failure.is_some() { 2 } else { 0 },
                    name: format!("hodyn: node {}", resolver.node_fqn()),
                    message: match &recording_failure {
                        Some(failure) => format!("{state_text}; recording stopped: {failure}"),
                        None => state_text.into(),
                    },
                    hardware_id: String::new(),
                    values,
                });
                let now = node.time_now().to_nanos();
                let array = DiagnosticArray {
                    header: Header { stamp: Time::from_nanos(now), frame_id: String::new() },
                    status,
                };
                // Wall-clock status: published, not recorded (replays cannot reproduce it).
                st.outputs.publish(&Published::Diagnostics(array), false);
                if let Some(live) = &st.live {
                    if let Ok(mut l) = live.lock() {
                        l.input_rate_hz = rate;
                        l.processing_p50_us = p50;
                        l.processing_p99_us = p99;
                        l.spline_only = st.core.as_ref().map(|_| st.model_text.is_none());
                        if let Some(rec) = &st.recorder {
                            l.recorded = rec.stats().written.load(std::sync::atomic::Ordering::Relaxed);
                        }
                    }
                }
            }
        }
    }

    // Stop the input path first (it may be in the middle of a sample), then finish: pending
    // outputs, then the file.
    input_handle.stop().await;
    while let Ok(message) = from_input.try_recv() {
        match message {
            FromInput::Log(level, text) => rosout!(node, level, "{text}"),
            FromInput::Failed(e) => fatal = fatal.or(Some(e)),
        }
    }
    if let Some(e) = fatal {
        return Err(e);
    }
    let summary = RunSummary {
        undecodable_requests: undecodable.count,
        ..finish(&mut lock(&state))?
    };
    drop(state); // Dropping the node tells its spinner to stop (calling stop_spinner as well would make the
    // drop's second stop signal fail with an error log).
    drop((
        evaluate_stream,
        get_segments_stream,
        reset_stream,
        p_list_stream,
        p_get_stream,
        p_types_stream,
        p_set_stream,
        p_set_atomic_stream,
        p_describe_stream,
        description_stream,
    ));
    drop(node);
    let _ = tokio::time::timeout(Duration::from_millis(500), spinner_task).await;
    Ok(summary)
}

/// After the input path stopped: the core's pending outputs, then the recording's file.
fn finish(st: &mut Processing) -> Result<RunSummary, NodeError> {
    if let Some(c) = st.core.as_mut() {
        st.out.clear();
        c.finish(&mut st.out);
        let keep = st.recorder.is_some();
        for p in st.out.drain(..) {
            if let (Some(cdr), Some(rec)) = (st.outputs.publish(&p, keep), &st.recorder) {
                rec.record_cdr(&st.outputs.names[p.kind()], cdr, st.last_input_log_ns);
            }
        }
    }
    let recording = match st.recorder.take() {
        Some(rec) => Some(rec.finish()?),
        None => None,
    };
    let (p50, p99) = st.timing.percentiles_us();
    Ok(RunSummary {
        received: st.received,
        rejected: st.rejected,
        published: st.outputs.count,
        publish_errors: st.outputs.errors,
        undecodable_requests: 0, // counted by the node's task, filled in by `run`
        recording,
        processing_p50_us: p50,
        processing_p99_us: p99,
        stages: st.stages.summary(),
    })
}

/// Service requests that arrived but could not be decoded (ros2-client's request stream
/// yields an error for them, with no request id to answer): counted (`undecodable_requests` in
/// /diagnostics and in the closing summary) and warned, rate-limited as rejected samples are.
#[derive(Default)]
struct UndecodableRequests {
    count: u64,
}

impl UndecodableRequests {
    /// The request in a request stream's item; an error is counted and its warning, when
    /// due, handed to `warn`.
    fn request<T, E: std::fmt::Debug>(
        &mut self,
        service: &str,
        item: Option<Result<T, E>>,
        warn: impl FnOnce(String),
    ) -> Option<T> {
        match item? {
            Ok(request) => Some(request),
            Err(error) => {
                self.count += 1;
                if self.count <= 5 || self.count.is_power_of_two() {
                    warn(format!(
                        "{service}: a request could not be decoded ({} so far): {error:?}",
                        self.count
                    ));
                }
                None
            }
        }
    }
}

/// Locks the node's processing state; a panic elsewhere while it was held does not stop the
/// node (the state is plain data, consistent between samples).
pub(super) fn lock(state: &Mutex<Processing>) -> std::sync::MutexGuard<'_, Processing> {
    state
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// What the input path tells the node's task.
pub(super) enum FromInput {
    /// A line for `/rosout` (rejections, the spline-only notice).
    Log(LogLevel, String),
    /// The input path stopped on an error; the node stops with it.
    Failed(NodeError),
}

/// Everything a sample touches, shared by the input path (one sample at a time) and the node's
/// task (services, parameters, model changes, diagnostics) under one lock: a service call or
/// a new model lands between two samples, never inside one.
pub(super) struct Processing {
    core: Option<Box<dyn Core>>,
    /// The configuration a core is built from (`input.max_gap` may change before it exists).
    config: HodynConfig,
    /// (source, URDF text) of the model in use, if any.
    model_text: Option<(String, String)>,
    factory: CoreFactory,
    outputs: Outputs,
    recorder: Option<Recorder>,
    /// Scratch space of the per-sample path.
    out: Vec<Published>,
    to_record: Vec<(usize, Vec<u8>)>,
    timing: TimingRing,
    stages: Stages,
    received: u64,
    rejected: u64,
    /// The last input's header stamp (its log time in the recording).
    last_input_log_ns: u64,
    said_spline_only: bool,
    live: Option<Arc<Mutex<LiveStatus>>>,
    input_topic_name: String,
    to_node: tokio::sync::mpsc::UnboundedSender<FromInput>,
}

impl Processing {
    fn log(&self, level: LogLevel, text: String) {
        // The node's task is gone only while shutting down; the line is then not needed.
        let _ = self.to_node.send(FromInput::Log(level, text));
    }

    fn build_core(&self, text: Option<&(String, String)>) -> Result<Box<dyn Core>, NodeError> {
        build_core(&self.factory, &self.config, text)
    }

    /// The core, built on first use (spline-only when no model has arrived by then; a
    /// service request before the first sample builds it too).
    fn ensure_core(&mut self) -> Result<&mut dyn Core, NodeError> {
        let core = match self.core.take() {
            Some(core) => core,
            None => {
                if self.model_text.is_none() && !self.said_spline_only {
                    self.said_spline_only = true;
                    self.log(
                        LogLevel::Info,
                        "no robot model (robot_description_file, robot_description or the \
                         robot_description topic): spline-only, no torques or energies"
                            .into(),
                    );
                }
                self.build_core(self.model_text.as_ref())?
            }
        };
        Ok(self.core.insert(core).as_mut())
    }

    /// A robot description from the topic: builds the core if there is none yet, else
    /// replaces the running core's model (from its next sample on). Err = the reason it was
    /// refused; the core and its model are then unchanged.
    fn apply_description(&mut self, topic: &str, urdf: &str) -> Result<(), String> {
        match &mut self.core {
            None => {
                let text = (topic.to_owned(), urdf.to_owned());
                self.core = Some(self.build_core(Some(&text)).map_err(|e| e.to_string())?);
            }
            Some(core) => {
                let model = model_from_urdf(urdf, &self.config)?;
                core.set_model(model)?;
            }
        }
        Ok(())
    }

    fn count_rejection(&mut self, reason: &str) {
        self.rejected += 1;
        if self.rejected <= 5 || self.rejected.is_power_of_two() {
            let text = format!(
                "{}: sample rejected ({} so far): {reason}",
                self.input_topic_name, self.rejected
            );
            self.log(LogLevel::Warn, text);
        }
    }

    /// An input sample that could not be decoded (truncated, wrong encapsulation): counted
    /// as malformed_cdr and warned like any rejection (rate-limited).
    pub(super) fn handle_undecodable(&mut self, error: &str) {
        self.received += 1;
        if let Some(c) = self.core.as_mut() {
            c.reject_malformed(error);
        }
        self.count_rejection(&format!("undecodable: {error}"));
    }

    /// One input sample: the core, its outputs published, then recording and bookkeeping.
    pub(super) fn handle_sample(
        &mut self,
        msg: &JointAccelerations,
        info: &ros2_client::MessageInfo,
        started: Instant,
        started_wall_ns: i64,
    ) -> Result<(), NodeError> {
        self.received += 1;
        self.ensure_core()?;
        let Some(c) = self.core.as_mut() else {
            return Ok(());
        };
        // The input's log time in the recording: its header stamp (time from stamps only, so
        // a recording is reproducible).
        self.last_input_log_ns = msg.header.stamp.as_nanos().max(0) as u64;
        self.out.clear();
        let processed = c.process(msg, &mut self.out);
        let processed_at = Instant::now();
        if let Some(live) = &self.live {
            update_live_outputs(live, &self.out);
        }
        // Publish first; recording and bookkeeping wait until the outputs are on their way.
        let keep = self.recorder.is_some();
        for p in self.out.drain(..) {
            if let Some(cdr) = self.outputs.publish(&p, keep) {
                self.to_record.push((p.kind(), cdr));
            }
        }
        let published_at = Instant::now();
        if let Some(rec) = &self.recorder {
            rec.record(&self.input_topic_name, msg, self.last_input_log_ns);
            for (kind, cdr) in self.to_record.drain(..) {
                rec.record_cdr(&self.outputs.names[kind], cdr, self.last_input_log_ns);
            }
        }
        let ns = |from: Instant, to: Instant| to.saturating_duration_since(from).as_nanos() as u64;
        if let (Some(source), Some(stored)) = (info.source_timestamp(), info.received_timestamp()) {
            let (source, stored) = (source.to_nanos(), stored.to_nanos());
            self.stages.rings[0].push(stored.saturating_sub(source).max(0) as u64);
            self.stages.rings[1].push(started_wall_ns.saturating_sub(stored).max(0) as u64);
        }
        self.stages.rings[2].push(ns(started, processed_at));
        self.stages.rings[3].push(ns(processed_at, published_at));
        self.timing.push(ns(started, processed_at));
        if let Err(reason) = processed {
            self.count_rejection(&reason);
        }
        if let Some(live) = &self.live {
            if let Ok(mut l) = live.lock() {
                l.received = self.received;
                l.rejected = self.rejected;
                l.latest_latency_us = Some(started.elapsed().as_secs_f64() * 1e6);
            }
        }
        Ok(())
    }
}

/// Applies an accepted parameter change to the node, the configuration of a core not built
/// yet, or the running core; the error is the reason given to the caller.
fn apply_change(
    node: &Node,
    change: &Change,
    config: &mut HodynConfig,
    core: Option<&mut (dyn Core + 'static)>,
) -> Result<(), String> {
    match (change.name.as_str(), &change.value) {
        ("use_sim_time", ParameterValue::Bool(b)) => node
            .set_parameter("use_sim_time", ros2_client::ParameterValue::Boolean(*b))
            .map_err(|e| format!("use_sim_time: {e}"))?,
        ("input.max_gap", ParameterValue::Double(v)) => match core {
            Some(core) => core.set_max_gap(*v)?,
            None => config.input_max_gap_s = *v,
        },
        (name, _) => return Err(format!("parameter `{name}` cannot be changed at run time")),
    }
    rosout!(
        *node,
        LogLevel::Info,
        "parameter {} := {}",
        change.name,
        change.value
    );
    Ok(())
}

/// The CDR size of a message (benchmarks compare equal payload sizes).
pub fn cdr_len<T: RosMessage>(msg: &T) -> usize {
    msgs::encode_cdr(msg).map(|v| v.len()).unwrap_or(0)
}
