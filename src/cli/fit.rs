//! `hodyn fit SAMPLES.csv`: batch C4 quintic fit of a CSV of acceleration samples.
//!
//! Input: header `t,<joint>,<joint>,…`, then one row per sample: time in seconds (strictly
//! increasing) and one acceleration per joint. Output: the segments per joint, as a table or
//! (`--json`) `{"joints":[{"name":…,"segments":[{"t0":…,"t1":…,"coeffs":[c0,…,c5]}]}]}`.
//! Every input error names file:line:column.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, anyhow, bail};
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
Defaults: --start jerk=0 (the robot starts at rest, as in the seeds) and --end not-a-knot
(assumes nothing about how the recording ends; the live node's default leading edge). The seeds'
Table 1 uses --start jerk=0 --end snap=0. Not-a-knot needs one extra interval per end
(both ends not-a-knot: at least 4 samples).
Coefficients: ascending powers of (t - t0) for --basis local, of t for --basis global.")]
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

/// The samples of a CSV file, column-major, with the line of every row for messages.
struct Samples {
    names: Vec<String>,
    times: Vec<f64>,
    accelerations: Vec<Vec<f64>>,
    last_line: u64,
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
    let smoothing: Smoothing = args.smoothing.parse().map_err(|e| {
        anyhow!("--smoothing: {e}; use off, auto, gcv, lambda=V or a noise level SIGMA")
    })?;
    let smoothing_on = smoothing != Smoothing::Off;
    if smoothing_on && (args.start.is_some() || args.end.is_some()) {
        bail!(
            "--start/--end do not apply with --smoothing {smoothing}: the smoothing spline has natural ends (snap 0)"
        );
    }
    let samples = read_samples(&file)?;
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
        let values: Vec<&[f64]> = smoothed
            .joints
            .iter()
            .map(|j| j.solution.values.as_slice())
            .collect();
        let snaps: Vec<&[f64]> = smoothed
            .joints
            .iter()
            .map(|j| j.solution.second_derivatives.as_slice())
            .collect();
        for (name, joint) in samples.names.iter().zip(&smoothed.joints) {
            let sigma = joint
                .sigma
                .map_or_else(|| "-".to_owned(), |s| format!("{s:.6e}"));
            eprintln!(
                "hodyn fit: joint {name}: smoothing weight λ = {:.6e}, noise σ = {sigma}",
                joint.lambda
            );
        }
        QuinticSpline::from_acceleration_spline(
            &samples.times,
            &values,
            &snaps,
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

fn read_samples(file: &str) -> anyhow::Result<Samples> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_path(file)
        .map_err(|e| anyhow!("{file}: cannot read: {}", csv_reason(&e)))?;
    let mut records = reader.records();
    let header = match records.next() {
        None => bail!("{file}:1:1: empty file: expected a header t,<joint>,..."),
        Some(record) => record.map_err(|e| csv_error(file, &e))?,
    };
    // A UTF-8 byte-order mark (spreadsheet exports) is not part of the first name.
    let first = header
        .get(0)
        .map(|f| f.trim_start_matches('\u{feff}').trim());
    if first != Some("t") {
        bail!(
            "{file}:1:1: first header column is \"{}\", expected \"t\" (time in seconds): the header is t,<joint>,...",
            header.get(0).unwrap_or("")
        );
    }
    if header.len() < 2 {
        bail!(
            "{file}:1:2: header has no joint columns: expected t,<joint>,... with one acceleration column per joint"
        );
    }
    let names: Vec<String> = header.iter().skip(1).map(str::to_string).collect();
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() {
            bail!("{file}:1:{}: empty joint name in the header", i + 2);
        }
        if names[..i].contains(name) {
            bail!(
                "{file}:1:{}: joint \"{name}\" appears twice in the header",
                i + 2
            );
        }
    }
    let mut samples = Samples {
        accelerations: vec![Vec::new(); names.len()],
        names,
        times: Vec::new(),
        last_line: 1,
    };
    let mut previous: Option<(f64, u64)> = None;
    for record in records {
        let record = record.map_err(|e| csv_error(file, &e))?;
        let line = record.position().map_or(0, |p| p.line());
        samples.last_line = line;
        let expected = samples.names.len() + 1;
        if record.len() != expected {
            bail!(
                "{file}:{line}:{}: row has {} fields, the header has {expected} (t and {} joints): every row needs a time and one acceleration per joint",
                record.len().min(expected) + 1,
                record.len(),
                samples.names.len()
            );
        }
        for (column, field) in record.iter().enumerate() {
            let what = if column == 0 {
                "time t".to_string()
            } else {
                format!("acceleration of joint \"{}\"", samples.names[column - 1])
            };
            let value: f64 = field.parse().map_err(|_| {
                anyhow!(
                    "{file}:{line}:{}: {what} \"{field}\" is not a number",
                    column + 1
                )
            })?;
            if value.is_nan() {
                bail!("{file}:{line}:{}: {what} is NaN", column + 1);
            }
            if value.is_infinite() {
                bail!("{file}:{line}:{}: {what} is infinite", column + 1);
            }
            if column == 0 {
                if let Some((t_previous, line_previous)) = previous
                    && value <= t_previous
                {
                    let kind = if value == t_previous {
                        "duplicates"
                    } else {
                        "is before"
                    };
                    bail!(
                        "{file}:{line}:1: t = {value} {kind} t = {t_previous} of line {line_previous}: times must strictly increase (sort the rows, drop duplicates)"
                    );
                }
                previous = Some((value, line));
                samples.times.push(value);
            } else {
                samples.accelerations[column - 1].push(value);
            }
        }
    }
    Ok(samples)
}

fn csv_reason(error: &csv::Error) -> String {
    match error.kind() {
        csv::ErrorKind::Io(e) => e.to_string(),
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8 text".to_string(),
        _ => error.to_string(),
    }
}

fn csv_error(file: &str, error: &csv::Error) -> anyhow::Error {
    let (line, column) = match error.kind() {
        csv::ErrorKind::Utf8 { pos, err } => {
            (pos.as_ref().map_or(0, |p| p.line()), err.field() + 1)
        }
        _ => (error.position().map_or(0, |p| p.line()), 1),
    };
    anyhow!("{file}:{line}:{column}: {}", csv_reason(error))
}
