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
    /// Efforts Q, Q', Q'' and energies E0..E3 of one state (JSON in, JSON out).
    Dynamics(cli::dynamics::DynamicsArgs),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result: anyhow::Result<ExitCode> = match cli.command {
        Command::Dynamics(args) => cli::dynamics::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("hodyn: error: {err:#}");
            ExitCode::from(2)
        }
    }
}
