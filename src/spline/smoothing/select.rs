//! Choosing λ: discrepancy principle (known or estimated σ) and generalised cross-validation.

use super::{ReinschFactor, SmoothingError, mean_spacing_s, validate_samples};

/// λ is searched over λ = ρ · h̄³ with ρ in this range of log10 (h̄ the mean spacing; ρ = 1 puts
/// the cutoff near f_s/6, ρ = 1e12 is a straight line for any practical n).
const LOG10_RHO_MIN: f64 = -8.0;
const LOG10_RHO_MAX: f64 = 12.0;

fn rss_at(knots_s: &[f64], samples: &[f64], lambda: f64) -> Result<f64, SmoothingError> {
    Ok(ReinschFactor::new(knots_s, None, lambda)?
        .solve(samples)?
        .residual_sum_of_squares)
}

/// The λ with residual sum of squares RSS(λ) = `target_rss` (unit weights). RSS grows
/// monotonically from 0 (λ = 0, interpolation) to the straight-line fit's RSS (λ → ∞), so a
/// bisection in log λ finds it; a target at or beyond the straight line's RSS returns the
/// largest λ searched (a straight line to working precision).
pub fn lambda_for_residual(
    knots_s: &[f64],
    samples: &[f64],
    target_rss: f64,
) -> Result<f64, SmoothingError> {
    validate_samples(knots_s, samples)?;
    if knots_s.len() < 3 || target_rss <= 0.0 {
        return Ok(0.0);
    }
    let scale = mean_spacing_s(knots_s).powi(3);
    let lambda_of = |u: f64| scale * 10f64.powf(u);
    let mut lo = LOG10_RHO_MIN;
    let mut hi = LOG10_RHO_MAX;
    if rss_at(knots_s, samples, lambda_of(hi))? <= target_rss {
        return Ok(lambda_of(hi));
    }
    if rss_at(knots_s, samples, lambda_of(lo))? >= target_rss {
        return Ok(lambda_of(lo));
    }
    // 60 halvings of a 20-decade interval: λ to a relative 4e-17 decades — far below any need.
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if rss_at(knots_s, samples, lambda_of(mid))? < target_rss {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lambda_of(0.5 * (lo + hi)))
}

/// Discrepancy principle: the λ with RSS(λ) = n σ².
pub fn lambda_for_sigma(
    knots_s: &[f64],
    samples: &[f64],
    sigma: f64,
) -> Result<f64, SmoothingError> {
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(SmoothingError::InvalidSigma { sigma });
    }
    lambda_for_residual(knots_s, samples, knots_s.len() as f64 * sigma * sigma)
}

/// Generalised cross-validation: the λ minimising V(λ) = n·RSS(λ) / (n − tr A(λ))². A grid of
/// 0.1 decade in ρ = λ/h̄³, refined by golden-section search around the best grid point.
pub fn gcv_lambda(knots_s: &[f64], samples: &[f64]) -> Result<f64, SmoothingError> {
    validate_samples(knots_s, samples)?;
    if knots_s.len() < 4 {
        return Ok(0.0);
    }
    let n = knots_s.len() as f64;
    let scale = mean_spacing_s(knots_s).powi(3);
    let lambda_of = |u: f64| scale * 10f64.powf(u);
    let score = |u: f64| -> Result<f64, SmoothingError> {
        let factor = ReinschFactor::new(knots_s, None, lambda_of(u))?;
        let rss = factor.solve(samples)?.residual_sum_of_squares;
        let dof_left = n - factor.influence_trace();
        Ok(n * rss / (dof_left * dof_left))
    };
    let steps = ((LOG10_RHO_MAX - LOG10_RHO_MIN) / 0.1).round() as usize;
    let mut best = (LOG10_RHO_MIN, f64::INFINITY);
    for step in 0..=steps {
        let u = LOG10_RHO_MIN + 0.1 * step as f64;
        let v = score(u)?;
        if v < best.1 {
            best = (u, v);
        }
    }
    let (mut a, mut b) = (best.0 - 0.1, best.0 + 0.1);
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    let (mut fc, mut fd) = (score(c)?, score(d)?);
    for _ in 0..40 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - ratio * (b - a);
            fc = score(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + ratio * (b - a);
            fd = score(d)?;
        }
    }
    Ok(lambda_of(0.5 * (a + b)))
}
