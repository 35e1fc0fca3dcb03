//! Fault latching of the board's own faults.
//!
//! Faults that the hardware reports (TB9051FTG DIAG low while the outputs are enabled)
//! and a watchdog reset are *latched* here: the wing coasts until a command clears them.
//! Faults that the controller reports (non-finite sample or output, supply out of range,
//! lost estimate) make that period coast and clear when the cause goes away; the
//! controller's stall guard (dsa-core `StallGuardConfig`, enabled by the firmware) latches
//! inside the controller until a mode change or `clear_stall`.

use dsa_telemetry::FaultFlags;

/// The latched faults of one wing.
#[derive(Clone, Copy, Debug, Default)]
pub struct FaultLatch {
    latched: FaultFlags,
}

/// Faults that stay until cleared by command.
pub const LATCHING: FaultFlags = FaultFlags::DRIVER_DIAG.union(FaultFlags::WATCHDOG_RESET);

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
