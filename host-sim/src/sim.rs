//! The closed loop: plant ⇄ ADC ⇄ `dsa_core::controller::Controller`, exactly as the
//! firmware drives the core (docs/core-api.md).
//!
//! Per PWM period `k` (`[kT, (k+1)T)`):
//! 1. the bridge applies the command decided at the end of period `k−1` (initially
//!    `Coast`);
//! 2. the ADC samples both terminals — at the instants of the previous tick's
//!    `next_plan` (synchronised estimator) or at every free-running clock instant that
//!    falls in the period (paper's estimator, each fed to `on_adc_sample` in order);
//! 3. at the period end `tick` gets the synchronised samples (volts after the divider
//!    is undone) and the supply voltage, and returns the next command and plan.
//!
//! The controller never sees the true velocity: only terminal voltages through the ADC
//! model. The true state is logged next to the estimate for comparison.

use std::time::Instant;

use dsa_core::controller::{Controller, Mode, TickInput};
use dsa_core::estimator::{EstimatorConfig, TerminalSample};
use dsa_core::mapper::{BridgeCommand, Direction};
use serde::Serialize;

use crate::adc::{Adc, FreeRunningClock};
use crate::analysis::{steady_state, SteadyState};
use crate::error::SimError;
use crate::plant::{AveragedPlant, DriveCommand, Ledger, Plant, SwitchingPlant, TerminalReading};
use crate::scenario::{Fidelity, Scenario, Value};
use crate::units::US;

/// Per-PWM-period time series. Row `k` describes period `k`: `t` is its end (the tick
/// instant), the state is the true state there, `duty`/`bridge_mode` are what the bridge
/// did during the period, and `tau_d`, `omega_est`, `valid`, `fault` are what the tick at
/// its end computed from its samples.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Trace {
    /// Period end (s from run start).
    pub t: Vec<f64>,
    /// True stroke angle (rad).
    pub phi: Vec<f64>,
    /// True stroke velocity (rad/s).
    pub phi_dot: Vec<f64>,
    /// dSA activation τ_D from the tick.
    pub tau_d: Vec<f64>,
    /// Actuation command `u = μ τ_D`.
    pub u: Vec<f64>,
    /// Signed duty applied during the period.
    pub duty: Vec<f64>,
    /// Period-average winding current (A).
    pub current: Vec<f64>,
    /// Winding current at the period end (A).
    pub current_end: Vec<f64>,
    /// Last OUT1 reading of the period as the controller saw it (V; NaN if none).
    pub v_terminal1: Vec<f64>,
    /// Last OUT2 reading of the period (V; NaN if none).
    pub v_terminal2: Vec<f64>,
    /// Speed estimate from the tick (rad/s).
    pub omega_est: Vec<f64>,
    /// Whether that estimate was fresh.
    pub valid: Vec<bool>,
    /// Bridge command of the period: 0 coast, 1 forward, 2 reverse, 3 brake.
    pub bridge_mode: Vec<u8>,
    /// Fault bits of the tick (dsa-core `Fault::bit`), 0 when none.
    pub fault: Vec<u16>,
}

/// Every ADC sample the controller received.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SampleTrace {
    /// Sample instant (s from run start).
    pub t: Vec<f64>,
    /// OUT1 as read (V).
    pub v1: Vec<f64>,
    /// OUT2 as read (V).
    pub v2: Vec<f64>,
    /// True stroke velocity at the instant (rad/s).
    pub omega_true: Vec<f64>,
}

/// Mean powers over the steady window (W), from the energy ledger over whole cycles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PowerSummary {
    /// Drawn from the supply (electrical input).
    pub electrical_w: f64,
    /// Copper loss `R i²`.
    pub copper_w: f64,
    /// Body-diode loss.
    pub diode_w: f64,
    /// Delivered to the shaft `K_t i ω` (mechanical output of the motor).
    pub mechanical_w: f64,
    /// Aerodynamic dissipation `Γ|ω|³`.
    pub aero_w: f64,
    /// Gearbox viscous + Coulomb loss.
    pub friction_w: f64,
    /// Stroke-stop damping loss.
    pub stop_w: f64,
    /// Rate of change of stored (kinetic, spring, magnetic) energy.
    pub stored_w: f64,
    /// `(electrical − losses − dissipation − stored) / electrical`.
    pub balance_residual: f64,
    /// Window length used (s).
    pub window_s: f64,
}

/// Back-EMF estimate quality over the steady window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct EstimateSummary {
    /// RMS of (estimate − true speed at the tick, when the estimate is used) (rad/s).
    pub rms_error_rad_s: f64,
    /// RMS of (estimate − mean true speed at the period's sample instants) (rad/s): the
    /// measurement error without the sampling lag.
    pub rms_error_at_samples_rad_s: f64,
    /// RMS true speed over the window, for scale (rad/s).
    pub rms_speed_rad_s: f64,
    /// Fraction of periods with a fresh estimate.
    pub valid_fraction: f64,
}

/// What a run produced, in the units of the key names. Serialises to the `--json` output.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub name: String,
    /// Plant fidelity.
    pub fidelity: Fidelity,
    /// Controller mode ("async", "sync", "off").
    pub mode: String,
    /// Estimator method.
    pub estimator: String,
    /// Steady oscillation frequency (Hz), `null` when not oscillating.
    pub frequency_hz: Option<f64>,
    /// Half amplitude, zero to peak (°).
    pub amplitude_deg: f64,
    /// Steady oscillation reached.
    pub converged: bool,
    /// Oscillating at all in the window.
    pub oscillating: bool,
    /// Details of the steady-state analysis.
    pub steady: SteadyState,
    /// Powers.
    pub power: PowerSummary,
    /// Estimator quality.
    pub estimate: EstimateSummary,
    /// Fraction of periods at the duty limit.
    pub duty_saturated_fraction: f64,
    /// Ticks that reported a fault.
    pub fault_ticks: u64,
    /// PWM periods simulated.
    pub periods: u64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// All scenario values used.
    pub params: std::collections::BTreeMap<&'static str, Value>,
}

/// A finished run.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// The scenario it ran.
    pub scenario: Scenario,
    /// PWM period (s).
    pub period_s: f64,
    /// Per-period series (empty unless recorded).
    pub trace: Trace,
    /// Per-sample series (empty unless recorded).
    pub samples: SampleTrace,
    /// Summary.
    pub summary: Summary,
    /// Wall-clock time of the simulation loop (s); not part of the summary.
    pub wall_time_s: f64,
}

/// What to keep from a run.
#[derive(Clone, Copy)]
pub struct RunOptions<'a> {
    /// Keep the per-period and per-sample traces.
    pub record: bool,
    /// Called now and then with the fraction done.
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        RunOptions {
            record: true,
            progress: None,
        }
    }
}

impl std::fmt::Debug for RunOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("record", &self.record)
            .finish_non_exhaustive()
    }
}

fn to_drive(c: BridgeCommand) -> DriveCommand {
    match c {
        BridgeCommand::Drive {
            direction: Direction::Forward,
            duty,
        } => DriveCommand::Drive {
            duty: f64::from(duty),
        },
        BridgeCommand::Drive {
            direction: Direction::Reverse,
            duty,
        } => DriveCommand::Drive {
            duty: -f64::from(duty),
        },
        BridgeCommand::Coast => DriveCommand::Coast,
        BridgeCommand::Brake => DriveCommand::Brake,
    }
}

/// Runs a scenario and records everything.
pub fn simulate(s: &Scenario) -> Result<Run, SimError> {
    simulate_with(s, &RunOptions::default())
}

/// Runs a scenario with options.
pub fn simulate_with(s: &Scenario, opts: &RunOptions<'_>) -> Result<Run, SimError> {
    s.check_consistency()?;
    let m = s.plant_model();
    let s0 = s.initial_state();
    match s.fidelity() {
        Fidelity::Averaged => {
            let p = AveragedPlant::new(
                m,
                s0,
                s.get_f64("sim.averaged_step_us") * US,
                s.get_str("sim.averaged_model") == "ideal",
            );
            run_loop(s, p, opts)
        }
        Fidelity::Switching => {
            let p = SwitchingPlant::new(m, s0, s.get_f64("sim.switching_step_us") * US);
            run_loop(s, p, opts)
        }
    }
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Async => "async",
        Mode::Sync => "sync",
        Mode::Off => "off",
    }
}

fn run_loop<P: Plant>(s: &Scenario, mut plant: P, opts: &RunOptions<'_>) -> Result<Run, SimError> {
    let cfg = s.controller_config()?;
    let period = s.period_s();
    let duration = s.get_f64("sim.duration_s");
    let n_periods = (duration / period).round().max(1.0) as u64;
    let window = s.get_f64("sim.analysis_window_s");
    let win_start = (n_periods as f64 - (window / period).round()).max(0.0) as u64;
    let supply = s.get_f64("bridge.supply_v");
    let duty_max = f64::from(cfg.mapper().duty_max);
    let free_running = matches!(cfg.estimator(), EstimatorConfig::FreeRunning(_));
    let on_threshold = match cfg.estimator() {
        EstimatorConfig::FreeRunning(c) => f64::from(c.on_threshold_v),
        EstimatorConfig::Synchronized(c) => f64::from(c.reject_above_v),
    };

    let mut ctl = Controller::new(cfg);
    ctl.set_mode(s.mode());
    let mut cmd = ctl.last_output().command;
    let mut plan = ctl.last_output().next_plan;
    let mut adc = Adc::new(s.adc_params(), s.get_f64("sim.seed") as u64);
    let mut clock = FreeRunningClock::new(adc.params());

    let mut trace = Trace::default();
    let mut samples = SampleTrace::default();
    let (mut win_t, mut win_phi) = (Vec::new(), Vec::new());
    let mut win_ledger: Vec<(Ledger, f64)> = Vec::new();
    let mut offsets: Vec<f64> = Vec::with_capacity(16);
    let mut readings: Vec<TerminalReading> = Vec::with_capacity(16);
    let mut sync_buf: Vec<TerminalSample> = Vec::with_capacity(16);
    let (mut err2, mut err2_s, mut speed2, mut n_err, mut n_err_s, mut n_valid) =
        (0.0, 0.0, 0.0, 0u64, 0u64, 0u64);
    let mut saturated = 0u64;
    let mut fault_ticks = 0u64;
    let started = Instant::now();
    let progress_every = (n_periods / 100).max(1);

    for k in 0..n_periods {
        let t0 = k as f64 * period;
        offsets.clear();
        if free_running {
            clock.take_in(t0, period, &mut offsets);
        } else {
            for i in 0..plan.count {
                offsets.push(
                    f64::from(plan.first_offset_s) + f64::from(i) * f64::from(plan.spacing_s),
                );
            }
        }
        let drive = to_drive(cmd);
        let res = plant.run_period(drive, period, &offsets, &mut readings);
        sync_buf.clear();
        let (mut last_v1, mut last_v2) = (f64::NAN, f64::NAN);
        let (mut w_sum, mut w_n) = (0.0, 0u32);
        for r in &readings {
            let v1 = adc.read(r.v1);
            let v2 = adc.read(r.v2);
            let sample = TerminalSample {
                v1: v1 as f32,
                v2: v2 as f32,
            };
            if free_running {
                ctl.on_adc_sample(sample);
            } else {
                sync_buf.push(sample);
            }
            if (v1 - v2).abs() <= on_threshold {
                w_sum += r.omega;
                w_n += 1;
            }
            last_v1 = v1;
            last_v2 = v2;
            if opts.record {
                samples.t.push(t0 + r.offset);
                samples.v1.push(v1);
                samples.v2.push(v2);
                samples.omega_true.push(r.omega);
            }
        }
        let out = ctl.tick(&TickInput {
            sync_samples: &sync_buf,
            supply_v: supply as f32,
        });
        let st = plant.mech_state();
        let t_end = t0 + period;
        if out.fault.is_some() {
            fault_ticks += 1;
        }
        if k >= win_start {
            win_t.push(t_end);
            win_phi.push(st.phi);
            win_ledger.push((plant.ledger(), plant.stored_energy()));
            let est = f64::from(out.omega_est);
            err2 += (est - st.omega).powi(2);
            speed2 += st.omega * st.omega;
            n_err += 1;
            if out.omega_valid {
                n_valid += 1;
                if w_n > 0 {
                    err2_s += (est - w_sum / f64::from(w_n)).powi(2);
                    n_err_s += 1;
                }
            }
            if (drive.duty().abs() - duty_max).abs() < 1e-6 {
                saturated += 1;
            }
        }
        if opts.record {
            trace.t.push(t_end);
            trace.phi.push(st.phi);
            trace.phi_dot.push(st.omega);
            trace.tau_d.push(f64::from(out.tau_d));
            trace.u.push(f64::from(out.u));
            trace.duty.push(drive.duty());
            trace.current.push(res.mean_current);
            trace.current_end.push(res.end_current);
            trace.v_terminal1.push(last_v1);
            trace.v_terminal2.push(last_v2);
            trace.omega_est.push(f64::from(out.omega_est));
            trace.valid.push(out.omega_valid);
            trace.bridge_mode.push(drive.code());
            trace.fault.push(out.fault.map_or(0, |f| f.bit()));
        }
        cmd = out.command;
        plan = out.next_plan;
        if let Some(p) = opts.progress {
            if k % progress_every == 0 {
                p(k as f64 / n_periods as f64);
            }
        }
    }
    let wall_time_s = started.elapsed().as_secs_f64();

    let steady = steady_state(&win_t, &win_phi);
    let power = power_summary(&win_t, &win_ledger, &steady);
    let n_win = win_t.len().max(1) as f64;
    let summary = Summary {
        name: s.get_str("sim.name").to_string(),
        fidelity: s.fidelity(),
        mode: mode_name(s.mode()).to_string(),
        estimator: s.get_str("estimator.method").to_string(),
        frequency_hz: steady.oscillating.then_some(steady.frequency_hz),
        amplitude_deg: steady.amplitude_deg,
        converged: steady.converged,
        oscillating: steady.oscillating,
        steady,
        power,
        estimate: EstimateSummary {
            rms_error_rad_s: (err2 / n_err.max(1) as f64).sqrt(),
            rms_error_at_samples_rad_s: (err2_s / n_err_s.max(1) as f64).sqrt(),
            rms_speed_rad_s: (speed2 / n_err.max(1) as f64).sqrt(),
            valid_fraction: n_valid as f64 / n_win,
        },
        duty_saturated_fraction: saturated as f64 / n_win,
        fault_ticks,
        periods: n_periods,
        duration_s: n_periods as f64 * period,
        params: s.values().clone(),
    };
    Ok(Run {
        scenario: s.clone(),
        period_s: period,
        trace,
        samples,
        summary,
        wall_time_s,
    })
}

/// Mean powers over whole cycles of the window (the whole window if it has none).
fn power_summary(t: &[f64], ledger: &[(Ledger, f64)], ss: &SteadyState) -> PowerSummary {
    if ledger.len() < 2 {
        return PowerSummary::default();
    }
    let (mut a, mut b) = (0, ledger.len() - 1);
    if ss.oscillating && ss.cycles >= 1 {
        let near = |x: f64| {
            t.iter()
                .enumerate()
                .min_by(|p, q| (p.1 - x).abs().total_cmp(&(q.1 - x).abs()))
                .map_or(0, |(i, _)| i)
        };
        let (ia, ib) = (near(ss.first_crossing_s), near(ss.last_crossing_s));
        if ib > ia {
            a = ia;
            b = ib;
        }
    }
    let dt = t[b] - t[a];
    let (la, sa) = ledger[a];
    let (lb, sb) = ledger[b];
    let e = |f: fn(&Ledger) -> f64| (f(&lb) - f(&la)) / dt;
    let electrical = e(|l| l.elec.supply);
    let copper = e(|l| l.elec.copper);
    let diode = e(|l| l.elec.diode);
    let mechanical = e(|l| l.mech.shaft);
    let aero = e(|l| l.mech.aero);
    let friction = e(|l| l.mech.viscous + l.mech.coulomb);
    let stop = e(|l| l.mech.stop);
    let stored = (sb - sa) / dt;
    let resid = electrical - copper - diode - aero - friction - stop - stored;
    PowerSummary {
        electrical_w: electrical,
        copper_w: copper,
        diode_w: diode,
        mechanical_w: mechanical,
        aero_w: aero,
        friction_w: friction,
        stop_w: stop,
        stored_w: stored,
        balance_residual: if electrical != 0.0 {
            resid / electrical
        } else {
            0.0
        },
        window_s: dt,
    }
}
