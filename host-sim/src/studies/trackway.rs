//! Paper Fig. 6A,B,E: the robot on the vertical trackway, lifted by its two wings.
//!
//! Two complete wing loops (each its own motor, bridge, ADC and dsa-core `Controller`, as
//! in [`crate::studies::pair`], with the crossed strings between the shafts) advance one
//! PWM period at a time; after each period the wings' period-mean lift (the lift impulse
//! of the RK4 step, [`crate::plant::wing::MechEnergy::lift_impulse`], over the period)
//! drives the body of [`crate::plant::trackway`] one step. The lift needs
//! `wing.model = "blade_element"` (the lumped wing has none).
//!
//! The wings start symmetric (the right wing at `−φ₀`, its synchronous drive half a
//! period behind the left's), the flapping the strings hold (Fig. 5). The scenario's
//! obstacle (`obstacle.*`) is in the **left** wing's path only (Fig. 6F,G); the right wing
//! runs free. With `trackway.mount = "load_cell"` the body stays on the floor and the run
//! measures the lift (Fig. S1).
//!
//! Outputs: height over time, the climb time to the top stop (first time within
//! [`TOP_WITHIN_MM`] of it), the steady height (mean over the analysis window), the lift.

use std::time::Instant;

use serde::Serialize;

use crate::config::params::{ObstacleMode, TrackwayMount, WingModel, KEY};
use crate::config::scenario::{Fidelity, Scenario};
use crate::error::SimError;
use crate::plant::coupling::Side;
use crate::plant::trackway::{BodyState, G};
use crate::plant::wing::Load;
use crate::plant::Plant;
use crate::sim::run::check_finite;
use crate::sim::{Run, RunOptions, ScenarioLoop, Summary};

/// Within this many mm of the top stop the robot counts as at the top.
pub const TOP_WITHIN_MM: f64 = 1.0;

/// Above this height (mm) the robot has lifted off.
pub const LIFTOFF_MM: f64 = 1.0;

/// What a trackway run produced (mm, mN, s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackwaySummary {
    /// `trackway.mount`.
    pub mount: TrackwayMount,
    /// Highest point reached (mm).
    pub max_height_mm: f64,
    /// Mean height over the analysis window (mm).
    pub steady_height_mm: f64,
    /// First time within [`TOP_WITHIN_MM`] of the top stop, from the start of the run
    /// (the wings start from rest with the scenario's initial stretch; s; `null` if never).
    pub climb_time_s: Option<f64>,
    /// First time the body is more than [`LIFTOFF_MM`] above the floor (s; `null` if never).
    pub liftoff_time_s: Option<f64>,
    /// Both wings' lift, mean over the analysis window (mN).
    pub lift_mn: f64,
    /// Left wing's lift over the window (mN).
    pub left_lift_mn: f64,
    /// Right wing's lift over the window (mN).
    pub right_lift_mn: f64,
    /// Robot weight `m g` (mN).
    pub weight_mn: f64,
    /// Lowest height while the obstacle is in place, after it was put there (mm; `null`
    /// without an obstacle).
    pub obstacle_min_height_mm: Option<f64>,
    /// Time from the obstacle's removal until the robot is back at the top (s; `null`
    /// without an obstacle or if it never gets back).
    pub recovery_time_s: Option<f64>,
    /// Phase of φ2 relative to φ1 over the analysis window (°; 180: symmetric flapping).
    pub phase_difference_deg: f64,
    /// Left wing (wing 1, the one the obstacle blocks).
    pub left: Summary,
    /// Right wing.
    pub right: Summary,
}

/// A finished trackway run.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackwayRun {
    /// The base scenario.
    pub scenario: Scenario,
    /// Left wing.
    pub left: Run,
    /// Right wing.
    pub right: Run,
    /// Period end times (s; empty unless recorded).
    pub t_s: Vec<f64>,
    /// Body height at each period end (m; empty unless recorded).
    pub height_m: Vec<f64>,
    /// Each wing's period-mean lift `[left, right]` (N; empty unless recorded).
    pub lift_n: Vec<[f64; 2]>,
    /// Each wing's passive pitch at the period end `[left, right]` (rad; empty unless
    /// recorded).
    pub pitch_rad: Vec<[f64; 2]>,
    /// Summary.
    pub summary: TrackwaySummary,
}

/// The two wings' scenarios `(left, right)` of a trackway scenario.
pub fn wing_scenarios(s: &Scenario) -> Result<(Scenario, Scenario), SimError> {
    s.check_consistency()?;
    let p = s.params();
    if p.wing.model != WingModel::BladeElement {
        return Err(SimError::invalid(
            KEY.wing.model,
            "\"lumped\"",
            "must be \"blade_element\" on the trackway (the lumped wing has no lift)",
        ));
    }
    // The trackway loop places the left wing's obstacle itself (with the strings).
    let mut left = s.clone();
    left.edit(|q| q.obstacle.mode = ObstacleMode::None)?;
    let mut right = s.clone();
    right.edit(|q| {
        q.obstacle.mode = ObstacleMode::None;
        q.sim.seed = p.sim.seed.saturating_add(1);
        q.sim.initial_phi_deg = -p.sim.initial_phi_deg;
        q.sim.initial_phi_dot_deg_per_s = -p.sim.initial_phi_dot_deg_per_s;
        q.sync.phase_deg = p.sync.phase_deg + 180.0;
    })?;
    Ok((left, right))
}

/// Runs a trackway scenario.
pub fn simulate_trackway(s: &Scenario, opts: &RunOptions<'_>) -> Result<TrackwayRun, SimError> {
    let (ls, rs) = wing_scenarios(s)?;
    match s.fidelity() {
        Fidelity::Averaged => run(s, &ls, &rs, ls.averaged_plant(), rs.averaged_plant(), opts),
        Fidelity::Switching => run(
            s,
            &ls,
            &rs,
            ls.switching_plant(),
            rs.switching_plant(),
            opts,
        ),
    }
}

fn run<P: Plant>(
    s: &Scenario,
    ls: &Scenario,
    rs: &Scenario,
    lp: P,
    rp: P,
    opts: &RunOptions<'_>,
) -> Result<TrackwayRun, SimError> {
    let strings = s.strings();
    let body = s.trackway_body();
    let fixed = s.trackway().mount == TrackwayMount::LoadCell;
    let (lm, rm) = (ls.mechanics(), rs.mechanics());
    let mut l = ScenarioLoop::new(ls, lp, opts.record)?;
    let mut r = ScenarioLoop::new(rs, rp, opts.record)?;
    let n = l.n_periods;
    let period = s.period_s();
    let win = ((s.sim().analysis_window / period).round() as u64).min(n);
    let w0 = n - win;
    let top = body.top;
    let obstacle = s.obstacle_event();
    let mut st = BodyState::default();
    let (mut imp_l, mut imp_r) = (0.0, 0.0);
    let (mut t_s, mut height, mut lift, mut pitch) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut max_z, mut z_sum, mut lift_sum) = (0.0_f64, 0.0, [0.0; 2]);
    let mut climb = None;
    let mut liftoff = None;
    let mut obstacle_min: Option<f64> = None;
    let mut recovery = None;
    let started = Instant::now();
    let progress_every = (n / 100).max(1);
    let mut placed = false;
    let (mut tw, mut p1, mut p2) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..n {
        let t0 = k as f64 * period;
        let (a, b) = (l.mech_state(), r.mech_state());
        if let Some((o, on, off)) = obstacle {
            // Put in place once the wing is on its free side (as a hand would), removed at off.
            placed = if t0 >= off {
                false
            } else {
                placed || (t0 >= on && a.phi <= o.angle)
            };
        }
        let left_load = match (strings, placed, obstacle) {
            (Some(c), true, Some((o, ..))) => Load::ObstacleAndStrings {
                obstacle: o,
                strings: c,
                side: Side::Left,
                other_phi: b.phi + 0.5 * period * b.omega,
                other_omega: b.omega,
            },
            (Some(c), _, _) => Load::Strings {
                strings: c,
                side: Side::Left,
                other_phi: b.phi + 0.5 * period * b.omega,
                other_omega: b.omega,
            },
            (None, true, Some((o, ..))) => Load::Obstacle(o),
            _ => Load::Free,
        };
        l.set_load(left_load);
        if let Some(c) = strings {
            r.set_load(Load::Strings {
                strings: c,
                side: Side::Right,
                other_phi: a.phi + 0.5 * period * a.omega,
                other_omega: a.omega,
            });
        }
        l.step(k);
        r.step(k);
        check_finite(l.mech_state(), k, period)?;
        check_finite(r.mech_state(), k, period)?;
        let (il, ir) = (l.ledger().mech.lift_impulse, r.ledger().mech.lift_impulse);
        let (fl, fr) = ((il - imp_l) / period, (ir - imp_r) / period);
        (imp_l, imp_r) = (il, ir);
        if !fixed {
            body.step(&mut st, fl + fr, period);
        }
        let t = (k + 1) as f64 * period;
        max_z = max_z.max(st.z);
        if liftoff.is_none() && st.z > LIFTOFF_MM * 1e-3 {
            liftoff = Some(t);
        }
        if climb.is_none() && st.z >= top - TOP_WITHIN_MM * 1e-3 {
            climb = Some(t);
        }
        if let Some((_, on, off)) = obstacle {
            if t > on && t <= off {
                obstacle_min = Some(obstacle_min.map_or(st.z, |m: f64| m.min(st.z)));
            } else if t > off && recovery.is_none() && st.z >= top - TOP_WITHIN_MM * 1e-3 {
                recovery = Some(t - off);
            }
        }
        if k >= w0 {
            tw.push(t);
            p1.push(l.mech_state().phi);
            p2.push(r.mech_state().phi);
            z_sum += st.z;
            lift_sum[0] += fl;
            lift_sum[1] += fr;
        }
        if opts.record {
            t_s.push(t);
            height.push(st.z);
            lift.push([fl, fr]);
            pitch.push([
                lm.pitch_of(l.mech_state(), l.pitch_state()),
                rm.pitch_of(r.mech_state(), r.pitch_state()),
            ]);
        }
        if let Some(p) = opts.progress {
            if k % progress_every == 0 {
                p(k as f64 / n as f64);
            }
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let left = l.finish(ls, wall);
    let right = r.finish(rs, wall);
    let nw = win.max(1) as f64;
    let phase = left
        .summary
        .frequency_hz
        .or(right.summary.frequency_hz)
        .map_or(f64::NAN, |f| {
            crate::studies::pair::phase_of(&tw, &p1, &p2, f)
        });
    let summary = TrackwaySummary {
        mount: s.trackway().mount,
        max_height_mm: max_z * 1e3,
        steady_height_mm: z_sum / nw * 1e3,
        climb_time_s: climb,
        liftoff_time_s: liftoff,
        lift_mn: (lift_sum[0] + lift_sum[1]) / nw * 1e3,
        left_lift_mn: lift_sum[0] / nw * 1e3,
        right_lift_mn: lift_sum[1] / nw * 1e3,
        weight_mn: body.mass * G * 1e3,
        obstacle_min_height_mm: obstacle_min.map(|z| z * 1e3),
        recovery_time_s: recovery,
        phase_difference_deg: phase,
        left: left.summary.clone(),
        right: right.summary.clone(),
    };
    Ok(TrackwayRun {
        scenario: s.clone(),
        left,
        right,
        t_s,
        height_m: height,
        lift_n: lift,
        pitch_rad: pitch,
        summary,
    })
}
