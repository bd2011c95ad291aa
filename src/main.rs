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
    /// Run the pipeline over a recording: inputs and outputs into a new MCAP, optionally compared.
    Replay(cli::replay::ReplayArgs),
    /// Write a synthetic JointAccelerations recording (fanuc-rotation, fanuc-sudden-stop, two-tr, noisy).
    Synth(cli::synth::SynthArgs),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result: anyhow::Result<ExitCode> = match cli.command {
        Command::Fit(args) => cli::fit::run(&args),
        Command::Dynamics(args) => cli::dynamics::run(args),
        Command::Recover(args) => cli::recover::run(&args),
        Command::Replay(args) => cli::replay::run(&args),
        Command::Synth(args) => cli::synth::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("hodyn: error: {err:#}");
            ExitCode::from(2)
        }
    }
}
