use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

/// hodyn — real-time higher-order dynamics for robot arms on ROS 2.
#[derive(Parser)]
#[command(name = "hodyn", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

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

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        // Without RUST_LOG: errors, the live node's own log lines (ros2-client's rosout target),
        // and not RustDDS's spurious leave_multicast_group errors at shutdown.
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
                tracing_subscriber::EnvFilter::new(
                    "error,ros2_client::rosout=info,rustdds::network::udp_listener=off",
                )
            }),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => return usage_error(err),
    };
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
            let rendered = err.render().to_string();
            let first = rendered.lines().next().unwrap_or("invalid arguments");
            let subcommand = std::env::args().nth(1).filter(|a| !a.starts_with('-'));
            let help =
                subcommand.map_or("hodyn --help".to_owned(), |s| format!("hodyn {s} --help"));
            eprintln!(
                "hodyn: {}; see `{help}`",
                first.trim_start_matches("error: ")
            );
            ExitCode::from(2)
        }
    }
}
