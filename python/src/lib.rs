//! `dsa_wing._core`: the pyo3 extension module behind the Python package `dsa_wing`.
//!
//! A thin layer over the `dsa_sim` library: scenarios, closed-loop runs, (μ, r3) sweeps,
//! the linear stability analysis, the two-wing pair (Fig. 5), the trackway (Fig. 6B,E), the Fig. 4–6 studies
//! (collisions, inertia ratio, wing damage) and the flight trials (Fig. 7F–H), with numpy arrays out and Python exceptions
//! that name the key. No physics lives here; every number comes from `dsa_sim`, so a run
//! from Python is the same computation as the `dsa-sim` command for the same scenario.
//!
//! Long computations release the GIL (`Python::detach`); sweeps run on rayon's pool (or on
//! a pool of `threads` threads).

use pyo3::prelude::*;

mod convert;
mod errors;
mod identify;
mod pair;
mod run;
mod scenario;
mod studies;
mod study;
mod telemetry;
mod trackway;
mod trials;

/// The extension module.
#[pymodule]
mod _core {
    #[pymodule_export]
    use crate::errors::{ParameterError, UnknownKeyError};
    #[pymodule_export]
    use crate::identify::{calibrate, identify, tune};
    #[pymodule_export]
    use crate::pair::{simulate_pair, PairRun};
    #[pymodule_export]
    use crate::run::{simulate, Run};
    #[pymodule_export]
    use crate::scenario::{check_overrides, key_specs, Scenario};
    #[pymodule_export]
    use crate::studies::{collision_sweep, damage_sweep, inertia_ratio_sweep};
    #[pymodule_export]
    use crate::study::{check_sweep_size, check_threads, mu_thresholds, stability, sweep};
    #[pymodule_export]
    use crate::telemetry::telemetry_to_mcap;
    #[pymodule_export]
    use crate::trackway::{simulate_trackway, TrackwayRun};
    #[pymodule_export]
    use crate::trials::{check_mode, check_trials, trial_flight, trials, wilson95};

    use super::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        m.add("TRACE_FIELDS", crate::run::trace_fields())?;
        m.add("MAX_SWEEP_POINTS", dsa_sim::studies::sweep::MAX_POINTS)?;
        m.add("MAX_THREADS", dsa_sim::io::limits::MAX_THREADS)?;
        m.add("MAX_TRIALS", dsa_sim::io::limits::MAX_TRIALS)?;
        m.add("TRIAL_OUTCOMES", crate::trials::OUTCOMES.to_vec())?;
        m.add(
            "MCAP_TOPICS",
            dsa_sim::io::mcap_out::TOPICS
                .iter()
                .map(|(t, f)| {
                    (
                        format!("/{}/{t}", dsa_sim::io::mcap_out::WING),
                        f.iter().map(|s| (*s).to_string()).collect::<Vec<_>>(),
                    )
                })
                .collect::<Vec<_>>(),
        )?;
        Ok(())
    }
}
