//! Shared helpers of the closed-loop tests: scenario construction with `--set`-style
//! overrides, so that every test states its deviations from the default robot in the
//! same key names a user would type.

use dsa_sim::sim::{simulate_with, RunOptions, Summary};
use dsa_sim::Scenario;

/// The default robot with `key=value` overrides applied.
///
/// # Panics
/// If an override is rejected (a bug in the test itself).
#[must_use]
pub fn scenario(overrides: &[(&str, &str)]) -> Scenario {
    let mut s = Scenario::defaults();
    for (k, v) in overrides {
        if let Err(e) = s.set(k, v) {
            panic!("test scenario override {k}={v}: {e}");
        }
    }
    if let Err(e) = s.check_consistency() {
        panic!("test scenario: {e}");
    }
    s
}

/// Runs without recording traces and returns the summary.
///
/// # Panics
/// If the simulation reports an error.
#[must_use]
pub fn summary(s: &Scenario) -> Summary {
    match simulate_with(
        s,
        &RunOptions {
            record: false,
            progress: None,
        },
    ) {
        Ok(r) => r.summary,
        Err(e) => panic!("simulation failed: {e}"),
    }
}

/// The scenario of the linear-threshold tests: the ideal averaged drive (torque linear in
/// duty, as in the linearisation), a 16-bit noiseless ADC so that a 0.3° stroke is
/// resolved, and a start from 0.3° where the quadratic aero drag adds under 2 % to the
/// linear damping. 4 s runs, growth measured over the last 3 s.
#[must_use]
pub fn threshold_scenario(mu: f64, r3: f64) -> Scenario {
    let (mu, r3) = (mu.to_string(), r3.to_string());
    scenario(&[
        ("dsa.mu", &mu),
        ("dsa.r3_per_s", &r3),
        ("sim.averaged_model", "ideal"),
        ("adc.bits", "16"),
        ("adc.noise_mv", "0"),
        ("sim.initial_phi_deg", "0.3"),
        ("sim.duration_s", "4"),
        ("sim.analysis_window_s", "3"),
    ])
}
