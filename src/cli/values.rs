//! Value parsers for numeric options: a bad value is refused by clap with a message that says
//! what is accepted, before any work starts.

/// `--tol`: a finite number ≥ 0 (0 = identical).
pub fn tolerance(text: &str) -> Result<f64, String> {
    let value: f64 = text.trim().parse().map_err(|_| {
        format!(
            "`{text}` is not a number; give a relative tolerance ≥ 0, e.g. 1e-9 (0 = identical)"
        )
    })?;
    if !(value.is_finite() && value >= 0.0) {
        return Err(format!(
            "{text} is not a tolerance; give a finite number ≥ 0, e.g. 1e-9 (0 = identical)"
        ));
    }
    Ok(value)
}

/// `--seconds`: a finite duration > 0.
pub fn positive_seconds(text: &str) -> Result<f64, String> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number of seconds, e.g. 10 or 2.5"))?;
    if !(value.is_finite() && value > 0.0) {
        return Err(format!("{text}: give a duration > 0 seconds, e.g. 10"));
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
