//! Paper Fig. 4: one wing against a rigid obstacle at φ*, dSA against the synchronous
//! drive `0.7 sin(ωt)` at the dSA's own (unobstructed) frequency.
//!
//! [`collision_sweep`] first runs the scenario without the obstacle in dSA mode to get the
//! dSA's own frequency `f_dSA`, then for each φ* runs both drive modes with the obstacle
//! switched in at `obstacle.t_on_s` (after steady flapping), in parallel. Everything is
//! measured over the scenario's analysis window, which must lie after `obstacle.t_on_s`.
//!
//! Scenarios `scenarios/fig4_collision_{22deg,neutral,past_neutral}.toml`; test
//! `tests/fig4_collisions.rs`; figure `dsa_wing.figures.fig4`.

use rayon::prelude::*;
use serde::Serialize;

use dsa_core::controller::Mode;

use crate::config::keys::Choice;
use crate::config::params::{ObstacleMode, KEY};
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::sim::{summarize, Summary};
use crate::studies::{StudyProgress, Tally};

/// Below this half amplitude (°) the wing counts as stopped.
pub const STOPPED_BELOW_DEG: f64 = 1.0;

/// One (φ*, drive) point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CollisionPoint {
    /// Obstacle angle φ* (°).
    pub angle_deg: f64,
    /// "async" (dSA) or "sync" (`A sin(2π f_dSA t)`).
    pub mode: String,
    /// Steady frequency during collision (Hz), `None` when stopped.
    pub frequency_hz: Option<f64>,
    /// Half amplitude `(max − min)/2` during collision (°), 0 when stopped.
    pub amplitude_deg: f64,
    /// Mean FIR-filtered collision force (N).
    pub mean_force_n: f64,
    /// Peak FIR-filtered collision force (N).
    pub peak_force_n: f64,
    /// Fraction of periods in contact.
    pub contact_fraction: f64,
    /// Whether the wing stopped.
    pub stopped: bool,
}

impl CollisionPoint {
    /// CSV columns of [`CollisionPoint::csv_fields`].
    pub const CSV_COLUMNS: [&'static str; 8] = [
        "angle_deg",
        "mode",
        "frequency_hz",
        "amplitude_deg",
        "mean_force_n",
        "peak_force_n",
        "contact_fraction",
        "stopped",
    ];

    /// One CSV row: the angle as given (`{}`), the frequency with 4 decimals (empty when
    /// stopped), amplitude and contact fraction 4, forces 6, `stopped` as `true`/`false`.
    #[must_use]
    pub fn csv_fields(&self) -> [String; 8] {
        [
            self.angle_deg.to_string(),
            self.mode.clone(),
            self.frequency_hz
                .map_or(String::new(), |f| format!("{f:.4}")),
            format!("{:.4}", self.amplitude_deg),
            format!("{:.6}", self.mean_force_n),
            format!("{:.6}", self.peak_force_n),
            format!("{:.4}", self.contact_fraction),
            self.stopped.to_string(),
        ]
    }

    fn from_summary(angle_deg: f64, mode: &str, s: &Summary) -> CollisionPoint {
        let stopped = !s.oscillating || s.amplitude_deg < STOPPED_BELOW_DEG;
        CollisionPoint {
            angle_deg,
            mode: mode.to_string(),
            frequency_hz: if stopped { None } else { s.frequency_hz },
            amplitude_deg: if stopped { 0.0 } else { s.amplitude_deg },
            mean_force_n: s.contact.mean_force_n,
            peak_force_n: s.contact.peak_force_n,
            contact_fraction: s.contact.contact_fraction,
            stopped,
        }
    }
}

/// Result of [`collision_sweep`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CollisionSweep {
    /// The unobstructed dSA frequency, also the synchronous drive's (Hz).
    pub free_frequency_hz: f64,
    /// The unobstructed dSA half amplitude (°).
    pub free_amplitude_deg: f64,
    /// Points in the order (φ* as given) × (async, sync).
    pub points: Vec<CollisionPoint>,
}

impl CollisionSweep {
    /// The whole sweep as CSV text (header line first), what `dsa-sim collisions` writes.
    #[must_use]
    pub fn to_csv(&self) -> String {
        crate::io::csv::table(
            &CollisionPoint::CSV_COLUMNS,
            self.points.iter().map(CollisionPoint::csv_fields),
        )
    }
}

/// Runs the φ* sweep of Fig. 4C–E in both drive modes (see the module docs).
pub fn collision_sweep(base: &Scenario, angles_deg: &[f64]) -> Result<CollisionSweep, SimError> {
    collision_sweep_with_progress(base, angles_deg, None)
}

/// [`collision_sweep`] reporting its `1 + 2·angles` runs (the unobstructed one, then
/// both drives at each angle) to `progress`; the same result.
pub fn collision_sweep_with_progress(
    base: &Scenario,
    angles_deg: &[f64],
    progress: Option<StudyProgress<'_>>,
) -> Result<CollisionSweep, SimError> {
    if angles_deg.is_empty() || angles_deg.len() > 200 {
        return Err(SimError::invalid(
            "--angles-deg",
            angles_deg.len(),
            "must list 1 to 200 obstacle angles",
        ));
    }
    let p = base.params();
    let t_on = p.obstacle.t_on_s;
    let win_start = p.sim.duration_s - p.sim.analysis_window_s;
    if win_start < t_on {
        return Err(SimError::invalid(
            KEY.sim.analysis_window_s,
            p.sim.analysis_window_s,
            format!("must start after obstacle.t_on_s = {t_on} (≤ sim.duration_s − {t_on})"),
        ));
    }
    let mut free = base.clone();
    free.edit(|p| {
        p.obstacle.mode = ObstacleMode::None;
        p.sim.mode = Mode::Async;
    })?;
    let tally = Tally::new(progress, 1 + 2 * angles_deg.len());
    let fs = tally.run(|| summarize(&free))?;
    let f0 = fs.frequency_hz.ok_or_else(|| {
        SimError::Request(
            "the unobstructed dSA wing does not oscillate: no synchronous frequency".into(),
        )
    })?;
    let mut jobs = Vec::new();
    for &a in angles_deg {
        for mode in [Mode::Async, Mode::Sync] {
            let mut s = base.clone();
            s.edit(|p| {
                p.obstacle.mode = ObstacleMode::Rigid;
                p.obstacle.angle_deg = a;
            })?;
            s.edit(|p| {
                p.sim.mode = mode;
                if mode == Mode::Sync {
                    p.sync.frequency_hz = f0;
                }
            })?;
            jobs.push((a, mode.word(), s));
        }
    }
    let points = jobs
        .par_iter()
        .map(|(a, mode, s)| {
            tally
                .run(|| summarize(s))
                .map(|sm| CollisionPoint::from_summary(*a, mode, &sm))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(CollisionSweep {
        free_frequency_hz: f0,
        free_amplitude_deg: fs.amplitude_deg,
        points,
    })
}
