//! The `position.*`, `velocity.noise` and `input.stamp_fallback` parameters: how the position
//! estimator runs on `sensor_msgs/JointState` input (docs/design.md#the-joint-state-estimator).

use super::{ParameterError, ParameterValue, Values, positive, wrong_type};

/// σ of the position samples (`position.noise`, `position.resolution_bits`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PositionNoise {
    /// Estimated per joint from the first samples (`estimate_sigma`).
    Auto,
    /// Given, rad or m.
    Sigma(f64),
    /// A revolute encoder's quantisation: σ = 2π / 2^bits / √12.
    ResolutionBits(u32),
}

/// Whether the estimator uses the message's velocities (`position.use_velocity`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UseVelocity {
    /// When the first message carries velocities.
    Auto,
    Yes,
    No,
}

/// The lag at which outputs are emitted (`position.lag`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PositionLag {
    /// ⌈2.5 / f_c⌉ worth of samples (docs/design.md#the-joint-state-estimator).
    Auto,
    /// A time, converted to samples at the measured sample interval.
    Seconds(f64),
    Samples(usize),
}

/// The position estimator's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PositionSettings {
    pub noise: PositionNoise,
    pub bandwidth_hz: f64,
    pub use_velocity: UseVelocity,
    /// σ of the velocity samples, rad/s or m/s.
    pub velocity_noise: f64,
    pub lag: PositionLag,
    /// Use the receive (or log) time for a zero `header.stamp`.
    pub stamp_fallback: bool,
}

/// Largest `position.resolution_bits` (an f64 resolves no finer).
pub const MAX_RESOLUTION_BITS: i64 = 48;

/// Largest lag, samples (the estimator's bound).
pub const MAX_LAG_SAMPLES: usize = crate::spline::position::config::MAX_LAG_SAMPLES;

impl PositionSettings {
    pub(super) fn read(v: &Values<'_>) -> Result<Self, ParameterError> {
        let bits = match v.get("position.resolution_bits")? {
            ParameterValue::Integer(0) => None,
            ParameterValue::Integer(b) if (1..=MAX_RESOLUTION_BITS).contains(b) => Some(*b as u32),
            ParameterValue::Integer(b) => {
                return Err(ParameterError::new(
                    "position.resolution_bits",
                    format!("must be 0 (not given) or 1 ..= {MAX_RESOLUTION_BITS}, got {b}"),
                ));
            }
            other => return Err(wrong_type("position.resolution_bits", "an integer", other)),
        };
        let noise = match (noise(v.get("position.noise")?)?, bits) {
            (PositionNoise::Auto, Some(bits)) => PositionNoise::ResolutionBits(bits),
            (noise, None) => noise,
            (_, Some(_)) => {
                return Err(ParameterError::new(
                    "position.resolution_bits",
                    "give either position.noise (σ) or position.resolution_bits, not both",
                ));
            }
        };
        let use_velocity = match v.get("position.use_velocity")? {
            ParameterValue::Bool(true) => UseVelocity::Yes,
            ParameterValue::Bool(false) => UseVelocity::No,
            ParameterValue::String(s) => match s.as_str() {
                "auto" => UseVelocity::Auto,
                "true" => UseVelocity::Yes,
                "false" => UseVelocity::No,
                other => {
                    return Err(ParameterError::new(
                        "position.use_velocity",
                        format!("`{other}` is not auto, true or false"),
                    ));
                }
            },
            other => {
                return Err(wrong_type(
                    "position.use_velocity",
                    "auto | true | false",
                    other,
                ));
            }
        };
        let stamp_fallback = match v.get("input.stamp_fallback")? {
            ParameterValue::Bool(b) => *b,
            other => return Err(wrong_type("input.stamp_fallback", "a bool", other)),
        };
        Ok(Self {
            noise,
            bandwidth_hz: positive("position.bandwidth_hz", v.double("position.bandwidth_hz")?)?,
            use_velocity,
            velocity_noise: positive("velocity.noise", v.double("velocity.noise")?)?,
            lag: lag(v.get("position.lag")?)?,
            stamp_fallback,
        })
    }
}

fn noise(value: &ParameterValue) -> Result<PositionNoise, ParameterError> {
    let name = "position.noise";
    let sigma = |s: f64| {
        if s > 0.0 && s.is_finite() {
            Ok(PositionNoise::Sigma(s))
        } else {
            Err(ParameterError::new(
                name,
                format!("σ must be positive and finite, got {s}"),
            ))
        }
    };
    match value {
        ParameterValue::Double(s) => sigma(*s),
        ParameterValue::Integer(s) => sigma(*s as f64),
        ParameterValue::String(s) if s.trim() == "auto" => Ok(PositionNoise::Auto),
        ParameterValue::String(s) => match s.trim().parse::<f64>() {
            Ok(x) => sigma(x),
            Err(_) => Err(ParameterError::new(
                name,
                format!("`{s}` is neither auto nor a σ in rad (or m), e.g. 1.7e-6"),
            )),
        },
        other => Err(wrong_type(name, "auto or a σ", other)),
    }
}

/// `auto`, a time (`0.16`, `0.16 s`, `160 ms`) or a count (`160 samples`).
fn lag(value: &ParameterValue) -> Result<PositionLag, ParameterError> {
    let name = "position.lag";
    let seconds = |s: f64| {
        if s >= 0.0 && s.is_finite() && s <= 3600.0 {
            Ok(PositionLag::Seconds(s))
        } else {
            Err(ParameterError::new(
                name,
                format!("a lag in seconds must lie in [0, 3600], got {s}"),
            ))
        }
    };
    let text = match value {
        ParameterValue::Double(s) => return seconds(*s),
        ParameterValue::Integer(n) => {
            return Err(ParameterError::new(
                name,
                format!("`{n}` is ambiguous: write `{n} samples`, or seconds as `{n}.0` / `{n} s`"),
            ));
        }
        ParameterValue::String(s) => s.trim(),
        other => return Err(wrong_type(name, "auto, seconds or `N samples`", other)),
    };
    if text == "auto" {
        return Ok(PositionLag::Auto);
    }
    let bad = || {
        ParameterError::new(
            name,
            format!("`{text}` is not auto, a time (0.16, 0.16 s, 160 ms) or `N samples`"),
        )
    };
    let split = text
        .find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E')
        .unwrap_or(text.len());
    let (number, unit) = (text[..split].trim(), text[split..].trim());
    match unit {
        "" | "s" => seconds(number.parse().map_err(|_| bad())?),
        "ms" => seconds(number.parse::<f64>().map_err(|_| bad())? * 1e-3),
        "samples" | "sample" => {
            let n: usize = number.parse().map_err(|_| bad())?;
            if n > MAX_LAG_SAMPLES {
                return Err(ParameterError::new(
                    name,
                    format!("at most {MAX_LAG_SAMPLES} samples, got {n}"),
                ));
            }
            Ok(PositionLag::Samples(n))
        }
        _ => Err(bad()),
    }
}

#[cfg(test)]
mod tests {
    use super::super::HodynConfig;
    use super::*;

    fn config(pairs: &[(&str, ParameterValue)]) -> Result<HodynConfig, ParameterError> {
        HodynConfig::from_parameters(pairs.iter().map(|(n, v)| (*n, v)))
    }

    fn s(text: &str) -> ParameterValue {
        ParameterValue::String(text.into())
    }

    #[test]
    fn defaults() {
        let c = config(&[]).unwrap();
        assert_eq!(c.position.noise, PositionNoise::Auto);
        assert_eq!(c.position.bandwidth_hz, 16.0);
        assert_eq!(c.position.use_velocity, UseVelocity::Auto);
        assert_eq!(c.position.lag, PositionLag::Auto);
        assert!(!c.position.stamp_fallback);
    }

    #[test]
    fn lag_spellings() {
        let lag_of = |v: ParameterValue| config(&[("position.lag", v)]).map(|c| c.position.lag);
        assert_eq!(lag_of(s("0.16")), Ok(PositionLag::Seconds(0.16)));
        assert_eq!(lag_of(s("0.16 s")), Ok(PositionLag::Seconds(0.16)));
        assert_eq!(lag_of(s("160 ms")), Ok(PositionLag::Seconds(0.16)));
        assert_eq!(lag_of(s("1e-1s")), Ok(PositionLag::Seconds(0.1)));
        assert_eq!(lag_of(s("160 samples")), Ok(PositionLag::Samples(160)));
        assert_eq!(
            lag_of(ParameterValue::Double(0.08)),
            Ok(PositionLag::Seconds(0.08))
        );
        for bad in ["fast", "-1", "10 min", "1.5 samples", "99999999 samples"] {
            let err = lag_of(s(bad)).unwrap_err();
            assert_eq!(err.name, "position.lag", "{bad}");
        }
        let err = lag_of(ParameterValue::Integer(160)).unwrap_err();
        assert!(err.message.contains("160 samples"), "{err}");
    }

    #[test]
    fn noise_and_resolution() {
        let noise_of = |pairs: &[(&str, ParameterValue)]| config(pairs).map(|c| c.position.noise);
        assert_eq!(
            noise_of(&[("position.noise", s("2e-6"))]),
            Ok(PositionNoise::Sigma(2e-6))
        );
        assert_eq!(
            noise_of(&[("position.noise", ParameterValue::Double(1e-5))]),
            Ok(PositionNoise::Sigma(1e-5))
        );
        assert_eq!(
            noise_of(&[("position.resolution_bits", ParameterValue::Integer(20))]),
            Ok(PositionNoise::ResolutionBits(20))
        );
        for pairs in [
            vec![("position.noise", s("-1"))],
            vec![("position.noise", s("loud"))],
            vec![("position.resolution_bits", ParameterValue::Integer(99))],
            vec![("position.resolution_bits", ParameterValue::Integer(-3))],
            vec![
                ("position.noise", s("1e-6")),
                ("position.resolution_bits", ParameterValue::Integer(20)),
            ],
        ] {
            assert!(noise_of(&pairs).is_err(), "{pairs:?}");
        }
    }

    #[test]
    fn other_values_checked() {
        let err = |pairs: &[(&str, ParameterValue)]| config(pairs).unwrap_err().name;
        assert_eq!(
            err(&[("position.bandwidth_hz", ParameterValue::Double(0.0))]),
            "position.bandwidth_hz"
        );
        assert_eq!(
            err(&[("velocity.noise", ParameterValue::Double(f64::NAN))]),
            "velocity.noise"
        );
        assert_eq!(
            err(&[("position.use_velocity", s("sometimes"))]),
            "position.use_velocity"
        );
        assert_eq!(err(&[("input.type", s("imu"))]), "input.type");
        let c = config(&[("position.use_velocity", ParameterValue::Bool(false))]).unwrap();
        assert_eq!(c.position.use_velocity, UseVelocity::No);
    }
}
