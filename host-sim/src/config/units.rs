//! Unit conversions between the paper's units (used at the edges: scenario keys, CLI,
//! logs) and SI (used everywhere inside).
//!
//! Every scenario key carries its unit in its name (`wing.inertia_g_mm2`,
//! `motor.inductance_uh`, ...); the factors here turn such a value into SI by
//! multiplication.

use std::f64::consts::PI;

/// g·mm² → kg·m².
pub const G_MM2: f64 = 1e-9;
/// N·mm → N·m (also N·mm/rad → N·m/rad, N·mm·s/rad → N·m·s/rad, ...).
pub const N_MM: f64 = 1e-3;
/// Degrees → radians.
pub const DEG: f64 = PI / 180.0;
/// µH → H.
pub const UH: f64 = 1e-6;
/// µs → s.
pub const US: f64 = 1e-6;
/// mV → V.
pub const MV: f64 = 1e-3;

/// Radians → degrees.
#[must_use]
pub fn to_deg(rad: f64) -> f64 {
    rad / DEG
}

/// A key's factor to SI and back: `si = value * to_si`, `value = si * from_si`.
///
/// Both directions are stored, so that a value converted back (a dsa-core
/// [`dsa_core::ConfigError`] reported to the user) is the exact product it always was
/// (`v * 1e6`, not `v / 1e-6`, which can differ in the last bit).
///
/// ```
/// use dsa_sim::config::units::{Scale, MICRO};
/// assert_eq!(MICRO.to_si, 1e-6);
/// assert_eq!(MICRO.from_si, 1e6);
/// assert_eq!(Scale::ONE.to_si, 1.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// Key unit → SI.
    pub to_si: f64,
    /// SI → key unit.
    pub from_si: f64,
}

impl Scale {
    /// Key already in SI.
    pub const ONE: Scale = Scale {
        to_si: 1.0,
        from_si: 1.0,
    };
}

/// k… (N/mm → N/m, N·s/mm → N·s/m).
pub const KILO: Scale = Scale {
    to_si: 1e3,
    from_si: 1e-3,
};
/// G… (GPa → Pa).
pub const GIGA: Scale = Scale {
    to_si: 1e9,
    from_si: 1e-9,
};
/// m… (mm → m, N·mm → N·m, mV → V).
pub const MILLI: Scale = Scale {
    to_si: N_MM,
    from_si: 1e3,
};
/// µ… (µs → s, µH → H).
pub const MICRO: Scale = Scale {
    to_si: US,
    from_si: 1e6,
};
/// g·mm² → kg·m².
pub const NANO: Scale = Scale {
    to_si: G_MM2,
    from_si: 1e9,
};
/// Degrees → radians (back: the factor of [`f64::to_degrees`]).
pub const DEGREE: Scale = Scale {
    to_si: DEG,
    from_si: 180.0 / PI,
};
