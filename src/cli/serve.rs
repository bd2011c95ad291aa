//! `hodyn serve [--config PARAMS.yaml] [--ros-args ...]`: the live ROS 2 node.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use hodyn::ros::dds::DdsEnvironment;
use hodyn::ros::node::{self, NodeOptionsHodyn};
use hodyn::ros::ros_args::RosArgs;

/// Arguments of `hodyn serve`.
#[derive(clap::Args, Debug)]
#[command(after_help = serve_help())]
pub struct ServeArgs {
    /// ROS 2 parameter file (`hodyn: ros__parameters:` or `/**:`); same as `--ros-args --params-file`.
    #[arg(long, value_name = "PARAMS.yaml")]
    pub config: Vec<PathBuf>,
    /// `--ros-args -r __ns:=/arm -r __node:=name -r from:=to -p name:=value --params-file F`.
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "--ros-args ..."
    )]
    pub ros_args: Vec<String>,
}

fn serve_help() -> String {
    let mut text = String::from(
        "Examples (from the repository root):\n  \
         hodyn serve --config launch-configs/fanuc.params.yaml\n  \
         hodyn serve --ros-args -r __ns:=/arm -p robot_description_file:=robots/two_tr.urdf -p spline.lag_samples:=2\n\n\
         Parameters:\n",
    );
    for p in hodyn::config::PARAMETERS {
        let kind = if p.read_only {
            ""
        } else {
            " (settable while running)"
        };
        text.push_str(&format!("  {:<24} {}{kind}\n", p.name, p.description));
    }
    for p in hodyn::ros::params::ADAPTER_PARAMETERS {
        let kind = if p.read_only {
            ""
        } else {
            " (settable while running)"
        };
        text.push_str(&format!("  {:<24} {}{kind}\n", p.name, p.description));
    }
    text.push_str(
        "\nEnvironment: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE (LOCALHOST | SUBNET | OFF), \
         RMW_IMPLEMENTATION (rmw_cyclonedds_cpp → Cyclone service mapping), RUST_LOG (log level).",
    );
    text
}

/// Splits the argument list into hodyn's own options and the `--ros-args` sections.
pub fn parse_ros_args(args: &[String]) -> anyhow::Result<RosArgs> {
    let (ros_args, rest) = RosArgs::parse(args).context("--ros-args")?;
    if let Some(extra) = rest.first() {
        anyhow::bail!("unexpected argument `{extra}` (ROS arguments go after --ros-args)");
    }
    Ok(ros_args)
}

/// Waits for SIGINT or SIGTERM.
pub async fn termination_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// Runs the node until SIGINT/SIGTERM.
pub fn run(args: ServeArgs) -> anyhow::Result<ExitCode> {
    let ros_args = parse_ros_args(&args.ros_args)?;
    let dds = DdsEnvironment::from_env()?;
    // Multi-threaded, 2 workers: measured against current_thread and 1 worker with
    // benches/latency.rs (2026-12-14): the same median within noise on this 2-core machine.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    let summary = runtime.block_on(async {
        node::run(
            NodeOptionsHodyn {
                ros_args,
                config_files: args.config,
                dds,
                extra_parameters: Vec::new(),
            },
            hodyn::driver::pipeline_factory(),
            Box::pin(termination_signal()),
        )
        .await
    })?;
    eprintln!(
        "hodyn serve: {} samples received, {} rejected, {} messages published{}{}",
        summary.received,
        summary.rejected,
        summary.published,
        match summary.undecodable_requests {
            0 => String::new(),
            n => format!(", {n} undecodable service requests"),
        },
        match &summary.recording {
            Some(r) => format!(
                ", {} messages recorded to {}{}",
                r.written,
                r.path.display(),
                if r.dropped > 0 {
                    format!(" ({} dropped: disk too slow)", r.dropped)
                } else {
                    String::new()
                }
            ),
            None => String::new(),
        }
    );
    if summary.received > 0 {
        let stages: Vec<String> = summary
            .stages
            .iter()
            .map(|s| format!("{} {:.0}/{:.0}", s.name, s.p50_us, s.p99_us))
            .collect();
        eprintln!(
            "hodyn serve stages (p50/p99 µs over the last samples): {}; {} of {} samples taken \
             while the input thread polled",
            stages.join(", "),
            summary.taken_while_polling,
            summary.received
        );
    }
    runtime.shutdown_timeout(std::time::Duration::from_millis(500));
    Ok(ExitCode::SUCCESS)
}
