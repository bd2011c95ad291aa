//! Jet arithmetic against closed-form derivatives (orders 0..4).
#![allow(clippy::unwrap_used, clippy::expect_used)]
#![allow(clippy::needless_range_loop)]

use hodyn::dynamics::{Jet, Scalar};

type J = Jet<5>;

fn close(got: f64, want: f64, what: &str) {
    // Closed forms evaluated in f64 against recurrences: a few ulps of the largest term.
    let err = (got - want).abs();
    assert!(
        err <= 1e-13 * want.abs().max(1.0),
        "{what}: got {got:e}, want {want:e}"
    );
}

/// u(t) = a + b t + c t² + d t³ at t = 0 has u' = b, u'' = 2c, u''' = 6d, u'''' = 0.
fn poly(a: f64, b: f64, c: f64, d: f64) -> J {
    J::from_coeffs([a, b, c, d, 0.0])
}

#[test]
fn sin_and_cos_follow_the_chain_rule() {
    for &(a, b, c, d) in &[
        (0.3, 1.1, -0.7, 0.25),
        (-2.0, 0.5, 0.9, -1.3),
        (1.0, 0.0, 0.0, 0.0),
    ] {
        let u = poly(a, b, c, d);
        let (u1, u2, u3, u4) = (b, 2.0 * c, 6.0 * d, 0.0);
        let (s, co) = (a.sin(), a.cos());
        let sin = u.sin();
        let cos = u.cos();
        close(sin.derivative(0), s, "sin");
        close(sin.derivative(1), co * u1, "sin'");
        close(sin.derivative(2), -s * u1 * u1 + co * u2, "sin''");
        close(
            sin.derivative(3),
            -co * u1.powi(3) - 3.0 * s * u1 * u2 + co * u3,
            "sin'''",
        );
        close(
            sin.derivative(4),
            s * u1.powi(4) - 6.0 * co * u1 * u1 * u2 - 3.0 * s * u2 * u2 - 4.0 * s * u1 * u3
                + co * u4,
            "sin''''",
        );
        close(cos.derivative(0), co, "cos");
        close(cos.derivative(1), -s * u1, "cos'");
        close(cos.derivative(2), -co * u1 * u1 - s * u2, "cos''");
        close(
            cos.derivative(3),
            s * u1.powi(3) - 3.0 * co * u1 * u2 - s * u3,
            "cos'''",
        );
        close(
            cos.derivative(4),
            co * u1.powi(4) + 6.0 * s * u1 * u1 * u2
                - 3.0 * co * u2 * u2
                - 4.0 * co * u1 * u3
                - s * u4,
            "cos''''",
        );
        let (s2, c2) = u.sin_cos();
        assert_eq!((s2, c2), (sin, cos));
    }
}

#[test]
fn products_follow_leibniz() {
    // f = 1 + 2t + 3t², g = sin t: (fg)^(k) = Σ C(k,i) f^(i) g^(k−i).
    let f = J::from_coeffs([1.0, 2.0, 3.0, 0.0, 0.0]);
    let t = J::from_coeffs([0.0, 1.0, 0.0, 0.0, 0.0]);
    let g = t.sin();
    let fd = [1.0, 2.0, 6.0, 0.0, 0.0];
    let gd = [0.0, 1.0, 0.0, -1.0, 0.0];
    let binom = [
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 2.0, 1.0, 0.0, 0.0],
        [1.0, 3.0, 3.0, 1.0, 0.0],
        [1.0, 4.0, 6.0, 4.0, 1.0],
    ];
    let p = f * g;
    for k in 0..5 {
        let want: f64 = (0..=k).map(|i| binom[k][i] * fd[i] * gd[k - i]).sum();
        close(p.derivative(k), want, &format!("(fg)^({k})"));
    }
    // Scalar ops.
    let q = (f * 2.0 + 1.0 - 0.5) * 3.0;
    for k in 0..5 {
        let want = 6.0 * fd[k] + if k == 0 { 1.5 } else { 0.0 };
        close(q.derivative(k), want, "scalar ops");
    }
    close((-f).derivative(2), -6.0, "neg");
    close((f - f).derivative(1), 0.0, "sub");
}

#[test]
fn quotients_and_square_roots_match_closed_forms() {
    // 1/(1+t): k-th derivative at 0 is (−1)^k k!.
    let one_plus_t = J::from_coeffs([1.0, 1.0, 0.0, 0.0, 0.0]);
    let inv = J::constant(1.0) / one_plus_t;
    let fact = [1.0, 1.0, 2.0, 6.0, 24.0];
    for k in 0..5 {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        close(
            inv.derivative(k),
            sign * fact[k],
            &format!("(1/(1+t))^({k})"),
        );
    }
    // sin t / cos t = tan t: tan' = 1, tan''' = 2 at 0; even derivatives 0.
    let t = J::from_coeffs([0.0, 1.0, 0.0, 0.0, 0.0]);
    let tan = t.sin() / t.cos();
    for (k, want) in [0.0, 1.0, 0.0, 2.0, 0.0].into_iter().enumerate() {
        close(tan.derivative(k), want, &format!("tan^({k})"));
    }
    // (u/v)·v = u for general jets.
    let u = poly(0.3, -1.2, 0.8, 2.0);
    let v = poly(1.7, 0.4, -0.9, 0.1);
    let back = (u / v) * v;
    for k in 0..5 {
        close(back.coeffs[k], u.coeffs[k], "(u/v)·v");
    }
    // sqrt(1+t) at 0: 1, 1/2, −1/4, 3/8, −15/16.
    let r = one_plus_t.sqrt();
    for (k, want) in [1.0, 0.5, -0.25, 0.375, -0.9375].into_iter().enumerate() {
        close(r.derivative(k), want, &format!("sqrt(1+t)^({k})"));
    }
    let w = poly(2.3, 0.7, -0.4, 0.9).sqrt();
    let sq = w * w;
    let orig = poly(2.3, 0.7, -0.4, 0.9);
    for k in 0..5 {
        close(sq.coeffs[k], orig.coeffs[k], "sqrt(u)²");
    }
}

#[test]
fn differentiate_shifts_and_loses_the_top_order() {
    let t = J::from_coeffs([0.0, 1.0, 0.0, 0.0, 0.0]);
    let s = t.sin(); // sin t → cos t, exact up to order 3
    let d = s.differentiate();
    for (k, want) in [1.0, 0.0, -1.0, 0.0].into_iter().enumerate() {
        close(d.derivative(k), want, "d/dt sin");
    }
    assert_eq!(d.coeffs[4], 0.0);
    assert_eq!(
        J::from_derivatives(&[1.0, 2.0]).coeffs,
        [1.0, 2.0, 0.0, 0.0, 0.0]
    );
    assert_eq!(Scalar::value(J::constant(4.5)), 4.5);
}
