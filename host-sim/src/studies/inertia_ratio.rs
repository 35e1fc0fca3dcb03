//! Paper Fig. 5G,H: two wings of unequal inertia, coupled by the crossed strings and not.
//!
//! For each inertia ratio `I1/I2` (`coupling.inertia_ratio`: the left wing's total shaft
//! inertia over the right's, the right keeping the scenario's) the pair runs twice, with
//! the scenario's strings and with `coupling.strings = "none"`, and each wing's steady
//! frequency and half amplitude are kept with the pair's phase difference and phase drift.
//! The paper's claims, checked in `tests/fig5gh_inertia_ratio.rs`:
//!
//! - uncoupled, each wing runs at its own emergent frequency (the heavier one lower);
//! - coupled, the wings share one frequency between the two uncoupled ones and stay
//!   phase-locked;
//! - the wing with the higher natural frequency (the lighter one) loses amplitude relative
//!   to its uncoupled amplitude, the other gains.
//!
//! The base is `scenarios/fig5gh_inertia_ratio.toml`: the Fig. 3F inertial beams (so that
//! the inertia can be set precisely, as in the paper) with `I2` = 695 g·mm² total, so that
//! the ratios 0.88–1.23 put `I1` on the Fig. 3F range 612–854 g·mm².

use rayon::prelude::*;
use serde::Serialize;

use crate::config::params::{Strings, KEY};
use crate::config::scenario::Scenario;
use crate::config::units::G_MM2;
use crate::error::SimError;
use crate::sim::RunOptions;
use crate::studies::pair::{simulate_pair, wing_scenarios, PairSummary};
use crate::studies::{StudyProgress, Tally};

/// Smallest and largest number of ratios [`inertia_ratio_sweep`] accepts.
pub const RATIOS: (usize, usize) = (1, 200);

/// One wing of one run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WingPoint {
    /// Steady frequency (Hz; NaN when not oscillating).
    pub frequency_hz: f64,
    /// Half amplitude, zero to peak (°).
    pub amplitude_deg: f64,
}

/// One run of the pair (coupled or not).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PairPoint {
    /// Left wing (wing 1, inertia `I1`).
    pub left: WingPoint,
    /// Right wing (wing 2, inertia `I2`).
    pub right: WingPoint,
    /// Phase of φ2 relative to φ1 (°; 180 is symmetric flapping φ1 = −φ2).
    pub phase_difference_deg: f64,
    /// Phase drift between the two halves of the analysis window (°; ≈ 0 when locked).
    pub phase_drift_deg: f64,
    /// Largest string stretch over the window (mm; 0 uncoupled).
    pub max_stretch_mm: f64,
}

impl PairPoint {
    fn from_summary(s: &PairSummary) -> PairPoint {
        let w = |sm: &crate::sim::Summary| WingPoint {
            frequency_hz: sm.frequency_hz.unwrap_or(f64::NAN),
            amplitude_deg: sm.amplitude_deg,
        };
        PairPoint {
            left: w(&s.left),
            right: w(&s.right),
            phase_difference_deg: s.phase_difference_deg,
            phase_drift_deg: s.phase_drift_deg,
            max_stretch_mm: s.max_stretch_mm,
        }
    }
}

/// One inertia ratio, coupled and uncoupled.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InertiaRatioPoint {
    /// `I1/I2`.
    pub inertia_ratio: f64,
    /// Left wing's total shaft inertia (g·mm²).
    pub i1_g_mm2: f64,
    /// Right wing's total shaft inertia (g·mm²).
    pub i2_g_mm2: f64,
    /// With the scenario's strings.
    pub coupled: PairPoint,
    /// With `coupling.strings = "none"`.
    pub uncoupled: PairPoint,
}

impl InertiaRatioPoint {
    /// CSV columns of [`Self::csv_fields`].
    pub const CSV_COLUMNS: [&'static str; 16] = [
        "inertia_ratio",
        "i1_g_mm2",
        "i2_g_mm2",
        "uncoupled_f1_hz",
        "uncoupled_f2_hz",
        "uncoupled_a1_deg",
        "uncoupled_a2_deg",
        "uncoupled_phase_deg",
        "uncoupled_phase_drift_deg",
        "coupled_f1_hz",
        "coupled_f2_hz",
        "coupled_a1_deg",
        "coupled_a2_deg",
        "coupled_phase_deg",
        "coupled_phase_drift_deg",
        "coupled_max_stretch_mm",
    ];

    /// One CSV row: the ratio as given (`{}`), inertias with 1 decimal, frequencies and
    /// the stretch 4, amplitudes 3, phases 2.
    #[must_use]
    pub fn csv_fields(&self) -> [String; 16] {
        let (u, c) = (&self.uncoupled, &self.coupled);
        [
            self.inertia_ratio.to_string(),
            format!("{:.1}", self.i1_g_mm2),
            format!("{:.1}", self.i2_g_mm2),
            format!("{:.4}", u.left.frequency_hz),
            format!("{:.4}", u.right.frequency_hz),
            format!("{:.3}", u.left.amplitude_deg),
            format!("{:.3}", u.right.amplitude_deg),
            format!("{:.2}", u.phase_difference_deg),
            format!("{:.2}", u.phase_drift_deg),
            format!("{:.4}", c.left.frequency_hz),
            format!("{:.4}", c.right.frequency_hz),
            format!("{:.3}", c.left.amplitude_deg),
            format!("{:.3}", c.right.amplitude_deg),
            format!("{:.2}", c.phase_difference_deg),
            format!("{:.2}", c.phase_drift_deg),
            format!("{:.4}", c.max_stretch_mm),
        ]
    }
}

/// The whole sweep as CSV (header and one row per ratio), what `dsa-sim inertia-ratio`
/// writes.
#[must_use]
pub fn to_csv(points: &[InertiaRatioPoint]) -> String {
    crate::io::csv::table(
        &InertiaRatioPoint::CSV_COLUMNS,
        points.iter().map(InertiaRatioPoint::csv_fields),
    )
}

/// Runs the pair at each ratio, with the base scenario's strings and without, in
/// parallel. The base must attach the strings (`coupling.strings = "crossed"`).
pub fn inertia_ratio_sweep(
    base: &Scenario,
    ratios: &[f64],
) -> Result<Vec<InertiaRatioPoint>, SimError> {
    inertia_ratio_sweep_with_progress(base, ratios, None)
}

/// [`inertia_ratio_sweep`] reporting its `2·ratios` pair runs (coupled and uncoupled at
/// each ratio) to `progress`; the same result.
pub fn inertia_ratio_sweep_with_progress(
    base: &Scenario,
    ratios: &[f64],
    progress: Option<StudyProgress<'_>>,
) -> Result<Vec<InertiaRatioPoint>, SimError> {
    if !(RATIOS.0..=RATIOS.1).contains(&ratios.len()) {
        return Err(SimError::invalid(
            "--ratios",
            format!("{} values", ratios.len()),
            format!("must list {} to {} inertia ratios", RATIOS.0, RATIOS.1),
        ));
    }
    if base.strings().is_none() {
        return Err(SimError::invalid(
            KEY.coupling.strings,
            format!("{:?}", base.coupling().strings.name()),
            "must be \"crossed\" (the sweep runs the uncoupled pair itself)",
        ));
    }
    let mut jobs = Vec::with_capacity(2 * ratios.len());
    for &r in ratios {
        for strings in [Strings::Crossed, Strings::None] {
            let mut s = base.clone();
            s.edit(|p| {
                p.coupling.inertia_ratio = r;
                p.coupling.strings = strings;
            })?;
            // Validates the ratio against the motor's share of the inertia.
            wing_scenarios(&s)?;
            jobs.push(s);
        }
    }
    let opts = RunOptions {
        record: false,
        progress: None,
    };
    let tally = Tally::new(progress, jobs.len());
    let sums = jobs
        .par_iter()
        .map(|s| tally.run(|| simulate_pair(s, &opts)).map(|r| r.summary))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = Vec::with_capacity(ratios.len());
    for (i, &r) in ratios.iter().enumerate() {
        let (ls, rs) = wing_scenarios(&jobs[2 * i])?;
        out.push(InertiaRatioPoint {
            inertia_ratio: r,
            i1_g_mm2: ls.mechanics().inertia / G_MM2,
            i2_g_mm2: rs.mechanics().inertia / G_MM2,
            coupled: PairPoint::from_summary(&sums[2 * i]),
            uncoupled: PairPoint::from_summary(&sums[2 * i + 1]),
        });
    }
    Ok(out)
}
