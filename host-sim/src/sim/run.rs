//! A scenario's run: the stepping loop built from the scenario (its plant, controller,
//! ADC, event [`Schedule`] and the standard observers), run to the end and summarised.

use std::time::Instant;

use dsa_core::controller::{Controller, Mode, TickInput, TickOutput};
use dsa_core::estimator::EstimatorConfig;
use serde::Serialize;

use crate::config::scenario::{Fidelity, Scenario, Value};
use crate::error::SimError;
use crate::plant::adc::Adc;
use crate::plant::wing::{Load, MechState};
use crate::plant::Plant;
use crate::sim::analysis::SteadyState;
use crate::sim::closed_loop::{PendingPeriod, Sampling, WingLoop};
use crate::sim::controller::TickController;
use crate::sim::events::{schedule, Schedule};
use crate::sim::load::{ContactSummary, LoadSeries};
use crate::sim::power::{PowerLedger, PowerSummary};
use crate::sim::recorder::Recorder;
use crate::sim::stats::{EstimateSummary, WindowStats};
use crate::sim::trace::{LoadTrace, SampleTrace, Trace};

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
    /// Obstacle force sensor over the window (all zero without an obstacle).
    pub contact: ContactSummary,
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
    /// External load series (empty unless recorded).
    pub load: LoadTrace,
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

/// Runs a scenario and records everything.
pub fn simulate(s: &Scenario) -> Result<Run, SimError> {
    simulate_with(s, &RunOptions::default())
}

/// Runs a scenario without recording its series and returns its summary: what the
/// studies need per point.
pub fn summarize(s: &Scenario) -> Result<Summary, SimError> {
    Ok(simulate_with(
        s,
        &RunOptions {
            record: false,
            progress: None,
        },
    )?
    .summary)
}

/// Runs a scenario with options.
pub fn simulate_with(s: &Scenario, opts: &RunOptions<'_>) -> Result<Run, SimError> {
    s.check_consistency()?;
    let mut ctl = Controller::new(s.controller_config()?);
    simulate_with_controller(s, &mut ctl, opts)
}

/// Runs a scenario's plant closed around `ctl` instead of the scenario's own
/// [`Controller`]: everything else — plant, ADC and its seed, sample instants, events,
/// trace and summary — is what [`simulate_with`] does, step for step, so a controller
/// that computes what `Controller` computes gives the same run bit for bit.
///
/// `ctl` must already hold the scenario's configuration (`Scenario::controller_config`);
/// the loop sets its mode (`sim.mode`, then any `sim.switch_mode` at `sim.switch_time_s`). A failed tick ends
/// the run with [`SimError::Controller`] naming the period.
///
/// ```
/// use dsa_core::controller::Controller;
/// use dsa_sim::{simulate_with, simulate_with_controller, RunOptions, Scenario};
/// let mut s = Scenario::defaults();
/// s.edit(|p| {
///     p.sim.duration_s = 0.05;
///     p.sim.analysis_window_s = 0.02;
/// })
/// .unwrap();
/// let mut ctl = Controller::new(s.controller_config().unwrap());
/// let mine = simulate_with_controller(&s, &mut ctl, &RunOptions::default()).unwrap();
/// let own = simulate_with(&s, &RunOptions::default()).unwrap();
/// assert_eq!(mine.trace, own.trace);
/// ```
pub fn simulate_with_controller<C: TickController>(
    s: &Scenario,
    ctl: &mut C,
    opts: &RunOptions<'_>,
) -> Result<Run, SimError> {
    s.check_consistency()?;
    match s.fidelity() {
        Fidelity::Averaged => run_loop(s, s.averaged_plant(), ctl, opts),
        Fidelity::Switching => run_loop(s, s.switching_plant(), ctl, opts),
    }
}

/// The largest accepted energy-balance residual of a run
/// ([`PowerSummary::balance_residual`], relative to the electrical input over the analysis
/// window): 1 %. The scenarios in `scenarios/` stay below 7e-4 (the stiff stop contacts of
/// `fig6_damage_half` the largest), RK4 on smooth dynamics far below that; 1 % is 15×
/// that margin and still catches an integration that loses a tenth of the energy (a
/// Coulomb friction of 100 N·mm without the stability bound on the step: 15 %). A run
/// above it ends with [`SimError::EnergyBalance`].
pub const ENERGY_RESIDUAL_MAX: f64 = 0.01;

/// PWM periods a scenario runs: `sim.duration_s` over the period, rounded, at least one.
#[must_use]
pub fn n_periods(s: &Scenario) -> u64 {
    (s.sim().duration / s.period_s()).round().max(1.0) as u64
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Async => "async",
        Mode::Sync => "sync",
        Mode::Off => "off",
    }
}

/// The observers of a scenario run, in the order the loop calls them: the recorder (when
/// recording), the window statistics, the power ledger and the load series (when
/// recording or with an obstacle).
pub type RunObservers = (
    Option<Recorder>,
    WindowStats,
    PowerLedger,
    Option<LoadSeries>,
);

/// One wing's loop as a scenario sets it up: its plant, the controller `C`, its ADC and
/// seed, its [`Schedule`] and the [`RunObservers`]. The single-wing run and each wing of a
/// pair ([`crate::studies::pair`]) use it.
pub(crate) struct ScenarioLoop<P, C = Controller> {
    wing: WingLoop<P, C, Schedule, RunObservers>,
    /// PWM periods the scenario runs.
    pub(crate) n_periods: u64,
    win_start: u64,
    has_obstacle: bool,
    record: bool,
    period: f64,
}

impl<P: Plant> ScenarioLoop<P> {
    /// The scenario's loop around its own [`Controller`].
    pub(crate) fn new(s: &Scenario, plant: P, record: bool) -> Result<Self, SimError> {
        let ctl = Controller::new(s.controller_config()?);
        ScenarioLoop::with_controller(s, plant, ctl, record)
    }

    /// Period `k`: events, drive, samples, tick.
    pub(crate) fn step(&mut self, k: u64) {
        self.wing.step(k);
    }
}

impl<P: Plant, C: TickController> ScenarioLoop<P, C> {
    /// The scenario's loop around `ctl`, which holds the scenario's configuration; puts
    /// it in the scenario's mode.
    pub(crate) fn with_controller(
        s: &Scenario,
        plant: P,
        mut ctl: C,
        record: bool,
    ) -> Result<Self, SimError> {
        let cfg = s.controller_config()?;
        let period = s.period_s();
        let n_periods = n_periods(s);
        let window = s.sim().analysis_window;
        let win_start = (n_periods as f64 - (window / period).round()).max(0.0) as u64;
        let duty_max = f64::from(cfg.mapper().duty_max);
        let (sampling, on_threshold) = match cfg.estimator() {
            EstimatorConfig::FreeRunning(c) => (Sampling::FreeRunning, f64::from(c.on_threshold_v)),
            EstimatorConfig::Synchronized(c) => {
                (Sampling::Synchronized, f64::from(c.reject_above_v))
            }
        };
        let events = schedule(s, period);
        let has_obstacle = events.0.is_some();
        ctl.set_mode(s.mode());
        let adc = Adc::new(s.adc_params(), s.sim().seed);
        let n_all = usize::try_from(n_periods).unwrap_or(0);
        let n_win = usize::try_from(n_periods - win_start.min(n_periods)).unwrap_or(0);
        let observers: RunObservers = (
            record.then(|| Recorder::with_periods(n_all)),
            WindowStats::new(win_start, n_win, on_threshold, duty_max),
            PowerLedger::new(win_start, n_win),
            // The load series feed the contact summary (obstacle) and the recorded
            // LoadTrace only: not kept otherwise.
            (record || has_obstacle).then(|| LoadSeries::with_periods(n_all)),
        );
        let wing = WingLoop::new(
            plant,
            ctl,
            adc,
            sampling,
            period,
            s.bridge().supply,
            events,
            observers,
        );
        Ok(ScenarioLoop {
            wing,
            n_periods,
            win_start,
            has_obstacle,
            record,
            period,
        })
    }

    /// The plant's mechanical state now.
    pub(crate) fn mech_state(&self) -> MechState {
        self.wing.mech_state()
    }

    /// The plant's pitch state now (the dynamic hinge's; at rest otherwise).
    pub(crate) fn pitch_state(&self) -> crate::plant::blade_element::PitchState {
        self.wing.pitch_state()
    }

    /// The plant's energy ledger now (its `mech.lift_impulse` gives the lift).
    pub(crate) fn ledger(&self) -> crate::plant::Ledger {
        self.wing.plant().ledger()
    }

    /// Attaches `load` to the shaft from the next period on.
    pub(crate) fn set_load(&mut self, load: Load) {
        self.wing.set_load(load);
    }

    /// Period `k`; fails only if the tick does.
    #[inline]
    pub(crate) fn try_step(&mut self, k: u64) -> Result<(), C::Error> {
        self.wing.try_step(k)
    }

    /// Period `k` up to its tick ([`WingLoop::begin_period`]).
    #[inline]
    pub(crate) fn begin_period(&mut self, k: u64) -> PendingPeriod {
        self.wing.begin_period(k)
    }

    /// The input of the tick ending the begun period.
    #[inline]
    pub(crate) fn tick_input(&self) -> TickInput<'_> {
        self.wing.tick_input()
    }

    /// The rest of the begun period, with the tick's output.
    #[inline]
    pub(crate) fn end_period(&mut self, pending: PendingPeriod, out: &TickOutput) {
        self.wing.end_period(pending, out);
    }

    /// The controller.
    #[inline]
    pub(crate) fn controller_mut(&mut self) -> &mut C {
        self.wing.controller_mut()
    }

    /// The summary and the run.
    pub(crate) fn finish(self, s: &Scenario, wall_time_s: f64) -> Run {
        let (recorder, stats, power, load) = self.wing.into_observers();
        let fig = stats.figures();
        let steady = fig.steady;
        let power = power.summary(&steady);
        let (contact, forces) = match &load {
            Some(l) if self.has_obstacle => {
                let arm = s.obstacle().lever_arm;
                let (c, raw, filt) = l.contact(arm, &s.force_filter(), self.win_start);
                (c, Some((raw, filt)))
            }
            _ => (ContactSummary::default(), None),
        };
        let (trace, samples) = recorder.map_or_else(Default::default, |r| (r.trace, r.samples));
        let load = match load {
            Some(l) if self.record => l.into_trace(forces),
            _ => LoadTrace::default(),
        };
        let summary = Summary {
            name: s.sim().name.clone(),
            fidelity: s.fidelity(),
            mode: mode_name(s.mode()).to_string(),
            estimator: s.estimator().method.name().to_string(),
            frequency_hz: steady.oscillating.then_some(steady.frequency_hz),
            amplitude_deg: steady.amplitude_deg,
            converged: steady.converged,
            oscillating: steady.oscillating,
            steady,
            power,
            estimate: fig.estimate,
            duty_saturated_fraction: fig.duty_saturated_fraction,
            fault_ticks: fig.fault_ticks,
            periods: self.n_periods,
            duration_s: self.n_periods as f64 * self.period,
            contact,
            params: s.values(),
        };
        Run {
            scenario: s.clone(),
            period_s: self.period,
            trace,
            samples,
            load,
            summary,
            wall_time_s,
        }
    }
}

fn run_loop<P: Plant, C: TickController>(
    s: &Scenario,
    plant: P,
    ctl: &mut C,
    opts: &RunOptions<'_>,
) -> Result<Run, SimError> {
    let mut w = ScenarioLoop::with_controller(s, plant, ctl, opts.record)?;
    let n_periods = w.n_periods;
    let started = Instant::now();
    let progress_every = (n_periods / 100).max(1);
    for k in 0..n_periods {
        w.try_step(k).map_err(|e| SimError::Controller {
            period: k,
            message: e.to_string(),
        })?;
        check_finite(w.mech_state(), k, w.period)?;
        if let Some(p) = opts.progress {
            if k % progress_every == 0 {
                p(k as f64 / n_periods as f64);
            }
        }
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let (first_period, last_period) = (w.win_start.min(n_periods - 1), n_periods - 1);
    let run = w.finish(s, wall_time_s);
    check_energy(&run.summary.power, first_period, last_period)?;
    Ok(run)
}

/// [`SimError::NonFinite`] if the state at the end of period `k` is not finite.
#[inline]
pub(crate) fn check_finite(st: MechState, k: u64, period: f64) -> Result<(), SimError> {
    if st.phi.is_finite() && st.omega.is_finite() {
        Ok(())
    } else {
        Err(SimError::NonFinite {
            period: k,
            time_s: (k + 1) as f64 * period,
            phi: st.phi,
            omega: st.omega,
        })
    }
}

/// [`SimError::EnergyBalance`] if the window's residual exceeds [`ENERGY_RESIDUAL_MAX`]
/// (or is not a number).
pub(crate) fn check_energy(p: &PowerSummary, first: u64, last: u64) -> Result<(), SimError> {
    if p.balance_residual.abs() <= ENERGY_RESIDUAL_MAX {
        Ok(())
    } else {
        Err(SimError::EnergyBalance {
            first_period: first,
            last_period: last,
            residual: p.balance_residual,
            bound: ENERGY_RESIDUAL_MAX,
        })
    }
}
