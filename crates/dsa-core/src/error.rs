//! Validation errors: a small `Copy` value naming the field, the offending value and the
//! allowed range. No allocation; `Display` renders a message fit for a user.

use core::fmt;

/// What a field must satisfy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Requirement {
    /// Any finite number.
    Finite,
    /// Finite and strictly positive.
    Positive,
    /// `min < x < max`.
    Open {
        /// Exclusive lower bound.
        min: f32,
        /// Exclusive upper bound.
        max: f32,
    },
    /// `min <= x <= max`.
    Closed {
        /// Inclusive lower bound.
        min: f32,
        /// Inclusive upper bound.
        max: f32,
    },
    /// `min < x <= max`.
    LeftOpen {
        /// Exclusive lower bound.
        min: f32,
        /// Inclusive upper bound.
        max: f32,
    },
    /// A structural rule that is not a numeric range.
    Rule(&'static str),
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Requirement::Finite => write!(f, "must be a finite number"),
            Requirement::Positive => write!(f, "must be finite and > 0"),
            Requirement::Open { min, max } => write!(f, "must be in ({min}, {max})"),
            Requirement::Closed { min, max } => write!(f, "must be in [{min}, {max}]"),
            Requirement::LeftOpen { min, max } => write!(f, "must be in ({min}, {max}]"),
            Requirement::Rule(r) => write!(f, "{r}"),
        }
    }
}

impl Requirement {
    /// Whether `x` satisfies the requirement. [`Requirement::Rule`] is checked by the caller
    /// and always reports `false` here.
    #[must_use]
    pub fn holds(&self, x: f32) -> bool {
        if !x.is_finite() {
            return false;
        }
        match *self {
            Requirement::Finite => true,
            Requirement::Positive => x > 0.0,
            Requirement::Open { min, max } => x > min && x < max,
            Requirement::Closed { min, max } => x >= min && x <= max,
            Requirement::LeftOpen { min, max } => x > min && x <= max,
            Requirement::Rule(_) => false,
        }
    }
}

/// A configuration value was rejected.
///
/// `field` uses the scenario key names (`dsa.mu`, `dsa.r3_per_s`, `mapper.duty_max`, ...).
///
/// ```
/// use dsa_core::dsa::DsaParams;
/// let err = DsaParams::builder().kappa(f32::NAN).try_build().unwrap_err();
/// assert_eq!(err.field, "dsa.kappa");
/// assert!(format!("{err}").contains("dsa.kappa"));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigError {
    /// The key of the rejected field.
    pub field: &'static str,
    /// The value that was given.
    pub value: f32,
    /// What the value must satisfy.
    pub requirement: Requirement,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.field, self.value, self.requirement)
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ConfigError {}

/// Checks `value` against `requirement`, naming `field` on failure.
pub(crate) fn check(
    field: &'static str,
    value: f32,
    requirement: Requirement,
) -> Result<f32, ConfigError> {
    if requirement.holds(value) {
        Ok(value)
    } else {
        Err(ConfigError {
            field,
            value,
            requirement,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The error message must name the field, the value and the range: that is the whole
    // contract of this type.
    #[test]
    fn message_names_field_value_and_range() {
        let e = check("dsa.kappa", 2.0, Requirement::Open { min: 0.0, max: 1.0 }).unwrap_err();
        assert_eq!(format!("{e}"), "dsa.kappa = 2: must be in (0, 1)");
    }

    // NaN and infinities fail every numeric requirement.
    #[test]
    fn non_finite_never_holds() {
        for r in [
            Requirement::Finite,
            Requirement::Positive,
            Requirement::Closed {
                min: f32::MIN,
                max: f32::MAX,
            },
        ] {
            assert!(!r.holds(f32::NAN));
            assert!(!r.holds(f32::INFINITY));
            assert!(!r.holds(f32::NEG_INFINITY));
        }
    }
}
