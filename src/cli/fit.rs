//! `hodyn fit SAMPLES.csv`: batch C4 quintic fit of a CSV of acceleration samples.
//!
//! Input: header `t,<joint>,<joint>,…`, then one row per sample: time in seconds (strictly
//! increasing) and one acceleration per joint. Output: the segments per joint, as a table or
//! (`--json`) `{"joints":[{"name":…,"segments":[{"t0":…,"t1":…,"coeffs":[c0,…,c5]}]}]}`.
//! Every input error names file:line:column (the reader is [`hodyn::samples_csv`]).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, anyhow, bail};
use hodyn::samples_csv;
use hodyn::spline::smoothing::{Smoothing, smooth_joints};
use hodyn::spline::{Basis, BatchConfig, EndCondition, QuinticSpline, boundary::min_intervals};

const DEFAULT_START: &str = "jerk=0";
const DEFAULT_END: &str = "not-a-knot";
/// `auto` estimates the noise from high-order differences, which needs this many samples.
const SMOOTHING_MIN_SAMPLES: usize = 10;
use serde::Serialize;

/// Fit the C4 quintic through acceleration samples from a CSV file and print its segments.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
CSV: header `t,<joint>,...`; rows of t (s, strictly increasing) and one acceleration per joint.
Defaults: --start jerk=0 (the robot starts at rest, as in the papers) and --end not-a-knot
(assumes nothing about how the recording ends; the live node's default leading edge). Table 1 of the
interpolation paper uses --start jerk=0 --end snap=0. Not-a-knot needs one extra interval per end
(both ends not-a-knot: at least 4 samples).
Coefficients: ascending powers of (t - t0) for --basis local, of t for --basis global.

Examples (from the repository root):
  hodyn fit tests/fixtures/fit/table1.csv --end snap=0 --basis global   # interpolation paper, Table 1
  hodyn fit examples/fanuc_noisy.csv --smoothing auto --json            # noisy samples, smoothed")]
pub struct FitArgs {
    /// CSV file of acceleration samples.
    pub samples: PathBuf,
    /// Condition at the first sample: jerk=V, snap=V or not-a-knot.
    #[arg(long, allow_hyphen_values = true, value_name = "COND (default jerk=0)")]
    pub start: Option<String>,
    /// Condition at the last sample: jerk=V, snap=V or not-a-knot.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "COND (default not-a-knot)"
    )]
    pub end: Option<String>,
    /// Initial positions q(t0), comma list in column order (default zeros).
    #[arg(long, allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// Initial velocities q'(t0), comma list in column order (default zeros).
    #[arg(long, allow_hyphen_values = true)]
    pub v0: Option<String>,
    /// Final positions q(tn), comma list in column order: solves for q'(t0) instead of --v0.
    #[arg(long, allow_hyphen_values = true)]
    pub end_position: Option<String>,
    /// Coefficient basis: local (powers of t - t0) or global (powers of t).
    #[arg(long, default_value = "local")]
    pub basis: String,
    /// Smoothing: off (exact interpolation), auto (noise estimated from the samples), gcv,
    /// lambda=V, or the noise level SIGMA of the accelerations. Smoothing has natural ends.
    #[arg(long, default_value = "off")]
    pub smoothing: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct JsonFit {
    joints: Vec<JsonJoint>,
}

#[derive(Serialize)]
struct JsonJoint {
    name: String,
    segments: Vec<JsonSegment>,
}

#[derive(Serialize)]
struct JsonSegment {
    t0: f64,
    t1: f64,
    coeffs: [f64; 6],
}

pub fn run(args: &FitArgs) -> anyhow::Result<ExitCode> {
    let file = args.samples.display().to_string();
    let start = parse_end("--start", args.start.as_deref().unwrap_or(DEFAULT_START))?;
    let end = parse_end("--end", args.end.as_deref().unwrap_or(DEFAULT_END))?;
    let basis = match args.basis.as_str() {
        "local" => Basis::Local,
        "global" => Basis::Global,
        other => bail!("--basis \"{other}\": use local or global"),
    };
    let smoothing: Smoothing = args
        .smoothing
        .parse()
        .map_err(|e| anyhow!("--smoothing: {e}"))?;
    let smoothing_on = smoothing != Smoothing::Off;
    if smoothing_on && (args.start.is_some() || args.end.is_some()) {
        bail!(
            "--start/--end do not apply with --smoothing {smoothing}: the smoothing spline has natural ends (snap 0)"
        );
    }
    let samples = samples_csv::read_path(&args.samples)?;
    let joints = samples.names.len();
    let needed = if smoothing_on {
        SMOOTHING_MIN_SAMPLES
    } else {
        min_intervals(start, end) + 1
    };
    if samples.times.len() < needed {
        bail!(
            "{file}:{}:1: {} samples, but --start {start} and --end {end} need at least {needed}; add samples or use jerk=V or snap=V ends",
            samples.last_line,
            samples.times.len()
        );
    }
    let mut config = BatchConfig::new(joints);
    config.start = start;
    config.end = end;
    if let Some(text) = &args.q0 {
        config.initial_position = parse_list("--q0", text, &samples.names)?;
    }
    if let Some(text) = &args.v0 {
        config.initial_velocity = parse_list("--v0", text, &samples.names)?;
    }
    if let Some(text) = &args.end_position {
        config.end_position = Some(parse_list("--end-position", text, &samples.names)?);
    }
    let fit = if smoothing_on {
        let smoothed = smooth_joints(&samples.times, &samples.accelerations, smoothing)
            .with_context(|| format!("{file}: smoothing failed"))?;
        for (name, joint) in samples.names.iter().zip(&smoothed.joints) {
            let sigma = joint
                .sigma
                .map_or_else(|| "-".to_owned(), |s| format!("{s:.6e}"));
            eprintln!(
                "hodyn fit: joint {name}: smoothing weight λ = {:.6e}, noise σ = {sigma}",
                joint.lambda
            );
        }
        QuinticSpline::from_smoothed(
            &smoothed,
            &config.initial_position,
            &config.initial_velocity,
            config.end_position.as_deref(),
        )
    } else {
        QuinticSpline::fit(&samples.times, &samples.accelerations, &config)
    }
    .with_context(|| format!("{file}: fit failed"))?;
    if args.json {
        let output = JsonFit {
            joints: samples
                .names
                .iter()
                .enumerate()
                .map(|(j, name)| JsonJoint {
                    name: name.clone(),
                    segments: fit
                        .segments(j, basis)
                        .map(|s| JsonSegment {
                            t0: s.start,
                            t1: s.end,
                            coeffs: s.coefficients,
                        })
                        .collect(),
                })
                .collect(),
        };
        println!("{}", serde_json::to_string(&output)?);
    } else {
        print_table(&fit, &samples.names, basis);
    }
    Ok(ExitCode::SUCCESS)
}

fn print_table(fit: &QuinticSpline, names: &[String], basis: Basis) {
    let powers = match basis {
        Basis::Local => "powers of (t - t0)",
        Basis::Global => "powers of t",
    };
    for (j, name) in names.iter().enumerate() {
        println!(
            "joint {name} ({} segments; coefficients c0..c5 in ascending {powers})",
            fit.segment_count()
        );
        println!(
            "{:>12} {:>12} {:>15} {:>15} {:>15} {:>15} {:>15} {:>15}",
            "t0", "t1", "c0", "c1", "c2", "c3", "c4", "c5"
        );
        for s in fit.segments(j, basis) {
            print!("{:>12.6} {:>12.6}", s.start, s.end);
            for c in s.coefficients {
                print!(" {c:>15.8e}");
            }
            println!();
        }
    }
}

fn parse_end(option: &str, text: &str) -> anyhow::Result<EndCondition> {
    text.parse::<EndCondition>()
        .map_err(|e| anyhow!("{option}: {e}"))
}

fn parse_list(option: &str, text: &str, names: &[String]) -> anyhow::Result<Vec<f64>> {
    let values = text
        .split(',')
        .enumerate()
        .map(|(i, item)| match item.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(anyhow!(
                "{option}: item {} \"{}\" is not a finite number",
                i + 1,
                item.trim()
            )),
        })
        .collect::<anyhow::Result<Vec<f64>>>()?;
    if values.len() != names.len() {
        bail!(
            "{option}: {} values for {} joints ({}): give one per joint, in column order",
            values.len(),
            names.len(),
            names.join(", ")
        );
    }
    Ok(values)
}
