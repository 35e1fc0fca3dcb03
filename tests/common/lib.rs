//! Shared helpers of the closed-loop tests: scenario construction with typed overrides
//! (the fields are the key names a user would type, `p.dsa.r3_per_s`), so that every test
//! states its deviations from the default robot.

use dsa_sim::config::params::Params;
use dsa_sim::sim::{simulate_with, RunOptions, Summary};
use dsa_sim::Scenario;

/// The default robot with the overrides `edit` makes.
///
/// # Panics
/// If an override is rejected (a bug in the test itself).
#[must_use]
pub fn scenario(edit: impl FnOnce(&mut Params)) -> Scenario {
    let mut s = Scenario::defaults();
    if let Err(e) = s.edit(edit) {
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

/// The scenario of the linear-threshold tests on the default robot
/// ([`dsa_sim::studies::claims_table::threshold_scenario`], the one definition).
///
/// # Panics
/// If `mu` or `r3` is outside its key's range.
#[must_use]
pub fn threshold_scenario(mu: f64, r3: f64) -> Scenario {
    dsa_sim::studies::claims_table::threshold_scenario(&Scenario::defaults(), mu, r3)
        .unwrap_or_else(|e| panic!("threshold scenario: {e}"))
}
