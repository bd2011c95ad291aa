//! `hodyn replay IN.mcap --out OUT.mcap [--config PARAMS.yaml] [--input-topic T]
//! [--expect REF.mcap [--tol X]]`: the live pipeline, offline, bit for bit.
//!
//! - Input: every `hodyn_msgs/msg/JointAccelerations` message (or those on `--input-topic`) of any
//!   ros2-profile MCAP, in log-time order, whoever wrote it; or its `sensor_msgs/msg/JointState`
//!   messages (a `ros2 bag record /joint_states`), chosen as [`input`] says. Undecodable payloads are counted as
//!   rejected (`malformed_cdr`), never fatal; a truncated file is read up to the cut (warned).
//! - OUT: the input messages as they were (same bytes, schema and channel metadata) and every
//!   output on `/<topic>` (namespace `/`), log time = publish time = log time of the input that
//!   caused it (for the outputs that `finish` emits: the last input's). Same input, same config →
//!   byte-identical OUT.
//! - `--config`: a ROS params file (`hodyn: ros__parameters:` or `/**:`). A relative
//!   `robot_description_file` is resolved against the current directory (the repo's configs are
//!   written for the repo root). Without a model: spline-only, said once on stderr.
//! - `--expect REF`: compares every message on the pipeline's output topics except
//!   `/diagnostics` (the live node's carry wall-clock figures) in order per topic; `--tol 0`
//!   (default) means identical values (floats bit for bit), `--tol X` allows
//!   |a − b| ≤ X·max(1, |b|) on floats (other fields exact). Differences → exit 1 with a summary.
//! - `--dump-json FILE`: every message written to OUT as one JSON line
//!   `{"topic", "log_time", "type", "message"}` (for the interop tests).

mod compare;
pub mod input;

use std::collections::BTreeMap;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context as _, bail};
use hodyn::bag::schema::MESSAGE_ENCODING;
use hodyn::bag::{
    BagMessage, BagReader, ChannelInfo, Compression, ThreadedBagWriter, ThreadedOptions,
    WriteOptions,
};
use hodyn::config::{HodynConfig, InputType, params_file};
use hodyn::driver::bag_sink::BagSink;
use hodyn::driver::{Driver, SampleError, Sink as _, model_from_urdf};
use hodyn::dynamics::Model;
use hodyn::msgs::RosMessage;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives,
    SegmentArray,
};
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::pipeline::{OutputKind, Pipeline};

/// Arguments of `hodyn replay`.
#[derive(clap::Args, Debug)]
#[command(after_help = after_help())]
pub struct ReplayArgs {
    /// The recording to replay (any ros2-profile MCAP).
    pub input: PathBuf,
    /// The MCAP file to write: inputs and outputs.
    #[arg(long)]
    pub out: PathBuf,
    /// ROS parameter file (`hodyn: ros__parameters:` or `/**:`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Only this topic's messages (JointAccelerations or JointState; default: every
    /// JointAccelerations topic, or the JointState ones of a recording without those).
    #[arg(long)]
    pub input_topic: Option<String>,
    /// The input message type, overriding the config's `input.type`.
    #[arg(long, value_enum)]
    pub input_type: Option<input::InputTypeArg>,
    /// Reference recording: compare every output message with it; exit 1 on differences.
    #[arg(long)]
    pub expect: Option<PathBuf>,
    /// Float tolerance of --expect: |a − b| ≤ tol·max(1, |b|); 0 = identical.
    #[arg(long, default_value_t = 0.0, requires = "expect", allow_negative_numbers = true,
          value_parser = super::values::tolerance)]
    pub tol: f64,
    /// Write every message of OUT as JSON lines to this file (debugging, interop tests).
    #[arg(long)]
    pub dump_json: Option<PathBuf>,
    /// Chunk compression of OUT: zstd (its fast level, −5, as rosbag2's `zstd_fast`), zstd:LEVEL
    /// (another zstd level, e.g. zstd:-10), lz4 or none.
    #[arg(long, default_value = "zstd", value_parser = parse_compression)]
    pub compression: Compression,
}

fn parse_compression(text: &str) -> Result<Compression, String> {
    text.parse()
        .map_err(|e: hodyn::bag::UnknownCompression| e.to_string())
}

/// The help text after the options: OUT's topics come from the output table.
fn after_help() -> String {
    let topics: Vec<&str> = OutputKind::ALL
        .iter()
        .map(|kind| kind.recorded_topic())
        .collect();
    // Two lines, as wide as the rest of the help.
    let (first, second) = topics.split_at(1);
    format!(
        "\
OUT holds the input messages unchanged and every output on {},
{}.
Exit status: 0, 1 when --expect finds differences (a summary names the first), 2 on errors.

Examples (from the repository root):
  hodyn synth fanuc-rotation --out in.mcap
  hodyn replay in.mcap --config launch-configs/fanuc.params.yaml --out out.mcap
  hodyn replay bags/two-tr.mcap --config launch-configs/two_tr.params.yaml --out out.mcap --expect bags/two-tr.expected.mcap",
        first.join(", "),
        second.join(", ")
    )
}

/// The topics `--expect` compares (OUT's topic of every compared output kind).
pub fn compared_topics() -> impl Iterator<Item = &'static str> {
    OutputKind::ALL
        .into_iter()
        .filter(|kind| kind.spec().compared)
        .map(OutputKind::recorded_topic)
}

/// Reads the parameters of node `/hodyn` from a params file (or the defaults).
pub fn load_config(path: Option<&Path>) -> anyhow::Result<HodynConfig> {
    let Some(path) = path else {
        return Ok(HodynConfig::default());
    };
    let flat = params_file::read(path, "/hodyn")?;
    HodynConfig::from_parameters(flat.iter().map(|(k, v)| (k.as_str(), v)))
        .with_context(|| format!("{}", path.display()))
}

/// The robot model the config names (file relative to the current directory, or the URDF text),
/// `None` for spline-only.
pub fn load_model(config: &HodynConfig) -> anyhow::Result<Option<Model>> {
    let (urdf, source) = if !config.robot_description_file.is_empty() {
        let path = &config.robot_description_file;
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("robot_description_file {path}"))?;
        (text, path.clone())
    } else if !config.robot_description.is_empty() {
        (
            config.robot_description.clone(),
            "robot_description".to_owned(),
        )
    } else {
        return Ok(None);
    };
    let model = model_from_urdf(&urdf, config).with_context(|| source.clone())?;
    Ok(Some(model))
}

/// Decodes a message of a type hodyn knows into JSON (for comparisons and dumps).
pub fn decode_json(message: &BagMessage) -> Option<anyhow::Result<serde_json::Value>> {
    fn json<T: RosMessage>(m: &BagMessage) -> anyhow::Result<serde_json::Value> {
        Ok(serde_json::to_value(m.decode::<T>()?)?)
    }
    Some(match message.schema_name() {
        JointAccelerations::TYPE_NAME => json::<JointAccelerations>(message),
        JointHigherDerivatives::TYPE_NAME => json::<JointHigherDerivatives>(message),
        AccelerationEnergies::TYPE_NAME => json::<AccelerationEnergies>(message),
        HigherOrderTorques::TYPE_NAME => json::<HigherOrderTorques>(message),
        JointState::TYPE_NAME => json::<JointState>(message),
        SegmentArray::TYPE_NAME => json::<SegmentArray>(message),
        DiagnosticArray::TYPE_NAME => json::<DiagnosticArray>(message),
        _ => return None,
    })
}

/// What `replay` works with once its arguments, config, model and input are checked.
struct Prepared {
    reader: BagReader,
    choice: input::InputChoice,
    pipeline: Pipeline,
    spline_only: bool,
}

/// Checks the arguments, loads the config and the model, opens the input and picks its topics;
/// says on stderr what the user should know before the run (no model, a truncated input).
fn prepare(args: &ReplayArgs) -> anyhow::Result<Prepared> {
    if !(args.tol >= 0.0 && args.tol.is_finite()) {
        bail!("--tol must be a finite number ≥ 0, got {}", args.tol);
    }
    if same_file(&args.input, &args.out) {
        bail!(
            "refusing to overwrite the input {}: give --out a different path",
            args.input.display()
        );
    }
    let mut config = load_config(args.config.as_deref())?;
    let model = load_model(&config)?;
    let spline_only = model.is_none();
    // (BagError names the file already: no context chain, so the line stays short.)
    let reader = BagReader::open(&args.input).map_err(|e| anyhow::anyhow!("{e}"))?;
    let choice = input::choose(
        reader.channels(),
        &config,
        args.input_topic.as_deref(),
        args.input_type,
    )?;
    if let Some(note) = &choice.note {
        eprintln!("{note}");
    }
    config.input_type = choice.input_type;
    let pipeline = Pipeline::new(&config, model).context("pipeline configuration")?;
    if spline_only {
        eprintln!(
            "hodyn replay: no robot model (no robot_description_file or robot_description in the config): spline-only, no energies or torques"
        );
    }
    if let Some(truncation) = reader.truncation() {
        eprintln!(
            "hodyn replay: warning: {} is truncated ({truncation:?}); replaying the complete part",
            args.input.display()
        );
    }
    Ok(Prepared {
        reader,
        choice,
        pipeline,
        spline_only,
    })
}

/// Runs `replay`: exit 0, 1 (differences from --expect) or 2 (error).
pub fn run(args: &ReplayArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let Prepared {
        reader,
        choice,
        mut pipeline,
        spline_only,
    } = prepare(args)?;
    let input_type_name = choice.input_type.message_type();
    let mut sink = output_sink(args)?;
    let mut driver = Driver::for_input(choice.input_type);
    let progress = progress_bar(reader.message_count());
    let mut samples_in = 0u64;
    let mut last_log_time = 0u64;
    let mut read_error = None;
    let mut input_channels = Vec::new();
    // Joints known before the input (from the model or the config's `joints`): a recording
    // none of whose samples names any of them is the wrong config, an error (after the run,
    // so a recording of several arms with one matching still replays).
    let configured_joints = pipeline.joint_names().to_vec();
    let mut joints_match = configured_joints.is_empty();
    let mut input_joints: Vec<String> = Vec::new();
    for message in reader.messages() {
        let message = match message {
            Ok(m) => m,
            Err(err) => {
                read_error = Some(err);
                break;
            }
        };
        if let Some(bar) = &progress {
            bar.inc(1);
        }
        if !choice.takes(&message.channel) {
            continue;
        }
        samples_in += 1;
        let channel = &message.channel;
        if !input_channels.contains(&channel.id) {
            add_input_topic(&mut sink, channel, input_type_name)?;
            input_channels.push(channel.id);
        }
        sink.set_input_topic(&channel.topic);
        last_log_time = message.log_time_ns;
        if channel.message_encoding == MESSAGE_ENCODING {
            let result =
                driver.process_cdr(&mut pipeline, &message.data, message.log_time_ns, &mut sink);
            while let Some(notice) = pipeline.take_notice() {
                eprintln!("hodyn replay: {}: {notice}", channel.topic);
            }
            if !joints_match && !matches!(result, Err(SampleError::Malformed(_))) {
                let names = match choice.input_type {
                    InputType::JointAccelerations => &driver.sample().name,
                    InputType::JointStates => &driver.joint_state().name,
                };
                joints_match = names.iter().any(|n| configured_joints.contains(n));
                note_joints(&mut input_joints, names);
            }
        } else {
            // Not CDR: kept in OUT as it was, counted as undecodable.
            sink.input(&message.data, message.log_time_ns);
            pipeline.reject_malformed(format!(
                "{}: message encoding {:?}, not {MESSAGE_ENCODING}",
                channel.topic, channel.message_encoding
            ));
        }
        sink.take_error()?;
    }
    driver.finish(&mut pipeline, last_log_time, &mut sink);
    while let Some(notice) = pipeline.take_notice() {
        eprintln!("hodyn replay: {notice}");
    }
    sink.finish()?;
    let per_topic: BTreeMap<String, u64> = OutputKind::ALL
        .iter()
        .zip(driver.outputs_per_kind())
        .filter(|&(_, count)| *count > 0)
        .map(|(kind, count)| (kind.recorded_topic().to_owned(), *count))
        .collect();
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    if let Some(err) = read_error {
        eprintln!("hodyn replay: warning: input ends early: {err}");
    }
    if !joints_match && !input_joints.is_empty() {
        return Err(no_joint_matched(
            &input_joints,
            &configured_joints,
            spline_only,
            args.input_topic.is_none(),
        ));
    }
    if samples_in == 0 {
        eprintln!(
            "hodyn replay: warning: no {input_type_name} messages{} in {}",
            choice
                .topic
                .as_deref()
                .map(|t| format!(" on {t}"))
                .unwrap_or_default(),
            args.input.display()
        );
    }
    eprintln!(
        "{}",
        summary(&pipeline, samples_in, &per_topic, started, &args.out)
    );
    compare::dump_and_compare(args)
}

/// OUT: a file behind the threaded writer.
type FileSink = BagSink<std::io::BufWriter<std::fs::File>>;

/// The output file behind a threaded writer: the MCAP write (records, zstd) runs on its own
/// thread, overlapping the pipeline.
fn output_sink(args: &ReplayArgs) -> anyhow::Result<FileSink> {
    let options = ThreadedOptions {
        write: WriteOptions {
            compression: args.compression,
            ..WriteOptions::default()
        },
        ..ThreadedOptions::replay()
    };
    let writer =
        ThreadedBagWriter::create_with(&args.out, &options).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(BagSink::new(writer))
}

/// Registers an input channel in OUT with its schema as recorded.
fn add_input_topic(
    sink: &mut FileSink,
    channel: &ChannelInfo,
    input_type_name: &str,
) -> anyhow::Result<()> {
    let schema_text = channel
        .schema
        .as_ref()
        .map(|s| String::from_utf8_lossy(&s.data).into_owned())
        .unwrap_or_default();
    sink.writer().add_topic_raw(
        &channel.topic,
        input_type_name,
        &schema_text,
        &channel.metadata,
    )?;
    Ok(())
}

/// The error of a recording none of whose samples names a configured joint.
fn no_joint_matched(
    input_joints: &[String],
    configured_joints: &[String],
    spline_only: bool,
    any_topic: bool,
) -> anyhow::Error {
    anyhow::anyhow!(
        "none of the input's joints ({}) is one of the {} joints ({}): every sample was rejected; \
         give a --config whose robot model (or `joints`) names the recorded joints{}",
        list_joints(input_joints),
        if spline_only {
            "config's `joints`"
        } else {
            "robot model's"
        },
        list_joints(configured_joints),
        if any_topic {
            ", or pick the arm's topic with --input-topic"
        } else {
            ""
        }
    )
}

/// Most distinct input joint names kept for the no-match error.
const MAX_NOTED_JOINTS: usize = 64;

/// Adds the names not seen yet (up to [`MAX_NOTED_JOINTS`]).
fn note_joints(seen: &mut Vec<String>, names: &[String]) {
    for name in names {
        if seen.len() < MAX_NOTED_JOINTS && !seen.contains(name) {
            seen.push(name.clone());
        }
    }
}

/// `a, b, c` (the first 12, then how many more).
fn list_joints(names: &[String]) -> String {
    const LISTED: usize = 12;
    let mut text = names
        .iter()
        .take(LISTED)
        .map(String::as_str)
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > LISTED {
        text.push_str(&format!(" … +{} more", names.len() - LISTED));
    }
    text
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

fn progress_bar(total: Option<u64>) -> Option<indicatif::ProgressBar> {
    let total = total?;
    if !std::io::stderr().is_terminal() || total < 10_000 {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "replay {bar:40} {pos}/{len} messages ({per_sec}, eta {eta})",
    ) {
        bar.set_style(style);
    }
    Some(bar)
}

fn summary(
    pipeline: &Pipeline,
    samples_in: u64,
    per_topic: &BTreeMap<String, u64>,
    started: Instant,
    out: &Path,
) -> String {
    let c = pipeline.counters();
    let rejected: Vec<String> = c
        .rejections()
        .filter(|(_, n)| *n > 0)
        .map(|(reason, n)| format!("{reason} {n}"))
        .collect();
    let rejected = if rejected.is_empty() {
        "0 rejected".to_owned()
    } else {
        format!("{} rejected ({})", c.rejected_total(), rejected.join(", "))
    };
    let topics: Vec<String> = per_topic.iter().map(|(t, n)| format!("{t} {n}")).collect();
    format!(
        "hodyn replay: {samples_in} samples in, {} accepted, {rejected}, {} gap restarts; outputs: {}; {:.3} s → {}",
        c.accepted,
        c.gap_restarts,
        if topics.is_empty() {
            "none".to_owned()
        } else {
            topics.join(", ")
        },
        started.elapsed().as_secs_f64(),
        out.display()
    )
}
