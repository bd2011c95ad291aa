//! End conditions of the acceleration spline q'' (one per end, chosen independently).

use std::fmt;
use std::str::FromStr;

/// What is prescribed at one end of the fit (docs/design.md#end-conditions).
///
/// q'' is a cubic spline through the acceleration samples, so each end needs one extra
/// condition:
/// - [`EndCondition::Jerk`]: q''' given there (clamped; rest-to-rest start: `Jerk(0.0)`).
/// - [`EndCondition::Snap`]: q'''' given there (`Snap(0.0)` is the natural end of the
///   interpolation paper, eq. (25)).
/// - [`EndCondition::NotAKnot`]: q''''' (crackle) continuous across the first (or last)
///   interior knot, i.e. the first (last) two segments share one cubic of q''.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EndCondition {
    /// q''' at that end, in units/s³.
    Jerk(f64),
    /// q'''' at that end, in units/s⁴.
    Snap(f64),
    /// Crackle continuous across the nearest interior knot.
    NotAKnot,
}

impl EndCondition {
    /// Intervals this end needs besides the one every fit needs: not-a-knot uses the
    /// nearest interior knot, so it adds one.
    pub fn extra_intervals(self) -> usize {
        match self {
            EndCondition::NotAKnot => 1,
            EndCondition::Jerk(_) | EndCondition::Snap(_) => 0,
        }
    }

    /// The prescribed value, if any (`None` for not-a-knot).
    pub fn value(self) -> Option<f64> {
        match self {
            EndCondition::Jerk(v) | EndCondition::Snap(v) => Some(v),
            EndCondition::NotAKnot => None,
        }
    }
}

/// Smallest number of intervals (knots − 1) a fit with these two ends needs:
/// 1, plus 1 for each not-a-knot end (both not-a-knot: 3 intervals, 4 knots, because with
/// only 2 intervals the two conditions would be the same equation).
pub fn min_intervals(start: EndCondition, end: EndCondition) -> usize {
    1 + start.extra_intervals() + end.extra_intervals()
}

impl fmt::Display for EndCondition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EndCondition::Jerk(v) => write!(f, "jerk={v}"),
            EndCondition::Snap(v) => write!(f, "snap={v}"),
            EndCondition::NotAKnot => f.write_str("not-a-knot"),
        }
    }
}

/// Why an end-condition text did not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParseEndConditionError {
    #[error(
        "\"{0}\" is not an end condition: use jerk=V, snap=V or not-a-knot (V a number, e.g. jerk=0)"
    )]
    Unknown(String),
    #[error("\"{text}\": the value \"{value}\" is not a finite number (e.g. {kind}=0)")]
    BadValue {
        text: String,
        kind: &'static str,
        value: String,
    },
}

impl FromStr for EndCondition {
    type Err = ParseEndConditionError;

    /// Parses `jerk=V`, `snap=V` or `not-a-knot` (also `jerk`/`snap` alone, meaning 0).
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let trimmed = text.trim();
        if trimmed.eq_ignore_ascii_case("not-a-knot") || trimmed.eq_ignore_ascii_case("notaknot") {
            return Ok(EndCondition::NotAKnot);
        }
        let (kind, value) = match trimmed.split_once('=') {
            Some((k, v)) => (k.trim(), Some(v.trim())),
            None => (trimmed, None),
        };
        let kind: &'static str = match kind.to_ascii_lowercase().as_str() {
            "jerk" => "jerk",
            "snap" => "snap",
            _ => return Err(ParseEndConditionError::Unknown(text.to_string())),
        };
        let number = match value {
            None => 0.0,
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => {
                    return Err(ParseEndConditionError::BadValue {
                        text: text.to_string(),
                        kind,
                        value: v.to_string(),
                    });
                }
            },
        };
        Ok(if kind == "jerk" {
            EndCondition::Jerk(number)
        } else {
            EndCondition::Snap(number)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_three_forms() {
        assert_eq!("jerk=0".parse(), Ok(EndCondition::Jerk(0.0)));
        assert_eq!("snap=-1.5".parse(), Ok(EndCondition::Snap(-1.5)));
        assert_eq!("not-a-knot".parse(), Ok(EndCondition::NotAKnot));
        assert!("jerk=abc".parse::<EndCondition>().is_err());
        assert!("jerk=inf".parse::<EndCondition>().is_err());
        assert!("clamped".parse::<EndCondition>().is_err());
    }

    #[test]
    fn minimum_intervals() {
        use EndCondition::*;
        assert_eq!(min_intervals(Jerk(0.0), Snap(0.0)), 1);
        assert_eq!(min_intervals(Jerk(0.0), NotAKnot), 2);
        assert_eq!(min_intervals(NotAKnot, NotAKnot), 3);
    }
}
