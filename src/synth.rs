//! Synthetic joint motions with exact derivatives: the papers' experiments as sample streams.
//!
//! Each scenario is a deterministic function of time (and, for `noisy`, of a fixed seed), so
//! the bags under `bags/` can be regenerated bit for bit and tests can compare fitted
//! derivatives against the truth.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Derivatives 0..=5 of one joint coordinate at one instant (q, q', q'', q''', q'''', q''''').
pub type Derivatives = [f64; 6];

/// The rest-to-rest septic law of the Fanuc experiment: p(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷,
/// with p(0) = 0, p(1) = 1 and derivatives 1..3 zero at both ends.
const REST_TO_REST: [f64; 8] = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];

/// Derivatives 0..=5 of `amplitude · p(t / duration)`, held at the end values outside [0, T].
pub fn rest_to_rest(amplitude: f64, duration_s: f64, t_s: f64) -> Derivatives {
    let x = (t_s / duration_s).clamp(0.0, 1.0);
    let mut out = [0.0; 6];
    let mut coeffs = REST_TO_REST;
    let mut time_scale = 1.0;
    for (order, value) in out.iter_mut().enumerate() {
        // Outside the motion only the position is non-zero.
        let inside = (0.0..=duration_s).contains(&t_s) || order == 0;
        *value = if inside {
            amplitude * horner(&coeffs, x) / time_scale
        } else {
            0.0
        };
        differentiate(&mut coeffs);
        time_scale *= duration_s;
    }
    out
}

fn horner(coeffs: &[f64], x: f64) -> f64 {
    coeffs.iter().rev().fold(0.0, |acc, c| acc * x + c)
}

/// Replaces ascending polynomial coefficients by those of the derivative (degree kept, top = 0).
fn differentiate(coeffs: &mut [f64]) {
    for k in 1..coeffs.len() {
        coeffs[k - 1] = coeffs[k] * k as f64;
    }
    if let Some(last) = coeffs.last_mut() {
        *last = 0.0;
    }
}

/// The scenarios of `hodyn synth`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Scenario {
    /// Single joint, 0 → π rest to rest in 1.7 s, 51 intervals of 1/30 s (the experiment of the
    /// acceleration-energies paper).
    FanucRotation,
    /// The same arm braking hard mid-motion: 0.12 s from full speed to rest.
    FanucSuddenStop,
    /// The 2TR robot (prismatic x, prismatic z, revolute z), every joint moving, 50 Hz for 2 s.
    TwoTr,
    /// fanuc-rotation plus Gaussian noise of 0.5 % of the peak acceleration (fixed seed).
    Noisy,
}

/// The Fanuc experiment's constants (acceleration-energies paper, section 4).
pub const FANUC_DURATION_S: f64 = 1.7;
pub const FANUC_INTERVALS: usize = 51;
pub const FANUC_ANGLE_RAD: f64 = std::f64::consts::PI;

/// Braking of `fanuc-sudden-stop`: it starts at this time and lasts this long.
pub const SUDDEN_STOP_AT_S: f64 = 0.7;
pub const SUDDEN_STOP_DURATION_S: f64 = 0.12;

/// Noise of the `noisy` scenario, relative to the peak acceleration, and its seed.
pub const NOISE_RELATIVE: f64 = 0.005;
pub const NOISE_SEED: u64 = 20261214;

/// One synthetic acceleration sample: stamp and one acceleration per joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub stamp_ns: i64,
    pub acceleration: Vec<f64>,
}

/// A generated scenario: joint names, samples, and the exact motion for comparisons.
pub struct Synthesis {
    pub joint_names: Vec<String>,
    pub samples: Vec<Sample>,
    scenario: Scenario,
}

/// Stamp of the first sample: a fixed, plausible ROS time (2026-01-01T00:00:00Z).
pub const START_STAMP_NS: i64 = 1_767_225_600_000_000_000;

impl Scenario {
    pub fn joint_names(self) -> Vec<String> {
        match self {
            Scenario::FanucRotation | Scenario::FanucSuddenStop | Scenario::Noisy => {
                vec!["j3".to_owned()]
            }
            Scenario::TwoTr => vec!["q1".to_owned(), "q2".to_owned(), "q3".to_owned()],
        }
    }

    /// Sample period and number of intervals.
    fn grid(self) -> (f64, usize) {
        match self {
            Scenario::TwoTr => (0.02, 100),
            _ => (FANUC_DURATION_S / FANUC_INTERVALS as f64, FANUC_INTERVALS),
        }
    }

    /// Exact derivatives 0..=5 of every joint at time `t_s` after the start (noise-free).
    pub fn motion(self, t_s: f64) -> Vec<Derivatives> {
        match self {
            Scenario::FanucRotation | Scenario::Noisy => {
                vec![rest_to_rest(FANUC_ANGLE_RAD, FANUC_DURATION_S, t_s)]
            }
            Scenario::FanucSuddenStop => vec![sudden_stop(t_s)],
            Scenario::TwoTr => vec![
                rest_to_rest(0.4, 2.0, t_s),
                rest_to_rest(0.25, 1.6, t_s),
                rest_to_rest(std::f64::consts::FRAC_PI_2, 1.8, t_s),
            ],
        }
    }

    pub fn generate(self) -> Synthesis {
        let (period_s, intervals) = self.grid();
        let mut noise = (self == Scenario::Noisy).then(|| {
            let peak = peak_acceleration(FANUC_ANGLE_RAD, FANUC_DURATION_S);
            // σ > 0 and finite by construction, so Normal::new cannot fail here.
            let normal = Normal::new(0.0, NOISE_RELATIVE * peak).unwrap_or_else(|_| unreachable!());
            (ChaCha8Rng::seed_from_u64(NOISE_SEED), normal)
        });
        let samples = (0..=intervals)
            .map(|i| {
                let t_s = i as f64 * period_s;
                let mut acceleration: Vec<f64> = self.motion(t_s).iter().map(|d| d[2]).collect();
                if let Some((rng, normal)) = noise.as_mut() {
                    for a in &mut acceleration {
                        *a += normal.sample(rng);
                    }
                }
                Sample {
                    stamp_ns: START_STAMP_NS + (t_s * 1e9).round() as i64,
                    acceleration,
                }
            })
            .collect();
        Synthesis {
            joint_names: self.joint_names(),
            samples,
            scenario: self,
        }
    }
}

impl Synthesis {
    /// Exact derivatives at a stamp (noise-free motion).
    pub fn truth(&self, stamp_ns: i64) -> Vec<Derivatives> {
        self.scenario
            .motion((stamp_ns - START_STAMP_NS) as f64 * 1e-9)
    }
}

/// Peak |q''| of `amplitude · p(t/T)`: p'' = 420x²(1−x)²(1−2x)·…; found by dense scan, which is
/// exact enough for a noise scale.
pub fn peak_acceleration(amplitude: f64, duration_s: f64) -> f64 {
    (0..=10_000)
        .map(|i| rest_to_rest(amplitude, duration_s, duration_s * i as f64 / 10_000.0)[2].abs())
        .fold(0.0, f64::max)
}

/// `fanuc-sudden-stop`: the rest-to-rest law until [`SUDDEN_STOP_AT_S`], then a braking phase
/// whose velocity is the quintic that takes (v, a, j) at the start of braking to (0, 0, 0) in
/// [`SUDDEN_STOP_DURATION_S`]; at rest afterwards. Acceleration and jerk stay continuous, snap
/// jumps: the acceleration-energies paper's "sudden motion".
fn sudden_stop(t_s: f64) -> Derivatives {
    let t_b = SUDDEN_STOP_AT_S;
    if t_s <= t_b {
        return rest_to_rest(FANUC_ANGLE_RAD, FANUC_DURATION_S, t_s);
    }
    let at_brake = rest_to_rest(FANUC_ANGLE_RAD, FANUC_DURATION_S, t_b);
    let velocity = braking_velocity_coefficients(at_brake[1], at_brake[2], at_brake[3]);
    let tau = SUDDEN_STOP_DURATION_S;
    let s = (t_s - t_b).min(tau);
    // Position: integral of the velocity quintic, ascending powers of s.
    let mut position = [0.0; 7];
    position[0] = at_brake[0];
    for (k, c) in velocity.iter().enumerate() {
        position[k + 1] = c / (k + 1) as f64;
    }
    let mut out = [0.0; 6];
    let mut coeffs = position;
    for (order, value) in out.iter_mut().enumerate() {
        *value = if order == 0 || t_s - t_b < tau {
            horner(&coeffs, s)
        } else {
            0.0
        };
        differentiate(&mut coeffs);
    }
    out
}

/// Ascending coefficients in s of the quintic v(s) with v(0)=v0, v'(0)=a0, v''(0)=j0 and
/// v(τ)=v'(τ)=v''(τ)=0.
fn braking_velocity_coefficients(v0: f64, a0: f64, j0: f64) -> [f64; 6] {
    let tau = SUDDEN_STOP_DURATION_S;
    let (c0, c1, c2) = (v0, a0, j0 / 2.0);
    // Remaining c3, c4, c5 from the three end conditions (closed form of the 3×3 solve).
    let r0 = -(c0 + c1 * tau + c2 * tau * tau);
    let r1 = -(c1 + 2.0 * c2 * tau);
    let r2 = -(2.0 * c2);
    let t = tau;
    let c3 = (10.0 * r0 - 4.0 * r1 * t + 0.5 * r2 * t * t) / t.powi(3);
    let c4 = (-15.0 * r0 + 7.0 * r1 * t - r2 * t * t) / t.powi(4);
    let c5 = (6.0 * r0 - 3.0 * r1 * t + 0.5 * r2 * t * t) / t.powi(5);
    [c0, c1, c2, c3, c4, c5]
}

/// How [`Scenario::joint_states`] samples a motion as an encoder would.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncoderOptions {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Encoder resolution: positions are rounded to multiples of 2π / 2^bits (rad, or m for
    /// prismatic joints: the same step).
    pub resolution_bits: u32,
    /// σ of a velocity channel (rad/s or m/s, Gaussian, fixed seed); `None`: no velocities.
    pub velocity_noise: Option<f64>,
    /// Stamp jitter: each stamp moves uniformly by up to ± this fraction of the period (fixed
    /// seed), as a driver's timestamps do.
    pub jitter: f64,
}

impl Default for EncoderOptions {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            resolution_bits: 20,
            velocity_noise: None,
            jitter: 0.0,
        }
    }
}

/// One synthetic `sensor_msgs/JointState` sample: stamp, quantised positions, velocities
/// (empty without a velocity channel).
#[derive(Clone, Debug, PartialEq)]
pub struct EncoderSample {
    pub stamp_ns: i64,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
}

/// Seed of the velocity noise and the stamp jitter of [`Scenario::joint_states`].
pub const ENCODER_SEED: u64 = 20261220;

/// The quantisation step of a `bits`-bit revolute encoder, rad.
pub fn encoder_step(bits: u32) -> f64 {
    std::f64::consts::TAU / 2f64.powi(bits as i32)
}

impl Scenario {
    /// Duration of the motion, s.
    pub fn duration_s(self) -> f64 {
        let (period_s, intervals) = self.grid();
        period_s * intervals as f64
    }

    /// The motion as an encoder reports it (the `noisy` scenario's acceleration noise does not
    /// apply: the encoder's quantisation is the noise). `None` if the options are unusable
    /// (rate not positive and finite, jitter outside [0, 0.5), bits outside 1 ..= 48, velocity
    /// noise negative or not finite).
    pub fn joint_states(self, options: &EncoderOptions) -> Option<Vec<EncoderSample>> {
        let usable = options.rate_hz.is_finite()
            && options.rate_hz > 0.0
            && (0.0..0.5).contains(&options.jitter)
            && (1..=48).contains(&options.resolution_bits)
            && options
                .velocity_noise
                .is_none_or(|s| s.is_finite() && s >= 0.0);
        if !usable {
            return None;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(ENCODER_SEED);
        let velocity_noise = match options.velocity_noise {
            Some(sigma) => Some(Normal::new(0.0, sigma).ok()?),
            None => None,
        };
        let jitter = rand_distr::Uniform::new_inclusive(-options.jitter, options.jitter).ok()?;
        let period_s = 1.0 / options.rate_hz;
        let step = encoder_step(options.resolution_bits);
        let count = (self.duration_s() * options.rate_hz).round() as usize;
        let samples = (0..=count)
            .map(|i| {
                // The first and last stamps stay on the grid (the motion's ends).
                let shift = if i == 0 || i == count {
                    0.0
                } else {
                    jitter.sample(&mut rng)
                };
                let t_s = (i as f64 + shift) * period_s;
                let motion = self.motion(t_s);
                let position = motion
                    .iter()
                    .map(|d| (d[0] / step).round() * step)
                    .collect();
                let velocity = match &velocity_noise {
                    Some(normal) => motion
                        .iter()
                        .map(|d| d[1] + normal.sample(&mut rng))
                        .collect(),
                    None => Vec::new(),
                };
                EncoderSample {
                    stamp_ns: START_STAMP_NS + (t_s * 1e9).round() as i64,
                    position,
                    velocity,
                }
            })
            .collect();
        Some(samples)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of order k−1 reproduce order k (checks the coefficient bookkeeping).
    fn check_derivative_chain(law: impl Fn(f64) -> Derivatives, t: f64) {
        let h = 1e-5;
        let (lo, hi) = (law(t - h), law(t + h));
        let now = law(t);
        for k in 0..5 {
            let fd = (hi[k] - lo[k]) / (2.0 * h);
            let scale = now[k + 1].abs().max(1.0);
            // Truncation error ~ h² · |f'''| with f''' up to ~1e4 here: 1e-6 relative is safe.
            assert!(
                (fd - now[k + 1]).abs() <= 1e-5 * scale,
                "order {k} at {t}: {fd} vs {}",
                now[k + 1]
            );
        }
    }

    #[test]
    fn rest_to_rest_ends_and_derivatives() {
        let start = rest_to_rest(FANUC_ANGLE_RAD, FANUC_DURATION_S, 0.0);
        let end = rest_to_rest(FANUC_ANGLE_RAD, FANUC_DURATION_S, FANUC_DURATION_S);
        // Rest to rest up to jerk; snap and crackle are non-zero at the ends (p''''(0) = 840).
        assert_eq!(start[..4], [0.0; 4]);
        assert!((end[0] - FANUC_ANGLE_RAD).abs() < 1e-12);
        for (k, value) in end.iter().enumerate().take(4).skip(1) {
            assert!(value.abs() < 1e-9, "order {k} at end: {value}");
        }
        for t in [0.1, 0.5, 0.85, 1.3, 1.6] {
            check_derivative_chain(|t| rest_to_rest(FANUC_ANGLE_RAD, FANUC_DURATION_S, t), t);
        }
    }

    #[test]
    fn braking_reaches_rest_continuously() {
        let before = sudden_stop(SUDDEN_STOP_AT_S - 1e-12);
        let after = sudden_stop(SUDDEN_STOP_AT_S + 1e-12);
        for k in 0..4 {
            assert!(
                (before[k] - after[k]).abs() < 1e-6 * before[k].abs().max(1.0),
                "order {k}"
            );
        }
        let stopped = sudden_stop(SUDDEN_STOP_AT_S + SUDDEN_STOP_DURATION_S - 1e-12);
        for (k, value) in stopped.iter().enumerate().take(4).skip(1) {
            assert!(value.abs() < 1e-4, "order {k} at end of braking: {value}");
        }
        for t in [0.72, 0.76, 0.8] {
            check_derivative_chain(sudden_stop, t);
        }
    }

    #[test]
    fn scenarios_are_deterministic_and_sized() {
        let a = Scenario::Noisy.generate();
        let b = Scenario::Noisy.generate();
        assert_eq!(a.samples, b.samples);
        assert_eq!(a.samples.len(), FANUC_INTERVALS + 1);
        let clean = Scenario::FanucRotation.generate();
        let diff: f64 = a
            .samples
            .iter()
            .zip(&clean.samples)
            .map(|(n, c)| (n.acceleration[0] - c.acceleration[0]).powi(2))
            .sum();
        let rms = (diff / a.samples.len() as f64).sqrt();
        let sigma = NOISE_RELATIVE * peak_acceleration(FANUC_ANGLE_RAD, FANUC_DURATION_S);
        // 52 draws: the sample rms lies within ±40 % of σ with overwhelming probability.
        assert!(
            (rms / sigma - 1.0).abs() < 0.4,
            "noise rms {rms} vs σ {sigma}"
        );
        assert_eq!(Scenario::TwoTr.generate().samples[0].acceleration.len(), 3);
    }

    #[test]
    fn encoder_samples_are_quantised_and_jittered() {
        let options = EncoderOptions {
            jitter: 0.2,
            velocity_noise: Some(1e-3),
            ..EncoderOptions::default()
        };
        let samples = Scenario::TwoTr.joint_states(&options).unwrap();
        assert_eq!(samples.len(), 2001);
        assert_eq!(samples, Scenario::TwoTr.joint_states(&options).unwrap());
        let step = encoder_step(20);
        let period_ns = 1_000_000.0;
        let mut shifted = 0;
        for (i, s) in samples.iter().enumerate() {
            for &q in &s.position {
                assert!(((q / step) - (q / step).round()).abs() < 1e-6, "{q}");
            }
            assert_eq!(s.velocity.len(), 3);
            let offset = (s.stamp_ns - START_STAMP_NS) as f64 - i as f64 * period_ns;
            assert!(offset.abs() <= 0.2 * period_ns + 1.0, "{i}: {offset}");
            shifted += usize::from(offset.abs() > 1.0);
        }
        assert!(shifted > 1900, "{shifted} stamps jittered");
        let exact = Scenario::TwoTr.motion(2.0);
        let last = samples.last().unwrap();
        assert!((last.position[2] - exact[2][0]).abs() <= step / 2.0);
        assert!(
            Scenario::TwoTr
                .joint_states(&EncoderOptions {
                    jitter: 0.5,
                    ..EncoderOptions::default()
                })
                .is_none()
        );
    }
}
