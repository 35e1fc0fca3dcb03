//! Fault latching and the stall guard.
//!
//! Faults that the hardware reports (TB9051FTG DIAG low while the outputs are enabled),
//! the stall guard and a watchdog reset are *latched* here: the wing coasts until a mode
//! command clears them. Faults that the controller reports (non-finite sample or output,
//! supply out of range, lost estimate) make that period coast and clear when the cause
//! goes away.
//!
//! The stall guard is board policy, so it lives here and not in dsa-core: it watches the
//! duty actually applied (after fault coasting) and a *fresh* back-EMF estimate, holds its
//! count through low-drive periods (a sinusoidal drive crosses zero twice a cycle, so a
//! blocked wing under synchronous drive must still trip it), and latches with the other
//! board faults until a mode command.

use dsa_telemetry::FaultFlags;

/// Stall guard settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StallConfig {
    /// A period counts as "driving" when `|duty|` is at least this.
    pub duty_min: f32,
    /// Back-EMF speed below which the wing is "not moving" (rad/s). 5 rad/s is about
    /// 0.08 V of back-EMF at Ke = 0.0157 V·s/rad, well above the ADC's resolution.
    pub omega_min_rad_s: f32,
    /// How long driving without motion is tolerated (s). Much longer than a flapping
    /// half-cycle (23 ms at 22 Hz), where speed crosses zero while the drive peaks.
    /// 0 disables the guard.
    pub time_s: f32,
}

impl Default for StallConfig {
    fn default() -> Self {
        Self {
            duty_min: 0.2,
            omega_min_rad_s: 5.0,
            time_s: 0.25,
        }
    }
}

/// Counts driving periods without back-EMF.
///
/// Periods with little drive neither count nor reset (the drive of a flapping wing
/// crosses zero twice a cycle); a period with motion resets.
#[derive(Clone, Copy, Debug, Default)]
pub struct StallGuard {
    periods: u32,
}

impl StallGuard {
    /// Feeds one period: applied signed `duty`, the speed estimate and its validity.
    /// Returns true when the wing has been driven without motion for longer than the
    /// configured time.
    pub fn update(
        &mut self,
        cfg: &StallConfig,
        period_s: f32,
        duty: f32,
        omega_rad_s: f32,
        omega_valid: bool,
    ) -> bool {
        let moving = omega_valid && omega_rad_s.abs() >= cfg.omega_min_rad_s;
        if moving {
            self.periods = 0;
        } else if duty.abs() >= cfg.duty_min {
            self.periods = self.periods.saturating_add(1);
        }
        cfg.time_s > 0.0 && self.periods as f32 * period_s > cfg.time_s
    }

    /// Forgets the count (after a fault is cleared).
    pub fn reset(&mut self) {
        self.periods = 0;
    }
}

/// The latched faults of one wing.
#[derive(Clone, Copy, Debug, Default)]
pub struct FaultLatch {
    latched: FaultFlags,
}

/// Faults that stay until cleared by command.
pub const LATCHING: FaultFlags = FaultFlags::DRIVER_DIAG
    .union(FaultFlags::STALL)
    .union(FaultFlags::WATCHDOG_RESET);

impl FaultLatch {
    /// Latches the latching part of `flags`.
    pub fn latch(&mut self, flags: FaultFlags) {
        self.latched
            .insert(FaultFlags::from_bits_retain(flags.bits() & LATCHING.bits()));
    }

    /// The latched faults.
    pub fn flags(&self) -> FaultFlags {
        self.latched
    }

    /// Whether any fault is latched (the wing must coast).
    pub fn active(&self) -> bool {
        !self.latched.is_empty()
    }

    /// Clears every latched fault.
    pub fn clear(&mut self) {
        self.latched = FaultFlags::NONE;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stall_needs_sustained_drive_without_motion() {
        let cfg = StallConfig::default();
        let mut g = StallGuard::default();
        let t = 5e-4;
        // 0.25 s = 500 periods: the 501st trips.
        for _ in 0..500 {
            assert!(!g.update(&cfg, t, 0.7, 0.0, true));
        }
        assert!(g.update(&cfg, t, 0.7, 0.0, true));
        g.reset();
        // Low drive holds the count, motion resets it.
        for _ in 0..400 {
            g.update(&cfg, t, -0.7, 0.0, false);
        }
        for _ in 0..1000 {
            assert!(!g.update(&cfg, t, 0.05, 0.0, true));
        }
        assert!(!g.update(&cfg, t, 0.7, 30.0, true));
        for _ in 0..500 {
            assert!(!g.update(&cfg, t, 0.7, 1.0, true));
        }
        let off = StallConfig { time_s: 0.0, ..cfg };
        let mut g = StallGuard::default();
        for _ in 0..5000 {
            assert!(!g.update(&off, t, 0.7, 0.0, true));
        }
    }

    #[test]
    fn latch_keeps_only_latching_faults() {
        let mut l = FaultLatch::default();
        l.latch(FaultFlags::SUPPLY_OUT_OF_RANGE);
        assert!(!l.active());
        l.latch(FaultFlags::DRIVER_DIAG.union(FaultFlags::SUPPLY_OUT_OF_RANGE));
        assert_eq!(l.flags(), FaultFlags::DRIVER_DIAG);
        l.clear();
        assert!(!l.active());
        assert!(LATCHING.contains(FaultFlags::WATCHDOG_RESET));
    }
}
