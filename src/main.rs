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
    /// Salvage a truncated recording: every complete message into a complete MCAP file.
    Recover(cli::recover::RecoverArgs),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result: anyhow::Result<ExitCode> = match cli.command {
        Command::Recover(args) => cli::recover::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("hodyn: error: {err:#}");
            ExitCode::from(2)
        }
    }
}
