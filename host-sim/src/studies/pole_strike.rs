//! Issue 11's single-wing measurement: how much lift a wing keeps while it strikes a pole
//! every stroke — one blade-element wing on a fixed body, one vertical pole of the cage in
//! its swept path, dSA against the synchronous drive at the dSA's own free frequency and
//! the scenario's duty amplitude (as Fig. 4), a rigid against a compliant wing
//! ([`crate::plant::cage`]), the pole near the root, at mid-span or near the tip.
//!
//! The wing's hinge sits at the origin (half the cage height up), its stroke axis vertical,
//! φ = 0 along +x; the pole stands at horizontal distance `d` and azimuth `β`, so the spar
//! meets it at span radius `d` and at `φ ≈ β`. The pole is put in place at `t_on` once the
//! wing is on its low side (φ below the contact angle, as Fig. 4's obstacle is placed) and
//! stays; every PWM period the stop is rebuilt from the wing's angle
//! ([`crate::plant::cage::Cage::wing_stops`]), so a tip that slipped past meets the pole
//! again on the way back. Over the scenario's analysis window (after `t_on`) it measures
//! the time-mean lift (from the RK4 lift impulse) against the same drive without the pole,
//! the stroke frequency and half amplitude, the time-mean and peak (per-period mean)
//! contact force on the wing, the fraction of periods in contact and the slips past the
//! pole per second.
//!
//! Contact and compliance keys: `cage.*` (`cage.wing` is set by the study, both values;
//! `cage.layout` is not used). Test `tests/pole_strike.rs`; table in docs/freeflight.md.

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use serde::Serialize;

use dsa_core::controller::Mode;

use crate::config::keys::Choice;
use crate::config::params::{CageWing, ObstacleMode, WingModel, KEY};
use crate::config::scenario::{Fidelity, Scenario};
use crate::error::SimError;
use crate::plant::cage::{Cage, PoleImpulses, PoleStops, WingFrame};
use crate::plant::wing::Load;
use crate::plant::Plant;
use crate::sim::run::check_finite;
use crate::sim::{RunOptions, ScenarioLoop, Summary};

/// Where a pole stands for one strike run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolePlace {
    /// Horizontal distance from the stroke axis (m).
    pub distance: f64,
    /// Azimuth from the wing's φ = 0 direction (rad).
    pub azimuth: f64,
    /// When the pole is put in place (s).
    pub t_on: f64,
}

/// One strike run's measurements.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrikeRun {
    /// Time-mean lift over the analysis window (mN).
    pub lift_mn: f64,
    /// The same with the periods in contact counted as zero lift (mN): a lower bound (the
    /// blade-element lift takes the blade as rigid at the root's φ', while a bent spar's
    /// outer blade moves slower).
    pub lift_low_mn: f64,
    /// Time-mean contact force on the wing over the window (mN).
    pub mean_force_mn: f64,
    /// Largest per-period mean contact force in the window (mN).
    pub peak_force_mn: f64,
    /// Fraction of window periods with contact.
    pub contact_fraction: f64,
    /// Slips past the pole per second over the window.
    pub slips_per_s: f64,
    /// The wing's loop summary (frequency, amplitude, power).
    pub summary: Summary,
}

/// One (pole distance, wing, drive) point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrikePoint {
    /// Pole distance from the stroke axis (mm).
    pub distance_mm: f64,
    /// Pole azimuth (°).
    pub azimuth_deg: f64,
    /// "rigid" or "compliant".
    pub wing: String,
    /// "async" (dSA) or "sync".
    pub mode: String,
    /// Time-mean lift (mN).
    pub lift_mn: f64,
    /// Lift over the same drive's free lift (%).
    pub lift_kept_pct: f64,
    /// Lower bound of the same, [`StrikeRun::lift_low_mn`] over the free lift (%).
    pub lift_kept_low_pct: f64,
    /// Stroke frequency (Hz; `None` when not oscillating).
    pub frequency_hz: Option<f64>,
    /// Half amplitude (°).
    pub amplitude_deg: f64,
    /// Time-mean contact force (mN).
    pub mean_force_mn: f64,
    /// Peak per-period contact force (mN).
    pub peak_force_mn: f64,
    /// Fraction of periods in contact.
    pub contact_fraction: f64,
    /// Slips past the pole per second.
    pub slips_per_s: f64,
}

/// The free (no pole) reference of one drive.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrikeFree {
    /// "async" or "sync".
    pub mode: String,
    /// Time-mean lift (mN).
    pub lift_mn: f64,
    /// Frequency (Hz).
    pub frequency_hz: Option<f64>,
    /// Half amplitude (°).
    pub amplitude_deg: f64,
}

/// Result of [`pole_strike`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrikeTable {
    /// Free dSA, then free sync at the dSA's frequency.
    pub free: [StrikeFree; 2],
    /// Points in the order distance × (rigid, compliant) × (async, sync).
    pub points: Vec<StrikePoint>,
}

impl StrikeTable {
    /// The point at `distance_mm`, `wing`, `mode`.
    #[must_use]
    pub fn point(&self, distance_mm: f64, wing: &str, mode: &str) -> Option<&StrikePoint> {
        self.points
            .iter()
            .find(|p| p.distance_mm == distance_mm && p.wing == wing && p.mode == mode)
    }

    /// The table as Markdown (what docs/freeflight.md shows).
    #[must_use]
    pub fn to_markdown(&self) -> String {
        let mut s = String::from(
            "| pole d (mm) | wing | drive | lift kept (%) | lower bound (%) | lift (mN) | f (Hz) | half ampl. (°) | mean force (mN) | peak force (mN) | contact | slips/s |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for p in &self.points {
            s.push_str(&format!(
                "| {} | {} | {} | {:.0} | {:.0} | {:.1} | {} | {:.1} | {:.0} | {:.0} | {:.2} | {:.1} |\n",
                p.distance_mm,
                p.wing,
                p.mode,
                p.lift_kept_pct,
                p.lift_kept_low_pct,
                p.lift_mn,
                p.frequency_hz.map_or("–".to_string(), |f| format!("{f:.1}")),
                p.amplitude_deg,
                p.mean_force_mn,
                p.peak_force_mn,
                p.contact_fraction,
                p.slips_per_s
            ));
        }
        s
    }
}

/// The wing's stroke frame on the fixed body: hinge at the origin half the cage height up,
/// vertical axis, φ = 0 along +x, the span of the scenario's (possibly cut) wing.
#[must_use]
pub fn fixed_wing_frame(s: &Scenario) -> WingFrame {
    let w = s.blade_element_wing();
    WingFrame {
        hinge: Point3::new(0.0, 0.0, 0.5 * s.cage_si().height),
        axis: Vector3::z_axis(),
        zero: Vector3::x_axis(),
        r_root: w.root_offset,
        r_tip: w.root_offset + w.remaining_length(),
    }
}

/// The one-pole cage of a strike run (the scenario's `cage.*` contact and compliance).
#[must_use]
pub fn strike_cage(s: &Scenario, place: &PolePlace) -> Cage {
    let c = s.cage_si();
    let w = fixed_wing_frame(s);
    Cage {
        poles: vec![[
            w.hinge.x + place.distance * place.azimuth.cos(),
            w.hinge.y + place.distance * place.azimuth.sin(),
        ]],
        pole_radius: 0.5 * c.pole_diameter,
        height: c.height,
        spar_radius: 0.5 * c.spar_diameter,
        law: s.contact_law(),
        wing: s.wing_yield(),
    }
}

fn check(s: &Scenario, place: Option<&PolePlace>) -> Result<(), SimError> {
    s.check_consistency()?;
    if place.is_some() {
        crate::config::rules::check_cage_stiffness(s)?;
    }
    if s.params().wing.model != WingModel::BladeElement {
        return Err(SimError::invalid(
            KEY.wing.model,
            "\"lumped\"",
            "must be \"blade_element\" for a pole strike (the lumped wing has no lift)",
        ));
    }
    if let Some(p) = place {
        if !(p.distance > 0.0 && p.distance <= 1.0) {
            return Err(SimError::invalid(
                "pole distance (mm)",
                p.distance * 1e3,
                "must be in (0, 1000]",
            ));
        }
        if !p.azimuth.is_finite() || p.azimuth.abs() > std::f64::consts::PI {
            return Err(SimError::invalid(
                "pole azimuth (°)",
                p.azimuth.to_degrees(),
                "must be in [-180, 180]",
            ));
        }
        let win_start = s.sim().duration - s.sim().analysis_window;
        if !(p.t_on >= 0.0 && p.t_on <= win_start) {
            return Err(SimError::invalid(
                "pole t_on (s)",
                p.t_on,
                format!("must be in [0, {win_start}] (before the analysis window)"),
            ));
        }
    }
    Ok(())
}

/// One wing, with the pole of `place` (or none), measured over the analysis window.
pub fn strike_run(s: &Scenario, place: Option<&PolePlace>) -> Result<StrikeRun, SimError> {
    check(s, place)?;
    match s.fidelity() {
        Fidelity::Averaged => run(s, place, s.averaged_plant()),
        Fidelity::Switching => run(s, place, s.switching_plant()),
    }
}

fn run<P: Plant>(s: &Scenario, place: Option<&PolePlace>, plant: P) -> Result<StrikeRun, SimError> {
    let opts = RunOptions::default();
    let mut l = ScenarioLoop::new(s, plant, opts.record)?;
    let n = l.n_periods;
    let period = s.period_s();
    let win = ((s.sim().analysis_window / period).round() as u64).min(n);
    let w0 = n - win;
    let frame = fixed_wing_frame(s);
    let cage = place.map(|p| strike_cage(s, p));
    let mut stops = PoleStops::empty(s.contact_law(), s.wing_yield());
    let mut placed = false;
    // The period index nearest to t_on, as the scenario's events (sim::events::schedule).
    let on = place.map_or(u64::MAX, |p| (p.t_on / period).round().max(0.0) as u64);
    let (mut lift0, mut imp0) = (0.0, PoleImpulses::default());
    let mut lift_low = 0.0;
    let (mut lift_sum, mut force_sum, mut peak, mut contact, mut slips) = (0.0, 0.0, 0.0_f64, 0, 0);
    for k in 0..n {
        if let Some(c) = &cage {
            let phi = l.mech_state().phi;
            let next = c.wing_stops(&frame, phi, &stops);
            if !placed && k >= on {
                // Placed once the wing is on the pole's low side (as Fig. 4's obstacle).
                placed = next
                    .stops()
                    .iter()
                    .all(|st| phi <= st.angle && st.side > 0.0);
            }
            if placed {
                if k >= w0 {
                    for st in next.stops() {
                        if let Some(o) = stops.stops().iter().find(|o| o.pole == st.pole) {
                            if o.side != st.side {
                                slips += 1;
                            }
                        }
                    }
                }
                stops = next;
                l.set_load(Load::Poles {
                    stops,
                    strings: None,
                });
            }
        }
        l.step(k);
        check_finite(l.mech_state(), k, period)?;
        let ledger = l.ledger().mech;
        if k >= w0 {
            let dl = ledger.lift_impulse - lift0;
            lift_sum += dl;
            let f = if placed {
                stops.reaction(&ledger.poles.since(&imp0)).impulse().norm() / period
            } else {
                0.0
            };
            force_sum += f;
            peak = peak.max(f);
            if f > 0.0 {
                contact += 1;
            } else {
                lift_low += dl;
            }
        }
        lift0 = ledger.lift_impulse;
        imp0 = ledger.poles;
    }
    let run = l.finish(s, 0.0);
    let t_win = win.max(1) as f64 * period;
    Ok(StrikeRun {
        lift_mn: lift_sum / t_win * 1e3,
        lift_low_mn: lift_low / t_win * 1e3,
        mean_force_mn: force_sum / win.max(1) as f64 * 1e3,
        peak_force_mn: peak * 1e3,
        contact_fraction: f64::from(contact) / win.max(1) as f64,
        slips_per_s: f64::from(slips) / t_win,
        summary: run.summary,
    })
}

/// The table: free references, then every distance × (rigid, compliant) × (async, sync),
/// the pole at `azimuth` (rad) from `t_on` (s), in parallel (see the module docs).
pub fn pole_strike(
    base: &Scenario,
    azimuth: f64,
    distances: &[f64],
    t_on: f64,
) -> Result<StrikeTable, SimError> {
    if distances.is_empty() || distances.len() > 50 {
        return Err(SimError::invalid(
            "pole distances",
            distances.len(),
            "must list 1 to 50 distances",
        ));
    }
    let mut free = base.clone();
    free.edit(|p| {
        p.obstacle.mode = ObstacleMode::None;
        p.sim.mode = Mode::Async;
    })?;
    let fa = strike_run(&free, None)?;
    let f0 = fa.summary.frequency_hz.ok_or_else(|| {
        SimError::Request("the free dSA wing does not oscillate: no synchronous frequency".into())
    })?;
    let mut sync = free.clone();
    sync.edit(|p| {
        p.sim.mode = Mode::Sync;
        p.sync.frequency_hz = f0;
    })?;
    let fs = strike_run(&sync, None)?;
    let mut jobs = Vec::new();
    for &d in distances {
        for wing in [CageWing::Rigid, CageWing::Compliant] {
            for (mode, sc) in [(Mode::Async, &free), (Mode::Sync, &sync)] {
                let mut s = sc.clone();
                s.edit(|p| p.cage.wing = wing)?;
                let place = PolePlace {
                    distance: d,
                    azimuth,
                    t_on,
                };
                check(&s, Some(&place))?;
                jobs.push((d, wing, mode, s, place));
            }
        }
    }
    let free_lift = |m: Mode| {
        if m == Mode::Async {
            fa.lift_mn
        } else {
            fs.lift_mn
        }
    };
    let points = jobs
        .par_iter()
        .map(|(d, wing, mode, s, place)| {
            strike_run(s, Some(place)).map(|r| StrikePoint {
                distance_mm: d * 1e3,
                azimuth_deg: azimuth.to_degrees(),
                wing: wing.word().to_string(),
                mode: mode.word().to_string(),
                lift_mn: r.lift_mn,
                lift_kept_pct: 100.0 * r.lift_mn / free_lift(*mode),
                lift_kept_low_pct: 100.0 * r.lift_low_mn / free_lift(*mode),
                frequency_hz: r.summary.frequency_hz,
                amplitude_deg: r.summary.amplitude_deg,
                mean_force_mn: r.mean_force_mn,
                peak_force_mn: r.peak_force_mn,
                contact_fraction: r.contact_fraction,
                slips_per_s: r.slips_per_s,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let fr = |m: &str, r: &StrikeRun| StrikeFree {
        mode: m.to_string(),
        lift_mn: r.lift_mn,
        frequency_hz: r.summary.frequency_hz,
        amplitude_deg: r.summary.amplitude_deg,
    };
    Ok(StrikeTable {
        free: [fr("async", &fa), fr("sync", &fs)],
        points,
    })
}
