//! `hodyn plot IN.mcap --out DIR [--svg] [--urdf ROBOT.urdf] [--config PARAMS.yaml]`: PNG (and
//! SVG) figures of a recording hodyn wrote (replay output or a live recording). See
//! [`hodyn::plot`]. A recording with only `joint_accelerations` input is first replayed, exactly
//! as `hodyn replay` does, into `DIR/<name>.replayed.mcap`, and that is plotted.

use std::collections::BTreeMap;
use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use hodyn::bag::BagReader;
use hodyn::plot::{self, JointUnit, PlotOptions, Recording};
use indicatif::{ProgressBar, ProgressStyle};

use super::replay;

/// Draw figures of a recording: one per quantity group, one panel per joint.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Figures (only those the recording has data for):
  kinematics.png          position, velocity, acceleration per joint
  higher_derivatives.png  jerk, snap, crackle per joint
  energies.png            E0 (kinetic) .. E3, whole robot and per link
  torques.png             efforts Q, Q', Q'' per joint
Solid lines: settled segments (the `segments` topic) evaluated; dashed lines with markers: the
output messages at the lag (provisional); ticks along the bottom: knots (input sample times).
Time is in seconds from the earliest stamp in the file. A recording with only joint_accelerations
input is replayed first (with --config, as `hodyn replay` would) into DIR/<name>.replayed.mcap.

Examples (from the repository root):
  hodyn plot bags/two-tr.expected.mcap --out /tmp/two-tr-figures --urdf robots/two_tr.urdf --svg
  hodyn plot bags/fanuc-rotation.mcap --out /tmp/fanuc --config launch-configs/fanuc.params.yaml")]
pub struct PlotArgs {
    /// A recording hodyn wrote, or one with only joint_accelerations input (replayed first).
    pub input: PathBuf,
    /// Directory for the figures (created if missing; existing figures are overwritten).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write SVG files next to the PNGs.
    #[arg(long)]
    pub svg: bool,
    /// Robot description: labels each joint in rad / N·m or m / N (default "rad or m";
    /// without it, the config's robot_description_file is used).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// ROS parameter file for replaying an input-only recording (as `hodyn replay --config`).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// A bar on stderr when it is a terminal; hidden otherwise (logs and CI stay clean).
fn progress_bar(length: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(length);
    if let Ok(style) = ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_owned());
    bar
}

/// Reads the plottable content of `path` (progress bar while reading).
fn read_recording(path: &Path) -> anyhow::Result<Recording> {
    let source = path.display().to_string();
    // Bag errors carry their causes in their text: flatten so main prints them once.
    let reader = BagReader::open(path).map_err(|err| anyhow::anyhow!("{err}"))?;
    if let Some(cut) = reader.truncation() {
        tracing::warn!("{source} is truncated ({cut}); plotting what it holds");
    }
    let reading = progress_bar(reader.message_count().unwrap_or(0), "reading");
    let recording = Recording::from_bag(&reader, &source, &mut || reading.inc(1))?;
    reading.finish_and_clear();
    for topic in &recording.ignored_topics {
        tracing::warn!("{source}: topic {topic} not plotted (another topic has the same type)");
    }
    Ok(recording)
}

/// Unit families from --urdf, else from the config's robot_description_file, else none.
fn joint_units(args: &PlotArgs) -> anyhow::Result<BTreeMap<String, JointUnit>> {
    if let Some(path) = &args.urdf {
        return plot::joint_units_from_urdf(path).with_context(|| {
            "--urdf: not a readable URDF (give the robot's URDF file, or leave --urdf out: \
             the axes then say \"rad or m\")"
        });
    }
    let config = replay::load_config(args.config.as_deref())?;
    if config.robot_description_file.is_empty() {
        return Ok(BTreeMap::new());
    }
    Ok(plot::joint_units_from_urdf(Path::new(
        &config.robot_description_file,
    ))?)
}

pub fn run(args: &PlotArgs) -> anyhow::Result<ExitCode> {
    let joint_units = joint_units(args)?;
    let mut plotted = args.input.clone();
    let mut recording = read_recording(&args.input)?;
    if !recording.has_outputs() {
        // Only inputs: replay them exactly as `hodyn replay` would, then plot the result.
        std::fs::create_dir_all(&args.out)
            .with_context(|| format!("creating {}", args.out.display()))?;
        let stem = args
            .input
            .file_stem()
            .map_or("input".into(), |s| s.to_string_lossy().into_owned());
        plotted = args.out.join(format!("{stem}.replayed.mcap"));
        let replay_args = replay::ReplayArgs {
            input: args.input.clone(),
            out: plotted.clone(),
            config: args.config.clone(),
            input_topic: None,
            input_type: None,
            expect: None,
            tol: 0.0,
            dump_json: None,
            compression: hodyn::bag::Compression::DEFAULT,
        };
        replay::run(&replay_args)?;
        recording = read_recording(&plotted)?;
    }
    let file_name = plotted
        .file_name()
        .map_or(plotted.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        });
    let options = PlotOptions {
        svg: args.svg,
        joint_units,
    };
    let drawing = progress_bar(plot::Group::ALL.len() as u64, "drawing");
    let written = plot::write_figures(&recording, &file_name, &args.out, &options, &mut |_| {
        drawing.inc(1)
    })?;
    drawing.finish_and_clear();
    for path in &written {
        println!("{}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
