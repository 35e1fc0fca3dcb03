//! One wing's control path: samples → `dsa_core::Controller::tick` → fault logic →
//! compare values and CC4 schedule for the next period. Identical on the STM32G431 (called
//! from the ADC interrupt) and on the QEMU board (called from the stimulus replay).

use dsa_core::controller::{Controller, ControllerConfig, Fault, Mode, TickInput, TickOutput};
use dsa_core::estimator::TerminalSample;
use dsa_core::mapper::{BridgeCommand, Direction, RlCompensation};
use dsa_core::sync_drive::SyncWaveform;
use dsa_telemetry::{BridgeMode, CommandKind, ControllerMode, FaultFlags, RlParams, SyncShape};

use super::guard::{FaultLatch, StallConfig, StallGuard};
use super::timing::{BridgeSetting, PwmTiming, Schedule, ScheduleLimits, TickLimits};

/// The inputs of one period, as the board measured them.
#[derive(Clone, Copy, Debug)]
pub struct PeriodInput<'a> {
    /// Synchronised samples taken where the previous plan said (volts).
    pub samples: &'a [TerminalSample],
    /// Supply voltage (V).
    pub supply_v: f32,
    /// DIAG was low at the mid-drive check of this period (a driver fault).
    pub diag_fault: bool,
}

/// What the board applies for the next period, plus what telemetry reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodOutput {
    /// The controller's output for this tick.
    pub tick: TickOutput,
    /// The command after the board's fault logic (what is applied).
    pub command: BridgeCommand,
    /// Compare values for CCR1..3.
    pub setting: BridgeSetting,
    /// CC4 events (ADC triggers) of the next period.
    pub schedule: Schedule,
    /// Faults of this period, latched ones included (dsa-telemetry layout).
    pub faults: FaultFlags,
}

/// Why a command was refused (nothing of it was applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CommandError {
    /// The resulting controller configuration did not validate.
    Config(dsa_core::ConfigError),
}

/// One wing.
#[derive(Clone, Copy, Debug)]
pub struct Wing {
    controller: Controller,
    timing: PwmTiming,
    limits: TickLimits,
    latch: FaultLatch,
    stall_cfg: StallConfig,
    stall: StallGuard,
    period_s: f32,
}

impl Wing {
    /// A wing in `Mode::Off` (coast). `timing` must give the same period as `cfg`.
    pub fn new(
        cfg: ControllerConfig,
        timing: PwmTiming,
        limits: ScheduleLimits,
        stall: StallConfig,
    ) -> Self {
        Self {
            controller: Controller::new(cfg),
            timing,
            limits: TickLimits::new(&limits, &timing),
            latch: FaultLatch::default(),
            stall_cfg: stall,
            stall: StallGuard::default(),
            period_s: cfg.period_s(),
        }
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The timer setting.
    pub fn timing(&self) -> &PwmTiming {
        &self.timing
    }

    /// Switches the controller mode (filter state kept; clears the latched faults, as a
    /// mode command does).
    pub fn set_mode(&mut self, mode: Mode) {
        self.controller.set_mode(mode);
        self.latch.clear();
        self.stall.reset();
    }

    /// Latched board faults.
    pub fn latched(&self) -> FaultFlags {
        self.latch.flags()
    }

    /// Latches a fault found outside the tick (e.g. a watchdog reset at boot): the wing
    /// coasts until the next mode command.
    pub fn latch_fault(&mut self, flags: FaultFlags) {
        self.latch.latch(flags);
    }

    /// The schedule of the first period after start-up (coast, supply only or the coast
    /// plan's samples).
    pub fn initial_schedule(&self) -> Schedule {
        Schedule::build(
            &BridgeSetting::COAST,
            &self.controller.last_output().next_plan,
            &self.timing,
            &self.limits,
        )
    }

    /// Runs one period: the controller tick, then the board's fault logic. Any fault
    /// (controller or latched) gives coast.
    pub fn period(&mut self, input: &PeriodInput<'_>) -> PeriodOutput {
        let tick = self.controller.tick(&TickInput {
            sync_samples: input.samples,
            supply_v: input.supply_v,
        });
        if input.diag_fault {
            self.latch.latch(FaultFlags::DRIVER_DIAG);
        }
        let drive = match tick.command {
            BridgeCommand::Drive { .. } => tick.duty,
            BridgeCommand::Coast | BridgeCommand::Brake => 0.0,
        };
        if self.stall.update(
            &self.stall_cfg,
            self.period_s,
            drive,
            tick.omega_est,
            tick.omega_valid,
        ) {
            self.latch.latch(FaultFlags::STALL);
        }
        let mut faults = self.latch.flags();
        if let Some(f) = tick.fault {
            faults.insert(fault_flag(f));
        }
        let command = if faults.is_empty() {
            tick.command
        } else {
            BridgeCommand::Coast
        };
        let setting = BridgeSetting::from_command(&command, &self.timing);
        let schedule = Schedule::build(&setting, &tick.next_plan, &self.timing, &self.limits);
        PeriodOutput {
            tick,
            command,
            setting,
            schedule,
            faults,
        }
    }

    /// Prepares a decoded telemetry command without applying anything: the new
    /// configuration is built and validated here. Apply the result with [`Wing::commit`].
    pub fn prepare(&self, kind: &CommandKind) -> Result<Change, CommandError> {
        let cfg = *self.controller.config();
        let new_cfg = match *kind {
            CommandKind::SetMode { mode } => return Ok(Change::Mode(core_mode(mode))),
            CommandKind::SetDsa {
                mu,
                r3_per_s,
                kappa,
            } => {
                let dsa = cfg
                    .dsa()
                    .to_builder()
                    .mu(mu)
                    .r3_per_s(r3_per_s)
                    .kappa(kappa)
                    .try_build()
                    .map_err(CommandError::Config)?;
                cfg.to_builder().dsa(dsa).try_build()
            }
            CommandKind::SetDutyLimit { duty_max } => {
                let mut m = *cfg.mapper();
                m.duty_max = duty_max;
                cfg.to_builder().mapper(m).try_build()
            }
            CommandKind::SetSync {
                amplitude,
                frequency_hz,
                phase_rad,
            } => {
                let mut s = *cfg.sync();
                s.amplitude = amplitude;
                s.frequency_hz = frequency_hz;
                s.phase_rad = phase_rad;
                cfg.to_builder().sync(s).try_build()
            }
            CommandKind::SetSyncBand {
                shape,
                band_start_hz,
                band_end_hz,
                chirp_duration_s,
                tones,
            } => {
                // dsa-core validates the band (a multisine's must increase).
                let mut s = *cfg.sync();
                s.waveform = core_waveform(shape);
                s.band_start_hz = band_start_hz;
                s.band_end_hz = band_end_hz;
                s.chirp_duration_s = chirp_duration_s;
                s.tones = tones;
                cfg.to_builder().sync(s).try_build()
            }
            CommandKind::SetRlCompensation { params } => {
                // dsa-core validates R, L, Ke, Vf and L/R against duty_max and the period
                // (which `try_build` sets from the configured PWM rate).
                let mut m = *cfg.mapper();
                m.rl_compensation = params.map(|p| rl_compensation(&p, cfg.period_s()));
                cfg.to_builder().mapper(m).try_build()
            }
        }
        .map_err(CommandError::Config)?;
        Ok(Change::Config(new_cfg))
    }

    /// Applies a prepared change. A mode change keeps filter state and clears the latched
    /// board faults (stall included); a new configuration keeps filter state and mode.
    pub fn commit(&mut self, change: Change) {
        match change {
            Change::Mode(m) => self.set_mode(m),
            Change::Config(c) => self.controller.set_config(c),
        }
    }
}

/// A validated change, ready to commit.
// Lives for one command on the stack; boxing is not an option without an allocator.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    /// Switch mode.
    Mode(Mode),
    /// Swap in a validated configuration.
    Config(ControllerConfig),
}

/// dsa-core's compensation settings for the wire's values at PWM period `period_s`.
pub fn rl_compensation(p: &RlParams, period_s: f32) -> RlCompensation {
    RlCompensation {
        resistance_ohm: p.resistance_ohm,
        inductance_h: p.inductance_h,
        ke_v_s_per_rad: p.ke_v_s_per_rad,
        diode_drop_v: p.diode_drop_v,
        period_s,
    }
}

/// The wire's values of dsa-core's compensation settings (the period is the receiver's).
pub fn rl_params(c: &RlCompensation) -> RlParams {
    RlParams {
        resistance_ohm: c.resistance_ohm,
        inductance_h: c.inductance_h,
        ke_v_s_per_rad: c.ke_v_s_per_rad,
        diode_drop_v: c.diode_drop_v,
    }
}

/// The telemetry bit of a controller fault.
pub fn fault_flag(f: Fault) -> FaultFlags {
    match f {
        Fault::NonFiniteSample => FaultFlags::NON_FINITE_SAMPLE,
        Fault::SupplyOutOfRange => FaultFlags::SUPPLY_OUT_OF_RANGE,
        Fault::EstimateLost => FaultFlags::ESTIMATE_LOST,
        Fault::NonFiniteOutput => FaultFlags::NON_FINITE_OUTPUT,
    }
}

/// The controller mode for a telemetry mode.
pub fn core_mode(m: ControllerMode) -> Mode {
    match m {
        ControllerMode::Off => Mode::Off,
        ControllerMode::Async => Mode::Async,
        ControllerMode::Sync => Mode::Sync,
    }
}

/// The controller's synchronous-drive waveform for a telemetry shape.
pub fn core_waveform(s: SyncShape) -> SyncWaveform {
    match s {
        SyncShape::Sine => SyncWaveform::Sine,
        SyncShape::Chirp => SyncWaveform::Chirp,
        SyncShape::Multisine => SyncWaveform::Multisine,
    }
}

/// The telemetry shape for a synchronous-drive waveform.
pub fn telemetry_shape(w: SyncWaveform) -> SyncShape {
    match w {
        SyncWaveform::Sine => SyncShape::Sine,
        SyncWaveform::Chirp => SyncShape::Chirp,
        SyncWaveform::Multisine => SyncShape::Multisine,
    }
}

/// The telemetry mode for a controller mode.
pub fn telemetry_mode(m: Mode) -> ControllerMode {
    match m {
        Mode::Off => ControllerMode::Off,
        Mode::Async => ControllerMode::Async,
        Mode::Sync => ControllerMode::Sync,
    }
}

/// The telemetry bridge mode of a command.
pub fn bridge_mode(c: &BridgeCommand) -> BridgeMode {
    match *c {
        BridgeCommand::Coast => BridgeMode::Coast,
        BridgeCommand::Brake => BridgeMode::Brake,
        BridgeCommand::Drive {
            direction: Direction::Forward,
            ..
        } => BridgeMode::Forward,
        BridgeCommand::Drive {
            direction: Direction::Reverse,
            ..
        } => BridgeMode::Reverse,
    }
}

/// Output-record code of a command: dsa-core's [`BridgeCommand::code`] (0 coast,
/// 1 forward, 2 reverse, 3 brake), widened for the 32-bit record fields.
pub fn command_code(c: &BridgeCommand) -> u32 {
    u32::from(c.code())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::boot_wing;

    /// Differential back-EMF `e` (V) around 7.5 V, as many samples as planned.
    fn feed(w: &mut Wing, e: f32, supply_v: f32, diag_fault: bool) -> PeriodOutput {
        let n = usize::from(w.controller().last_output().next_plan.count).max(1);
        let s = [TerminalSample {
            v1: 7.5 + 0.5 * e,
            v2: 7.5 - 0.5 * e,
        }; 8];
        w.period(&PeriodInput {
            samples: &s[..n.min(8)],
            supply_v,
            diag_fault,
        })
    }

    /// Runs the wing on a 22 Hz back-EMF until it drives; returns the output.
    fn until_drive(w: &mut Wing) -> PeriodOutput {
        for k in 0..2000 {
            let t = k as f32 * 5e-4;
            let e = 0.0157 * 1.19 * 138.2 * (138.2 * t).cos();
            let o = feed(w, e, 15.0, false);
            if matches!(o.command, BridgeCommand::Drive { .. }) {
                return o;
            }
        }
        panic!("never drove");
    }

    #[test]
    fn diag_latches_coast_until_mode_command() {
        let mut w = boot_wing(2000, Mode::Async).unwrap();
        let o = until_drive(&mut w);
        assert!(o.setting.en_ticks > 0 && o.faults.is_empty());
        let o = feed(&mut w, 0.5, 15.0, true);
        assert_eq!(o.command, BridgeCommand::Coast);
        assert_eq!(o.setting, BridgeSetting::COAST);
        assert!(o.faults.contains(FaultFlags::DRIVER_DIAG));
        // Still latched with a healthy DIAG.
        for _ in 0..100 {
            assert_eq!(feed(&mut w, 0.5, 15.0, false).command, BridgeCommand::Coast);
        }
        w.commit(
            w.prepare(&CommandKind::SetMode {
                mode: ControllerMode::Async,
            })
            .unwrap(),
        );
        assert!(w.latched().is_empty());
        until_drive(&mut w);
    }

    #[test]
    fn supply_dip_coasts_and_recovers() {
        let mut w = boot_wing(2000, Mode::Async).unwrap();
        until_drive(&mut w);
        let o = feed(&mut w, 0.5, 4.0, false);
        assert_eq!(o.command, BridgeCommand::Coast);
        assert!(o.faults.contains(FaultFlags::SUPPLY_OUT_OF_RANGE));
        assert!(!w.latched().contains(FaultFlags::SUPPLY_OUT_OF_RANGE));
        until_drive(&mut w);
    }

    #[test]
    fn stall_guard_coasts_a_blocked_wing() {
        let mut w = boot_wing(2000, Mode::Sync).unwrap();
        // Sync drive at 0.7 with no back-EMF at all: blocked. 0.25 s = 500 periods.
        let mut stalled_at = None;
        for k in 0..2000 {
            let o = feed(&mut w, 0.0, 15.0, false);
            if o.faults.contains(FaultFlags::STALL) {
                stalled_at = Some(k);
                break;
            }
        }
        let k = stalled_at.expect("stall guard never tripped");
        assert!(k > 500, "tripped too early at {k}");
        assert_eq!(feed(&mut w, 0.0, 15.0, false).command, BridgeCommand::Coast);
    }

    #[test]
    fn controller_faults_map_to_their_telemetry_bits() {
        // NonFiniteOutput cannot be provoked through finite inputs (the estimator refuses
        // implausible back-EMF first); its path is Wing::period's "any fault → coast",
        // shared with the supply dip above, and the bit is dsa-core's own.
        for f in [
            Fault::NonFiniteSample,
            Fault::SupplyOutOfRange,
            Fault::EstimateLost,
            Fault::NonFiniteOutput,
        ] {
            assert_eq!(fault_flag(f).bits(), f.bit());
        }
        assert_eq!(
            fault_flag(Fault::NonFiniteOutput),
            FaultFlags::NON_FINITE_OUTPUT
        );
    }

    #[test]
    fn watchdog_reset_latch_holds_coast() {
        let mut w = boot_wing(2000, Mode::Async).unwrap();
        w.latch_fault(FaultFlags::WATCHDOG_RESET);
        for _ in 0..200 {
            let o = feed(&mut w, 1.0, 15.0, false);
            assert_eq!(o.command, BridgeCommand::Coast);
            assert!(o.faults.contains(FaultFlags::WATCHDOG_RESET));
        }
    }
}
