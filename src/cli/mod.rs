//! Subcommand implementations of the `hodyn` binary. Each returns `anyhow::Result<ExitCode>`;
//! `main` prints an error once, on one line, and exits with status 2.

#[cfg(feature = "ros")]
pub mod demo;
pub mod dynamics;
pub mod fit;
#[cfg(feature = "plot")]
pub mod plot;
pub mod recover;
pub mod replay;
#[cfg(feature = "ros")]
pub mod serve;
pub mod synth;
pub mod values;
