//! Packing one period for telemetry and for the QEMU comparison.

use dsa_core::estimator::TerminalSample;
use dsa_telemetry::{Sample, Wing as WingId};

use super::wing::{bridge_mode, command_code, telemetry_mode, PeriodOutput};
use crate::stimulus::OutputRecord;
use dsa_core::controller::Mode;

/// Telemetry reports every n-th period of each wing: a [`telemetry_sample`] is sent for
/// period `p` when `p` is a multiple of this (2: at 2 kHz and two wings, 2 000 `Sample`
/// frames/s · 42 bytes = 84 kB/s, 42 % of the 2 Mbaud link). The STM32G431 binary and the
/// QEMU board's replay both use it, and the host check of the replay's telemetry expects it.
pub const TELEMETRY_DECIMATION: u32 = 2;

/// Whether period `period` of a wing is reported in telemetry ([`TELEMETRY_DECIMATION`]).
///
/// ```
/// use dsa_firmware::control::report::is_reported;
/// assert!(is_reported(0) && !is_reported(1) && is_reported(2));
/// ```
pub const fn is_reported(period: u32) -> bool {
    period.is_multiple_of(TELEMETRY_DECIMATION)
}

/// The telemetry sample of one period. `terminals` is the last synchronised sample of the
/// period (or the last one seen), reported as measured.
pub fn telemetry_sample(
    wing: WingId,
    period_index: u32,
    terminals: TerminalSample,
    supply_v: f32,
    mode: Mode,
    out: &PeriodOutput,
) -> Sample {
    Sample {
        wing,
        period_index,
        v1_v: terminals.v1,
        v2_v: terminals.v2,
        omega_est_rad_s: out.tick.omega_est,
        omega_valid: out.tick.omega_valid,
        tau_d: out.tick.tau_d,
        duty: out.command.signed_duty(),
        bridge: bridge_mode(&out.command),
        controller_mode: telemetry_mode(mode),
        faults: out.faults,
        supply_v,
    }
}

/// The output record the QEMU board writes and the host reference recomputes.
pub fn output_record(period: u32, out: &PeriodOutput) -> OutputRecord {
    OutputRecord {
        period,
        duty_bits: out.tick.duty.to_bits(),
        tau_d_bits: out.tick.tau_d.to_bits(),
        u_bits: out.tick.u.to_bits(),
        omega_bits: out.tick.omega_est.to_bits(),
        omega_valid: u32::from(out.tick.omega_valid),
        command: command_code(&out.command),
        en_ticks: out.setting.en_ticks,
        plan_count: u32::from(out.tick.next_plan.count),
        plan_first_bits: out.tick.next_plan.first_offset_s.to_bits(),
        events: out.schedule.len() as u32,
        faults: u32::from(out.faults.bits()),
    }
}
