//! The stepping loop: one wing's plant ⇄ ADC ⇄ controller, one PWM period per step,
//! exactly as the firmware drives the core (docs/core-api.md).
//!
//! Per PWM period `k` (`[kT, (k+1)T)`):
//! 1. the schedule's changes due before `k` are applied ([`crate::sim::events`]), then the
//!    observers see the plant at the period start;
//! 2. the bridge applies the command decided at the end of period `k−1` (initially
//!    `Coast`);
//! 3. the ADC samples both terminals — at the instants of the previous tick's
//!    `next_plan` (synchronised estimator) or at every free-running clock instant that
//!    falls in the period (paper's estimator, each fed to `on_adc_sample` in order);
//! 4. at the period end `tick` gets the synchronised samples (volts after the divider
//!    is undone) and the supply voltage, and returns the next command and plan;
//! 5. the observers see the period ([`crate::sim::observer::PeriodView`]).
//!
//! The controller never sees the true velocity: only terminal voltages through the ADC
//! model. The loop knows nothing of what is kept or summarised: that is the observers'.

use dsa_core::controller::{TickInput, TickOutput};
use dsa_core::estimator::{SamplePlan, TerminalSample};
use dsa_core::mapper::{BridgeCommand, Direction};

use crate::plant::adc::{Adc, FreeRunningClock};
use crate::plant::wing::{Load, MechState};
use crate::plant::{DriveCommand, PeriodResult, Plant, TerminalReading};
use crate::sim::controller::TickController;
use crate::sim::events::{Change, Event};
use crate::sim::observer::{Observer, PeriodView, Sample};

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

/// How the ADC is clocked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// At the instants of the last tick's `next_plan`, handed to the tick.
    Synchronized,
    /// At every instant of the free-running clock, each fed to `on_adc_sample`.
    FreeRunning,
}

/// A period [`WingLoop::begin_period`] ran up to its tick, for
/// [`WingLoop::end_period`].
#[derive(Clone, Copy, Debug)]
#[must_use = "a begun period ends with WingLoop::end_period"]
pub struct PendingPeriod {
    k: u64,
    t0: f64,
    drive: DriveCommand,
    result: PeriodResult,
}

/// One wing's closed loop around plant `P` and controller `C`, with the event schedule
/// `E` and the observers `O`; one PWM period per [`try_step`](Self::try_step).
pub struct WingLoop<P, C, E, O> {
    plant: P,
    ctl: C,
    cmd: BridgeCommand,
    plan: SamplePlan,
    adc: Adc,
    clock: FreeRunningClock,
    sampling: Sampling,
    period: f64,
    supply: f64,
    /// The external load last attached (by the schedule or [`Self::set_load`]).
    load: Load,
    events: E,
    observers: O,
    offsets: Vec<f64>,
    /// The plan `offsets` were built from (bit patterns), while synchronised: rebuilt
    /// only when the tick returns a different plan.
    offsets_plan: Option<(u32, u32, u8)>,
    readings: Vec<TerminalReading>,
    sync_buf: Vec<TerminalSample>,
    samples: Vec<Sample>,
}

impl<P: Plant, C: TickController, E: Event, O: Observer> WingLoop<P, C, E, O> {
    /// The loop around `ctl` as it is now (its mode set): the first period runs its
    /// [`last_output`](TickController::last_output)'s command and plan. `period` and
    /// `supply_v` are the PWM period (s) and the supply (V) handed to every tick.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        plant: P,
        ctl: C,
        adc: Adc,
        sampling: Sampling,
        period: f64,
        supply_v: f64,
        events: E,
        observers: O,
    ) -> Self {
        let first = ctl.last_output();
        let clock = FreeRunningClock::new(adc.params());
        WingLoop {
            plant,
            ctl,
            cmd: first.command,
            plan: first.next_plan,
            adc,
            clock,
            sampling,
            period,
            supply: supply_v,
            load: Load::Free,
            events,
            observers,
            offsets: Vec::with_capacity(16),
            offsets_plan: None,
            readings: Vec::with_capacity(16),
            sync_buf: Vec::with_capacity(16),
            samples: Vec::with_capacity(16),
        }
    }

    /// The plant's mechanical state now.
    #[inline]
    pub fn mech_state(&self) -> MechState {
        self.plant.mech_state()
    }

    /// The plant's pitch state now (the dynamic hinge's; at rest otherwise).
    #[inline]
    #[must_use]
    pub fn pitch_state(&self) -> crate::plant::blade_element::PitchState {
        self.plant.pitch_state()
    }

    /// The plant (its ledger, for a co-simulation's lift).
    #[inline]
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// Attaches `load` to the shaft from the next period on (a co-simulation's coupling).
    #[inline]
    pub fn set_load(&mut self, load: Load) {
        self.plant.set_load(load);
        self.load = load;
    }

    /// The observers.
    pub fn observers(&self) -> &O {
        &self.observers
    }

    /// The observers, the loop done with.
    pub fn into_observers(self) -> O {
        self.observers
    }

    /// Period `k`: events, drive, samples, tick, observers; fails only if the tick does.
    /// The same as [`begin_period`](Self::begin_period), the controller's tick on
    /// [`tick_input`](Self::tick_input), then [`end_period`](Self::end_period).
    #[inline]
    pub fn try_step(&mut self, k: u64) -> Result<(), C::Error> {
        let pending = self.begin_period(k);
        let out = self.ctl.tick(&TickInput {
            sync_samples: &self.sync_buf,
            supply_v: self.supply as f32,
        })?;
        self.end_period(pending, &out);
        Ok(())
    }

    /// The first half of period `k`, up to the tick: the schedule's changes (a mode
    /// change reaches the controller here), the observers' look at the period start, the
    /// bridge driving the plant through the period with the command in force, and the ADC
    /// readings (free-running ones fed to the controller). The tick's input is then
    /// [`tick_input`](Self::tick_input); finish the period with
    /// [`end_period`](Self::end_period) and the tick's output. A co-simulation that ticks
    /// several wings' controllers in one exchange (a two-wing board) uses the halves.
    #[inline]
    pub fn begin_period(&mut self, k: u64) -> PendingPeriod {
        let period = self.period;
        let t0 = k as f64 * period;
        self.apply_events(k);
        self.observers.before_period(k, &self.plant);
        self.plan_offsets(t0);
        let drive = to_drive(self.cmd);
        let result = self
            .plant
            .run_period(drive, period, &self.offsets, &mut self.readings);
        self.read_samples();
        PendingPeriod {
            k,
            t0,
            drive,
            result,
        }
    }

    /// The input of the tick that ends the period [`begin_period`](Self::begin_period)
    /// ran: the synchronised samples and the supply.
    #[inline]
    pub fn tick_input(&self) -> TickInput<'_> {
        TickInput {
            sync_samples: &self.sync_buf,
            supply_v: self.supply as f32,
        }
    }

    /// The second half of the period `pending` is: the observers see it with the tick's
    /// output `out`, whose command and plan drive the next period.
    #[inline]
    pub fn end_period(&mut self, pending: PendingPeriod, out: &TickOutput) {
        let PendingPeriod {
            k,
            t0,
            drive,
            result,
        } = pending;
        let period = self.period;
        self.observers.after_period(&PeriodView {
            k,
            t0,
            t_end: t0 + period,
            period,
            drive,
            result,
            samples: &self.samples,
            out,
            state: self.plant.mech_state(),
            load: &self.load,
            plant: &self.plant,
        });
        self.cmd = out.command;
        self.plan = out.next_plan;
    }

    /// The controller.
    #[inline]
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.ctl
    }

    /// The schedule's changes before period `k`, applied in order.
    #[inline]
    fn apply_events(&mut self, k: u64) {
        let state = self.plant.mech_state();
        let (plant, ctl, load) = (&mut self.plant, &mut self.ctl, &mut self.load);
        self.events
            .before_period(k, &state, &mut |c: Change| match c {
                Change::Load(l) => {
                    plant.set_load(l);
                    *load = l;
                }
                Change::Mode(m) => ctl.set_mode(m),
                Change::Hold(h) => plant.set_hold(h),
            });
    }

    /// The sample offsets of the period starting at `t0`.
    #[inline]
    fn plan_offsets(&mut self, t0: f64) {
        match self.sampling {
            Sampling::FreeRunning => {
                self.offsets.clear();
                self.clock.take_in(t0, self.period, &mut self.offsets);
            }
            Sampling::Synchronized => {
                // The plan usually stays the same from one period to the next: the offsets
                // are rebuilt only when it changes (compared bit for bit, so the offsets
                // are exactly those the plan gives).
                let plan = self.plan;
                let key = (
                    plan.first_offset_s.to_bits(),
                    plan.spacing_s.to_bits(),
                    plan.count,
                );
                if self.offsets_plan != Some(key) {
                    self.offsets.clear();
                    for i in 0..plan.count {
                        self.offsets.push(
                            f64::from(plan.first_offset_s)
                                + f64::from(i) * f64::from(plan.spacing_s),
                        );
                    }
                    self.offsets_plan = Some(key);
                }
            }
        }
    }

    /// The period's readings through the ADC, in order: fed to the controller one by one
    /// (free-running) or kept for the tick (synchronised), and kept for the observers.
    #[inline]
    fn read_samples(&mut self) {
        self.sync_buf.clear();
        self.samples.clear();
        for r in &self.readings {
            let (v1, v2) = self.adc.read_pair(r.v1, r.v2);
            let sample = TerminalSample {
                v1: v1 as f32,
                v2: v2 as f32,
            };
            match self.sampling {
                Sampling::FreeRunning => self.ctl.on_adc_sample(sample),
                Sampling::Synchronized => self.sync_buf.push(sample),
            }
            self.samples.push(Sample {
                offset: r.offset,
                v1,
                v2,
                omega: r.omega,
            });
        }
    }
}

impl<P: Plant, C: TickController<Error = std::convert::Infallible>, E: Event, O: Observer>
    WingLoop<P, C, E, O>
{
    /// Period `k` of a loop whose controller cannot fail.
    #[inline]
    pub fn step(&mut self, k: u64) {
        match self.try_step(k) {
            Ok(()) => {}
            Err(e) => match e {},
        }
    }
}

#[cfg(test)]
mod tests {
    use dsa_core::controller::Controller;

    use super::*;
    use crate::config::scenario::Scenario;
    use crate::plant::AveragedPlant;
    use crate::sim::events::ModeSwitch;
    use crate::sim::recorder::Recorder;

    /// Counts the calls it gets and checks they alternate before/after with `k` in order.
    #[derive(Default)]
    struct Calls {
        before: Vec<u64>,
        after: Vec<(u64, f64, usize)>,
    }

    impl Observer for Calls {
        fn before_period<P: Plant>(&mut self, k: u64, _: &P) {
            assert_eq!(self.before.len(), self.after.len(), "before twice");
            self.before.push(k);
        }

        fn after_period<P: Plant>(&mut self, v: &PeriodView<'_, P>) {
            assert_eq!(self.before.last(), Some(&v.k), "after without before");
            self.after.push((v.k, v.t_end, v.samples.len()));
        }
    }

    fn run(switch_at: u64) -> (Calls, Recorder) {
        let s = Scenario::defaults();
        let period = s.period_s();
        let plant = AveragedPlant::new(s.plant_model(), s.initial_state(), 20e-6, false);
        let ctl = Controller::new(s.controller_config().unwrap());
        let adc = Adc::new(s.adc_params(), 7);
        let switch = ModeSwitch {
            at: switch_at,
            mode: dsa_core::controller::Mode::Sync,
        };
        let observers = (Calls::default(), Recorder::default());
        let mut w = WingLoop::new(
            plant,
            ctl,
            adc,
            Sampling::Synchronized,
            period,
            15.0,
            (switch,),
            observers,
        );
        for k in 0..40 {
            w.step(k);
        }
        w.into_observers()
    }

    #[test]
    fn observers_see_every_period_once_in_order() {
        let (calls, rec) = run(5);
        assert_eq!(calls.before, (0..40).collect::<Vec<_>>());
        assert_eq!(calls.after.len(), 40);
        for (i, &(k, t_end, n)) in calls.after.iter().enumerate() {
            assert_eq!(k, i as u64);
            assert_eq!(t_end.to_bits(), rec.trace.t[i].to_bits());
            assert!(n > 0, "the synchronised plan samples every period");
        }
        let n_samples: usize = calls.after.iter().map(|a| a.2).sum();
        assert_eq!(rec.samples.t.len(), n_samples);
    }

    #[test]
    fn the_schedule_acts_at_its_period_and_not_before() {
        let (_, switched) = run(5);
        let (_, never) = run(1000);
        // The switch is applied before period 5 runs: the tick at its end is the first to
        // run in the new mode, so the duty differs from period 6 on, never before.
        let first = (0..40).find(|&k| switched.trace.duty[k] != never.trace.duty[k]);
        assert!(first.is_some_and(|k| k >= 6), "{first:?}");
        assert_eq!(switched.trace.duty[..6], never.trace.duty[..6]);
    }
}
