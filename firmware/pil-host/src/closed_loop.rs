//! host-sim's closed loop with the controller behind an interface: either dsa-core on the
//! host ([`LocalCore`], what `dsa_sim::simulate` runs) or the firmware in QEMU
//! ([`crate::board::QemuBoard`]).
//!
//! [`run`] is `dsa_sim::sim`'s loop for the synchronised estimator, step for step: per
//! period the plan's offsets, `Plant::run_period` under the previous command, the ADC read
//! of OUT1 then OUT2 for every reading, one tick with the samples (`f32` volts) and the
//! scenario's supply, and the same per-period [`Trace`] row. It builds the plant and the
//! ADC from the scenario exactly as `simulate_with` does, so that with [`LocalCore`] it
//! reproduces `simulate`'s trace bit for bit (checked by `record` and `pil`).

use dsa_core::controller::{Controller, TickInput};
use dsa_core::estimator::{EstimatorConfig, SamplePlan, TerminalSample, SYNC_MAX_SAMPLES};
use dsa_core::mapper::{BridgeCommand, Direction};
use dsa_firmware::stimulus::StimulusRecord;
use dsa_sim::adc::Adc;
use dsa_sim::plant::{AveragedPlant, DriveCommand, Plant, SwitchingPlant, TerminalReading};
use dsa_sim::units::US;
use dsa_sim::{Fidelity, Scenario, Trace};

/// What one tick returned, as the loop needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// Command for the next period (what the bridge applies).
    pub command: BridgeCommand,
    /// Where to sample in the next period.
    pub plan: SamplePlan,
    /// Signed duty the controller computed.
    pub duty: f32,
    /// dSA activation τ_D.
    pub tau_d: f32,
    /// μ·τ_D.
    pub u: f32,
    /// Speed estimate (rad/s).
    pub omega_est: f32,
    /// Whether the estimate was fresh.
    pub omega_valid: bool,
    /// dsa-core fault bit, 0 when none.
    pub fault_bit: u16,
}

/// The controller side of the loop.
pub trait ControlSide {
    /// Command and plan of the first period.
    fn start(&mut self) -> Result<(BridgeCommand, SamplePlan), String>;
    /// One tick at the end of a period.
    fn tick(&mut self, samples: &[TerminalSample], supply_v: f32) -> Result<Tick, String>;
}

/// dsa-core's `Controller` on the host, set up as `dsa_sim::simulate` sets it up.
pub struct LocalCore {
    ctl: Controller,
}

impl LocalCore {
    /// The scenario's controller in the scenario's mode.
    pub fn new(s: &Scenario) -> Result<Self, String> {
        let mut ctl = Controller::new(s.controller_config().map_err(|e| e.to_string())?);
        ctl.set_mode(s.mode());
        Ok(Self { ctl })
    }
}

impl ControlSide for LocalCore {
    fn start(&mut self) -> Result<(BridgeCommand, SamplePlan), String> {
        let o = self.ctl.last_output();
        Ok((o.command, o.next_plan))
    }

    fn tick(&mut self, samples: &[TerminalSample], supply_v: f32) -> Result<Tick, String> {
        let o = self.ctl.tick(&TickInput {
            sync_samples: samples,
            supply_v,
        });
        Ok(Tick {
            command: o.command,
            plan: o.next_plan,
            duty: o.duty,
            tau_d: o.tau_d,
            u: o.u,
            omega_est: o.omega_est,
            omega_valid: o.omega_valid,
            fault_bit: o.fault.map_or(0, |f| f.bit()),
        })
    }
}

/// The plant's drive for a dsa-core command (host-sim's mapping).
pub fn to_drive(c: BridgeCommand) -> DriveCommand {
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

/// Periods a scenario runs (as `dsa_sim::simulate` counts them).
pub fn n_periods(s: &Scenario) -> u64 {
    (s.get_f64("sim.duration_s") / s.period_s())
        .round()
        .max(1.0) as u64
}

/// Runs the scenario's plant closed around `ctl`. With `record`, every period's tick input
/// is appended to it (the stimulus of the QEMU replay).
pub fn run<C: ControlSide>(
    s: &Scenario,
    ctl: &mut C,
    record: Option<&mut Vec<StimulusRecord>>,
) -> Result<Trace, String> {
    s.check_consistency().map_err(|e| e.to_string())?;
    let cfg = s.controller_config().map_err(|e| e.to_string())?;
    if !matches!(cfg.estimator(), EstimatorConfig::Synchronized(_)) {
        return Err(
            "the firmware samples synchronously: set estimator.method = \"synchronized\"".into(),
        );
    }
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
            run_plant(s, p, ctl, record)
        }
        Fidelity::Switching => {
            let p = SwitchingPlant::new(m, s0, s.get_f64("sim.switching_step_us") * US);
            run_plant(s, p, ctl, record)
        }
    }
}

fn run_plant<P: Plant, C: ControlSide>(
    s: &Scenario,
    mut plant: P,
    ctl: &mut C,
    mut record: Option<&mut Vec<StimulusRecord>>,
) -> Result<Trace, String> {
    let period = s.period_s();
    let n = n_periods(s);
    let supply = s.get_f64("bridge.supply_v");
    let mut adc = Adc::new(s.adc_params(), s.get_f64("sim.seed") as u64);
    let (mut cmd, mut plan) = ctl.start()?;
    let mut trace = Trace::default();
    let mut offsets: Vec<f64> = Vec::with_capacity(SYNC_MAX_SAMPLES);
    let mut readings: Vec<TerminalReading> = Vec::with_capacity(SYNC_MAX_SAMPLES);
    let mut sync_buf: Vec<TerminalSample> = Vec::with_capacity(SYNC_MAX_SAMPLES);
    for k in 0..n {
        let t0 = k as f64 * period;
        offsets.clear();
        for i in 0..plan.count {
            offsets.push(f64::from(plan.first_offset_s) + f64::from(i) * f64::from(plan.spacing_s));
        }
        let drive = to_drive(cmd);
        let res = plant.run_period(drive, period, &offsets, &mut readings);
        sync_buf.clear();
        let (mut last_v1, mut last_v2) = (f64::NAN, f64::NAN);
        for r in &readings {
            let v1 = adc.read(r.v1);
            let v2 = adc.read(r.v2);
            sync_buf.push(TerminalSample {
                v1: v1 as f32,
                v2: v2 as f32,
            });
            last_v1 = v1;
            last_v2 = v2;
        }
        if sync_buf.len() > SYNC_MAX_SAMPLES {
            return Err(format!(
                "period {k}: {} samples, the link carries at most {SYNC_MAX_SAMPLES}",
                sync_buf.len()
            ));
        }
        let supply_v = supply as f32;
        if let Some(rec) = record.as_deref_mut() {
            let mut r = StimulusRecord {
                supply_v,
                count: sync_buf.len() as u8,
                samples: [TerminalSample { v1: 0.0, v2: 0.0 }; SYNC_MAX_SAMPLES],
            };
            r.samples[..sync_buf.len()].copy_from_slice(&sync_buf);
            rec.push(r);
        }
        let out = ctl
            .tick(&sync_buf, supply_v)
            .map_err(|e| format!("period {k}: {e}"))?;
        let st = plant.mech_state();
        trace.t.push(t0 + period);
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
        trace.fault.push(out.fault_bit);
        cmd = out.command;
        plan = out.plan;
    }
    Ok(trace)
}
