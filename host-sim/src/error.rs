//! Errors of the simulator's library API. Every configuration error names the key, the
//! value given and what is allowed; nothing in the library panics on bad input.

use thiserror::Error;

/// Anything that can go wrong building or running a simulation.
#[derive(Debug, Error)]
pub enum SimError {
    /// A key that does not exist.
    #[error("unknown key `{key}`{}", .hint.as_ref().map(|h| format!(" (did you mean `{h}`?)")).unwrap_or_default())]
    UnknownKey {
        /// The key given.
        key: String,
        /// The closest existing key, if any is close.
        hint: Option<String>,
    },
    /// A value outside the allowed range or of the wrong type.
    #[error("{key} = {value}: {allowed}")]
    InvalidValue {
        /// The key.
        key: String,
        /// The value given, as text.
        value: String,
        /// What is allowed, as a phrase ("must be in [0, 1]").
        allowed: String,
    },
    /// A TOML document that does not parse.
    #[error("scenario TOML: {0}")]
    Toml(String),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// MCAP writing failed.
    #[error("MCAP: {0}")]
    Mcap(String),
    /// The QP solver did not converge.
    #[error("solver: {0}")]
    Solver(String),
    /// An analysis request that makes no sense for the data (e.g. empty range).
    #[error("{0}")]
    Request(String),
    /// The controller of a [`crate::sim::simulate_with_controller`] run failed a tick.
    #[error("period {period}: controller: {message}")]
    Controller {
        /// The period whose tick failed (0-based).
        period: u64,
        /// What the controller reported.
        message: String,
    },
}

impl SimError {
    /// An [`SimError::InvalidValue`].
    pub fn invalid(key: &str, value: impl ToString, allowed: impl ToString) -> SimError {
        SimError::InvalidValue {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}

/// Translates a dsa-core validation error (field names in SI seconds) into the scenario's
/// key names and units.
#[must_use]
pub fn from_core(e: dsa_core::ConfigError) -> SimError {
    let v = f64::from(e.value);
    let (key, value, scale) = match e.field {
        "estimator.blanking_s" => ("estimator.blanking_us", v * 1e6, 1e6),
        "estimator.spacing_s" => ("estimator.spacing_us", v * 1e6, 1e6),
        "estimator.guard_s" => ("estimator.guard_us", v * 1e6, 1e6),
        "estimator.max_gap_s" => ("estimator.max_gap_us", v * 1e6, 1e6),
        "estimator.sample_rate_hz" => ("adc.free_running_hz", v, 1.0),
        "calibration.table" | "calibration.table.volts" => ("calibration.table_volts", v, 1.0),
        "calibration.table.omega_rad_s" => ("calibration.table_omega_rad_s", v, 1.0),
        "sync.phase_rad" => (
            "sync.phase_deg",
            v.to_degrees(),
            180.0 / std::f64::consts::PI,
        ),
        "motor.kt_n_m_per_a" => ("motor.kt_n_mm_per_a", v * 1e3, 1e3),
        "mapper.torque_per_unit_n_m" => ("mapper.torque_per_unit_n_mm", v * 1e3, 1e3),
        "dsa.sample_period_s" => {
            return SimError::InvalidValue {
                key: "control.pwm_hz".into(),
                value: format!("{}", 1.0 / v),
                allowed: format!(
                    "must be high enough to resolve the dSA poles (period {})",
                    e.requirement
                ),
            }
        }
        f => (f, v, 1.0),
    };
    let allowed = match e.requirement {
        dsa_core::Requirement::Closed { min, max } => {
            format!("must be in [{}, {}]", bound(min, scale), bound(max, scale))
        }
        dsa_core::Requirement::Open { min, max } => {
            format!("must be in ({}, {})", bound(min, scale), bound(max, scale))
        }
        dsa_core::Requirement::LeftOpen { min, max } => {
            format!("must be in ({}, {}]", bound(min, scale), bound(max, scale))
        }
        r => format!("{r}"),
    };
    SimError::InvalidValue {
        key: key.to_string(),
        value: format!("{value}"),
        allowed,
    }
}

/// A range bound of the core (an `f32`, often a computed one such as `0.5/T`) in the
/// scenario's units, shown with 6 significant digits so `999.99994` reads as `1000`.
fn bound(x: f32, scale: f64) -> String {
    let v = f64::from(x) * scale;
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = 6 - 1 - v.abs().log10().floor() as i32;
    let p = 10f64.powi(digits);
    format!("{}", (v * p).round() / p)
}
