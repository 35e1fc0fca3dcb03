//! ADC counts to volts.
//!
//! Each motor terminal and the supply reach the 12-bit ADC through a divider
//! `R_top / R_bottom` (100 kΩ / 18 kΩ on the board: 21.6 V full scale at VREF+ = 3.3 V),
//! so `v = counts · vref / 4095 · (R_top + R_bottom) / R_bottom`.

/// Scale of one ADC input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdcScale {
    /// Volts per count at the pin side of the divider multiplied by the divider ratio.
    volts_per_count: f32,
}

impl AdcScale {
    /// Full-scale count of the 12-bit converter.
    pub const FULL_SCALE: u16 = 4095;

    /// The scale for reference `vref_v` and divider `r_top_ohm` / `r_bottom_ohm`.
    pub fn new(vref_v: f32, r_top_ohm: f32, r_bottom_ohm: f32) -> Self {
        let ratio = (r_top_ohm + r_bottom_ohm) / r_bottom_ohm;
        Self {
            volts_per_count: vref_v / f32::from(Self::FULL_SCALE) * ratio,
        }
    }

    /// The board's divider: 3.3 V reference, 100 kΩ over 18 kΩ.
    pub fn board() -> Self {
        Self::new(3.3, 100_000.0, 18_000.0)
    }

    /// Volts for a right-aligned 12-bit count (upper bits ignored).
    pub fn volts(&self, counts: u16) -> f32 {
        f32::from(counts & 0x0FFF) * self.volts_per_count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_scale_is_21_6_volts() {
        let s = AdcScale::board();
        assert!((s.volts(4095) - 21.633).abs() < 1e-3);
        assert_eq!(s.volts(0), 0.0);
        assert_eq!(s.volts(0xF000), 0.0);
    }
}
