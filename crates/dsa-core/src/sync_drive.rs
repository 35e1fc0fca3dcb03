//! The paper's comparison mode: a prescribed duty `A·sin(2π f t + phase)`, blind to the
//! wing's state.
//!
//! The phase is accumulated per control period and wrapped to `[0, 2π)`, so a change of
//! frequency keeps the waveform continuous and `f32` time never loses resolution.

use crate::error::{check, ConfigError, Requirement};
use core::f32::consts::TAU;

/// Synchronous drive settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyncDriveConfig {
    /// Duty amplitude `A` in [0, 1] (saturated at the mapper's `duty_max`).
    pub amplitude: f32,
    /// Drive frequency (Hz), in [0, 1000].
    pub frequency_hz: f32,
    /// Phase offset (rad), finite (e.g. π/3 between the wings in the coupling test).
    pub phase_rad: f32,
}

impl Default for SyncDriveConfig {
    fn default() -> Self {
        SyncDriveConfig {
            amplitude: 0.7,
            frequency_hz: 22.0,
            phase_rad: 0.0,
        }
    }
}

impl SyncDriveConfig {
    /// Validates the settings.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            "sync.amplitude",
            self.amplitude,
            Requirement::Closed { min: 0.0, max: 1.0 },
        )?;
        check(
            "sync.frequency_hz",
            self.frequency_hz,
            Requirement::Closed {
                min: 0.0,
                max: 1000.0,
            },
        )?;
        check(
            "sync.phase_rad",
            self.phase_rad,
            Requirement::Closed {
                min: -1e3,
                max: 1e3,
            },
        )?;
        Ok(())
    }
}

/// Phase accumulator of the synchronous drive.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SyncDriveState {
    /// `2π f t` wrapped to `[0, 2π)`.
    pub phase: f32,
}

impl SyncDriveState {
    /// The duty for the period starting now, then advances the phase by one period.
    ///
    /// ```
    /// use dsa_core::sync_drive::{SyncDriveConfig, SyncDriveState};
    /// let cfg = SyncDriveConfig { amplitude: 0.5, frequency_hz: 500.0, phase_rad: 0.0 };
    /// let mut s = SyncDriveState::default();
    /// assert_eq!(s.next(&cfg, 5e-4), 0.0);          // sin(0)
    /// // one period of 0.5 ms at 500 Hz advances the phase by π/2
    /// assert!((s.next(&cfg, 5e-4) - 0.5).abs() < 1e-6);
    /// ```
    pub fn next(&mut self, cfg: &SyncDriveConfig, period_s: f32) -> f32 {
        let d = self.duty(cfg);
        self.advance(cfg, period_s);
        d
    }

    /// The duty `A·sin(phase + phase_rad)` at the current phase.
    #[must_use]
    pub fn duty(&self, cfg: &SyncDriveConfig) -> f32 {
        cfg.amplitude * libm::sinf(self.phase + cfg.phase_rad)
    }

    /// Advances the phase by one period without evaluating the sine.
    pub fn advance(&mut self, cfg: &SyncDriveConfig, period_s: f32) {
        let mut p = self.phase + TAU * cfg.frequency_hz * period_s;
        // Bounded: one subtraction for f·T ≤ 1, else libm's remainder.
        if p >= TAU {
            p -= TAU;
            if p >= TAU {
                p = libm::fmodf(p, TAU);
            }
        }
        self.phase = if p.is_finite() { p } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Over many periods the accumulated phase equals 2π f t mod 2π (computed in f64),
    // within f32 accumulation error (1e-3 rad after 10^5 periods).
    #[test]
    fn phase_tracks_time() {
        let cfg = SyncDriveConfig {
            amplitude: 0.2,
            frequency_hz: 15.5,
            phase_rad: 0.3,
        };
        let mut s = SyncDriveState::default();
        let t = 5e-4f32;
        let n = 100_000;
        let mut last = 0.0;
        for _ in 0..n {
            last = s.next(&cfg, t);
        }
        let tn = f64::from(t) * (n - 1) as f64;
        let expect = 0.2 * libm::sin(2.0 * core::f64::consts::PI * 15.5 * tn + 0.3);
        assert!(
            (f64::from(last) - expect).abs() < 2e-3,
            "{last} vs {expect}"
        );
    }
}
