//! Shared helpers of the closed-loop tests: scenario construction with typed overrides
//! (the fields are the key names a user would type, `p.dsa.r3_per_s`), so that every test
//! states its deviations from the default robot.
//!
//! The figure tests' robot is the default robot with the lumped wing (`wing.model =
//! "lumped"`): every figure test here was derived with it before the blade-element wing
//! became the default (issue 10), and [`scenario`] keeps it so; a test of the
//! blade-element wing says `p.wing.model = WingModel::BladeElement` (or starts from
//! `Scenario::defaults()`).

use dsa_sim::config::params::{Params, WingModel};
use dsa_sim::sim::{simulate_with, RunOptions, Summary};
use dsa_sim::Scenario;

/// The default robot with the lumped wing (`wing.model = "lumped"`, the figure tests'
/// robot), then the overrides `edit` makes.
///
/// # Panics
/// If an override is rejected (a bug in the test itself).
#[must_use]
pub fn scenario(edit: impl FnOnce(&mut Params)) -> Scenario {
    let mut s = lumped();
    if let Err(e) = s.edit(edit) {
        panic!("test scenario: {e}");
    }
    s
}

/// The default robot with the lumped wing (`wing.model = "lumped"`).
///
/// # Panics
/// Never: the lumped wing is valid with every other default.
#[must_use]
pub fn lumped() -> Scenario {
    let mut s = Scenario::defaults();
    if let Err(e) = s.edit(|p| p.wing.model = WingModel::Lumped) {
        panic!("lumped wing: {e}");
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

/// The scenario of the linear-threshold tests on the default robot with the lumped wing
/// ([`dsa_sim::studies::claims_table::threshold_scenario`], the one definition).
///
/// # Panics
/// If `mu` or `r3` is outside its key's range.
#[must_use]
pub fn threshold_scenario(mu: f64, r3: f64) -> Scenario {
    dsa_sim::studies::claims_table::threshold_scenario(&lumped(), mu, r3)
        .unwrap_or_else(|e| panic!("threshold scenario: {e}"))
}
