//! Truncated Taylor polynomials ("jets") and the [`Scalar`] trait that kinematics and RNEA are
//! written against once, for `f64` and for jets alike.
//!
//! A `Jet<K>` holds the first `K` **Taylor coefficients** of a function of time at one instant:
//! `c[k] = f⁽ᵏ⁾(t₀) / k!`, so its truncation order is `K − 1` (stable Rust cannot write
//! `[f64; ORDER + 1]`, hence the count of coefficients as the parameter). Arithmetic is exact up to
//! that order: the product is the truncated Cauchy product, the quotient, `sin`, `cos` and `sqrt`
//! use the usual recurrences. [`Jet::derivative`] converts a coefficient back to a derivative.

// Index loops read like the recurrences they implement.
#![allow(clippy::needless_range_loop)]

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// The number type the dynamics algorithms are generic over: `f64`, or a [`Jet`] in time.
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + AddAssign
    + SubAssign
    + 'static
{
    /// A constant (all higher Taylor coefficients zero for a jet).
    fn constant(value: f64) -> Self;
    /// `(sin x, cos x)` in one go (jets compute both in one recurrence anyway).
    fn sin_cos(self) -> (Self, Self);
    /// The value at the instant (the order-0 coefficient of a jet).
    fn value(self) -> f64;
    /// Zero.
    fn zero() -> Self {
        Self::constant(0.0)
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn constant(value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn value(self) -> f64 {
        self
    }
}

/// Truncated Taylor polynomial with `K` coefficients (order `K − 1`); see the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet<const K: usize> {
    /// Taylor coefficients, `coeffs[k] = f⁽ᵏ⁾(t₀) / k!`.
    pub coeffs: [f64; K],
}

/// `k!` as f64 for the small orders used here.
#[inline(always)]
pub fn factorial(k: usize) -> f64 {
    (1..=k).fold(1.0, |acc, i| acc * i as f64)
}

impl<const K: usize> Jet<K> {
    /// A jet from its Taylor coefficients.
    pub const fn from_coeffs(coeffs: [f64; K]) -> Self {
        Self { coeffs }
    }

    /// A jet from derivatives `f(t₀), f'(t₀), f''(t₀), …`; missing ones are zero, extra ones ignored.
    pub fn from_derivatives(derivatives: &[f64]) -> Self {
        let mut coeffs = [0.0; K];
        let mut inv_factorial = 1.0;
        for (k, slot) in coeffs.iter_mut().enumerate() {
            if k > 0 {
                inv_factorial /= k as f64;
            }
            if let Some(d) = derivatives.get(k) {
                *slot = d * inv_factorial;
            }
        }
        Self { coeffs }
    }

    /// The `k`-th time derivative at the instant, `k! · coeffs[k]` (0 beyond the order).
    #[inline]
    pub fn derivative(&self, k: usize) -> f64 {
        self.coeffs.get(k).map_or(0.0, |c| c * factorial(k))
    }

    /// The time derivative as a jet; its top coefficient is unknown at this truncation and set to 0,
    /// so the result is exact only up to order `K − 2`.
    #[inline]
    pub fn differentiate(&self) -> Self {
        let mut coeffs = [0.0; K];
        for k in 1..K {
            coeffs[k - 1] = self.coeffs[k] * k as f64;
        }
        Self { coeffs }
    }

    /// Square root (recurrence on `r² = u`); NaN for a negative value, as `f64::sqrt`.
    pub fn sqrt(self) -> Self {
        let mut r = [0.0; K];
        if K == 0 {
            return Self { coeffs: r };
        }
        r[0] = self.coeffs[0].sqrt();
        let two_r0 = 2.0 * r[0];
        for k in 1..K {
            let mut acc = self.coeffs[k];
            for j in 1..k {
                acc -= r[j] * r[k - j];
            }
            r[k] = acc / two_r0;
        }
        Self { coeffs: r }
    }

    /// Sine.
    pub fn sin(self) -> Self {
        self.sin_cos_jets().0
    }

    /// Cosine.
    pub fn cos(self) -> Self {
        self.sin_cos_jets().1
    }

    /// `(sin u, cos u)` by the coupled recurrences `k·s_k = Σ j·u_j·c_{k−j}`,
    /// `k·c_k = −Σ j·u_j·s_{k−j}` (j = 1..k).
    #[inline(always)]
    fn sin_cos_jets(self) -> (Self, Self) {
        let mut s = [0.0; K];
        let mut c = [0.0; K];
        if K == 0 {
            return (Self { coeffs: s }, Self { coeffs: c });
        }
        let (s0, c0) = self.coeffs[0].sin_cos();
        s[0] = s0;
        c[0] = c0;
        for k in 1..K {
            let mut sk = 0.0;
            let mut ck = 0.0;
            for j in 1..=k {
                let ju = j as f64 * self.coeffs[j];
                sk += ju * c[k - j];
                ck -= ju * s[k - j];
            }
            let inv_k = 1.0 / k as f64;
            s[k] = sk * inv_k;
            c[k] = ck * inv_k;
        }
        (Self { coeffs: s }, Self { coeffs: c })
    }
}

impl<const K: usize> Scalar for Jet<K> {
    #[inline(always)]
    fn constant(value: f64) -> Self {
        let mut coeffs = [0.0; K];
        if K > 0 {
            coeffs[0] = value;
        }
        Self { coeffs }
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        self.sin_cos_jets()
    }
    #[inline(always)]
    fn value(self) -> f64 {
        if K > 0 { self.coeffs[0] } else { 0.0 }
    }
}

impl<const K: usize> Add for Jet<K> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, rhs: Self) -> Self {
        for k in 0..K {
            self.coeffs[k] += rhs.coeffs[k];
        }
        self
    }
}

impl<const K: usize> Sub for Jet<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, rhs: Self) -> Self {
        for k in 0..K {
            self.coeffs[k] -= rhs.coeffs[k];
        }
        self
    }
}

impl<const K: usize> Neg for Jet<K> {
    type Output = Self;
    #[inline(always)]
    fn neg(mut self) -> Self {
        for c in &mut self.coeffs {
            *c = -*c;
        }
        self
    }
}

impl<const K: usize> AddAssign for Jet<K> {
    #[inline(always)]
    fn add_assign(&mut self, rhs: Self) {
        for k in 0..K {
            self.coeffs[k] += rhs.coeffs[k];
        }
    }
}

impl<const K: usize> SubAssign for Jet<K> {
    #[inline(always)]
    fn sub_assign(&mut self, rhs: Self) {
        for k in 0..K {
            self.coeffs[k] -= rhs.coeffs[k];
        }
    }
}

impl<const K: usize> Mul for Jet<K> {
    type Output = Self;
    /// Truncated Cauchy product.
    #[inline(always)]
    fn mul(self, rhs: Self) -> Self {
        let mut out = [0.0; K];
        for k in 0..K {
            let mut acc = 0.0;
            for j in 0..=k {
                acc += self.coeffs[j] * rhs.coeffs[k - j];
            }
            out[k] = acc;
        }
        Self { coeffs: out }
    }
}

impl<const K: usize> Mul<f64> for Jet<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(mut self, rhs: f64) -> Self {
        for c in &mut self.coeffs {
            *c *= rhs;
        }
        self
    }
}

impl<const K: usize> Div for Jet<K> {
    type Output = Self;
    /// Quotient by the recurrence `q_k = (a_k − Σ_{j<k} q_j·b_{k−j}) / b_0`.
    #[inline]
    fn div(self, rhs: Self) -> Self {
        let mut q = [0.0; K];
        for k in 0..K {
            let mut acc = self.coeffs[k];
            for j in 0..k {
                acc -= q[j] * rhs.coeffs[k - j];
            }
            q[k] = acc / rhs.coeffs[0];
        }
        Self { coeffs: q }
    }
}

impl<const K: usize> Div<f64> for Jet<K> {
    type Output = Self;
    #[inline(always)]
    fn div(self, rhs: f64) -> Self {
        self * (1.0 / rhs)
    }
}

impl<const K: usize> Add<f64> for Jet<K> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, rhs: f64) -> Self {
        if K > 0 {
            self.coeffs[0] += rhs;
        }
        self
    }
}

impl<const K: usize> Sub<f64> for Jet<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, rhs: f64) -> Self {
        if K > 0 {
            self.coeffs[0] -= rhs;
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_round_trip() {
        let j = Jet::<5>::from_derivatives(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        for (k, d) in [1.0, 2.0, 3.0, 4.0, 5.0].iter().enumerate() {
            assert!((j.derivative(k) - d).abs() < 1e-15);
        }
    }
}
