use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

/// hodyn — real-time higher-order dynamics for robot arms on ROS 2.
#[derive(Parser)]
#[command(name = "hodyn", version, about, long_about = None, after_help = MAIN_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The newcomer's path (README "Walkthrough"), shown under `hodyn --help`.
const MAIN_HELP: &str = "\
Examples (from the repository root):
  hodyn demo                                          # live node + simulated sensor, 10 s, records demo.mcap
  hodyn synth fanuc-rotation --out in.mcap            # a synthetic input recording
  hodyn replay in.mcap --config launch-configs/fanuc.params.yaml --out out.mcap
  hodyn plot out.mcap --out figures --urdf robots/fanuc_arm.urdf
  hodyn fit tests/fixtures/fit/table1.csv --end snap=0 --basis global
  hodyn serve --config launch-configs/fanuc.params.yaml

`hodyn <command> --help` shows each command's options with an example.
Logging: RUST_LOG (e.g. RUST_LOG=info or RUST_LOG=hodyn=debug) to stderr; default: errors and warnings.
Errors: one line on stderr, exit status 2 (replay --expect differences: exit 1).";

#[derive(Subcommand)]
enum Command {
    /// Fit the C4 quintic through a CSV of acceleration samples and print its segments.
    Fit(cli::fit::FitArgs),
    /// Efforts Q, Q', Q'' and energies E0..E3 of one state (JSON in, JSON out).
    Dynamics(cli::dynamics::DynamicsArgs),
    /// Salvage a truncated recording: every complete message into a complete MCAP file.
    Recover(cli::recover::RecoverArgs),
    #[cfg(feature = "ros")]
    /// The live ROS 2 node (topics, services, parameters; --ros-args conventions).
    Serve(cli::serve::ServeArgs),
    #[cfg(feature = "ros")]
    /// The node plus a simulated sensor on loopback, with a live status line and a recording.
    Demo(cli::demo::DemoArgs),
    /// Run the pipeline over a recording: inputs and outputs into a new MCAP, optionally compared.
    Replay(cli::replay::ReplayArgs),
    /// Write a synthetic JointAccelerations recording (fanuc-rotation, fanuc-sudden-stop, two-tr, noisy).
    Synth(cli::synth::SynthArgs),
    #[cfg(feature = "plot")]
    /// PNG (and SVG) figures of a recording: one per quantity group, one panel per joint.
    Plot(cli::plot::PlotArgs),
}

/// Blocks of 4 MiB and more (an 80 MB service request being reassembled and decoded, its
/// growing buffers) come from mmap and go back to the OS when freed. glibc's default is a
/// dynamic threshold: after such a block is freed it rises to that size (up to 32 MiB) and the
/// heap may keep twice that unreturned, so the node's RSS after a 10⁷-stamp request varied by
/// ~40 MB from round to round (README "Service requests"). A fixed threshold turns that off;
/// smaller allocations (every per-sample one, the 1 MiB recording chunks) are unchanged.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn return_large_blocks_to_the_os() -> bool {
    const MMAP_THRESHOLD_BYTES: libc::c_int = 4 << 20;
    // SAFETY: mallopt only sets an allocator parameter; it runs first in main, before any
    // other thread exists, and takes no pointers.
    unsafe { libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES) == 1 }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn return_large_blocks_to_the_os() -> bool {
    false
}

fn main() -> ExitCode {
    let fixed_mmap_threshold = return_large_blocks_to_the_os();
    tracing_subscriber::fmt()
        // Without RUST_LOG: errors, hodyn's own warnings (e.g. a truncated recording), the live
        // node's own log lines (ros2-client's rosout target), and not RustDDS's spurious
        // leave_multicast_group errors at shutdown.
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
                tracing_subscriber::EnvFilter::new(
                    "error,hodyn=warn,ros2_client::rosout=info,rustdds::network::udp_listener=off",
                )
            }),
        )
        .with_writer(std::io::stderr)
        // Colours only for a person at a terminal, not in log files and CI output.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => return usage_error(err),
    };
    // One line per run at debug level: `RUST_LOG=hodyn=debug` shows it for every subcommand.
    tracing::debug!(
        version = env!("CARGO_PKG_VERSION"),
        fixed_mmap_threshold,
        "hodyn {}: starting",
        std::env::args().nth(1).unwrap_or_default()
    );
    let result: anyhow::Result<ExitCode> = match cli.command {
        Command::Fit(args) => cli::fit::run(&args),
        Command::Dynamics(args) => cli::dynamics::run(args),
        Command::Recover(args) => cli::recover::run(&args),
        #[cfg(feature = "ros")]
        Command::Serve(args) => cli::serve::run(args),
        #[cfg(feature = "ros")]
        Command::Demo(args) => cli::demo::run(args),
        Command::Replay(args) => cli::replay::run(&args),
        Command::Synth(args) => cli::synth::run(&args),
        #[cfg(feature = "plot")]
        Command::Plot(args) => cli::plot::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            // `{:#}`: the error and its causes on one line, `a: b: c`. Library errors either
            // quote their cause or chain it as `source()`, never both, so each cause is said once.
            eprintln!("hodyn: error: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// Help and version go to stdout as clap prints them; a usage error becomes one line on
/// stderr (exit 2) that names the problem and where to read more.
fn usage_error(err: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match err.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = err.print();
            ExitCode::SUCCESS
        }
        _ => {
            // Everything clap says before the usage, on one line: the message, for missing
            // arguments the indented list of what is missing, and its tips ("a similar argument
            // exists: '--out'").
            let rendered = err.render().to_string();
            let before_usage: Vec<&str> = rendered
                .lines()
                .map(str::trim)
                .take_while(|line| !line.starts_with("Usage:"))
                .filter(|line| !line.is_empty() && !line.starts_with("For more information"))
                .collect();
            let message = before_usage.join(" ");
            let message = match message.trim_start_matches("error: ") {
                "" => "invalid arguments".to_owned(),
                text => text.replace(" tip: ", "; tip: "),
            };
            let subcommand = std::env::args().nth(1).filter(|a| !a.starts_with('-'));
            let help =
                subcommand.map_or("hodyn --help".to_owned(), |s| format!("hodyn {s} --help"));
            eprintln!("hodyn: {message}; see `{help}`");
            ExitCode::from(2)
        }
    }
}
