//! Value parsers for numeric options: a bad value is refused by clap with a message that says
//! what is accepted, before any work starts.

/// A refused option value; the message says what is accepted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OptionValueError {
    #[error("`{0}` is not a number; give a relative tolerance ≥ 0, e.g. 1e-9 (0 = identical)")]
    ToleranceNotANumber(String),
    #[error("{0} is not a tolerance; give a finite number ≥ 0, e.g. 1e-9 (0 = identical)")]
    ToleranceRange(String),
    #[error("`{0}` is not a number of seconds, e.g. 10 or 2.5")]
    SecondsNotANumber(String),
    #[error("{0}: give a duration > 0 seconds, e.g. 10")]
    SecondsRange(String),
}

/// `--tol`: a finite number ≥ 0 (0 = identical).
pub fn tolerance(text: &str) -> Result<f64, OptionValueError> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|_| OptionValueError::ToleranceNotANumber(text.to_owned()))?;
    if !(value.is_finite() && value >= 0.0) {
        return Err(OptionValueError::ToleranceRange(text.to_owned()));
    }
    Ok(value)
}

/// `--seconds`: a finite duration > 0.
pub fn positive_seconds(text: &str) -> Result<f64, OptionValueError> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|_| OptionValueError::SecondsNotANumber(text.to_owned()))?;
    if !(value.is_finite() && value > 0.0) {
        return Err(OptionValueError::SecondsRange(text.to_owned()));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_accepts_zero_and_positive_and_refuses_the_rest() {
        assert_eq!(tolerance("0"), Ok(0.0));
        assert_eq!(tolerance("1e-9"), Ok(1e-9));
        for bad in ["-1", "nan", "inf", "abc", ""] {
            assert!(tolerance(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn seconds_must_be_positive() {
        assert_eq!(positive_seconds("2.5"), Ok(2.5));
        for bad in ["0", "-3", "nan", "x"] {
            assert!(positive_seconds(bad).is_err(), "{bad}");
        }
    }
}
