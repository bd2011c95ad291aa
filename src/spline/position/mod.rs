//! Quintic smoothing spline through joint positions and/or velocities (encoders), streaming
//! (docs/design.md#the-joint-state-estimator).
//!
//! The fit minimises Σ_k (y_k − q(t_k))²/σ² + (1/Q_c) ∫ q'''(t)² dt (velocity samples add
//! their own term with σ_v). Its minimiser is a natural quintic spline with knots at the
//! samples — C4, fifth-order segments, as the acceleration spline — and the same curve is the
//! posterior mean of the state-space model x = (q, q', q''), q''' white noise of density Q_c
//! (Wahba 1978; Wecker & Ansley 1983). So a Kalman filter with a Rauch–Tung–Striebel smoother
//! computes it in O(n) ([`smooth_joint`]), and a fixed-lag smoother over the last L knots
//! computes it streaming ([`PositionEstimator`]).
//!
//! - [`model`]: F, Q, the quintic Hermite between two knot states, σ from the encoder
//!   resolution, Q_c from a cutoff frequency (Q_c = h σ² (2π f_c)⁶).
//! - [`start`]: the exact start (no prior on the first state: a small dense block).
//! - [`lagged`]: the lagged means and cross-covariances and their exact O(L) update.
//! - [`estimator`]: pushes, restarts, consistent-pass segments, the lagged output.
//! - [`full`]: the whole-record smoother.
//!
//! Pure: no I/O, no clocks.

pub mod config;
pub mod error;
pub mod estimator;
pub mod full;
pub mod lagged;
pub mod model;
pub mod start;
pub mod window;

pub use config::{PositionConfig, estimate_sigma, lag_for_bandwidth, resolution_of};
pub use error::PositionError;
pub use estimator::{PositionEstimator, PushOutcome, Start};
pub use full::{hermite_segments, smooth_joint};
pub use model::{JointModel, Measured, State, revolute_encoder_sigma};
pub use start::StartKind;
pub use window::Span;
