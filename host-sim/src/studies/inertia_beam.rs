//! Paper Fig. 3F: an inertial beam in place of the wing. The dSA frequency tracks the
//! shaft's mechanical resonance `√(k/I)` as the beam's inertia grows, staying slightly
//! above it, and the amplitude grows with inertia.
//!
//! [`inertia_beam`] runs the scenario (normally `scenarios/fig3f_inertia_beam.toml`, whose
//! comments give the beam's damping and start) once per **total** shaft inertia
//! `I = motor.inertia_g_mm2 + wing.inertia_g_mm2` (the beam takes the wing's key), in
//! parallel, and reports each point's steady frequency and half amplitude next to the
//! undamped resonance `√(k/I)/2π` of the same shaft. Test: `tests/fig3f_inertia_beam.rs`;
//! figure: `dsa_wing.figures.fig3f`.

use rayon::prelude::*;
use serde::Serialize;

use crate::config::scenario::Scenario;
use crate::config::units::G_MM2;
use crate::error::SimError;
use crate::sim::summarize;

/// One beam inertia of the Fig. 3F sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InertiaBeamPoint {
    /// Total shaft inertia, motor + beam (g·mm²).
    pub inertia_g_mm2: f64,
    /// Steady flapping frequency (Hz); `None` if the beam does not oscillate.
    pub frequency_hz: Option<f64>,
    /// Undamped mechanical resonance `√(k/I)/2π` of the shaft (Hz).
    pub resonance_hz: f64,
    /// Steady half amplitude (°).
    pub amplitude_deg: f64,
}

/// Runs `base` once per total shaft inertia in `totals_g_mm2` (g·mm², each above the
/// scenario's `motor.inertia_g_mm2`), in parallel, in the given order.
///
/// Errors: a wing that is not the lumped one (`wing.model`: the beam is the lumped wing's
/// `wing.inertia_g_mm2`, which the blade-element wing does not read), an empty list, a
/// total not above the motor's inertia (naming the value), or any run's error.
pub fn inertia_beam(
    base: &Scenario,
    totals_g_mm2: &[f64],
) -> Result<Vec<InertiaBeamPoint>, SimError> {
    crate::studies::require_lumped(
        base,
        "the inertia beam",
        "the beam is wing.inertia_g_mm2, which the blade-element wing does not read",
    )?;
    if totals_g_mm2.is_empty() {
        return Err(SimError::Request(
            "inertia beam: give at least one total inertia".into(),
        ));
    }
    let motor = base.params().motor.inertia_g_mm2;
    if let Some(&bad) = totals_g_mm2.iter().find(|&&t| !t.is_finite() || t <= motor) {
        return Err(SimError::Request(format!(
            "inertia beam: total inertia {bad} g·mm² must exceed the motor's {motor} g·mm²"
        )));
    }
    let stiffness = base.wing().stiffness;
    totals_g_mm2
        .par_iter()
        .map(|&total| {
            let mut s = base.clone();
            s.edit(|p| p.wing.inertia_g_mm2 = total - motor)?;
            let sm = summarize(&s)?;
            Ok(InertiaBeamPoint {
                inertia_g_mm2: total,
                frequency_hz: sm.frequency_hz,
                resonance_hz: (stiffness / (total * G_MM2)).sqrt() / std::f64::consts::TAU,
                amplitude_deg: sm.amplitude_deg,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::params::{WingModel, KEY};

    // The resonance column is √(k/I)/2π of the total inertia: for the default k =
    // 12.9 N·mm/rad and I = 1141 g·mm² (541 motor + 600 wing) that is
    // √(12.9e-3 / 1.141e-6)/2π = 16.92 Hz (docs/paper-comparison.md's 16.9 Hz).
    #[test]
    fn resonance_column_is_sqrt_k_over_i() {
        let mut s = Scenario::defaults();
        s.edit(|p| {
            p.wing.model = WingModel::Lumped;
            p.sim.duration_s = 0.3;
            p.sim.analysis_window_s = 0.1;
        })
        .unwrap();
        let pts = inertia_beam(&s, &[1141.0]).unwrap();
        assert!((pts[0].resonance_hz - 16.92).abs() < 0.01, "{pts:?}");
    }

    // A total at or below the motor's own inertia has no beam: refused, naming it.
    #[test]
    fn total_below_motor_refused() {
        let mut s = Scenario::defaults();
        s.edit(|p| p.wing.model = WingModel::Lumped).unwrap();
        let e = inertia_beam(&s, &[500.0]).unwrap_err();
        assert!(e.to_string().contains("500"), "{e}");
        assert!(inertia_beam(&s, &[]).is_err());
    }

    // The default robot's blade-element wing has no wing.inertia_g_mm2 to become the
    // beam: refused before any run, naming wing.model.
    #[test]
    fn blade_element_wing_refused() {
        let e = inertia_beam(&Scenario::defaults(), &[1141.0]).unwrap_err();
        assert!(
            e.to_string().contains(KEY.wing.model) && e.to_string().contains("lumped"),
            "{e}"
        );
    }
}
