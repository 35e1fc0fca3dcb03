//! The paper's experiments, one file per figure, each naming its figure, its scenario
//! files and its test.
//!
//! - [`stability`](mod@stability): linearisation, eigenvalues and the Hopf thresholds
//!   (Eq. 3; the white curve of Fig. 3A,B).
//! - [`sweep`](mod@sweep): (μ, r3) grids in parallel (Fig. 3A–D).
//! - [`inertia_beam`]: the inertial beam of Fig. 3F (frequency tracks √(k/I)).
//! - [`collision`]: the obstacle-angle sweep of Fig. 4.
//! - [`pair`]: two wings coupled by crossed strings (Fig. 5A–F).
//! - [`inertia_ratio`]: two wings of unequal inertia (Fig. 5G,H).
//! - [`damage`]: wing damage, dSA against an untuned synchronous drive (Fig. 6C,D).
//! - [`trackway`]: the robot on the vertical trackway, two wings lifting a body (Fig. 6B,E).
//! - [`trials`]: Monte Carlo flights in the cage, paired between the drives, with Wilson
//!   intervals (Fig. 7F–H).
//! - [`hover_modes`]: the open-air hover's attitude modes, linearised from the flight
//!   model's own loads, against the nonlinear flight (issue 11).
//! - [`fig7_sensitivity`]: one-at-a-time variations of the cage trials, both drives
//!   paired: which parameter flips the Fig. 7 contrast (issue 11 item 4).
//! - [`pole_strike`]: one wing striking a cage pole every stroke, rigid against compliant,
//!   dSA against sync: the lift kept (issue 11, the number behind Fig. 7).
//! - [`calibrate`](mod@calibrate): the back-EMF → speed calibration run and its monotone
//!   fit (a QP solved with Clarabel; Methods).
//! - [`identify`]: wing and motor parameters from a log (constrained least squares with
//!   Clarabel), the robot as a scenario file.
//! - [`tune`]: μ and r3 for a target frequency and amplitude (linear analysis bounds the
//!   region, the simulator refines).
//! - [`unknowns`]: the paper's unknowns (κ, inertia split, losses, L) fitted to its
//!   reported numbers (weighted least squares over simulator runs, Nelder–Mead; `make long`).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::config::params::{WingModel, KEY};
use crate::config::scenario::Scenario;
use crate::error::SimError;

pub mod calibrate;
pub mod claims_table;
pub mod collision;
pub mod damage;
pub mod fig7_sensitivity;
pub mod flight;
pub mod hover_modes;
pub mod identify;
pub mod inertia_beam;
pub mod inertia_ratio;
pub mod pair;
pub mod pole_strike;
pub mod stability;
pub mod sweep;
pub mod trackway;
pub mod trials;
pub mod tune;
pub mod unknowns;

/// A study's progress hook: `hook(done, total)` after each of the study's `total` runs
/// finishes (`done` counts them, 1 to `total`; the runs may finish on any thread of the
/// pool, each count is reported once and the last call has `done == total` when the
/// study completes). Returning `false` stops the study: no further run starts, and it
/// ends with the [`SimError::Request`] of [`STOPPED`] (a run already going finishes).
/// [`collision::collision_sweep_with_progress`], [`damage::wing_damage_with_progress`],
/// [`inertia_ratio::inertia_ratio_sweep_with_progress`] take one.
pub type StudyProgress<'a> = &'a (dyn Fn(usize, usize) -> bool + Sync);

/// The message of a study stopped by its [`StudyProgress`] hook.
pub const STOPPED: &str = "stopped by the progress hook";

/// Counts a study's finished runs for its [`StudyProgress`] hook.
pub(crate) struct Tally<'a> {
    hook: Option<StudyProgress<'a>>,
    total: usize,
    done: AtomicUsize,
    stopped: AtomicBool,
}

impl<'a> Tally<'a> {
    /// A tally of `total` runs reporting to `hook`.
    pub(crate) fn new(hook: Option<StudyProgress<'a>>, total: usize) -> Self {
        Tally {
            hook,
            total,
            done: AtomicUsize::new(0),
            stopped: AtomicBool::new(false),
        }
    }

    /// One of the study's runs: `f`, unless the hook asked to stop; counted and reported
    /// when it succeeds.
    pub(crate) fn run<T>(&self, f: impl FnOnce() -> Result<T, SimError>) -> Result<T, SimError> {
        if self.stopped.load(Ordering::SeqCst) {
            return Err(SimError::Request(STOPPED.into()));
        }
        let out = f()?;
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if let Some(hook) = self.hook {
            if !hook(done, self.total) {
                self.stopped.store(true, Ordering::SeqCst);
            }
        }
        Ok(out)
    }
}

/// Refuses a scenario whose wing is not the lumped one, for a study that is defined on the
/// lumped wing's keys only (`wing.inertia_g_mm2`, `wing.drag_n_mm_s2_per_rad2`, which the
/// blade-element wing does not read): the error names `wing.model` and says why, `study`
/// and `why` completing "must be \"lumped\" for {study} ({why})".
pub(crate) fn require_lumped(s: &Scenario, study: &str, why: &str) -> Result<(), SimError> {
    match s.params().wing.model {
        WingModel::Lumped => Ok(()),
        m => Err(SimError::invalid(
            KEY.wing.model,
            format!("\"{}\"", m.name()),
            format!("must be \"lumped\" for {study} ({why})"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;
    use std::sync::Mutex;

    use super::*;
    use crate::config::scenario::Scenario;

    #[test]
    fn a_tally_reports_each_run_once_and_stops_when_asked() {
        let seen = Mutex::new(Vec::new());
        let hook = |d: usize, t: usize| {
            seen.lock().unwrap().push((d, t));
            d < 2
        };
        let t = Tally::new(Some(&hook), 4);
        assert_eq!(t.run(|| Ok(10)).unwrap(), 10);
        // A failed run is not counted.
        assert!(t
            .run(|| Err::<(), _>(SimError::Request("bad".into())))
            .is_err());
        t.run(|| Ok(())).unwrap();
        // The hook returned false at 2: no further run starts.
        let e = t.run(|| Ok(())).unwrap_err();
        assert_eq!(e.to_string(), STOPPED);
        assert_eq!(*seen.lock().unwrap(), vec![(1, 4), (2, 4)]);
    }

    #[test]
    fn the_collision_sweep_reports_every_run_and_its_result_is_unchanged() {
        let base = Scenario::from_toml_file(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/fig4_collision_neutral.toml"
        )))
        .unwrap();
        let angles = [20.0, 40.0];
        let seen = Mutex::new(Vec::new());
        let hook = |d: usize, t: usize| {
            seen.lock().unwrap().push((d, t));
            true
        };
        let with = collision::collision_sweep_with_progress(&base, &angles, Some(&hook)).unwrap();
        let plain = collision::collision_sweep(&base, &angles).unwrap();
        assert_eq!(with.to_csv(), plain.to_csv());
        // 1 unobstructed run + 2 drives × 2 angles, each count once (in any order of
        // arrival: the pool runs them in parallel), the last being the total.
        let mut got = seen.into_inner().unwrap();
        got.sort_unstable();
        assert_eq!(got, (1..=5).map(|d| (d, 5)).collect::<Vec<_>>());

        // A hook that stops after the unobstructed run: the sweep ends with STOPPED.
        let stop = |_: usize, _: usize| false;
        let e = collision::collision_sweep_with_progress(&base, &angles, Some(&stop)).unwrap_err();
        assert_eq!(e.to_string(), STOPPED);
    }
}
