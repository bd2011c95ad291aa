//! Smoothing mode: the penalised (Reinsch) cubic smoothing spline of the accelerations.
//!
//! Exact interpolation makes q'' the cubic spline *through* the acceleration samples, which
//! multiplies sample noise by about 6/h² in the snap. In smoothing mode q'' is instead the cubic
//! smoothing spline g of the samples (y_i at knots t_i, weights w_i):
//!
//! ```text
//! minimise  Σ w_i (y_i − g(t_i))²  +  λ ∫ g''(t)² dt ,     natural ends g'' = 0.
//! ```
//!
//! g is still a C2 cubic spline, so the quintic q obtained by integrating it twice stays C4.
//! The quintic integrator needs per knot exactly what this module returns: the smoothed knot
//! values g_i (accelerations) and the knot second derivatives γ_i = g''(t_i) (snaps); the
//! jerk is g' and follows from them.
//!
//! # Pieces
//! - [`ReinschFactor`]: the banded O(n) batch solver (pentadiagonal LDLᵀ), with the residual sum
//!   of squares and the trace of the influence matrix (Hutchinson–de Hoog band of B⁻¹).
//! - [`Smoothing`] and [`smooth_joints`]: how λ is chosen — fixed, from a noise σ by the
//!   discrepancy principle, automatic (σ estimated from high-order differences, then the
//!   discrepancy principle), or plain GCV.
//! - [`StreamingSmoother`]: the same spline for a fixed λ, one sample at a time, with bounded
//!   lookback and settled knots.
//!
//! # Equivalent low-pass cutoff
//! For uniform spacing h and unit weights the smoother is, away from the ends, a linear
//! time-invariant filter. Replacing the sum by an integral, Σ_i (y_i − g(t_i))² ≈ (1/h) ∫ (y − g)²,
//! the functional becomes (1/h)[∫ (y − g)² + λh ∫ g''²], whose Euler–Lagrange equation is
//! g + λh g'''' = y, i.e. in frequency
//!
//! ```text
//! H(ω) = 1 / (1 + λ h ω⁴),     half gain at  ω_c = (λh)^(-1/4),  f_c = (λh)^(-1/4) / (2π).
//! ```
//!
//! The exact response of the discrete Reinsch equations on an infinite uniform grid (symbols
//! Q ↦ −4 sin²(θ/2)/h, R ↦ h (2 + cos θ)/3, θ = ωh) is
//! H(θ) = 1 / (1 + 48 λ sin⁴(θ/2) / (h³ (2 + cos θ))); its O(θ²) corrections cancel, so the
//! continuous formula is accurate to O(θ⁴): within 1 % of the gain for f ≤ 0.2·f_s. See
//! [`cutoff_frequency_hz`], [`lambda_for_cutoff`], [`discrete_gain`]. Smoothing with a cutoff f_c
//! removes noise above f_c and attenuates the signal's own content near f_c; for derivative
//! (snap) accuracy the cutoff should sit just above the motion's bandwidth.

mod noise;
mod reinsch;
mod select;
mod stream;

pub use noise::{
    NoiseEstimate, ScaleEstimator, difference_sigma, difference_sigma_with, estimate_noise_sigma,
    normalized_differences,
};
pub use reinsch::{ReinschFactor, SmoothSolution};
pub use select::{gcv_lambda, lambda_for_residual, lambda_for_sigma};
pub use stream::{DEFAULT_SETTLE_TOLERANCE, StreamingSmoother, lambda_from_initial_block};

use std::str::FromStr;

/// Errors of the smoothing module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SmoothingError {
    #[error("smoothing needs at least {needed} knots, got {got}")]
    TooFewKnots { needed: usize, got: usize },
    #[error("{what}: expected {expected} values, got {got}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("knots must increase strictly: t[{index}] = {current} after t[{}] = {previous}", index - 1)]
    NonIncreasingKnots {
        index: usize,
        previous: f64,
        current: f64,
    },
    #[error("non-finite {what} at index {index}")]
    NonFinite { what: &'static str, index: usize },
    #[error("smoothing weight λ must be finite and ≥ 0, got {lambda}")]
    InvalidLambda { lambda: f64 },
    #[error("noise σ must be finite and > 0, got {sigma}")]
    InvalidSigma { sigma: f64 },
    #[error("weight w[{index}] must be finite and > 0, got {value}")]
    InvalidWeight { index: usize, value: f64 },
    #[error("system not positive definite at interior knot {row}: pivot {pivot}")]
    NotPositiveDefinite { row: usize, pivot: f64 },
    #[error(
        "unknown smoothing '{input}': expected off, auto, gcv, lambda=VALUE or a noise σ (number > 0)"
    )]
    Parse { input: String },
    #[error("settle tolerance must be finite and in (0, 1), got {tolerance}")]
    InvalidSettleTolerance { tolerance: f64 },
    #[error("{what} must be at least {min}, got {got}")]
    InvalidCapacity {
        what: &'static str,
        min: usize,
        got: usize,
    },
    #[error("sample {sample}: interval dt = {dt_s} s must be finite and > 0")]
    InvalidInterval { sample: u64, dt_s: f64 },
    #[error("sample {sample}: non-finite value for joint {joint}")]
    NonFiniteSample { sample: u64, joint: usize },
    #[error(
        "sample {sample}: {held} knots held, buffer capacity {capacity} full of settled knots not taken"
    )]
    BufferFull {
        sample: u64,
        held: usize,
        capacity: usize,
    },
    #[error("knot {knot} not held (held: {first}..{end})")]
    KnotNotHeld { knot: u64, first: u64, end: u64 },
    #[error("sample {sample}: the stream was finished")]
    Finished { sample: u64 },
    #[error("joint {joint} out of range (joints: {n_joints})")]
    JointOutOfRange { joint: usize, n_joints: usize },
}

/// How the smoothing weight λ is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Smoothing {
    /// No smoothing: exact interpolation (λ = 0 here; the exact fit with its own end conditions
    /// is `spline::batch`).
    Off,
    /// Noise standard deviation σ of the samples is known (same units as the samples): λ from
    /// the discrepancy principle Σ (y_i − g_i)² = n σ².
    NoiseSigma(f64),
    /// σ estimated from high-order differences of the samples ([`estimate_noise_sigma`]), then
    /// the discrepancy principle.
    Auto,
    /// Plain generalised cross-validation. Known to undersmooth for derivatives: on the
    /// benchmark its snap error is several times that of [`Smoothing::Auto`].
    Gcv,
    /// A fixed λ (units: s³ for unit weights; see [`cutoff_frequency_hz`]).
    Lambda(f64),
}

impl FromStr for Smoothing {
    type Err = SmoothingError;

    /// CLI spelling: `off`, `auto`, `gcv`, `lambda=VALUE`, or a number (the noise σ).
    fn from_str(input: &str) -> Result<Self, Self::Err> {
        let trimmed = input.trim();
        let parse_err = || SmoothingError::Parse {
            input: input.to_string(),
        };
        match trimmed.to_ascii_lowercase().as_str() {
            "off" => return Ok(Smoothing::Off),
            "auto" => return Ok(Smoothing::Auto),
            "gcv" => return Ok(Smoothing::Gcv),
            _ => {}
        }
        if let Some(value) = trimmed.strip_prefix("lambda=") {
            let lambda: f64 = value.trim().parse().map_err(|_| parse_err())?;
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(SmoothingError::InvalidLambda { lambda });
            }
            return Ok(Smoothing::Lambda(lambda));
        }
        let sigma: f64 = trimmed.parse().map_err(|_| parse_err())?;
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(SmoothingError::InvalidSigma { sigma });
        }
        Ok(Smoothing::NoiseSigma(sigma))
    }
}

impl std::fmt::Display for Smoothing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Smoothing::Off => write!(f, "off"),
            Smoothing::NoiseSigma(sigma) => write!(f, "{sigma}"),
            Smoothing::Auto => write!(f, "auto"),
            Smoothing::Gcv => write!(f, "gcv"),
            Smoothing::Lambda(lambda) => write!(f, "lambda={lambda}"),
        }
    }
}

/// Checks that knots are finite and strictly increasing and that there are at least 2.
pub(crate) fn validate_knots(knots_s: &[f64]) -> Result<(), SmoothingError> {
    if knots_s.len() < 2 {
        return Err(SmoothingError::TooFewKnots {
            needed: 2,
            got: knots_s.len(),
        });
    }
    if let Some(index) = knots_s.iter().position(|t| !t.is_finite()) {
        return Err(SmoothingError::NonFinite {
            what: "knot",
            index,
        });
    }
    for index in 1..knots_s.len() {
        if knots_s[index] <= knots_s[index - 1] {
            return Err(SmoothingError::NonIncreasingKnots {
                index,
                previous: knots_s[index - 1],
                current: knots_s[index],
            });
        }
    }
    Ok(())
}

/// Checks the knots, that there is one sample per knot and that every sample is finite.
pub(crate) fn validate_samples(knots_s: &[f64], samples: &[f64]) -> Result<(), SmoothingError> {
    validate_knots(knots_s)?;
    if samples.len() != knots_s.len() {
        return Err(SmoothingError::LengthMismatch {
            what: "samples",
            expected: knots_s.len(),
            got: samples.len(),
        });
    }
    match samples.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SmoothingError::NonFinite {
            what: "sample",
            index,
        }),
        None => Ok(()),
    }
}

/// Mean knot spacing (t_{n−1} − t_0)/(n − 1), the h of the cutoff formula for non-uniform knots.
pub fn mean_spacing_s(knots_s: &[f64]) -> f64 {
    match knots_s {
        [first, .., last] => (last - first) / (knots_s.len() - 1) as f64,
        _ => f64::NAN,
    }
}

/// Half-gain cutoff f_c = (λh)^(-1/4)/(2π) in Hz for weight λ and spacing h (s), unit weights.
pub fn cutoff_frequency_hz(lambda: f64, spacing_s: f64) -> f64 {
    (lambda * spacing_s).powf(-0.25) / (2.0 * std::f64::consts::PI)
}

/// The λ whose half-gain cutoff is `cutoff_hz` at spacing h: λ = 1 / (h (2π f_c)⁴).
pub fn lambda_for_cutoff(cutoff_hz: f64, spacing_s: f64) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * cutoff_hz;
    1.0 / (spacing_s * omega.powi(4))
}

/// Gain of the continuous approximation, 1/(1 + λhω⁴), at frequency `f_hz`.
pub fn continuous_gain(lambda: f64, spacing_s: f64, f_hz: f64) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * f_hz;
    1.0 / (1.0 + lambda * spacing_s * omega.powi(4))
}

/// Exact gain of the discrete smoother on an infinite uniform grid at frequency `f_hz`:
/// 1 / (1 + 48 λ sin⁴(θ/2) / (h³ (2 + cos θ))), θ = 2π f h.
pub fn discrete_gain(lambda: f64, spacing_s: f64, f_hz: f64) -> f64 {
    let theta = 2.0 * std::f64::consts::PI * f_hz * spacing_s;
    let s = (0.5 * theta).sin();
    1.0 / (1.0 + 48.0 * lambda * s.powi(4) / (spacing_s.powi(3) * (2.0 + theta.cos())))
}

/// One joint's smoothing result.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothedJoint {
    /// The weight used.
    pub lambda: f64,
    /// The noise σ the weight was chosen for (configured or estimated), if any.
    pub sigma: Option<f64>,
    /// Knot values g_i and knot second derivatives γ_i (snaps), RSS.
    pub solution: SmoothSolution,
    /// Trace of the influence matrix (effective degrees of freedom).
    pub influence_trace: f64,
}

/// Several joints smoothed on shared knots.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothedSpline {
    pub knots_s: Vec<f64>,
    pub joints: Vec<SmoothedJoint>,
}

/// Smooths every joint (samples per joint, all on `knots_s`) with λ chosen per joint as
/// `smoothing` says; unit weights.
pub fn smooth_joints<S: AsRef<[f64]>>(
    knots_s: &[f64],
    joints: &[S],
    smoothing: Smoothing,
) -> Result<SmoothedSpline, SmoothingError> {
    validate_knots(knots_s)?;
    let mut out = Vec::with_capacity(joints.len());
    for samples in joints {
        out.push(smooth_joint(knots_s, samples.as_ref(), smoothing)?);
    }
    Ok(SmoothedSpline {
        knots_s: knots_s.to_vec(),
        joints: out,
    })
}

/// Smooths one joint; see [`smooth_joints`].
pub fn smooth_joint(
    knots_s: &[f64],
    samples: &[f64],
    smoothing: Smoothing,
) -> Result<SmoothedJoint, SmoothingError> {
    validate_samples(knots_s, samples)?;
    let (lambda, sigma) = match smoothing {
        Smoothing::Off => (0.0, None),
        Smoothing::Lambda(lambda) => (lambda, None),
        Smoothing::NoiseSigma(sigma) => (lambda_for_sigma(knots_s, samples, sigma)?, Some(sigma)),
        Smoothing::Auto => {
            let estimate = estimate_noise_sigma(knots_s, samples)?;
            if estimate.sigma > 0.0 {
                (
                    lambda_for_sigma(knots_s, samples, estimate.sigma)?,
                    Some(estimate.sigma),
                )
            } else {
                // Noise-free (e.g. polynomial) data: interpolate.
                (0.0, Some(0.0))
            }
        }
        Smoothing::Gcv => (gcv_lambda(knots_s, samples)?, None),
    };
    let factor = ReinschFactor::new(knots_s, None, lambda)?;
    let solution = factor.solve(samples)?;
    Ok(SmoothedJoint {
        lambda,
        sigma,
        solution,
        influence_trace: factor.influence_trace(),
    })
}

impl SmoothedSpline {
    /// Derivative `order` (0 = g, 1 = g', 2 = g'', 3 = g''') of joint `joint` at `t_s`
    /// (clamped to the knot range; g'' is linear between knots, g''' piecewise constant).
    pub fn eval(&self, joint: usize, order: usize, t_s: f64) -> Result<f64, SmoothingError> {
        let j = &self
            .joints
            .get(joint)
            .ok_or(SmoothingError::JointOutOfRange {
                joint,
                n_joints: self.joints.len(),
            })?
            .solution;
        eval_cubic(&self.knots_s, &j.values, &j.second_derivatives, order, t_s)
    }
}

/// Evaluates the cubic spline with knot values `values` and knot second derivatives
/// `second` at `t_s` (derivative `order` 0..=3; higher orders are 0). Segment lookup by
/// binary search; `t_s` outside the knots extrapolates the end segment's cubic. The knots need
/// at least 2 entries and the three slices equal lengths.
pub fn eval_cubic(
    knots_s: &[f64],
    values: &[f64],
    second: &[f64],
    order: usize,
    t_s: f64,
) -> Result<f64, SmoothingError> {
    let n = knots_s.len();
    if n < 2 {
        return Err(SmoothingError::TooFewKnots { needed: 2, got: n });
    }
    for (what, len) in [
        ("values", values.len()),
        ("second derivatives", second.len()),
    ] {
        if len != n {
            return Err(SmoothingError::LengthMismatch {
                what,
                expected: n,
                got: len,
            });
        }
    }
    let k = knots_s
        .partition_point(|&t| t <= t_s)
        .saturating_sub(1)
        .min(n - 2);
    let h = knots_s[k + 1] - knots_s[k];
    let a = (knots_s[k + 1] - t_s) / h;
    let b = 1.0 - a;
    let (g0, g1, m0, m1) = (values[k], values[k + 1], second[k], second[k + 1]);
    Ok(match order {
        0 => a * g0 + b * g1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0,
        1 => {
            (g1 - g0) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0 + (3.0 * b * b - 1.0) / 6.0 * h * m1
        }
        2 => a * m0 + b * m1,
        3 => (m1 - m0) / h,
        _ => 0.0,
    })
}
