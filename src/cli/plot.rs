//! `hodyn plot IN.mcap --out DIR [--svg] [--urdf ROBOT.urdf]`: PNG (and SVG) figures of a
//! recording hodyn wrote (replay output or a live recording). See [`hodyn::plot`].

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use hodyn::bag::BagReader;
use hodyn::plot::{self, PlotOptions, Recording};
use indicatif::{ProgressBar, ProgressStyle};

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
Time is in seconds from the earliest stamp in the file.

Example:
  hodyn replay bags/two-tr.mcap --out /tmp/two-tr.out.mcap --config launch-configs/two_tr.params.yaml
  hodyn plot /tmp/two-tr.out.mcap --out /tmp/two-tr-figures --urdf robots/two_tr.urdf --svg")]
pub struct PlotArgs {
    /// A recording hodyn wrote (its outputs; a bag with only joint_accelerations must be
    /// replayed first).
    pub input: PathBuf,
    /// Directory for the figures (created if missing; existing figures are overwritten).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write SVG files next to the PNGs.
    #[arg(long)]
    pub svg: bool,
    /// Robot description: labels each joint in rad / N·m or m / N (default "rad or m").
    #[arg(long)]
    pub urdf: Option<PathBuf>,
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

pub fn run(args: &PlotArgs) -> anyhow::Result<ExitCode> {
    let source = args.input.display().to_string();
    let joint_units = match &args.urdf {
        Some(path) => plot::joint_units_from_urdf(path)?,
        None => Default::default(),
    };
    // Bag errors carry their causes in their text: flatten so main prints them once.
    let reader = BagReader::open(&args.input).map_err(|err| anyhow::anyhow!("{err}"))?;
    if let Some(cut) = reader.truncation() {
        tracing::warn!("{source} is truncated ({cut}); plotting what it holds");
    }
    let reading = progress_bar(reader.message_count().unwrap_or(0), "reading");
    let recording = Recording::from_bag(&reader, &source, &mut || reading.inc(1))?;
    reading.finish_and_clear();
    for topic in &recording.ignored_topics {
        tracing::warn!("{source}: topic {topic} not plotted (another topic has the same type)");
    }
    if !recording.has_outputs() {
        bail!(
            "{source} holds only joint_accelerations input, no hodyn outputs: replay it first \
             (`hodyn replay {source} --out OUT.mcap [--config PARAMS.yaml]`) and plot OUT.mcap"
        );
    }
    let file_name = args
        .input
        .file_name()
        .map_or(source.clone(), |n| n.to_string_lossy().into_owned());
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
