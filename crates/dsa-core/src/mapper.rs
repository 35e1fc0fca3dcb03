//! Torque command → signed duty → H-bridge command.
//!
//! The bridge is a TB9051FTG-style driver: during the ON part of a period it drives the
//! motor forward or reverse from the supply; the OFF part of **every** period is coast
//! (outputs high-impedance, through EN/ENB), never brake, so that the back-EMF can be
//! read. [`BridgeCommand::Brake`] exists for completeness (terminals shorted low: no
//! back-EMF visible) and is never produced by the mapper.
//!
//! Two mappings from the actuation command `u = μ·τ_D` ([`MappingMode`]):
//! - **Voltage**: `duty = gain·u` (the paper's "torque to duty" block). The default
//!   gain 1/150 reproduces the paper's nominal point (PHYSICS-NOTES §3).
//! - **Torque**: `u` is read as a shaft torque `τ = u·torque_per_unit_n_m` and the duty is
//!   solved from the averaged drive/coast current with back-EMF feed-forward. With duty
//!   `d` on a drive/coast bridge the winding conducts only during the ON time (in coast
//!   the current decays to zero within microseconds), so
//!   `i_avg = |d|·(sgn(d)·Vs − Ke·ω̂)/R` and `τ = Kt·i_avg` give
//!   `|d| = |τ|·R / (Kt·(Vs − sgn(τ)·Ke·ω̂))`, saturated at `duty_max` (also when the
//!   bracket is not positive: the bridge cannot deliver that torque).
//!
//! Then `|d| < deadband` becomes `Coast`, and `|d|` is clamped to `duty_max` (0.7 by
//! default: 30 % of each period stays available for sensing).

use crate::error::{check, ConfigError, Requirement};

/// Direction of drive during the ON part of a period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// OUT1 high, OUT2 low: positive torque.
    Forward,
    /// OUT1 low, OUT2 high: negative torque.
    Reverse,
}

/// What the bridge does for one PWM period.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum BridgeCommand {
    /// Drive for `duty·T` from the period start, coast for the rest.
    Drive {
        /// Polarity of the drive.
        direction: Direction,
        /// ON fraction of the period, in `(0, duty_max]`.
        duty: f32,
    },
    /// Outputs high-impedance all period (the safe state).
    #[default]
    Coast,
    /// Both low-side switches on all period.
    Brake,
}

impl BridgeCommand {
    /// The signed duty: `+duty` forward, `−duty` reverse, 0 for coast and brake.
    #[must_use]
    pub fn signed_duty(&self) -> f32 {
        match *self {
            BridgeCommand::Drive {
                direction: Direction::Forward,
                duty,
            } => duty,
            BridgeCommand::Drive {
                direction: Direction::Reverse,
                duty,
            } => -duty,
            _ => 0.0,
        }
    }

    /// The ON time within a period of `period_s` (0 for coast and brake).
    #[must_use]
    pub fn on_time_s(&self, period_s: f32) -> f32 {
        match *self {
            BridgeCommand::Drive { duty, .. } => duty * period_s,
            _ => 0.0,
        }
    }

    /// A small code for logs and telemetry: 0 coast, 1 forward, 2 reverse, 3 brake.
    #[must_use]
    pub fn code(&self) -> u8 {
        match *self {
            BridgeCommand::Coast => 0,
            BridgeCommand::Drive {
                direction: Direction::Forward,
                ..
            } => 1,
            BridgeCommand::Drive {
                direction: Direction::Reverse,
                ..
            } => 2,
            BridgeCommand::Brake => 3,
        }
    }
}

/// How `u = μ·τ_D` becomes a duty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MappingMode {
    /// `duty = gain_per_unit·u`.
    Voltage {
        /// Duty per unit of `u`.
        gain_per_unit: f32,
    },
    /// Torque control with back-EMF feed-forward (see the module docs).
    Torque {
        /// Shaft torque (N·m) per unit of `u`.
        torque_per_unit_n_m: f32,
        /// Winding resistance (Ω).
        resistance_ohm: f32,
        /// Torque constant at the output shaft (N·m/A).
        kt_n_m_per_a: f32,
        /// Back-EMF constant at the output shaft (V·s/rad).
        ke_v_s_per_rad: f32,
    },
}

/// Duty mapping settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapperConfig {
    /// Largest duty magnitude, in (0, 1); 0.7 in the paper.
    pub duty_max: f32,
    /// Duty magnitudes below this give `Coast`, in [0, duty_max).
    pub deadband: f32,
    /// The mapping law.
    pub mode: MappingMode,
}

impl Default for MapperConfig {
    fn default() -> Self {
        MapperConfig {
            duty_max: 0.7,
            deadband: 0.0,
            mode: MappingMode::Voltage {
                gain_per_unit: 1.0 / 150.0,
            },
        }
    }
}

impl MapperConfig {
    /// Validates the settings.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            "mapper.duty_max",
            self.duty_max,
            Requirement::Open { min: 0.0, max: 1.0 },
        )?;
        if !(self.deadband >= 0.0 && self.deadband < self.duty_max) {
            return Err(ConfigError {
                field: "mapper.deadband",
                value: self.deadband,
                requirement: Requirement::Rule("must be in [0, duty_max)"),
            });
        }
        match self.mode {
            MappingMode::Voltage { gain_per_unit } => {
                check(
                    "mapper.gain_per_unit",
                    gain_per_unit,
                    Requirement::Closed {
                        min: -1e3,
                        max: 1e3,
                    },
                )?;
            }
            MappingMode::Torque {
                torque_per_unit_n_m,
                resistance_ohm,
                kt_n_m_per_a,
                ke_v_s_per_rad,
            } => {
                check(
                    "mapper.torque_per_unit_n_m",
                    torque_per_unit_n_m,
                    Requirement::Closed {
                        min: -1e3,
                        max: 1e3,
                    },
                )?;
                check(
                    "motor.resistance_ohm",
                    resistance_ohm,
                    Requirement::LeftOpen { min: 0.0, max: 1e4 },
                )?;
                check(
                    "motor.kt_n_m_per_a",
                    kt_n_m_per_a,
                    Requirement::LeftOpen {
                        min: 0.0,
                        max: 100.0,
                    },
                )?;
                check(
                    "motor.ke_v_s_per_rad",
                    ke_v_s_per_rad,
                    Requirement::LeftOpen {
                        min: 0.0,
                        max: 100.0,
                    },
                )?;
            }
        }
        Ok(())
    }

    /// Saturates a signed duty into a bridge command: `|d| < deadband` → `Coast`,
    /// `|d| > duty_max` → `duty_max`. A non-finite duty gives `None`.
    ///
    /// ```
    /// use dsa_core::mapper::{BridgeCommand, Direction, MapperConfig};
    /// let m = MapperConfig::default();
    /// assert_eq!(m.from_duty(-2.0), Some(BridgeCommand::Drive { direction: Direction::Reverse, duty: 0.7 }));
    /// assert_eq!(m.from_duty(f32::NAN), None);
    /// ```
    #[must_use]
    pub fn from_duty(&self, d: f32) -> Option<BridgeCommand> {
        if !d.is_finite() {
            return None;
        }
        let mag = d.abs();
        if mag <= self.deadband || mag == 0.0 {
            return Some(BridgeCommand::Coast);
        }
        let duty = if mag > self.duty_max {
            self.duty_max
        } else {
            mag
        };
        let direction = if d > 0.0 {
            Direction::Forward
        } else {
            Direction::Reverse
        };
        Some(BridgeCommand::Drive { direction, duty })
    }

    /// Maps the actuation command `u` to a bridge command, given the speed estimate
    /// (rad/s) and the measured supply voltage (V). `None` if anything is non-finite.
    #[must_use]
    pub fn map(&self, u: f32, omega_rad_s: f32, supply_v: f32) -> Option<BridgeCommand> {
        if !u.is_finite() {
            return None;
        }
        let d = match self.mode {
            MappingMode::Voltage { gain_per_unit } => gain_per_unit * u,
            MappingMode::Torque {
                torque_per_unit_n_m,
                resistance_ohm,
                kt_n_m_per_a,
                ke_v_s_per_rad,
            } => {
                if !(omega_rad_s.is_finite() && supply_v.is_finite()) {
                    return None;
                }
                let tau = u * torque_per_unit_n_m;
                if tau == 0.0 {
                    0.0
                } else {
                    let sgn = if tau > 0.0 { 1.0 } else { -1.0 };
                    let headroom = supply_v - sgn * ke_v_s_per_rad * omega_rad_s;
                    let need = tau.abs() * resistance_ohm / kt_n_m_per_a;
                    let mag = if headroom > 0.0 && need < headroom {
                        need / headroom
                    } else {
                        1.0
                    };
                    sgn * mag
                }
            }
        };
        self.from_duty(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Saturation at duty_max, sign, and deadband (definitions in the module docs).
    #[test]
    fn saturation_sign_deadband() {
        let m = MapperConfig {
            deadband: 0.02,
            ..MapperConfig::default()
        };
        // 150 units × 1/150 = 1.0 → saturates at 0.7.
        assert_eq!(
            m.map(150.0, 0.0, 15.0),
            Some(BridgeCommand::Drive {
                direction: Direction::Forward,
                duty: 0.7
            })
        );
        // −30 units → −0.2 exactly representable? 30/150 = 0.2 in f32 arithmetic.
        let c = m.map(-30.0, 0.0, 15.0).unwrap();
        assert_eq!(c.code(), 2);
        assert!((c.signed_duty() + 0.2).abs() < 1e-7);
        // 1.5 units → 0.01 < deadband → coast.
        assert_eq!(m.map(1.5, 0.0, 15.0), Some(BridgeCommand::Coast));
        assert_eq!(m.map(0.0, 0.0, 15.0), Some(BridgeCommand::Coast));
    }

    // NaN or infinity anywhere gives None (the controller turns it into Coast + fault).
    #[test]
    fn non_finite_gives_none() {
        let m = MapperConfig::default();
        assert_eq!(m.map(f32::NAN, 0.0, 15.0), None);
        assert_eq!(m.map(f32::INFINITY, 0.0, 15.0), None);
        let t = MapperConfig {
            mode: MappingMode::Torque {
                torque_per_unit_n_m: 1e-4,
                resistance_ohm: 9.0,
                kt_n_m_per_a: 0.0157,
                ke_v_s_per_rad: 0.0157,
            },
            ..MapperConfig::default()
        };
        assert_eq!(t.map(1.0, f32::NAN, 15.0), None);
        assert_eq!(t.map(1.0, 0.0, f32::NAN), None);
    }

    // Torque mode: the duty solves i_avg = |d|(Vs − Ke ω)/R = τ/Kt. Independent check:
    // plug the duty back into the averaged current and compare the torque.
    #[test]
    fn torque_mode_feed_forward_inverts_averaged_current() {
        let (r, kt, ke, vs) = (9.0f32, 0.0157f32, 0.0157f32, 15.0f32);
        let t = MapperConfig {
            mode: MappingMode::Torque {
                torque_per_unit_n_m: 1e-3,
                resistance_ohm: r,
                kt_n_m_per_a: kt,
                ke_v_s_per_rad: ke,
            },
            ..MapperConfig::default()
        };
        for (u, w) in [
            (5.0f32, 150.0f32),
            (-5.0, 150.0),
            (5.0, -150.0),
            (-3.0, -40.0),
        ] {
            let d = t.map(u, w, vs).unwrap().signed_duty();
            let sgn = d.signum();
            let i_avg = d.abs() * (sgn * vs - ke * w) / r;
            let tau = kt * i_avg;
            assert!((tau - u * 1e-3).abs() < 1e-6, "u {u} w {w}: tau {tau}");
        }
        // Demand beyond what the supply can give saturates.
        assert_eq!(t.map(1e3, 0.0, vs).unwrap().signed_duty(), 0.7);
    }

    #[test]
    fn validation_names_fields() {
        let bad = MapperConfig {
            duty_max: 1.0,
            ..MapperConfig::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "mapper.duty_max");
        let bad = MapperConfig {
            deadband: 0.8,
            ..MapperConfig::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "mapper.deadband");
    }
}
