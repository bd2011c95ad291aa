//! The ROS 2 adapter: command-line conventions, parameters, and (with the live node) topics and
//! services over ros2-client.

pub mod affinity;
mod arrival;
pub mod dds;
mod diagnostics;
mod entities;
pub mod error;
pub mod input;
mod input_backend;
mod live_sample;
mod live_sink;
pub mod node;
pub mod params;
mod processing;
pub mod qos;
pub mod recorder;
pub mod ros_args;
mod services;
pub mod startup;
mod timing;
pub mod transport;
#[cfg(feature = "zenoh")]
pub mod zenoh_clock;
#[cfg(feature = "zenoh")]
mod zenoh_input;
#[cfg(feature = "zenoh")]
pub mod zenoh_node;
#[cfg(feature = "zenoh")]
pub mod zenoh_router;

pub use entities::{input_qos, output_qos};
pub use timing::StageSummary;
