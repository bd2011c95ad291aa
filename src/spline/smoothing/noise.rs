//! Noise level from high-order differences of the samples.
//!
//! For noise e_i of standard deviation σ, the k-th divided difference over knots i..=i+k,
//! Σ_j c_j y_j with c_j = 1 / Π_{m≠j} (t_j − t_m), divided by sqrt(Σ c_j²), has standard deviation
//! exactly σ whatever the spacing. For uniform spacing this is Δᵏy / sqrt(C(2k, k)), the binomial
//! normalisation Var(Δᵏe) = C(2k, k) σ². The smooth signal contributes about h^k y^(k)/√C(2k,k),
//! which falls quickly with k while the noise part stays σ, so the estimate at a k where the
//! signal has died out is σ.

use super::{SmoothingError, validate_samples};

/// Highest difference order tried.
pub const MAX_ORDER: usize = 8;

/// Normalised k-th divided differences of `samples` (unit noise gain), one per window.
pub fn normalized_differences(knots_s: &[f64], samples: &[f64], order: usize, out: &mut Vec<f64>) {
    out.clear();
    let n = knots_s.len();
    if order == 0 || n <= order {
        return;
    }
    let mut coeffs = [0.0_f64; MAX_ORDER + 1];
    for start in 0..n - order {
        let window = &knots_s[start..=start + order];
        let mut norm2 = 0.0;
        // Scale each coefficient by the window width^order to keep magnitudes near 1.
        let width = window[order] - window[0];
        for (j, c) in coeffs.iter_mut().enumerate().take(order + 1) {
            let mut prod = 1.0;
            for (m, &t_m) in window.iter().enumerate() {
                if m != j {
                    prod *= (window[j] - t_m) / width;
                }
            }
            *c = 1.0 / prod;
            norm2 += *c * *c;
        }
        let norm = norm2.sqrt();
        let value: f64 = coeffs[..=order]
            .iter()
            .zip(&samples[start..=start + order])
            .map(|(c, y)| c * y)
            .sum();
        out.push(value / norm);
    }
}

/// How a set of normalised differences is turned into σ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaleEstimator {
    /// 1.4826 · median |d|.
    Mad,
    /// sqrt(mean d²).
    Rms,
    /// sqrt(mean d²) over the values within 6 MAD-σ: outliers dropped, Gaussian tails kept
    /// (even a MAD 30 % low cuts at 4σ, where the Gaussian has 6e-5 of its mass, so no
    /// truncation correction is applied).
    TrimmedRms,
}

/// σ from the `order`-th normalised differences with the given estimator.
pub fn difference_sigma_with(
    knots_s: &[f64],
    samples: &[f64],
    order: usize,
    estimator: ScaleEstimator,
) -> f64 {
    let mut d = Vec::new();
    normalized_differences(knots_s, samples, order, &mut d);
    scale(&mut d, estimator)
}

fn scale(d: &mut [f64], estimator: ScaleEstimator) -> f64 {
    if d.is_empty() {
        return f64::NAN;
    }
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    match estimator {
        ScaleEstimator::Rms => rms(d),
        ScaleEstimator::Mad | ScaleEstimator::TrimmedRms => {
            let mut abs: Vec<f64> = d.iter().map(|x| x.abs()).collect();
            abs.sort_by(f64::total_cmp);
            let mid = abs.len() / 2;
            let median = if abs.len() % 2 == 1 {
                abs[mid]
            } else {
                0.5 * (abs[mid - 1] + abs[mid])
            };
            let mad_sigma = 1.482_602_218_505_602 * median;
            if estimator == ScaleEstimator::Mad {
                return mad_sigma;
            }
            let cut = 6.0 * mad_sigma;
            let kept: Vec<f64> = d.iter().copied().filter(|x| x.abs() <= cut).collect();
            if kept.is_empty() {
                return mad_sigma;
            }
            rms(&kept)
        }
    }
}

/// σ from the `order`-th normalised differences (the estimator [`estimate_noise_sigma`] uses).
pub fn difference_sigma(knots_s: &[f64], samples: &[f64], order: usize) -> f64 {
    difference_sigma_with(knots_s, samples, order, ScaleEstimator::TrimmedRms)
}

/// Result of [`estimate_noise_sigma`].
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseEstimate {
    /// The σ estimate.
    pub sigma: f64,
    /// The difference order it was taken at.
    pub order: usize,
    /// σ estimates per order 1..=MAX_ORDER (NaN where too few samples).
    pub per_order: [f64; MAX_ORDER],
}

/// Estimates the noise σ of `samples` from their high-order differences.
pub fn estimate_noise_sigma(
    knots_s: &[f64],
    samples: &[f64],
) -> Result<NoiseEstimate, SmoothingError> {
    validate_samples(knots_s, samples)?;
    let min_windows = 8;
    if knots_s.len() < 1 + 1 + min_windows {
        return Err(SmoothingError::TooFewKnots {
            needed: 2 + min_windows,
            got: knots_s.len(),
        });
    }
    let mut per_order = [f64::NAN; MAX_ORDER];
    for (k, slot) in per_order.iter_mut().enumerate() {
        let order = k + 1;
        if knots_s.len() >= order + min_windows {
            *slot = difference_sigma(knots_s, samples, order);
        }
    }
    let (order, sigma) = choose_order(&per_order);
    Ok(NoiseEstimate {
        sigma,
        order,
        per_order,
    })
}

/// The signal's share of σ̂_k falls by a factor of about (ωh/2) per order while the noise
/// share stays σ, so σ̂_k drops steeply with k until the signal is negligible and then wanders
/// (estimates of neighbouring orders share most of their noise). Lower orders have the smaller
/// variance (their differences overlap less), so take the first order k whose estimate is
/// within 5 % of the next one: there the signal inflates σ̂ by at most ~5 % (upwards, towards
/// slightly more smoothing, the safe side for derivatives). Fallback: the smallest estimate.
pub const PLATEAU_RATIO: f64 = 1.05;

fn choose_order(per_order: &[f64; MAX_ORDER]) -> (usize, f64) {
    for k in 0..MAX_ORDER - 1 {
        let (s, next) = (per_order[k], per_order[k + 1]);
        if s.is_finite() && next.is_finite() && s <= PLATEAU_RATIO * next {
            return (k + 1, s);
        }
    }
    let mut best = (1, per_order[0]);
    for (k, &s) in per_order.iter().enumerate() {
        if s.is_finite() && (best.1.is_nan() || s < best.1) {
            best = (k + 1, s);
        }
    }
    best
}
