//! The live node: one DDS participant or Zenoh session ([`super::transport`]), the subscription to `joint_accelerations`, a publisher
//! per output kind, the three hodyn services, the parameter services, `/diagnostics` at 1 Hz
//! wall clock and the optional recording. This file is the wiring; the parts are
//! [`super::startup`], [`super::entities`], [`super::input`] (the input thread, which runs
//! each sample through the [`crate::driver::Driver`]), [`super::services`] and
//! [`super::diagnostics`] (docs/design.md#architecture).
//!
//! Services, parameters, the robot description and diagnostics stay in one tokio task (a
//! `select!` loop). It shares the core with the input thread under one lock
//! ([`super::processing`]), so a service call or a model change lands between two samples.

use std::future::Future;
use std::path::PathBuf;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use futures::StreamExt;
use ros2_client::{log::LogLevel, rosout};

use super::affinity;
use super::dds::DdsEnvironment;
use super::diagnostics::{Reporter, TaskFigures, publish_diagnostics};
use super::entities::Entities;
use super::input::InputPath;
use super::live_sink::LiveSink;
use super::params::{Change, ParameterSet};
use super::processing::{FromInput, Processing, lock};
use super::recorder::{Recorder, RecordingSummary};
use super::ros_args::RosArgs;
use super::services::{UndecodableRequests, apply_change, serve};
use super::startup::{
    ModelText, ReadyLine, build_core, ready_line, service_mapping_of, startup_model_text,
};
use super::timing::StageSummary;
use super::transport::{Rmw, RosNode as Node};
use crate::bag::schema::QosProfile as BagQos;
use crate::config::{InputQos, InputType, ParameterValue};
use crate::driver::bag_sink::bag_qos;
use crate::msgs::diagnostic_msgs::msg::DiagnosticArray;
use crate::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives,
    SegmentArray,
};
use crate::msgs::sensor_msgs::msg::JointState;
use crate::pipeline::OutputKind;
use crate::pipeline::output::ROBOT_DESCRIPTION_TOPIC;

pub use super::error::NodeError;
pub use super::startup::startup_parameters;
pub use crate::driver::{Core, CoreError, CoreFactory, model_from_urdf};

/// The names the node resolves that are not outputs (the outputs' are in
/// [`crate::pipeline::OUTPUT_KINDS`]).
pub mod topics {
    pub use crate::pipeline::output::{
        INPUT_TOPIC as INPUT, ROBOT_DESCRIPTION_TOPIC as ROBOT_DESCRIPTION,
    };
}

/// Start-up options of [`run`].
pub struct NodeOptionsHodyn {
    pub ros_args: RosArgs,
    /// `--config` files, applied before `--params-file` files.
    pub config_files: Vec<PathBuf>,
    pub dds: DdsEnvironment,
    /// Parameters applied before the files (e.g. the demo's model and recording path).
    pub extra_parameters: Vec<(String, ParameterValue)>,
}

/// What a finished run did.
#[derive(Clone, Debug, Default)]
pub struct RunSummary {
    pub received: u64,
    /// Of those, taken while the input thread polled (`input.wait`: spin, adaptive).
    pub taken_while_polling: u64,
    pub rejected: u64,
    pub published: u64,
    pub publish_errors: u64,
    /// Service requests (any of the node's services) that could not be decoded.
    pub undecodable_requests: u64,
    pub recording: Option<RecordingSummary>,
    pub processing_p50_us: f64,
    pub processing_p99_us: f64,
    /// Where an input sample's time goes, p50/p99 (µs) per stage: dds_receive, wake,
    /// process, publish.
    pub stages: Vec<StageSummary>,
}

/// The recording, if `record.path` is set: every output kind's topic declared, and the input.
fn start_recorder(
    node: &Node,
    path: &str,
    input_topic: &str,
    input_type: InputType,
    input_qos: InputQos,
) -> Option<Recorder> {
    if path.is_empty() {
        return None;
    }
    // A path that cannot be written stops the recording, not the node (see recorder.rs).
    let rec = Recorder::start(std::path::Path::new(path));
    let input_bag_qos = match input_qos {
        InputQos::SensorData => BagQos::SENSOR_DATA,
        InputQos::Reliable => BagQos::RELIABLE,
    };
    match input_type {
        InputType::JointAccelerations => {
            rec.add_topic::<JointAccelerations>(input_topic, input_bag_qos)
        }
        InputType::JointStates => rec.add_topic::<JointState>(input_topic, input_bag_qos),
    }
    for kind in OutputKind::ALL {
        let (topic, qos) = (kind.recorded_topic(), bag_qos(kind.spec().qos));
        match kind {
            OutputKind::Derivatives => rec.add_topic::<JointHigherDerivatives>(topic, qos),
            OutputKind::Energies => rec.add_topic::<AccelerationEnergies>(topic, qos),
            OutputKind::Torques => rec.add_topic::<HigherOrderTorques>(topic, qos),
            OutputKind::JointState => rec.add_topic::<JointState>(topic, qos),
            OutputKind::Segments => rec.add_topic::<SegmentArray>(topic, qos),
            OutputKind::Diagnostics => rec.add_topic::<DiagnosticArray>(topic, qos),
        }
    }
    match rec.stats().failure() {
        None => rosout!(*node, LogLevel::Info, "recording to {path}"),
        Some(failure) => rosout!(
            *node,
            LogLevel::Error,
            "recording stopped, outputs continue: {failure}"
        ),
    }
    Some(rec)
}

/// Runs the node until `shutdown` completes, then finishes the core's pending outputs and the
/// recording.
///
/// One function on purpose, though longer than the others: it is the node's wiring, read top
/// to bottom (settings, model, entities, the one `select!` over every service stream, the
/// description and the diagnostics tick, then shutdown in reverse order). The request streams
/// borrow the servers and the select arms borrow the node, the parameters and `state` at once;
/// split across functions they would need a struct of borrowed streams that reads worse.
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
    let mapping = service_mapping_of(&parameters);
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

    // The robot model and the core built on it, before any DDS entity exists.
    let model_text = startup_model_text(&config)?;
    let core = match &model_text {
        Some(text) => Some(build_core(&factory, &config, Some(text))?),
        None => None, // built at the first sample or request, on a model from the topic if any
    };
    let model_source = model_text.as_ref().map(|t| t.source.clone());

    let rmw = Rmw::from_env()?;
    let mut node = Node::create(rmw, &options.dds, &resolver)?;
    if use_sim_time {
        node.set_parameter("use_sim_time", ros2_client::ParameterValue::Boolean(true))
            .map_err(|message| NodeError::Create {
                what: "use_sim_time".into(),
                message,
            })?;
    }
    let spinner_task = node.spawn_spinner()?;

    let mut entities = Entities {
        node: &mut node,
        resolver: &resolver,
    };
    let input = entities.input(config.input_topic(), config.input_type, config.input_qos)?;
    let writers = entities.outputs()?;
    let servers = entities.servers(mapping)?;
    // Without a model from the file or the parameter: the latched topic (whichever comes first:
    // a description that arrives after the first sample is too late for this run).
    let description_sub = match model_text {
        None => Some(entities.description()?),
        Some(_) => None,
    };
    let description_topic = resolver.resolve(ROBOT_DESCRIPTION_TOPIC);
    let input_topic_name = resolver.resolve(config.input_topic());
    let recorder = start_recorder(
        &node,
        &config.record_path,
        &input_topic_name,
        config.input_type,
        config.input_qos,
    );
    let input_path = InputPath::choose(config.input_wait);
    let input_type = config.input_type;

    rosout!(
        node,
        LogLevel::Info,
        "{}",
        ready_line(&ReadyLine {
            node_fqn: &resolver.node_fqn(),
            rmw: rmw.name(),
            input_topic: &input_topic_name,
            input_type,
            input_qos: config.input_qos,
            input_path: input_path.describe(),
            evaluate: &resolver.resolve("~/evaluate"),
            mapping,
            domain_id: options.dds.domain_id,
        })
    );

    // Said at start-up when the file could not be created.
    let said_recording_failure = recorder
        .as_ref()
        .is_some_and(|r| r.stats().failure().is_some());
    let (to_node, mut from_input) = tokio::sync::mpsc::unbounded_channel::<FromInput>();
    let sink = LiveSink::new(writers, recorder, input_topic_name.clone());
    let state = Arc::new(Mutex::new(Processing::new(
        core,
        config,
        model_text,
        factory,
        sink,
        input_topic_name.clone(),
        to_node.clone(),
    )));
    if let Some(source) = model_source {
        rosout!(node, LogLevel::Info, "robot model from {source}");
    }
    let input_handle = input.start(input_path, Arc::clone(&state), to_node)?;

    let mut shutdown = shutdown;
    let s = &servers;
    let mut evaluate_stream = s.evaluate.requests();
    let mut get_segments_stream = s.get_segments.requests();
    let mut reset_stream = s.reset.requests();
    let mut list_stream = s.list.requests();
    let mut get_stream = s.get.requests();
    let mut types_stream = s.types.requests();
    let mut set_stream = s.set.requests();
    let mut set_atomic_stream = s.set_atomic.requests();
    let mut describe_stream = s.describe.requests();
    let mut description_stream = description_sub.as_ref().map(|s| s.stream());
    let mut diagnostics_timer = tokio::time::interval(Duration::from_secs(1));
    diagnostics_timer.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);

    let mut reporter = Reporter::new(
        input_topic_name.clone(),
        resolver.node_fqn(),
        said_recording_failure,
    );
    // Robot descriptions applied after the first (on the topic) and the last one refused.
    let mut model_changes: u64 = 0;
    let mut undecodable = UndecodableRequests::default();
    let mut model_rejection: Option<String> = None;

    async fn next_opt<S: futures::Stream + Unpin>(s: &mut Option<S>) -> Option<S::Item> {
        match s {
            Some(s) => s.next().await,
            None => std::future::pending().await,
        }
    }

    // Services, parameters, the robot description and diagnostics; the samples are handled
    // by the input thread, both under the one lock of `state`. An error stops the node (from
    // the input path or a core that cannot be built); the input path is stopped first.
    let stopped: Result<(), NodeError> = loop {
        let u = &mut undecodable;
        // Each service answer locks only for its own statement, before the reply is sent.
        let handled = tokio::select! {
            biased;
            () = &mut shutdown => break Ok(()),
            message = from_input.recv() => match message {
                Some(FromInput::Log(level, text)) => { rosout!(node, level, "{text}"); Ok(()) }
                Some(FromInput::Failed(e)) => break Err(e),
                None => break Ok(()),
            },
            req = evaluate_stream.next() => serve(&node, &s.evaluate, "~/evaluate", req, u,
                |req| Ok(lock(&state).ensure_core()?.evaluate(&req))),
            req = get_segments_stream.next() => serve(&node, &s.get_segments, "~/get_segments", req, u,
                |req| Ok(lock(&state).ensure_core()?.get_segments(&req))),
            req = reset_stream.next() => serve(&node, &s.reset, "~/reset", req, u, |req| {
                let resp = lock(&state).ensure_core()?.reset(&req);
                rosout!(node, LogLevel::Info, "~/reset: {}", if resp.success { "done" } else { resp.message.as_str() });
                Ok(resp)
            }),
            req = list_stream.next() => serve(&node, &s.list, "~/list_parameters", req, u,
                |req| Ok(parameters.handle_list(&req))),
            req = get_stream.next() => serve(&node, &s.get, "~/get_parameters", req, u,
                |req| Ok(parameters.handle_get(&req))),
            req = types_stream.next() => serve(&node, &s.types, "~/get_parameter_types", req, u,
                |req| Ok(parameters.handle_get_types(&req))),
            req = describe_stream.next() => serve(&node, &s.describe, "~/describe_parameters", req, u,
                |req| Ok(parameters.handle_describe(&req))),
            req = set_stream.next() => serve(&node, &s.set, "~/set_parameters", req, u,
                |req| Ok(set_parameters(&node, &mut parameters, &state, req))),
            req = set_atomic_stream.next() => serve(&node, &s.set_atomic, "~/set_parameters_atomically", req, u,
                |req| Ok(set_parameters_atomically(&node, &mut parameters, &state, req))),
            description = next_opt(&mut description_stream) => {
                if let Some(Ok((msg, _))) = description {
                    let text = ModelText { source: description_topic.clone(), urdf: msg.data };
                    on_description(&node, &state, text, &mut model_changes, &mut model_rejection);
                }
                Ok(())
            }
            _ = diagnostics_timer.tick() => {
                let task = TaskFigures {
                    undecodable_requests: undecodable.count,
                    model_changes,
                    model_rejection: model_rejection.as_deref(),
                };
                publish_diagnostics(&node, &state, &mut reporter, &task);
                Ok(())
            }
        };
        if let Err(e) = handled {
            break Err(e);
        }
    };

    // Stop the input path first (it may be in the middle of a sample), then finish: pending
    // outputs, then the file.
    input_handle.stop();
    let mut fatal = stopped.err();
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
    // Dropping the node tells its spinner to stop (calling stop_spinner as well would make the
    // drop's second stop signal fail with an error log).
    drop(state);
    drop((
        evaluate_stream,
        get_segments_stream,
        reset_stream,
        list_stream,
        get_stream,
        types_stream,
        set_stream,
        set_atomic_stream,
        describe_stream,
        description_stream,
    ));
    drop(servers);
    drop(node);
    if let Some(task) = spinner_task {
        let _ = tokio::time::timeout(Duration::from_millis(500), task).await;
    }
    Ok(summary)
}

/// `~/set_parameters`: each accepted change applied; a refused one restored and its result
/// marked failed with the reason.
fn set_parameters(
    node: &Node,
    parameters: &mut ParameterSet,
    state: &Mutex<Processing>,
    req: ros2_client::rcl_interfaces::SetParametersRequest,
) -> ros2_client::rcl_interfaces::SetParametersResponse {
    let (mut resp, changes) = parameters.handle_set(req);
    let mut guard = lock(state);
    let st = &mut *guard;
    for change in &changes {
        if let Err(reason) = apply_change(node, change, &mut st.config, st.core.as_deref_mut()) {
            parameters.restore(&change.name, change.old.clone());
            if let Some(r) = resp.results.get_mut(change.index) {
                r.successful = false;
                r.reason = reason.to_string();
            }
        }
    }
    resp
}

/// `~/set_parameters_atomically`: all changes or none (a refused one rolls back the others).
fn set_parameters_atomically(
    node: &Node,
    parameters: &mut ParameterSet,
    state: &Mutex<Processing>,
    req: ros2_client::rcl_interfaces::SetParametersRequest,
) -> ros2_client::rcl_interfaces::SetParametersAtomicallyResponse {
    let (mut result, changes) = parameters.handle_set_atomically(req);
    let mut guard = lock(state);
    let st = &mut *guard;
    let failed = changes.iter().find_map(|change| {
        apply_change(node, change, &mut st.config, st.core.as_deref_mut()).err()
    });
    if let Some(reason) = failed {
        for change in &changes {
            parameters.restore(&change.name, change.old.clone());
            let undo = Change {
                value: change.old.clone(),
                ..change.clone()
            };
            let _ = apply_change(node, &undo, &mut st.config, st.core.as_deref_mut());
        }
        result.successful = false;
        result.reason = reason.to_string();
    }
    ros2_client::rcl_interfaces::SetParametersAtomicallyResponse { result }
}

/// A robot description from the latched topic, applied under the lock so that a new model
/// takes effect at a sample boundary. A republish of the same text changes nothing.
fn on_description(
    node: &Node,
    state: &Mutex<Processing>,
    text: ModelText,
    model_changes: &mut u64,
    model_rejection: &mut Option<String>,
) {
    let mut st = lock(state);
    if st.model_text.as_ref().is_some_and(|t| t.urdf == text.urdf) {
        return;
    }
    let topic = text.source.clone();
    match st.apply_description(&text) {
        Ok(()) => {
            let first = st.model_text.is_none();
            st.model_text = Some(text);
            *model_rejection = None;
            if first && st.received == 0 {
                rosout!(*node, LogLevel::Info, "robot model from {topic}");
            } else {
                *model_changes += 1;
                rosout!(
                    *node,
                    LogLevel::Info,
                    "robot model changed ({topic}): applied from the next sample on (the last \
                     one applied to the old model was stamped {} ns)",
                    st.last_input_log_ns()
                );
            }
        }
        Err(reason) => {
            let kept = if st.model_text.is_some() {
                "the old model stays"
            } else {
                "no model"
            };
            rosout!(*node, LogLevel::Error, "{topic} rejected, {kept}: {reason}");
            *model_rejection = Some(reason.to_string());
        }
    }
}

/// After the input path stopped: the core's pending outputs, then the recording's file.
fn finish(st: &mut Processing) -> Result<RunSummary, NodeError> {
    st.finish_core();
    let recording = match st.sink.recorder.take() {
        Some(rec) => Some(rec.finish().map_err(NodeError::Recording)?),
        None => None,
    };
    let stages = st.stages.summary();
    let process = stages
        .iter()
        .find(|s| s.name == "process")
        .map_or((0.0, 0.0), |s| (s.p50_us, s.p99_us));
    Ok(RunSummary {
        received: st.received,
        taken_while_polling: st.taken_while_polling,
        rejected: st.rejected,
        published: st.sink.published,
        publish_errors: st.sink.errors + st.driver.encode_errors(),
        undecodable_requests: 0, // counted by the node's task, filled in by `run`
        recording,
        processing_p50_us: process.0,
        processing_p99_us: process.1,
        stages,
    })
}
