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
        cfg.amplitude * sin_f32(self.phase + cfg.phase_rad)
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

/// `sin(x)` in pure `f32` for `|x| ≤ 1e4`: reduction to `[−π, π]` by the nearest multiple
/// of 2π, folding to `[−π/2, π/2]`, then the odd Taylor polynomial to `x¹¹` (truncation
/// error `(π/2)¹³/13! ≈ 6e-8`). The reduction costs `|x|·2⁻²⁴` of absolute phase error
/// (6e-5 rad at |x| = 1000): irrelevant for a duty command. No `f64` anywhere, so the
/// Cortex-M4F evaluates it in its single-precision FPU (libm's `sinf` reduces in `f64`,
/// which is soft-float there), and host and target compute the same bits.
#[must_use]
pub fn sin_f32(x: f32) -> f32 {
    use core::f32::consts::{FRAC_PI_2, PI};
    if !x.is_finite() {
        return 0.0;
    }
    let n = libm::floorf(x * (1.0 / TAU) + 0.5);
    let mut r = x - n * TAU;
    if r > FRAC_PI_2 {
        r = PI - r;
    } else if r < -FRAC_PI_2 {
        r = -PI - r;
    }
    let r2 = r * r;
    let p = -1.0 / 39_916_800.0;
    let p = 1.0 / 362_880.0 + r2 * p;
    let p = -1.0 / 5040.0 + r2 * p;
    let p = 1.0 / 120.0 + r2 * p;
    let p = -1.0 / 6.0 + r2 * p;
    let p = 1.0 + r2 * p;
    r * p
}

#[cfg(test)]
mod tests {
    use super::*;

    // sin_f32 against f64 sin over ±20 rad and at large phases: f32 rounding of the
    // reduced argument and the polynomial (≈ 1.5e-7) plus |n|·1.75e-7 from 2π rounded to
    // f32 (n ≤ 3 up to |x| = 20): within 7e-7 (measured 4.4e-7); beyond, within the
    // reduction error |x|·1.2e-7.
    #[test]
    fn sin_f32_matches_f64() {
        let mut worst = 0.0f64;
        for i in -20_000..=20_000 {
            let x = i as f32 * 1e-3;
            let e = (f64::from(sin_f32(x)) - libm::sin(f64::from(x))).abs();
            worst = worst.max(e);
        }
        assert!(worst < 7e-7, "{worst}");
        for x in [100.0f32, 999.9, -537.25] {
            let e = (f64::from(sin_f32(x)) - libm::sin(f64::from(x))).abs();
            assert!(e < f64::from(x.abs()) * 1.2e-7, "{x}: {e}");
        }
        assert_eq!(sin_f32(f32::NAN), 0.0);
    }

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
