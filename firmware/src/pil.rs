//! Processor-in-the-loop link: the messages the QEMU board and the host plant
//! (`tools/pil-host/`) exchange, once at start-up and once per control tick.
//!
//! Transport: two named pipes in QEMU's working directory, opened by the board through
//! semihosting file calls (`SYS_OPEN` / `SYS_READ` / `SYS_WRITE`): the board reads
//! [`DOWN_PIPE`] (host → board) and writes [`UP_PIPE`] (board → host). Every semihosting
//! call is a synchronous trap, so the board blocks exactly where the STM32's ADC interrupt
//! would wait for its samples; with `-icount shift=0` the instruction stream, and so
//! every SysTick count, is independent of how long the host takes.
//!
//! All fields little-endian; floats are IEEE-754 `f32` bit patterns.
//!
//! ```text
//! host → board  Setup   magic "DSAPIL01" | pwm_hz u32 | n_periods u32 | command_bytes u32
//!                       then command_bytes bytes of dsa-telemetry command frames
//!                       (COBS, 0x00-terminated), applied through control::commands
//! board → host  Ready   magic "DSAPILOK" | accepted u32 | rejected u32
//!                       | counts_per_kinstr u32 | biquad b0 b1 b2 a1 a2 (f32)
//!                       | first command: code u32, duty f32 | first plan: count u32,
//!                       first_offset f32, spacing f32
//! per period k:
//! host → board  StimulusRecord (crate::stimulus): supply + the synchronised samples the
//!               previous plan asked for, as the plant's ADC read them
//! board → host  Reply   OutputRecord (48 bytes, crate::stimulus) | command duty f32
//!                       | plan spacing f32 | dsa-core fault bit u32 (0 = none)
//!                       | SysTick counts of the control-path call u32
//! ```
//!
//! A **two-wing run** (the robot's pair: both wings of the board, each closed with its own
//! host plant, the strings between them in the host) starts with the magic "DSAPIL02"
//! instead, the same fields after it; the setup's commands address each wing by its
//! `WingMask`. The board then sends one `Ready` per wing (left, then right) and per
//! period:
//!
//! ```text
//! host → board  command_bytes u32 (≤ MAX_TICK_COMMAND_BYTES), then that many bytes of
//!               dsa-telemetry command frames (a mid-run mode switch: SetMode), applied
//!               through control::commands before the period's ticks, as the STM32G431's
//!               main loop applies its link's commands between interrupts
//!               | StimulusRecord left | StimulusRecord right
//! board → host  PairReply: Reply left | Reply right | command log accepted u32
//!               | rejected u32 (totals since reset, setup included)
//! ```
//! Both wings tick in the order the STM32G431's ADC interrupts end their periods, left
//! (TIM1) then right (TIM8), each timed alone.
//!
//! The command of the reply (code in the output record, duty magnitude here) is what the
//! board's fault logic lets through — what the timer would apply in period k+1 — and the
//! plan (count and first offset in the output record, spacing here) where the ADC would
//! sample in it.

use dsa_core::controller::TickOutput;
use dsa_core::estimator::SamplePlan;
use dsa_core::mapper::{BridgeCommand, Direction};

use crate::control::wing::{command_code, PeriodOutput};
use crate::control::{report, wing::Wing};
use crate::stimulus::{OutputRecord, OUTPUT_RECORD_LEN};

/// Pipe the board reads (host → board), relative to QEMU's working directory.
pub const DOWN_PIPE: &[u8] = b"pil-down\0";
/// Pipe the board writes (board → host).
pub const UP_PIPE: &[u8] = b"pil-up\0";
/// Word of the semihosting command line that selects the PIL mode of the QEMU board.
pub const MODE_ARG: &[u8] = b"pil";

/// Magic of the setup message.
pub const SETUP_MAGIC: [u8; 8] = *b"DSAPIL01";
/// Magic of the setup message of a two-wing run.
pub const SETUP_PAIR_MAGIC: [u8; 8] = *b"DSAPIL02";
/// Magic of the ready message.
pub const READY_MAGIC: [u8; 8] = *b"DSAPILOK";
/// Setup message length without its command bytes.
pub const SETUP_LEN: usize = 20;
/// Most command bytes a setup may carry.
pub const MAX_SETUP_COMMAND_BYTES: usize = 512;
/// Ready message length.
pub const READY_LEN: usize = 8 + 4 * 13;
/// Reply length.
pub const REPLY_LEN: usize = OUTPUT_RECORD_LEN + 16;
/// Most command bytes one period of a two-wing run may carry.
pub const MAX_TICK_COMMAND_BYTES: usize = 64;
/// Length of a two-wing period's command header (its command byte count).
pub const TICK_HEADER_LEN: usize = 4;
/// Two-wing reply length: both wings' replies and the command log's two counters.
pub const PAIR_REPLY_LEN: usize = 2 * REPLY_LEN + 8;

/// Start of a PIL run (host → board).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Setup {
    /// PWM (= control) frequency (Hz).
    pub pwm_hz: u32,
    /// Periods the run lasts.
    pub n_periods: u32,
    /// Length of the command frames that follow.
    pub command_bytes: u32,
    /// A two-wing run (magic [`SETUP_PAIR_MAGIC`]): both wings closed with the host.
    pub pair: bool,
}

impl Setup {
    /// Encodes the fixed part.
    pub fn to_bytes(&self) -> [u8; SETUP_LEN] {
        let mut b = [0u8; SETUP_LEN];
        b[..8].copy_from_slice(if self.pair {
            &SETUP_PAIR_MAGIC
        } else {
            &SETUP_MAGIC
        });
        put(&mut b, 8, self.pwm_hz);
        put(&mut b, 12, self.n_periods);
        put(&mut b, 16, self.command_bytes);
        b
    }

    /// Decodes the fixed part; `None` on a wrong magic or too many command bytes.
    pub fn from_bytes(b: &[u8; SETUP_LEN]) -> Option<Self> {
        let pair = if b[..8] == SETUP_MAGIC {
            false
        } else if b[..8] == SETUP_PAIR_MAGIC {
            true
        } else {
            return None;
        };
        let s = Self {
            pwm_hz: get(b, 8),
            n_periods: get(b, 12),
            command_bytes: get(b, 16),
            pair,
        };
        (s.command_bytes as usize <= MAX_SETUP_COMMAND_BYTES).then_some(s)
    }
}

/// The board is configured (board → host).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ready {
    /// Setup commands the command path applied.
    pub accepted: u32,
    /// Setup frames it rejected.
    pub rejected: u32,
    /// SysTick counts per 1000 instructions (calibrated).
    pub counts_per_kinstr: u32,
    /// The dSA biquad the board designed: b0, b1, b2, a1, a2.
    pub biquad: [f32; 5],
    /// Command of the first period (the state after reset).
    pub command: BridgeCommand,
    /// Sample plan of the first period.
    pub plan: SamplePlan,
}

impl Ready {
    /// The ready message of a configured wing (first period: coast, the reset state, with
    /// the controller's initial plan).
    pub fn of(wing: &Wing, accepted: u32, rejected: u32, counts_per_kinstr: u32) -> Self {
        let c = wing.controller().coefficients();
        Self {
            accepted,
            rejected,
            counts_per_kinstr,
            biquad: [c.b0, c.b1, c.b2, c.a1, c.a2],
            command: BridgeCommand::Coast,
            plan: wing.controller().last_output().next_plan,
        }
    }

    /// Encodes the message.
    pub fn to_bytes(&self) -> [u8; READY_LEN] {
        let mut b = [0u8; READY_LEN];
        b[..8].copy_from_slice(&READY_MAGIC);
        put(&mut b, 8, self.accepted);
        put(&mut b, 12, self.rejected);
        put(&mut b, 16, self.counts_per_kinstr);
        for (i, x) in self.biquad.iter().enumerate() {
            put(&mut b, 20 + 4 * i, x.to_bits());
        }
        put(&mut b, 40, command_code(&self.command));
        put(&mut b, 44, command_duty(&self.command).to_bits());
        put(&mut b, 48, u32::from(self.plan.count));
        put(&mut b, 52, self.plan.first_offset_s.to_bits());
        put(&mut b, 56, self.plan.spacing_s.to_bits());
        b
    }

    /// Decodes the message; `None` on a wrong magic or an unknown command code.
    pub fn from_bytes(b: &[u8; READY_LEN]) -> Option<Self> {
        if b[..8] != READY_MAGIC {
            return None;
        }
        let mut biquad = [0f32; 5];
        for (i, x) in biquad.iter_mut().enumerate() {
            *x = f32::from_bits(get(b, 20 + 4 * i));
        }
        Some(Self {
            accepted: get(b, 8),
            rejected: get(b, 12),
            counts_per_kinstr: get(b, 16),
            biquad,
            command: command_from(get(b, 40), f32::from_bits(get(b, 44)))?,
            plan: plan_from(get(b, 48), get(b, 52), get(b, 56))?,
        })
    }
}

/// What the board returns after each tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reply {
    /// The period's output record (the fields the QEMU replay compares).
    pub record: OutputRecord,
    /// Duty magnitude of the applied command, `f32` bits (0 for coast and brake).
    pub command_duty_bits: u32,
    /// Spacing of the next plan (s), `f32` bits.
    pub plan_spacing_bits: u32,
    /// dsa-core's fault of the tick (`Fault::bit`), 0 when none.
    pub core_fault: u32,
    /// SysTick counts of the control-path call (`control::Wing::period`).
    pub tick_counts: u32,
}

impl Reply {
    /// The reply for period `period`.
    pub fn of(period: u32, out: &PeriodOutput, tick_counts: u32) -> Self {
        Self {
            record: report::output_record(period, out),
            command_duty_bits: command_duty(&out.command).to_bits(),
            plan_spacing_bits: out.tick.next_plan.spacing_s.to_bits(),
            core_fault: out.tick.fault.map_or(0, |f| u32::from(f.bit())),
            tick_counts,
        }
    }

    /// Encodes the reply.
    pub fn to_bytes(&self) -> [u8; REPLY_LEN] {
        let mut b = [0u8; REPLY_LEN];
        b[..OUTPUT_RECORD_LEN].copy_from_slice(&self.record.to_bytes());
        put(&mut b, OUTPUT_RECORD_LEN, self.command_duty_bits);
        put(&mut b, OUTPUT_RECORD_LEN + 4, self.plan_spacing_bits);
        put(&mut b, OUTPUT_RECORD_LEN + 8, self.core_fault);
        put(&mut b, OUTPUT_RECORD_LEN + 12, self.tick_counts);
        b
    }

    /// Decodes a reply.
    pub fn from_bytes(b: &[u8; REPLY_LEN]) -> Self {
        let mut rec = [0u8; OUTPUT_RECORD_LEN];
        rec.copy_from_slice(&b[..OUTPUT_RECORD_LEN]);
        Self {
            record: OutputRecord::from_bytes(&rec),
            command_duty_bits: get(b, OUTPUT_RECORD_LEN),
            plan_spacing_bits: get(b, OUTPUT_RECORD_LEN + 4),
            core_fault: get(b, OUTPUT_RECORD_LEN + 8),
            tick_counts: get(b, OUTPUT_RECORD_LEN + 12),
        }
    }

    /// The bridge command the board applies next; `None` on an unknown code.
    pub fn command(&self) -> Option<BridgeCommand> {
        command_from(self.record.command, f32::from_bits(self.command_duty_bits))
    }

    /// The plan of the next period; `None` when its count is out of range.
    pub fn plan(&self) -> Option<SamplePlan> {
        plan_from(
            self.record.plan_count,
            self.record.plan_first_bits,
            self.plan_spacing_bits,
        )
    }

    /// The controller's outputs as far as the reply carries them (`command` is the board's,
    /// after its fault logic).
    pub fn tick_fields(&self) -> (f32, f32, f32, f32, bool) {
        let r = &self.record;
        (
            f32::from_bits(r.duty_bits),
            f32::from_bits(r.tau_d_bits),
            f32::from_bits(r.u_bits),
            f32::from_bits(r.omega_bits),
            r.omega_valid != 0,
        )
    }
}

/// The command header of a two-wing period: `command_bytes` frames follow.
pub fn tick_header(command_bytes: u32) -> [u8; TICK_HEADER_LEN] {
    command_bytes.to_le_bytes()
}

/// The command byte count of a two-wing period's header; `None` above
/// [`MAX_TICK_COMMAND_BYTES`].
pub fn tick_command_bytes(b: &[u8; TICK_HEADER_LEN]) -> Option<usize> {
    let n = u32::from_le_bytes(*b) as usize;
    (n <= MAX_TICK_COMMAND_BYTES).then_some(n)
}

/// What the board returns after each period of a two-wing run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PairReply {
    /// The left wing's reply, then the right wing's.
    pub wings: [Reply; 2],
    /// Commands the command path applied since reset (setup included).
    pub accepted: u32,
    /// Command frames it rejected since reset.
    pub rejected: u32,
}

impl PairReply {
    /// Encodes the reply.
    pub fn to_bytes(&self) -> [u8; PAIR_REPLY_LEN] {
        let mut b = [0u8; PAIR_REPLY_LEN];
        b[..REPLY_LEN].copy_from_slice(&self.wings[0].to_bytes());
        b[REPLY_LEN..2 * REPLY_LEN].copy_from_slice(&self.wings[1].to_bytes());
        put(&mut b, 2 * REPLY_LEN, self.accepted);
        put(&mut b, 2 * REPLY_LEN + 4, self.rejected);
        b
    }

    /// Decodes a reply.
    pub fn from_bytes(b: &[u8; PAIR_REPLY_LEN]) -> Self {
        let wing = |i: usize| {
            let mut r = [0u8; REPLY_LEN];
            r.copy_from_slice(&b[i * REPLY_LEN..(i + 1) * REPLY_LEN]);
            Reply::from_bytes(&r)
        };
        Self {
            wings: [wing(0), wing(1)],
            accepted: get(b, 2 * REPLY_LEN),
            rejected: get(b, 2 * REPLY_LEN + 4),
        }
    }
}

/// Whether a tick output and a reply carry the same controller values (bit for bit).
pub fn same_tick(t: &TickOutput, r: &Reply) -> bool {
    let (duty, tau_d, u, omega, valid) = r.tick_fields();
    duty.to_bits() == t.duty.to_bits()
        && tau_d.to_bits() == t.tau_d.to_bits()
        && u.to_bits() == t.u.to_bits()
        && omega.to_bits() == t.omega_est.to_bits()
        && valid == t.omega_valid
        && r.plan() == Some(t.next_plan)
        && r.core_fault == t.fault.map_or(0, |f| u32::from(f.bit()))
}

/// Duty magnitude of a command (0 for coast and brake).
pub fn command_duty(c: &BridgeCommand) -> f32 {
    match *c {
        BridgeCommand::Drive { duty, .. } => duty,
        BridgeCommand::Coast | BridgeCommand::Brake => 0.0,
    }
}

/// The command for an output-record code and a duty magnitude.
pub fn command_from(code: u32, duty: f32) -> Option<BridgeCommand> {
    Some(match code {
        0 => BridgeCommand::Coast,
        1 => BridgeCommand::Drive {
            direction: Direction::Forward,
            duty,
        },
        2 => BridgeCommand::Drive {
            direction: Direction::Reverse,
            duty,
        },
        3 => BridgeCommand::Brake,
        _ => return None,
    })
}

fn plan_from(count: u32, first_bits: u32, spacing_bits: u32) -> Option<SamplePlan> {
    Some(SamplePlan {
        first_offset_s: f32::from_bits(first_bits),
        spacing_s: f32::from_bits(spacing_bits),
        count: u8::try_from(count).ok()?,
    })
}

fn put(b: &mut [u8], o: usize, v: u32) {
    b[o..o + 4].copy_from_slice(&v.to_le_bytes());
}

fn get(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::boot_wing;
    use crate::control::wing::PeriodInput;
    use dsa_core::controller::Mode;
    use dsa_core::estimator::TerminalSample;

    #[test]
    fn messages_round_trip() {
        let s = Setup {
            pwm_hz: 2000,
            n_periods: 1000,
            command_bytes: 40,
            pair: false,
        };
        assert_eq!(Setup::from_bytes(&s.to_bytes()), Some(s));
        assert_eq!(&s.to_bytes()[..8], b"DSAPIL01");
        let p = Setup { pair: true, ..s };
        assert_eq!(Setup::from_bytes(&p.to_bytes()), Some(p));
        assert_eq!(&p.to_bytes()[..8], b"DSAPIL02");
        let mut bad = p.to_bytes();
        bad[7] = b'3';
        assert_eq!(Setup::from_bytes(&bad), None);
        let mut too_long = s;
        too_long.command_bytes = MAX_SETUP_COMMAND_BYTES as u32 + 1;
        assert_eq!(Setup::from_bytes(&too_long.to_bytes()), None);

        let mut w = boot_wing(2000, Mode::Async).unwrap();
        let r = Ready::of(&w, 3, 1, 1000);
        assert_eq!(Ready::from_bytes(&r.to_bytes()), Some(r));
        assert_eq!(r.command, BridgeCommand::Coast);

        let e = 0.4f32;
        let samples = [TerminalSample {
            v1: 7.5 + 0.5 * e,
            v2: 7.5 - 0.5 * e,
        }; 4];
        for k in 0..400 {
            let o = w.period(&PeriodInput {
                samples: &samples[..usize::from(r.plan.count).min(4)],
                supply_v: 15.0,
                diag_fault: false,
            });
            let rep = Reply::of(k, &o, 1234);
            let back = Reply::from_bytes(&rep.to_bytes());
            assert_eq!(back, rep);
            assert_eq!(back.command(), Some(o.command));
            assert!(same_tick(&o.tick, &back));
        }
    }

    #[test]
    fn pair_messages_round_trip() {
        assert_eq!(tick_command_bytes(&tick_header(0)), Some(0));
        assert_eq!(
            tick_command_bytes(&tick_header(MAX_TICK_COMMAND_BYTES as u32)),
            Some(MAX_TICK_COMMAND_BYTES)
        );
        assert_eq!(
            tick_command_bytes(&tick_header(MAX_TICK_COMMAND_BYTES as u32 + 1)),
            None
        );
        // Two wings on different inputs (one driven, one at rest), so their replies
        // differ and a swapped or shifted field would show.
        let mut w = [
            boot_wing(2000, Mode::Async).unwrap(),
            boot_wing(2000, Mode::Async).unwrap(),
        ];
        let moving = [TerminalSample { v1: 7.7, v2: 7.3 }; 4];
        let rest = [TerminalSample { v1: 7.5, v2: 7.5 }; 4];
        let mut differed = false;
        for k in 0..200 {
            let o: [PeriodOutput; 2] = [
                w[0].period(&PeriodInput {
                    samples: &moving,
                    supply_v: 15.0,
                    diag_fault: false,
                }),
                w[1].period(&PeriodInput {
                    samples: &rest,
                    supply_v: 14.0,
                    diag_fault: false,
                }),
            ];
            let rep = PairReply {
                wings: [Reply::of(k, &o[0], 100 + k), Reply::of(k, &o[1], 200 + k)],
                accepted: 7,
                rejected: k,
            };
            let back = PairReply::from_bytes(&rep.to_bytes());
            assert_eq!(back, rep);
            assert!(same_tick(&o[0].tick, &back.wings[0]));
            assert!(same_tick(&o[1].tick, &back.wings[1]));
            assert_eq!(back.wings[1].tick_counts, 200 + k);
            differed |= back.wings[0].record.tau_d_bits != back.wings[1].record.tau_d_bits;
        }
        assert!(
            differed,
            "the two wings' inputs should give different tau_d"
        );
    }
}
