//! Telemetry commands: every addressed wing's change is prepared and validated first, and
//! only when all of them are valid are they committed — a command is applied whole or not
//! at all. Rejections are counted and reported in `Status` frames.

use dsa_telemetry::{Command, DecodeError, FaultFlags, Frame, Message, Status, Wing as WingId};

use super::wing::{Change, Wing};

/// Acceptance bookkeeping of the command channel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CommandLog {
    /// Commands applied.
    pub accepted: u32,
    /// Frames rejected (bad CRC, unknown type, bad value, invalid configuration, ...).
    pub rejected: u32,
    /// Sequence number of the last applied command.
    pub last_accepted_seq: u16,
    /// Why the last rejection happened.
    pub last_reject: Option<DecodeError>,
}

impl CommandLog {
    /// The `Status` message for the host.
    pub fn status(&self) -> Status {
        Status {
            accepted: self.accepted,
            rejected: self.rejected,
            last_accepted_seq: self.last_accepted_seq,
            last_reject: self.last_reject,
        }
    }

    /// The fault bits of the command channel for every telemetry sample:
    /// `BAD_COMMAND_OVERFLOW` (bit 7) once the rejected counter has saturated (it no longer
    /// counts, so the host cannot see further rejections in `Status`).
    pub fn fault_flags(&self) -> FaultFlags {
        if self.rejected == u32::MAX {
            FaultFlags::BAD_COMMAND_OVERFLOW
        } else {
            FaultFlags::NONE
        }
    }

    /// Counts a frame the decoder refused.
    pub fn reject(&mut self, e: DecodeError) {
        self.rejected = self.rejected.saturating_add(1);
        self.last_reject = Some(e);
    }
}

/// Outcome of one decoded frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// A command was applied.
    Applied,
    /// Refused (counted in the log); nothing changed.
    Rejected,
    /// Not a command (a host never sends samples or status); ignored and counted.
    Ignored,
}

/// Validates `cmd` against every wing it names and commits only if all are valid.
/// `wings[0]` is the left wing, `wings[1]` the right one.
pub fn apply(wings: &mut [Wing; 2], log: &mut CommandLog, frame: &Frame) -> Outcome {
    let cmd: Command = match frame.message {
        Message::Command(c) => c,
        Message::Sample(_) | Message::Status(_) => {
            log.rejected = log.rejected.saturating_add(1);
            return Outcome::Ignored;
        }
    };
    if let Err(field) = cmd.validate() {
        log.reject(DecodeError::OutOfRange { field });
        return Outcome::Rejected;
    }
    let ids = [WingId::Left, WingId::Right];
    let mut changes: [Option<Change>; 2] = [None, None];
    for (i, id) in ids.iter().enumerate() {
        if cmd.wings.contains(*id) {
            match wings[i].prepare(&cmd.kind) {
                Ok(c) => changes[i] = Some(c),
                Err(_) => {
                    // The values passed the wire's ranges but not the controller's
                    // validation (e.g. an off window too short for the sample burst).
                    log.rejected = log.rejected.saturating_add(1);
                    log.last_reject = None;
                    return Outcome::Rejected;
                }
            }
        }
    }
    for (w, c) in wings.iter_mut().zip(changes) {
        if let Some(c) = c {
            w.commit(c);
        }
    }
    log.accepted = log.accepted.saturating_add(1);
    log.last_accepted_seq = frame.seq;
    Outcome::Applied
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::boot_wing;
    use dsa_core::controller::Mode;
    use dsa_telemetry::{CommandKind, ControllerMode, WingMask};

    fn wings() -> [Wing; 2] {
        [
            boot_wing(2000, Mode::Async).unwrap(),
            boot_wing(2000, Mode::Async).unwrap(),
        ]
    }

    #[test]
    fn valid_command_reaches_both_wings() {
        let mut w = wings();
        let mut log = CommandLog::default();
        let f = Frame::new(
            9,
            Command {
                wings: WingMask::BOTH,
                kind: CommandKind::SetDsa {
                    mu: 100.0,
                    r3_per_s: 50.0,
                    kappa: 0.4,
                },
            },
        );
        assert_eq!(apply(&mut w, &mut log, &f), Outcome::Applied);
        for x in &w {
            assert_eq!(x.controller().config().dsa().mu(), 100.0);
            assert_eq!(x.controller().config().dsa().kappa(), 0.4);
        }
        assert_eq!((log.accepted, log.last_accepted_seq), (1, 9));
        let f = Frame::new(
            10,
            Command {
                wings: WingMask::LEFT,
                kind: CommandKind::SetMode {
                    mode: ControllerMode::Off,
                },
            },
        );
        assert_eq!(apply(&mut w, &mut log, &f), Outcome::Applied);
        assert_eq!(w[0].controller().mode(), Mode::Off);
        assert_eq!(w[1].controller().mode(), Mode::Async);
    }

    // SetRlCompensation: the boot default is on with dsa-core's DEFAULT (period 1/pwm_hz);
    // off and on again reach the addressed wings only; a value dsa-core refuses (here
    // L/R = 111 µs > (1 − 0.7)·500 µs/2 = 75 µs, in the wire's range) changes neither wing,
    // and a duty limit that would break L/R ≤ (1 − duty_max)T/2 with compensation on is
    // refused while it is on and accepted once it is off.
    #[test]
    fn rl_compensation_command_is_all_or_nothing() {
        use dsa_core::mapper::RlCompensation;
        use dsa_telemetry::RlParams;
        let mut w = wings();
        let mut log = CommandLog::default();
        let boot = RlCompensation {
            period_s: 1.0 / 2000.0,
            ..RlCompensation::DEFAULT
        };
        for x in &w {
            assert_eq!(x.controller().config().mapper().rl_compensation, Some(boot));
        }
        let rl = |params| Command {
            wings: WingMask::LEFT,
            kind: CommandKind::SetRlCompensation { params },
        };
        let off = Frame::new(1, rl(None));
        assert_eq!(apply(&mut w, &mut log, &off), Outcome::Applied);
        assert_eq!(w[0].controller().config().mapper().rl_compensation, None);
        assert_eq!(
            w[1].controller().config().mapper().rl_compensation,
            Some(boot)
        );
        let p = RlParams {
            resistance_ohm: 4.5,
            inductance_h: 90e-6,
            ke_v_s_per_rad: 0.02,
            diode_drop_v: 0.7,
        };
        let on = Frame::new(2, rl(Some(p)));
        assert_eq!(apply(&mut w, &mut log, &on), Outcome::Applied);
        let got = w[0].controller().config().mapper().rl_compensation.unwrap();
        assert_eq!(
            (got.resistance_ohm, got.inductance_h, got.ke_v_s_per_rad),
            (4.5, 90e-6, 0.02)
        );
        assert_eq!((got.diode_drop_v, got.period_s), (0.7, 5e-4));
        let before = [*w[0].controller().config(), *w[1].controller().config()];
        let too_slow = Command {
            wings: WingMask::BOTH,
            kind: CommandKind::SetRlCompensation {
                params: Some(RlParams {
                    inductance_h: 1e-3,
                    ..p
                }),
            },
        };
        assert_eq!(too_slow.validate(), Ok(()));
        assert_eq!(
            apply(&mut w, &mut log, &Frame::new(3, too_slow)),
            Outcome::Rejected
        );
        assert_eq!(
            [*w[0].controller().config(), *w[1].controller().config()],
            before
        );
        let duty = |d| Command {
            wings: WingMask::RIGHT,
            kind: CommandKind::SetDutyLimit { duty_max: d },
        };
        // Right wing at 300 µH: L/R = 33.3 µs; duty 0.9 needs L/R ≤ 25 µs (the estimator's
        // burst alone allows up to 0.91).
        let slow = Command {
            wings: WingMask::RIGHT,
            kind: CommandKind::SetRlCompensation {
                params: Some(RlParams {
                    resistance_ohm: 9.0,
                    inductance_h: 300e-6,
                    ke_v_s_per_rad: 0.0157,
                    diode_drop_v: 0.8,
                }),
            },
        };
        assert_eq!(
            apply(&mut w, &mut log, &Frame::new(4, slow)),
            Outcome::Applied
        );
        let before = [*w[0].controller().config(), *w[1].controller().config()];
        assert_eq!(
            apply(&mut w, &mut log, &Frame::new(5, duty(0.9))),
            Outcome::Rejected
        );
        assert_eq!(
            [*w[0].controller().config(), *w[1].controller().config()],
            before
        );
        let right_off = Command {
            wings: WingMask::RIGHT,
            kind: CommandKind::SetRlCompensation { params: None },
        };
        assert_eq!(
            apply(&mut w, &mut log, &Frame::new(6, right_off)),
            Outcome::Applied
        );
        assert_eq!(
            apply(&mut w, &mut log, &Frame::new(7, duty(0.9))),
            Outcome::Applied
        );
        assert_eq!(w[1].controller().config().mapper().duty_max, 0.9);
        assert_eq!((log.accepted, log.rejected), (5, 2));
        assert_eq!(log.last_accepted_seq, 7);
    }

    #[test]
    fn saturated_reject_counter_sets_bit_7() {
        let mut log = CommandLog {
            rejected: u32::MAX - 1,
            ..CommandLog::default()
        };
        assert_eq!(log.fault_flags(), FaultFlags::NONE);
        log.reject(DecodeError::Crc);
        assert_eq!(log.rejected, u32::MAX);
        assert_eq!(log.fault_flags(), FaultFlags::BAD_COMMAND_OVERFLOW);
        assert_eq!(log.fault_flags().bits(), 1 << 7);
        log.reject(DecodeError::Crc);
        assert_eq!(log.fault_flags(), FaultFlags::BAD_COMMAND_OVERFLOW);
        // A non-command frame counts too.
        let mut log = CommandLog {
            rejected: u32::MAX - 1,
            ..CommandLog::default()
        };
        let mut w = wings();
        let f = Frame::new(0, Message::Status(log.status()));
        assert_eq!(apply(&mut w, &mut log, &f), Outcome::Ignored);
        assert_eq!(log.fault_flags(), FaultFlags::BAD_COMMAND_OVERFLOW);
    }

    #[test]
    fn invalid_command_changes_nothing() {
        let mut w = wings();
        let before = *w[0].controller().config();
        let mut log = CommandLog::default();
        // Out of the wire's range.
        let f = Frame::new(
            1,
            Command {
                wings: WingMask::BOTH,
                kind: CommandKind::SetDsa {
                    mu: 100.0,
                    r3_per_s: 50.0,
                    kappa: 1.5,
                },
            },
        );
        assert_eq!(apply(&mut w, &mut log, &f), Outcome::Rejected);
        // In the wire's range, but a duty limit of 0.99 leaves no off window for the
        // synchronised sample burst at 2 kHz: the controller's validation refuses it.
        let f = Frame::new(
            2,
            Command {
                wings: WingMask::BOTH,
                kind: CommandKind::SetDutyLimit { duty_max: 0.99 },
            },
        );
        assert_eq!(apply(&mut w, &mut log, &f), Outcome::Rejected);
        assert_eq!(*w[0].controller().config(), before);
        assert_eq!(*w[1].controller().config(), before);
        assert_eq!((log.accepted, log.rejected), (0, 2));
    }

    // SetSyncBand (protocol revision 1.2): a chirp reaches the controller's sync drive
    // with its band, amplitude and frequency kept from SetSync; a multisine whose band
    // decreases passes the wire's ranges but not dsa-core's validation, and changes nothing.
    #[test]
    fn sync_band_sets_the_waveform() {
        use dsa_core::sync_drive::SyncWaveform;
        use dsa_telemetry::SyncShape;
        let mut w = wings();
        let mut log = CommandLog::default();
        let before = *w[0].controller().config().sync();
        let band = |shape, start, end| {
            Frame::new(
                3,
                Command {
                    wings: WingMask::LEFT,
                    kind: CommandKind::SetSyncBand {
                        shape,
                        band_start_hz: start,
                        band_end_hz: end,
                        chirp_duration_s: 2.0,
                        tones: 8,
                    },
                },
            )
        };
        assert_eq!(
            apply(&mut w, &mut log, &band(SyncShape::Chirp, 5.0, 40.0)),
            Outcome::Applied
        );
        let s = *w[0].controller().config().sync();
        assert_eq!(s.waveform, SyncWaveform::Chirp);
        assert_eq!(
            (s.band_start_hz, s.band_end_hz, s.chirp_duration_s, s.tones),
            (5.0, 40.0, 2.0, 8)
        );
        assert_eq!(
            (s.amplitude, s.frequency_hz),
            (before.amplitude, before.frequency_hz)
        );
        assert_eq!(*w[1].controller().config().sync(), before);
        let chirp = *w[0].controller().config();
        assert_eq!(
            apply(&mut w, &mut log, &band(SyncShape::Multisine, 40.0, 5.0)),
            Outcome::Rejected
        );
        assert_eq!(*w[0].controller().config(), chirp);
    }
}
