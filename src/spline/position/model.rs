//! The state-space model behind the quintic smoothing spline through positions
//! (docs/design.md#the-joint-state-estimator).
//!
//! State x = (q, q', q''); the jerk q''' is white noise of density Q_c (integrated Wiener
//! process of order 2). Over an interval h the state moves by the transition F(h) and picks up
//! the noise w ~ N(0, Q(h)):
//!
//! ```text
//! F = [[1, h, h²/2], [0, 1, h], [0, 0, 1]],
//! Q = Q_c [[h⁵/20, h⁴/8, h³/6], [h⁴/8, h³/3, h²/2], [h³/6, h²/2, h]].
//! ```
//!
//! Q/Q_c is the Gramian of the jerk-to-state map, so (x₁ − F x₀)ᵀ Q⁻¹ (x₁ − F x₀) is
//! (1/Q_c) min ∫ q'''² dt over all q joining the two states, and the minimiser is the quintic
//! Hermite of the two states ([`hermite`]). With measurements y = H x + e this makes the
//! posterior mean the smoothing spline (Wahba 1978; Wecker & Ansley 1983).

use nalgebra::{Matrix3, Vector3};

use super::super::segment::LocalCoefficients;

/// (q, q', q'') of one joint at one knot.
pub type State = [f64; 3];

/// What the samples of a joint measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measured {
    /// Positions only (H = [1, 0, 0]).
    Position,
    /// Velocities only (H = [0, 1, 0]); the position is their integral from the start state.
    Velocity,
    /// Positions and velocities (the 2×3 H), each with its own σ.
    PositionVelocity,
}

impl Measured {
    /// Whether positions are measured.
    pub fn position(self) -> bool {
        matches!(self, Self::Position | Self::PositionVelocity)
    }

    /// Whether velocities are measured.
    pub fn velocity(self) -> bool {
        matches!(self, Self::Velocity | Self::PositionVelocity)
    }
}

/// The model of one joint: measurement noise and jerk density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointModel {
    /// What is measured.
    pub measured: Measured,
    /// σ of a position sample (rad or m); unused without positions.
    pub position_sigma: f64,
    /// σ of a velocity sample (rad/s or m/s); unused without velocities.
    pub velocity_sigma: f64,
    /// Q_c, the density of the white jerk ((rad/s³)² · s); larger follows the data closer.
    pub jerk_density: f64,
}

/// Transition over `h` seconds.
#[inline]
pub fn transition(h: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, h, 0.5 * h * h, 0.0, 1.0, h, 0.0, 0.0, 1.0)
}

/// Process noise over `h` seconds for jerk density `qc`.
pub fn process_noise(h: f64, qc: f64) -> Matrix3<f64> {
    let (h2, h3) = (h * h, h * h * h);
    let (h4, h5) = (h3 * h, h3 * h2);
    Matrix3::new(
        h5 / 20.0,
        h4 / 8.0,
        h3 / 6.0,
        h4 / 8.0,
        h3 / 3.0,
        h2 / 2.0,
        h3 / 6.0,
        h2 / 2.0,
        h,
    ) * qc
}

/// Q⁻¹ in closed form (the inverse of the Gramian, exact for every h > 0).
pub fn process_noise_inverse(h: f64, qc: f64) -> Matrix3<f64> {
    let (h2, h3) = (h * h, h * h * h);
    let (h4, h5) = (h3 * h, h3 * h2);
    Matrix3::new(
        720.0 / h5,
        -360.0 / h4,
        60.0 / h3,
        -360.0 / h4,
        192.0 / h3,
        -36.0 / h2,
        60.0 / h3,
        -36.0 / h2,
        9.0 / h,
    ) / qc
}

/// Local coefficients (ascending powers of t − t₀) of the quintic Hermite joining state `x0`
/// at t₀ to state `x1` at t₀ + `h`: the conditional mean of q between two knots given their
/// states, and the minimiser of ∫ q'''² between them.
pub fn hermite(x0: &State, x1: &State, h: f64) -> LocalCoefficients {
    let [p0, v0, a0] = *x0;
    let [p1, v1, a1] = *x1;
    let dp = p1 - p0;
    let (h2, h3) = (h * h, h * h * h);
    [
        p0,
        v0,
        0.5 * a0,
        (20.0 * dp - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3),
        (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2) / (2.0 * h3 * h),
        (12.0 * dp - 6.0 * (v1 + v0) * h - (a0 - a1) * h2) / (2.0 * h3 * h2),
    ]
}

/// Converts a state array to a vector.
#[inline]
pub fn vector(x: &State) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

/// Converts a vector to a state array.
#[inline]
pub fn state(v: &Vector3<f64>) -> State {
    [v[0], v[1], v[2]]
}

/// Encoder quantisation noise of a revolute joint: quantum Δ = 2π / 2^bits, σ = Δ / √12
/// (the standard deviation of a uniform rounding error).
pub fn revolute_encoder_sigma(resolution_bits: u32) -> f64 {
    let quantum = std::f64::consts::TAU / 2f64.powi(resolution_bits as i32);
    quantum / 12f64.sqrt()
}

/// Q_c for a cutoff of `bandwidth_hz` with position noise `position_sigma` at the nominal
/// sample interval `interval_s`. Away from the ends the smoother is the low-pass
/// 1/(1 + (ω/ω_c)⁶) with ω_c = (Q_c/(h σ²))^(1/6), hence Q_c = h σ² (2π f_c)⁶.
pub fn jerk_density_for_position(bandwidth_hz: f64, position_sigma: f64, interval_s: f64) -> f64 {
    let omega = std::f64::consts::TAU * bandwidth_hz;
    interval_s * position_sigma * position_sigma * omega.powi(6)
}

/// Q_c for a cutoff of `bandwidth_hz` from velocity samples alone: on the velocity the model
/// is the cubic smoothing spline, low-pass 1/(1 + (ω/ω_c)⁴) with ω_c = (Q_c/(h σ_v²))^(1/4),
/// hence Q_c = h σ_v² (2π f_c)⁴.
pub fn jerk_density_for_velocity(bandwidth_hz: f64, velocity_sigma: f64, interval_s: f64) -> f64 {
    let omega = std::f64::consts::TAU * bandwidth_hz;
    interval_s * velocity_sigma * velocity_sigma * omega.powi(4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spline::segment::evaluate_local;

    #[test]
    fn closed_form_inverse_is_the_inverse() {
        for h in [1e-3f64, 0.02, 0.7] {
            // Q is ill-conditioned for small h (entries h⁵ … h); D Q D with
            // D = diag(h^-5/2, h^-3/2, h^-1/2) is the same matrix for every h, so the check is
            // made on the scaled pair, where rounding stays near machine precision.
            let d = Matrix3::from_diagonal(&Vector3::new(h.powf(-2.5), h.powf(-1.5), h.powf(-0.5)));
            let d_inv = d.try_inverse().unwrap();
            let scaled = d * process_noise(h, 3.0) * d;
            let scaled_inverse = d_inv * process_noise_inverse(h, 3.0) * d_inv;
            let error = (scaled * scaled_inverse - Matrix3::identity()).abs().max();
            assert!(error < 1e-12, "h = {h}: Q Q⁻¹ − I = {error:e}");
        }
    }

    #[test]
    fn hermite_meets_both_states() {
        let (x0, x1, h) = ([0.3, -1.2, 4.0], [0.1, 0.5, -2.0], 0.04);
        let c = hermite(&x0, &x1, h);
        let start = evaluate_local(&c, 0.0);
        let end = evaluate_local(&c, h);
        for d in 0..3 {
            assert!((start[d] - x0[d]).abs() < 1e-12, "start d{d}: {start:?}");
            let scale = 1.0 + x1[d].abs();
            assert!((end[d] - x1[d]).abs() < 1e-9 * scale, "end d{d}: {end:?}");
        }
    }

    #[test]
    fn twenty_bit_encoder_sigma() {
        let sigma = revolute_encoder_sigma(20);
        let quantum = std::f64::consts::TAU / 1_048_576.0;
        assert!((sigma * 12f64.sqrt() - quantum).abs() < 1e-20);
    }
}
