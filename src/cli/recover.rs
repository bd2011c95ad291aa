//! `hodyn recover IN.mcap OUT.mcap`: salvage a truncated recording into a complete file.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;

/// Arguments of `hodyn recover`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Reads up to the cut (a crash, a kill -9, a full disk) and writes every complete message, with its
channel and schema, into a new file with an index; prints what was kept. `hodyn replay` reads a
truncated file directly too; recover makes it readable by every other MCAP tool.

Example (live.mcap: a recording whose writer did not finish):
  hodyn recover live.mcap live.recovered.mcap")]
pub struct RecoverArgs {
    /// The (possibly truncated) recording to read.
    pub input: PathBuf,
    /// The complete MCAP file to write (must differ from the input).
    pub output: PathBuf,
}

/// Runs `recover`; prints one summary line on stdout.
pub fn run(args: &RecoverArgs) -> anyhow::Result<ExitCode> {
    // (BagError carries its causes in its own message and has no source: the chain printed
    // by main says each once.)
    let report = hodyn::bag::recover(&args.input, &args.output).with_context(|| {
        format!(
            "recover {} → {}",
            args.input.display(),
            args.output.display()
        )
    })?;
    println!("{report}; wrote {}", args.output.display());
    Ok(ExitCode::SUCCESS)
}
