//! The whole claims table of `docs/paper-comparison.md` for one parameter set (issue 12
//! item 3): every row a simulator run can measure, each with the paper's number, a
//! tolerance and the metric the workspace tests use (`tests/*.rs`), so that two sets (the
//! lumped-wing robot and the fitted unknowns, [`Unknowns`]) can be compared row by row.
//! Every scenario of the table must have the lumped wing (`wing.model = "lumped"`, as
//! `scenarios/*.toml` of these figures name it); another is refused, naming `wing.model`.
//!
//! # Rows
//!
//! The eight fitted claims of [`crate::studies::unknowns::claims`] (nominal point, Fig. S3
//! resonance, Fig. 4C ratio at 22.5°, Fig. 6C,D cuts) and:
//!
//! - the motor-only resonance √(k/I_m), paper 24.1 Hz (Results);
//! - Eq. 3 with damping: the time-domain loop brackets the linear μ threshold within ±5 %
//!   at r3 = 60 (as `tests/threshold.rs`);
//! - Fig. 3C: the amplitude saturates in μ (A(250) − A(150), paper ≈ 0) and the saturated
//!   frequency at μ = 250 against the experiment's 19.5 Hz;
//! - Fig. 3D: the first oscillating point of the r3 sweep of `tests/sweeps.rs`, ≈ 17 Hz,
//!   the frequency monotone, the amplitude still growing from r3 = 60 to 100;
//! - Fig. 3F: the inertial beam's frequency at 612 and 854 g·mm² against the paper's
//!   resonances there, 23 and 20.5 Hz (the emergent frequency "slightly above"), the
//!   amplitude growing with inertia;
//! - Fig. 4: the force ratio at φ* = 0 (> 3), dSA stopped and sync not at −22.5°, the dSA
//!   frequency rise from free to 22.5° (paper 21.4 → 23.5 Hz, +2.1 Hz), the Fig. 4D
//!   amplitude-loss ordering at 45° and 22.5° (sync loss − dSA loss; issue 12 reads the
//!   paper's Fig. 4D as the dSA wing losing less, > 0), and the synchronous drive's later
//!   impacts against its first at φ* = 0 (paper ≈ 80 %, Fig. 4B text);
//! - Fig. 5D–F: coupled pair converges to 180°, uncoupled keeps 60°;
//! - Fig. 5G,H: uncoupled beam frequency ratio f1(0.88)/f1(1.23), paper 22.9/20.2, and the
//!   coupled frequency between the uncoupled ones, and the amplitude redistribution (the
//!   lighter wing's coupled amplitude below its uncoupled one, the heavier's not below).
//!
//! # Applying a set
//!
//! The wing scenarios take the whole set ([`Unknowns::apply`]). The inertial-beam
//! scenarios (Fig. 3F, 5G,H) replace the wing by a beam of a given *total* inertia, so
//! they take only the motor side (κ, the motor's inertia `(1 − s)·I_tot`, viscous friction,
//! inductance) and keep the beam's own drag and Coulomb friction; a beam total below the
//! set's motor inertia cannot be built, and its rows fail (NaN).
//!
//! # Misses
//!
//! A row's miss is its distance from the paper in tolerances (0 when a one-sided claim or
//! a yes/no claim is met, 1 when a yes/no claim is not; [`FAILED`] when the run failed).

use serde::Serialize;

use crate::config::params::{AveragedModel, ObstacleMode, RlCompensationMode, Strings};
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::sim::{simulate_with, summarize, RunOptions, Summary};
use crate::studies::collision::collision_sweep;
use crate::studies::inertia_beam::inertia_beam;
use crate::studies::inertia_ratio::inertia_ratio_sweep;
use crate::studies::pair::simulate_pair;
use crate::studies::stability::LinearModel;
use crate::studies::unknowns::{claims, ClaimScenarios, Unknowns};
use dsa_core::controller::Mode;

/// The miss of a row whose run failed (tolerances).
pub const FAILED: f64 = 10.0;

/// How a row is judged.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Kind {
    /// Within a tolerance of the paper's number.
    Near,
    /// At least the paper's number.
    AtLeast,
    /// A yes/no claim (1 = holds).
    Holds,
}

/// One row of the table.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// The claim (with its unit).
    pub claim: String,
    /// The paper's number (1 for a yes/no claim).
    pub paper: f64,
    /// The simulation's (NaN when the run failed).
    pub simulated: f64,
    /// Tolerance (the unit of the miss).
    pub tolerance: f64,
    /// How it is judged.
    pub kind: Kind,
    /// Distance from the paper in tolerances (0 when met for one-sided and yes/no claims).
    pub miss: f64,
}

fn row(claim: &str, paper: f64, simulated: f64, tolerance: f64, kind: Kind) -> Row {
    let miss = if !simulated.is_finite() {
        FAILED
    } else {
        match kind {
            Kind::Near => ((simulated - paper) / tolerance).abs(),
            Kind::AtLeast => ((paper - simulated) / tolerance).max(0.0),
            Kind::Holds => {
                if simulated >= 0.5 {
                    0.0
                } else {
                    1.0
                }
            }
        }
    };
    Row {
        claim: claim.to_string(),
        paper,
        simulated,
        tolerance,
        kind,
        miss,
    }
}

fn holds(b: Option<bool>) -> f64 {
    b.map_or(f64::NAN, |b| if b { 1.0 } else { 0.0 })
}

/// Every scenario the table runs.
#[derive(Clone, Debug)]
pub struct TableScenarios {
    /// The fitted claims' scenarios (nominal, resonance, Fig. 4 collision, Fig. 6 damage).
    pub claims: ClaimScenarios,
    /// `scenarios/fig3f_inertia_beam.toml`.
    pub beam: Scenario,
    /// `scenarios/fig5_coupled_wings.toml`.
    pub pair: Scenario,
    /// `scenarios/fig5gh_inertia_ratio.toml`.
    pub inertia_ratio: Scenario,
}

/// `base` with the motor side of `u` (κ, motor inertia, viscous friction, inductance); the
/// beam's wing inertia is set so that the beam's total stays `beam_total_g_mm2`. A `base`
/// whose wing is not the lumped one is refused, naming `wing.model` (the table's rows are
/// the lumped robot's: `scenarios/*.toml` pin it).
fn apply_motor_side(
    u: &Unknowns,
    base: &Scenario,
    total_g_mm2: f64,
    beam_total_g_mm2: Option<f64>,
) -> Result<Scenario, SimError> {
    crate::studies::require_lumped(
        base,
        "the claims table",
        "its motor split and beams are the lumped wing's wing.inertia_g_mm2",
    )?;
    let mut s = base.clone();
    let motor = (1.0 - u.wing_share) * total_g_mm2;
    s.edit(|p| {
        p.dsa.kappa = u.kappa;
        p.motor.inertia_g_mm2 = motor;
        p.motor.viscous_n_mm_s_per_rad = u.viscous_n_mm_s_per_rad;
        p.motor.inductance_uh = u.inductance_uh;
        if let Some(t) = beam_total_g_mm2 {
            p.wing.inertia_g_mm2 = t - motor;
        }
    })?;
    Ok(s)
}

/// The frequency (NaN when not oscillating) and amplitude of a summary.
fn fa(s: &Summary) -> (f64, f64) {
    (
        s.frequency_hz.filter(|_| s.oscillating).unwrap_or(f64::NAN),
        s.amplitude_deg,
    )
}

/// The nominal point of `u`: (frequency Hz, half amplitude °) of the nominal scenario
/// with the set applied — the same run as `dsa-sim run scenarios/nominal.toml` for the
/// lumped-wing robot's own values.
pub fn nominal(
    sc: &ClaimScenarios,
    u: &Unknowns,
    total_g_mm2: f64,
) -> Result<(f64, f64), SimError> {
    Ok(fa(&summarize(&u.apply(&sc.nominal, total_g_mm2)?)?))
}

/// The synchronous drive's later impacts against its first, obstacle at φ* = 0 (Fig. 4B):
/// the mean of the filtered-force peaks in the analysis window over the first peak after
/// the obstacle is in place. Peaks: local maxima of the force above 10 % of its maximum.
/// Returns (FIR-filtered sensor force, unfiltered period-mean force).
fn later_impact_ratio(collision: &Scenario) -> Result<(f64, f64), SimError> {
    let mut free = collision.clone();
    free.edit(|p| {
        p.obstacle.mode = ObstacleMode::None;
        p.sim.mode = Mode::Async;
    })?;
    let f0 = summarize(&free)?
        .frequency_hz
        .ok_or_else(|| SimError::Request("free dSA wing does not oscillate".into()))?;
    let mut s = collision.clone();
    s.edit(|p| {
        p.obstacle.mode = ObstacleMode::Rigid;
        p.obstacle.angle_deg = 0.0;
        p.sim.mode = Mode::Sync;
        p.sync.frequency_hz = f0;
    })?;
    let run = simulate_with(
        &s,
        &RunOptions {
            record: true,
            progress: None,
        },
    )?;
    let p = s.params();
    let ratio = |f: &[f64]| {
        ratio_of_peaks(
            &run.trace.t,
            f,
            p.obstacle.t_on_s,
            p.sim.duration_s - p.sim.analysis_window_s,
        )
    };
    Ok((ratio(&run.load.force_n), ratio(&run.load.force_raw_n)))
}

/// Mean of the peaks of `f` after `win` over the first peak after `t_on` (NaN if none).
fn ratio_of_peaks(t: &[f64], f: &[f64], t_on: f64, win: f64) -> f64 {
    let fmax = f.iter().copied().fold(0.0, f64::max);
    let peaks: Vec<(f64, f64)> = (1..f.len().saturating_sub(1))
        .filter(|&i| f[i] > 0.1 * fmax && f[i] >= f[i - 1] && f[i] > f[i + 1])
        .map(|i| (t[i], f[i]))
        .filter(|(ti, _)| *ti >= t_on)
        .collect();
    let first = peaks.first().map_or(f64::NAN, |x| x.1);
    let later: Vec<f64> = peaks.iter().filter(|x| x.0 >= win).map(|x| x.1).collect();
    if later.is_empty() {
        return f64::NAN;
    }
    later.iter().sum::<f64>() / later.len() as f64 / first
}

/// The scenario of the linear-threshold check (`tests/threshold.rs` and the Eq. 3 row):
/// `nominal` with the ideal averaged drive (torque linear in duty, as in the
/// linearisation), a 16-bit noiseless ADC so that a 0.3° stroke is resolved, and a start
/// from 0.3° where the quadratic aero drag adds under 2 % to the linear damping. 4 s runs,
/// growth measured over the last 3 s. The mapper's RL compensation is off: the ideal drive
/// has no RL rise to compensate (on, it would lengthen small on-times of a plant that
/// needs no help).
///
/// # Errors
/// If `mu` or `r3` is outside its key's range.
pub fn threshold_scenario(nominal: &Scenario, mu: f64, r3: f64) -> Result<Scenario, SimError> {
    let mut s = nominal.clone();
    s.edit(|p| {
        p.dsa.mu = mu;
        p.dsa.r3_per_s = r3;
        p.sim.averaged_model = AveragedModel::Ideal;
        p.mapper.rl_compensation = RlCompensationMode::Off;
        p.adc.bits = 16;
        p.adc.noise_mv = 0.0;
        p.sim.initial_phi_deg = 0.3;
        p.sim.duration_s = 4.0;
        p.sim.analysis_window_s = 3.0;
    })?;
    Ok(s)
}

/// Every row for the set `u` (total shaft inertia `total_g_mm2`). A failed run gives its
/// rows NaN (miss [`FAILED`]); the table itself never fails.
#[must_use]
pub fn claims_table(sc: &TableScenarios, u: &Unknowns, total_g_mm2: f64) -> Vec<Row> {
    let nan = f64::NAN;
    let mut rows: Vec<Row> = claims(&sc.claims, u, total_g_mm2)
        .into_iter()
        .map(|c| {
            let kind = if c.name.starts_with("Fig. 4C") {
                Kind::AtLeast
            } else {
                Kind::Near
            };
            row(c.name, c.paper, c.simulated, c.tolerance, kind)
        })
        .collect();
    let wing = |base: &Scenario| u.apply(base, total_g_mm2);

    // Motor-only resonance (Results: 24.1 Hz with I_m = 541 g·mm²).
    let motor_hz = wing(&sc.claims.nominal).map_or(nan, |s| {
        let i_m = s.params().motor.inertia_g_mm2 * 1e-9;
        (s.wing().stiffness / i_m).sqrt() / std::f64::consts::TAU
    });
    rows.push(row(
        "motor-only resonance √(k/I_m) (Hz)",
        24.1,
        motor_hz,
        0.5,
        Kind::Near,
    ));

    // Eq. 3 with damping, bracketed in the time domain at r3 = 60.
    let bracket = (|| -> Result<bool, SimError> {
        let base = wing(&sc.claims.nominal)?;
        let lin = LinearModel::of(&threshold_scenario(&base, 100.0, 60.0)?)?;
        let Some((mu_c, _)) = lin.mu_threshold() else {
            return Ok(false);
        };
        let below = summarize(&threshold_scenario(&base, 0.95 * mu_c, 60.0)?)?;
        let above = summarize(&threshold_scenario(&base, 1.05 * mu_c, 60.0)?)?;
        Ok(below.steady.growth_per_s < 0.0 && above.steady.growth_per_s > 0.0)
    })()
    .ok();
    rows.push(row(
        "Eq. 3 + damping: μ threshold bracketed ±5 % (r3 60)",
        1.0,
        holds(bracket),
        1.0,
        Kind::Holds,
    ));

    // Fig. 3C: μ sweep at r3 = 60.
    let at_mu = |mu: f64| {
        wing(&sc.claims.nominal)
            .and_then(|mut s| {
                s.edit(|p| p.dsa.mu = mu)?;
                summarize(&s)
            })
            .map_or((nan, nan), |m| fa(&m))
    };
    let (_, a150) = at_mu(150.0);
    let (f250, a250) = at_mu(250.0);
    rows.push(row(
        "Fig. 3C: amplitude saturates, A(μ 250) − A(μ 150) (°)",
        0.0,
        a250 - a150,
        5.0,
        Kind::Near,
    ));
    rows.push(row(
        "Fig. 3C: saturated frequency at μ 250, experiment (Hz)",
        19.5,
        f250,
        1.0,
        Kind::Near,
    ));

    // Fig. 3D: r3 sweep at μ = 125 (the points and runs of tests/sweeps.rs).
    let r3s = [10.0, 15.0, 20.0, 30.0, 45.0, 60.0, 80.0, 100.0];
    let sweep: Vec<(f64, f64, f64)> = r3s
        .iter()
        .filter_map(|&r3| {
            let m = wing(&sc.claims.nominal)
                .and_then(|mut s| {
                    s.edit(|p| {
                        p.dsa.r3_per_s = r3;
                        p.sim.duration_s = 2.5;
                        p.sim.analysis_window_s = 1.0;
                    })?;
                    summarize(&s)
                })
                .ok()?;
            Some((r3, m.frequency_hz?, m.amplitude_deg))
        })
        .collect();
    let first_f = sweep.first().map_or(nan, |x| x.1);
    let monotone = (sweep.len() >= 6).then(|| sweep.windows(2).all(|w| w[1].1 > w[0].1));
    let amp = |r3: f64| sweep.iter().find(|x| x.0 == r3).map_or(nan, |x| x.2);
    rows.push(row(
        "Fig. 3D: first oscillating point of the r3 sweep (Hz)",
        17.0,
        first_f,
        1.0,
        Kind::Near,
    ));
    rows.push(row(
        "Fig. 3D: frequency rises monotonically with r3",
        1.0,
        holds(monotone),
        1.0,
        Kind::Holds,
    ));
    rows.push(row(
        "Fig. 3D: amplitude still grows, A(r3 100) − A(r3 60) (°)",
        0.0,
        amp(100.0) - amp(60.0),
        5.0,
        Kind::AtLeast,
    ));

    // Fig. 3F: inertial beam.
    let beams = apply_motor_side(u, &sc.beam, total_g_mm2, None)
        .and_then(|s| inertia_beam(&s, &[612.0, 733.0, 854.0]))
        .ok();
    let beam_f = |i: usize| {
        beams
            .as_ref()
            .and_then(|b| b.get(i)?.frequency_hz)
            .unwrap_or(nan)
    };
    rows.push(row(
        "Fig. 3F: beam 612 g·mm² frequency, paper resonance 23 Hz, emergent slightly above (Hz)",
        23.0,
        beam_f(0),
        1.0,
        Kind::Near,
    ));
    rows.push(row(
        "Fig. 3F: beam 854 g·mm² frequency, paper resonance 20.5 Hz, emergent slightly above (Hz)",
        20.5,
        beam_f(2),
        1.0,
        Kind::Near,
    ));
    let grows = beams.as_ref().map(|b| {
        b.windows(2)
            .all(|w| w[1].amplitude_deg > w[0].amplitude_deg)
    });
    rows.push(row(
        "Fig. 3F: amplitude grows with inertia",
        1.0,
        holds(grows),
        1.0,
        Kind::Holds,
    ));

    // Fig. 4: collisions (100° blocks nothing: the free amplitudes of both drives).
    let sw = wing(&sc.claims.collision)
        .and_then(|s| collision_sweep(&s, &[100.0, 45.0, 22.5, 0.0, -22.5]))
        .ok();
    let pt = |a: f64, m: &str| {
        sw.as_ref()
            .and_then(|w| w.points.iter().find(|p| p.angle_deg == a && p.mode == m))
    };
    let ratio0 = match (pt(0.0, "sync"), pt(0.0, "async")) {
        (Some(s), Some(d)) => s.mean_force_n / d.mean_force_n,
        _ => nan,
    };
    rows.push(row(
        "Fig. 4C: sync/dSA mean force at 0°",
        3.0,
        ratio0,
        0.5,
        Kind::AtLeast,
    ));
    rows.push(row(
        "Fig. 4B: past neutral (−22.5°) dSA stops, sync keeps pushing",
        1.0,
        holds(match (pt(-22.5, "async"), pt(-22.5, "sync")) {
            (Some(d), Some(s)) => Some(d.stopped && !s.stopped),
            _ => None,
        }),
        1.0,
        Kind::Holds,
    ));
    let rise = match (pt(22.5, "async").and_then(|p| p.frequency_hz), sw.as_ref()) {
        (Some(f), Some(w)) => f - w.free_frequency_hz,
        _ => nan,
    };
    rows.push(row(
        "Fig. 4E: dSA frequency rise, free → 22.5° (Hz)",
        2.1,
        rise,
        0.5,
        Kind::Near,
    ));
    for a in [45.0, 22.5] {
        let loss = |m: &str| match (pt(a, m), pt(100.0, m)) {
            (Some(p), Some(f)) => 100.0 * (1.0 - p.amplitude_deg / f.amplitude_deg),
            _ => nan,
        };
        rows.push(row(
            &format!("Fig. 4D: sync amplitude loss − dSA loss at {a}° (points)"),
            0.0,
            loss("sync") - loss("async"),
            10.0,
            Kind::AtLeast,
        ));
    }
    let (later, later_raw) = wing(&sc.claims.collision)
        .and_then(|s| later_impact_ratio(&s))
        .unwrap_or((nan, nan));
    rows.push(row(
        "Fig. 4B: sync later impacts / first impact at 0° (sensor, FIR)",
        0.8,
        later,
        0.1,
        Kind::Near,
    ));
    rows.push(row(
        "Fig. 4B: the same on the unfiltered period-mean force",
        0.8,
        later_raw,
        0.1,
        Kind::Near,
    ));

    // Fig. 5D–F: coupled and uncoupled pair.
    let phase = |strings: Strings| {
        wing(&sc.pair)
            .and_then(|mut s| {
                s.edit(|p| p.coupling.strings = strings)?;
                simulate_pair(
                    &s,
                    &RunOptions {
                        record: false,
                        progress: None,
                    },
                )
            })
            .map_or(nan, |r| r.summary.phase_difference_deg.abs())
    };
    rows.push(row(
        "Fig. 5D: coupled wings converge to anti-phase, phase difference magnitude (°)",
        180.0,
        phase(Strings::Crossed),
        10.0,
        Kind::Near,
    ));
    rows.push(row(
        "Fig. 5F: uncoupled wings keep the 60° offset (°)",
        60.0,
        phase(Strings::None),
        10.0,
        Kind::Near,
    ));

    // Fig. 5G,H: the right beam keeps the scenario's I2 total.
    let i2 = sc.inertia_ratio.params().wing.inertia_g_mm2
        + sc.inertia_ratio.params().motor.inertia_g_mm2;
    let ir = apply_motor_side(u, &sc.inertia_ratio, total_g_mm2, Some(i2))
        .and_then(|s| inertia_ratio_sweep(&s, &[0.88, 1.23]))
        .ok();
    let fr = ir.as_ref().map_or(nan, |p| {
        p[0].uncoupled.left.frequency_hz / p[1].uncoupled.left.frequency_hz
    });
    rows.push(row(
        "Fig. 5G: uncoupled f1(0.88)/f1(1.23) (22.9/20.2 Hz)",
        22.9 / 20.2,
        fr,
        0.05,
        Kind::Near,
    ));
    let between = ir.as_ref().map(|p| {
        p.iter().all(|x| {
            let (a, b) = (
                x.uncoupled.left.frequency_hz,
                x.uncoupled.right.frequency_hz,
            );
            let f = x.coupled.left.frequency_hz;
            f > a.min(b) && f < a.max(b)
        })
    });
    rows.push(row(
        "Fig. 5G: coupled frequency between the uncoupled ones",
        1.0,
        holds(between),
        1.0,
        Kind::Holds,
    ));
    let redistributed = ir.as_ref().map(|p| {
        p.iter().all(|x| {
            let (u, c) = (&x.uncoupled, &x.coupled);
            let (light_u, light_c, heavy_u, heavy_c) = if x.inertia_ratio < 1.0 {
                (&u.left, &c.left, &u.right, &c.right)
            } else {
                (&u.right, &c.right, &u.left, &c.left)
            };
            light_c.amplitude_deg < light_u.amplitude_deg
                && heavy_c.amplitude_deg >= heavy_u.amplitude_deg
        })
    });
    rows.push(row(
        "Fig. 5H: lighter wing loses amplitude when coupled, heavier does not",
        1.0,
        holds(redistributed),
        1.0,
        Kind::Holds,
    ));
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    // Misses: two-sided in tolerances, one-sided 0 when met, yes/no 0/1, failed 10.
    #[test]
    fn row_misses() {
        assert_eq!(row("x", 22.0, 23.0, 0.5, Kind::Near).miss, 2.0);
        assert_eq!(row("x", 3.0, 4.0, 0.5, Kind::AtLeast).miss, 0.0);
        assert_eq!(row("x", 3.0, 2.0, 0.5, Kind::AtLeast).miss, 2.0);
        assert_eq!(row("x", 1.0, 0.0, 1.0, Kind::Holds).miss, 1.0);
        assert_eq!(row("x", 1.0, f64::NAN, 1.0, Kind::Holds).miss, FAILED);
    }
}
