//! Paper Fig. 6C,D: wing damage, dSA against a synchronous drive that is not retuned.
//!
//! The cut is the scenario key `wing.cut_fraction` = c (the fraction of the span removed,
//! uniform chord): the wing's own inertia scales by `(1−c)³` (the motor and gearbox's
//! `motor.inertia_g_mm2` is untouched) and the quadratic drag Γ by `(1−c)⁴`
//! ([`crate::config::scenario::Scenario::mechanics`]).
//!
//! [`wing_damage`] follows the paper's protocol: "(r3) and (μ) were held constant for
//! asynchronous actuation, while the flapping frequency and amplitude were kept unchanged
//! for synchronous actuation". So:
//!
//! 1. the intact wing runs in dSA: frequency `f0`, half amplitude `A0`;
//! 2. the synchronous drive is fixed at `f0` and its duty amplitude `a_sync` is calibrated
//!    on the intact wing by bisection until its stroke equals `A0` (the drive's duty is
//!    clipped at `mapper.duty_max`, so `a_sync` above that flattens the sine);
//! 3. every cut runs both drives unchanged; the frequency rise is `f_dSA/f0 − 1` (the
//!    synchronous wing stays at `f0`) and the amplitude change `A_dSA/A_sync − 1`.
//!
//! Scenarios `scenarios/fig6_damage_{intact,quarter,half}.toml`; test
//! `tests/fig6_wing_damage.rs`; figure `dsa_wing.figures.fig6cd`.

use rayon::prelude::*;
use serde::Serialize;

use dsa_core::controller::Mode;

use crate::config::params::{ObstacleMode, SwitchMode};
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::sim::{summarize, Summary};
use crate::studies::{StudyProgress, Tally};

/// Bisection steps of the synchronous-amplitude calibration (0.7/2⁹ ≈ 0.0014 in duty).
pub const CALIBRATION_STEPS: usize = 9;

/// Within this many degrees of `wing.stop_deg` a stroke counts as reaching the stop.
pub const AT_STOP_WITHIN_DEG: f64 = 3.0;

/// One drive on one cut.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DrivePoint {
    /// Steady frequency (Hz; NaN when not oscillating).
    pub frequency_hz: f64,
    /// Half amplitude, zero to peak (°).
    pub amplitude_deg: f64,
    /// Whether the stroke reaches the stroke stop (the amplitude is then the stop's).
    pub at_stop: bool,
}

impl DrivePoint {
    fn from_summary(s: &Summary, stop_deg: f64) -> DrivePoint {
        DrivePoint {
            frequency_hz: s.frequency_hz.unwrap_or(f64::NAN),
            amplitude_deg: s.amplitude_deg,
            at_stop: s.amplitude_deg > stop_deg - AT_STOP_WITHIN_DEG,
        }
    }
}

/// One cut, both drives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DamagePoint {
    /// `wing.cut_fraction`.
    pub cut_fraction: f64,
    /// Total shaft inertia (g·mm²).
    pub inertia_g_mm2: f64,
    /// Undamped resonance `√(k/I)/2π` (Hz).
    pub resonance_hz: f64,
    /// dSA at the scenario's μ, r3.
    pub dsa: DrivePoint,
    /// Synchronous drive at the intact dSA frequency and the calibrated duty amplitude.
    pub sync: DrivePoint,
    /// `f_dSA / f_sync − 1` (%).
    pub frequency_rise_pct: f64,
    /// `A_dSA / A_sync − 1` (%).
    pub amplitude_change_pct: f64,
}

impl DamagePoint {
    /// CSV columns of [`Self::csv_fields`], the header of [`DamageStudy::to_csv`].
    pub const CSV_COLUMNS: [&'static str; 11] = [
        "cut_fraction",
        "inertia_g_mm2",
        "resonance_hz",
        "dsa_frequency_hz",
        "dsa_amplitude_deg",
        "dsa_at_stop",
        "sync_frequency_hz",
        "sync_amplitude_deg",
        "sync_at_stop",
        "frequency_rise_pct",
        "amplitude_change_pct",
    ];

    /// One CSV row: the cut as given (`{}`), inertia with 1 decimal, resonance and
    /// amplitudes 3, frequencies 4, percentages 2, `*_at_stop` as `true`/`false`.
    #[must_use]
    pub fn csv_fields(&self) -> [String; 11] {
        [
            self.cut_fraction.to_string(),
            format!("{:.1}", self.inertia_g_mm2),
            format!("{:.3}", self.resonance_hz),
            format!("{:.4}", self.dsa.frequency_hz),
            format!("{:.3}", self.dsa.amplitude_deg),
            self.dsa.at_stop.to_string(),
            format!("{:.4}", self.sync.frequency_hz),
            format!("{:.3}", self.sync.amplitude_deg),
            self.sync.at_stop.to_string(),
            format!("{:.2}", self.frequency_rise_pct),
            format!("{:.2}", self.amplitude_change_pct),
        ]
    }
}

/// The whole study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DamageStudy {
    /// Intact dSA frequency `f0` (Hz): the synchronous drive's frequency.
    pub intact_frequency_hz: f64,
    /// Intact dSA half amplitude `A0` (°): the synchronous drive's target stroke.
    pub intact_amplitude_deg: f64,
    /// Calibrated synchronous duty amplitude.
    pub sync_amplitude: f64,
    /// Intact stroke under that synchronous drive (°).
    pub sync_intact_amplitude_deg: f64,
    /// One point per cut.
    pub points: Vec<DamagePoint>,
}

impl DamageStudy {
    /// Header and one row per cut ([`DamagePoint::csv_fields`]), what `dsa-sim damage`
    /// writes.
    #[must_use]
    pub fn to_csv(&self) -> String {
        crate::io::csv::table(
            &DamagePoint::CSV_COLUMNS,
            self.points.iter().map(DamagePoint::csv_fields),
        )
    }
}

fn with_cut(base: &Scenario, c: f64) -> Result<Scenario, SimError> {
    let mut s = base.clone();
    s.edit(|p| p.wing.cut_fraction = c)?;
    Ok(s)
}

fn sync_of(base: &Scenario, f0: f64, a: f64) -> Result<Scenario, SimError> {
    let mut s = base.clone();
    s.edit(|p| {
        p.sim.mode = Mode::Sync;
        p.sim.switch_mode = SwitchMode::None;
        p.sync.frequency_hz = f0;
        p.sync.amplitude = a;
    })?;
    Ok(s)
}

/// Runs the protocol of the module doc on `intact` (its own `wing.cut_fraction` is
/// replaced by 0 for the calibration and by each of `cuts`).
pub fn wing_damage(intact: &Scenario, cuts: &[f64]) -> Result<DamageStudy, SimError> {
    wing_damage_with_progress(intact, cuts, None)
}

/// [`wing_damage`] reporting its runs to `progress`: the calibration's
/// `3 + CALIBRATION_STEPS` (intact dSA, full-duty drive, the bisection, the calibrated
/// drive) one after the other, then both drives at each cut in parallel; the same result.
pub fn wing_damage_with_progress(
    intact: &Scenario,
    cuts: &[f64],
    progress: Option<StudyProgress<'_>>,
) -> Result<DamageStudy, SimError> {
    if cuts.is_empty() || cuts.len() > 100 {
        return Err(SimError::invalid(
            "--cuts",
            format!("{} values", cuts.len()),
            "must list 1 to 100 cut fractions in [0, 0.95]",
        ));
    }
    let mut base = intact.clone();
    base.edit(|p| {
        p.sim.mode = Mode::Async;
        p.sim.switch_mode = SwitchMode::None;
        p.obstacle.mode = ObstacleMode::None;
    })?;
    let zero = with_cut(&base, 0.0)?;
    zero.check_consistency()?;
    let tally = Tally::new(progress, 3 + CALIBRATION_STEPS + 2 * cuts.len());
    let s0 = tally.run(|| summarize(&zero))?;
    let f0 = s0.frequency_hz.ok_or_else(|| {
        SimError::Request("the intact dSA wing does not oscillate: no synchronous frequency".into())
    })?;
    let a0 = s0.amplitude_deg;
    // The stroke grows monotonically with the duty amplitude: bisect on [0, 1].
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let top = tally
        .run(|| summarize(&sync_of(&zero, f0, hi)?))?
        .amplitude_deg;
    if top < a0 {
        return Err(SimError::Request(format!(
            "the synchronous drive at {f0:.2} Hz reaches only {top:.1}° at full duty amplitude, \
             below the intact dSA stroke {a0:.1}°"
        )));
    }
    for _ in 0..CALIBRATION_STEPS {
        let mid = 0.5 * (lo + hi);
        if tally
            .run(|| summarize(&sync_of(&zero, f0, mid)?))?
            .amplitude_deg
            < a0
        {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let a_sync = 0.5 * (lo + hi);
    let sync_intact = tally
        .run(|| summarize(&sync_of(&zero, f0, a_sync)?))?
        .amplitude_deg;

    let mut jobs = Vec::with_capacity(2 * cuts.len());
    for &c in cuts {
        let d = with_cut(&base, c)?;
        let s = sync_of(&d, f0, a_sync)?;
        jobs.push(d);
        jobs.push(s);
    }
    let sums = jobs
        .par_iter()
        .map(|s| tally.run(|| summarize(s)))
        .collect::<Result<Vec<_>, _>>()?;
    let stop = base.params().wing.stop_deg;
    let points = cuts
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            let m = jobs[2 * i].mechanics();
            let dsa = DrivePoint::from_summary(&sums[2 * i], stop);
            let sync = DrivePoint::from_summary(&sums[2 * i + 1], stop);
            DamagePoint {
                cut_fraction: c,
                inertia_g_mm2: m.inertia / crate::config::units::G_MM2,
                resonance_hz: (m.stiffness / m.inertia).sqrt() / std::f64::consts::TAU,
                dsa,
                sync,
                frequency_rise_pct: 100.0 * (dsa.frequency_hz / sync.frequency_hz - 1.0),
                amplitude_change_pct: 100.0 * (dsa.amplitude_deg / sync.amplitude_deg - 1.0),
            }
        })
        .collect();
    Ok(DamageStudy {
        intact_frequency_hz: f0,
        intact_amplitude_deg: a0,
        sync_amplitude: a_sync,
        sync_intact_amplitude_deg: sync_intact,
        points,
    })
}
