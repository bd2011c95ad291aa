//! hodyn: higher-order dynamics for robot arms.
//!
//! The pure, deterministic core ([`spline`], [`dynamics`]) knows nothing of ROS or files;
//! [`pipeline`] turns samples into output messages using message stamps only; [`driver`] is
//! one sample's way through it (decode, process, encode, sink), the same for every adapter
//! (`bag`, `ros`, the CLI in `main.rs`) around it.

pub mod bag;
pub mod config;
pub mod driver;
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
