//! One quintic piece of q: coefficients, evaluation of derivatives 0..5, and bases.

/// Derivatives of q at one time: `[q, q', q'', q''', q'''', q''''']`
/// (position, velocity, acceleration, jerk, snap, crackle).
pub type Derivatives = [f64; 6];

/// Which power basis the six coefficients of a segment are in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Basis {
    /// Ascending powers of (t − start): well conditioned; the default and the wire format
    /// (`hodyn_msgs/Segment`).
    #[default]
    Local,
    /// Ascending powers of the global time t (the interpolation paper's Table 1 prints these,
    /// highest first).
    /// Badly conditioned far from t = 0: for display and comparison only.
    Global,
}

/// Local coefficients `[c0, …, c5]` of q(s) = Σ c_k s^k, s = t − start, on one segment.
pub type LocalCoefficients = [f64; 6];

/// Builds the local coefficients of the quintic on one segment
/// (docs/design.md#the-acceleration-spline) from the state at its start (q, q',
/// q'' = `acceleration_start`), the acceleration at its end and the knot snaps at both ends; `duration` is the segment length h in seconds.
pub fn local_coefficients(
    position: f64,
    velocity: f64,
    acceleration_start: f64,
    acceleration_end: f64,
    snap_start: f64,
    snap_end: f64,
    duration: f64,
) -> LocalCoefficients {
    let h = duration;
    // Jerk at the segment start: derivative of the cubic spline of accelerations.
    let jerk_start =
        (acceleration_end - acceleration_start) / h - h * (2.0 * snap_start + snap_end) / 6.0;
    [
        position,
        velocity,
        acceleration_start / 2.0,
        jerk_start / 6.0,
        snap_start / 24.0,
        (snap_end - snap_start) / (120.0 * h),
    ]
}

/// q and q' at local time `s` of a segment (the carry of position and velocity).
#[inline]
pub fn position_velocity(c: &LocalCoefficients, s: f64) -> (f64, f64) {
    let position = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    let velocity = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * (5.0 * c[5]))));
    (position, velocity)
}

/// Derivatives 0..5 of the polynomial Σ c_k s^k at `s` (Horner per derivative).
#[inline]
pub fn evaluate_local(c: &LocalCoefficients, s: f64) -> Derivatives {
    let (position, velocity) = position_velocity(c, s);
    let acceleration = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * (20.0 * c[5])));
    let jerk = 6.0 * c[3] + s * (24.0 * c[4] + s * (60.0 * c[5]));
    let snap = 24.0 * c[4] + s * (120.0 * c[5]);
    let crackle = 120.0 * c[5];
    [position, velocity, acceleration, jerk, snap, crackle]
}

/// Re-expands local coefficients (powers of t − start) in ascending powers of t:
/// g_m = Σ_{k≥m} c_k · C(k, m) · (−start)^(k−m).
pub fn to_global(c: &LocalCoefficients, start: f64) -> [f64; 6] {
    const BINOMIAL: [[f64; 6]; 6] = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 2.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 3.0, 3.0, 1.0, 0.0, 0.0],
        [1.0, 4.0, 6.0, 4.0, 1.0, 0.0],
        [1.0, 5.0, 10.0, 10.0, 5.0, 1.0],
    ];
    let mut powers = [1.0; 6];
    for k in 1..6 {
        powers[k] = powers[k - 1] * (-start);
    }
    let mut global = [0.0; 6];
    for (m, g) in global.iter_mut().enumerate() {
        *g = (m..6).map(|k| c[k] * BINOMIAL[k][m] * powers[k - m]).sum();
    }
    global
}

/// One exported segment of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start time, s.
    pub start: f64,
    /// End time, s.
    pub end: f64,
    /// Coefficients in ascending powers of (t − start) ([`Basis::Local`]) or of t
    /// ([`Basis::Global`]).
    pub coefficients: [f64; 6],
    /// The basis of `coefficients`.
    pub basis: Basis,
}

impl Segment {
    /// Derivatives 0..5 at time `t` (seconds, any basis).
    pub fn evaluate(&self, t: f64) -> Derivatives {
        match self.basis {
            Basis::Local => evaluate_local(&self.coefficients, t - self.start),
            Basis::Global => evaluate_local(&self.coefficients, t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn global_and_local_agree() {
        let c = [0.3, -1.0, 2.0, 0.5, -0.25, 0.125];
        let start = 1.7;
        let g = to_global(&c, start);
        for s in [0.0, 0.1, 0.37] {
            let local = evaluate_local(&c, s);
            let global = evaluate_local(&g, start + s);
            for k in 0..6 {
                // Cancellation in the global basis grows like start^5 ≈ 14: 1e-12 is ample.
                assert!(
                    (local[k] - global[k]).abs() < 1e-11,
                    "k={k}: {local:?} vs {global:?}"
                );
            }
        }
    }

    #[test]
    fn segment_matches_its_definition() {
        let (a0, a1, m0, m1, h) = (1.0, 2.0, 3.0, -4.0, 0.5);
        let c = local_coefficients(0.1, 0.2, a0, a1, m0, m1, h);
        let end = evaluate_local(&c, h);
        assert!(
            (end[2] - a1).abs() < 1e-14,
            "acceleration at the end: {}",
            end[2]
        );
        assert!((end[4] - m1).abs() < 1e-13, "snap at the end: {}", end[4]);
    }
}
