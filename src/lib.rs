//! hodyn: higher-order dynamics for robot arms.
//!
//! The pure, deterministic core ([`spline`], [`dynamics`]) knows nothing of ROS or files;
//! [`pipeline`] turns samples into output messages using message stamps only; the adapters
//! (`bag`, `ros`, the CLI in `main.rs`) sit around it.

pub mod bag;
pub mod config;
pub mod dynamics;
pub mod msgs;
pub mod pipeline;
#[cfg(feature = "plot")]
pub mod plot;
#[cfg(feature = "ros")]
pub mod ros;
pub mod samples_csv;
pub mod spline;
pub mod synth;
