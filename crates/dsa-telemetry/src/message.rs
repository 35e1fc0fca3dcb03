//! The frame types and their contents.

use crate::error::{DecodeError, Field};
use crate::types::{BridgeMode, ControllerMode, FaultFlags, Wing, WingMask};

/// Upper bound of [`CommandKind::SetDsa::mu`] (inclusive).
pub const MU_MAX: f32 = 1.0e4;
/// Upper bound of [`CommandKind::SetDsa::r3_per_s`] (inclusive), in 1/s.
pub const R3_MAX_PER_S: f32 = 1.0e4;
/// Upper bound of [`CommandKind::SetSync::frequency_hz`] (inclusive), in Hz.
pub const SYNC_FREQUENCY_MAX_HZ: f32 = 1000.0;
/// Upper bound of [`CommandKind::SetSyncBand::chirp_duration_s`] (inclusive), s.
pub const SYNC_CHIRP_MAX_S: f32 = 1.0e4;
/// Upper bound of [`CommandKind::SetSyncBand::tones`] (inclusive; dsa-core's
/// `MULTISINE_MAX_TONES`).
pub const SYNC_MAX_TONES: u8 = 32;
/// Upper bound of [`RlParams::resistance_ohm`] (inclusive), Ω.
pub const RL_RESISTANCE_MAX_OHM: f32 = 1.0e4;
/// Upper bound of [`RlParams::inductance_h`] (inclusive), H.
pub const RL_INDUCTANCE_MAX_H: f32 = 1.0;
/// Upper bound of [`RlParams::ke_v_s_per_rad`] (inclusive), V·s/rad.
pub const RL_KE_MAX_V_S_PER_RAD: f32 = 100.0;
/// Upper bound of [`RlParams::diode_drop_v`] (inclusive), V.
pub const RL_DIODE_DROP_MAX_V: f32 = 10.0;

/// What the mapper's on-time compensation of the winding's RL rise needs to know of the
/// motor and the bridge ([`CommandKind::SetRlCompensation`]; dsa-core's
/// `mapper::RlCompensation` without the PWM period, which the receiver knows). SI units,
/// output-shaft referred; the ranges are dsa-core's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlParams {
    /// Winding (+ bridge) resistance `R`, Ω: finite, `0 < R <= 1e4`.
    pub resistance_ohm: f32,
    /// Winding inductance `L`, H: finite, `0 < L <= 1`. (The receiver's controller also
    /// requires `L/R <= (1 − duty_max)·T/2`, which the wire cannot check.)
    pub inductance_h: f32,
    /// Back-EMF constant `K_e`, V·s/rad: finite, `0 <= Ke <= 100`.
    pub ke_v_s_per_rad: f32,
    /// Body-diode drop `V_f`, V: finite, `0 <= Vf <= 10`.
    pub diode_drop_v: f32,
}

/// The waveform of the synchronous drive ([`CommandKind::SetSyncBand`]; dsa-core's
/// `sync_drive::SyncWaveform`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SyncShape {
    /// `amplitude · sin(2π frequency_hz t + phase_rad)`, wire code 0.
    Sine = 0,
    /// A linear sweep over the band, repeated every `chirp_duration_s`, wire code 1.
    Chirp = 1,
    /// `tones` Schroeder-phased sines spread evenly over the band, wire code 2.
    Multisine = 2,
}

impl SyncShape {
    /// Wire code.
    ///
    /// ```
    /// assert_eq!(dsa_telemetry::SyncShape::Chirp.code(), 1);
    /// ```
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// Shape for a wire code, `None` for unknown codes.
    ///
    /// ```
    /// use dsa_telemetry::SyncShape;
    /// assert_eq!(SyncShape::from_code(2), Some(SyncShape::Multisine));
    /// assert_eq!(SyncShape::from_code(3), None);
    /// ```
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Self::Sine),
            1 => Some(Self::Chirp),
            2 => Some(Self::Multisine),
            _ => None,
        }
    }
}

/// One wing's state over one PWM period (firmware → host), sent once per period per wing.
///
/// Float fields are sent as they are, NaN and infinities included: a non-finite value is
/// what the [`FaultFlags`] then explain, and the log should show it. Only the enum and
/// flag bytes are validated on decode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Which wing this sample describes.
    pub wing: Wing,
    /// Index of the PWM period, counted from controller start; wraps at `u32::MAX`.
    pub period_index: u32,
    /// Terminal voltage OUT1, volts (after undoing the divider).
    pub v1_v: f32,
    /// Terminal voltage OUT2, volts.
    pub v2_v: f32,
    /// Estimated wing-motor speed, rad/s.
    pub omega_est_rad_s: f32,
    /// Whether `omega_est_rad_s` is a valid estimate this period.
    pub omega_valid: bool,
    /// dSA filter output τ_D (the controller's `tau_d`).
    pub tau_d: f32,
    /// Signed duty applied for the next period, in [-1, 1]; the sign is the direction.
    pub duty: f32,
    /// Bridge state commanded for the next period.
    pub bridge: BridgeMode,
    /// Controller mode in force.
    pub controller_mode: ControllerMode,
    /// Faults seen this period.
    pub faults: FaultFlags,
    /// Measured supply voltage, volts.
    pub supply_v: f32,
}

/// A parameter or mode change (host → firmware) for one or both wings.
///
/// A decoded `Command` is always valid ([`Command::validate`] passed), so a receiver can
/// apply it whole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Wings the command applies to.
    pub wings: WingMask,
    /// What to change.
    pub kind: CommandKind,
}

/// What a [`Command`] changes. Each variant is its own frame type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CommandKind {
    /// New dSA parameters.
    SetDsa {
        /// Feedback gain μ: finite, `0 < mu <= 1e4` ([`MU_MAX`]).
        mu: f32,
        /// Filter rate r3 in 1/s: finite, `0 < r3_per_s <= 1e4` ([`R3_MAX_PER_S`]).
        r3_per_s: f32,
        /// Filter factor κ: finite, `0 < kappa < 1`.
        kappa: f32,
    },
    /// New limit of the absolute duty.
    SetDutyLimit {
        /// Largest `|duty|`: finite, `0 < duty_max < 1`.
        duty_max: f32,
    },
    /// Switch the controller mode (filter state is kept).
    SetMode {
        /// The new mode.
        mode: ControllerMode,
    },
    /// New synchronous-drive waveform `amplitude * sin(2 pi frequency_hz t + phase_rad)`.
    SetSync {
        /// Duty amplitude: finite, `0 <= amplitude <= 1`.
        amplitude: f32,
        /// Frequency in Hz: finite, `0 <= frequency_hz <= 1000` ([`SYNC_FREQUENCY_MAX_HZ`]).
        frequency_hz: f32,
        /// Phase in rad: finite.
        phase_rad: f32,
    },
    /// Turn the mapper's RL on-time compensation on (with these motor values) or off
    /// (`None`: the uncompensated mapper).
    SetRlCompensation {
        /// `Some` = on with these values, `None` = off.
        params: Option<RlParams>,
    },
    /// The synchronous drive's waveform and band (revision 1.2): a sine (then
    /// [`CommandKind::SetSync`]'s frequency applies), or a chirp / multisine over
    /// `[band_start_hz, band_end_hz]` for system identification. Amplitude and phase stay
    /// [`CommandKind::SetSync`]'s. The receiver's controller also requires a multisine's
    /// band to be increasing, which the wire does not check.
    SetSyncBand {
        /// The waveform.
        shape: SyncShape,
        /// Lowest (chirp: first) frequency, Hz: finite, `0 <= band_start_hz <= 1000`.
        band_start_hz: f32,
        /// Highest (chirp: last) frequency, Hz: finite, `0 <= band_end_hz <= 1000`.
        band_end_hz: f32,
        /// Chirp: one sweep's duration, s: finite, `0 < chirp_duration_s <= 1e4`
        /// ([`SYNC_CHIRP_MAX_S`]).
        chirp_duration_s: f32,
        /// Multisine: number of tones, `1 <= tones <= 32` ([`SYNC_MAX_TONES`]).
        tones: u8,
    },
}

impl Command {
    /// Checks every value against its documented range; `Err` names the first field that
    /// fails (in wire order). Non-finite values always fail.
    ///
    /// ```
    /// use dsa_telemetry::{Command, CommandKind, Field, WingMask};
    /// let bad = Command {
    ///     wings: WingMask::LEFT,
    ///     kind: CommandKind::SetDsa { mu: 1.0, r3_per_s: 50.0, kappa: 1.0 },
    /// };
    /// assert_eq!(bad.validate(), Err(Field::Kappa));
    /// ```
    pub fn validate(&self) -> Result<(), Field> {
        match self.kind {
            CommandKind::SetDsa {
                mu,
                r3_per_s,
                kappa,
            } => {
                check(mu.is_finite() && mu > 0.0 && mu <= MU_MAX, Field::Mu)?;
                check(
                    r3_per_s.is_finite() && r3_per_s > 0.0 && r3_per_s <= R3_MAX_PER_S,
                    Field::R3PerS,
                )?;
                check(
                    kappa.is_finite() && kappa > 0.0 && kappa < 1.0,
                    Field::Kappa,
                )
            }
            CommandKind::SetDutyLimit { duty_max } => check(
                duty_max.is_finite() && duty_max > 0.0 && duty_max < 1.0,
                Field::DutyMax,
            ),
            CommandKind::SetMode { .. } => Ok(()),
            CommandKind::SetSync {
                amplitude,
                frequency_hz,
                phase_rad,
            } => {
                check(
                    amplitude.is_finite() && (0.0..=1.0).contains(&amplitude),
                    Field::Amplitude,
                )?;
                check(
                    frequency_hz.is_finite()
                        && (0.0..=SYNC_FREQUENCY_MAX_HZ).contains(&frequency_hz),
                    Field::FrequencyHz,
                )?;
                check(phase_rad.is_finite(), Field::PhaseRad)
            }
            CommandKind::SetSyncBand {
                shape: _,
                band_start_hz,
                band_end_hz,
                chirp_duration_s,
                tones,
            } => {
                let band = |f: f32| f.is_finite() && (0.0..=SYNC_FREQUENCY_MAX_HZ).contains(&f);
                check(band(band_start_hz), Field::BandStartHz)?;
                check(band(band_end_hz), Field::BandEndHz)?;
                check(
                    chirp_duration_s.is_finite()
                        && chirp_duration_s > 0.0
                        && chirp_duration_s <= SYNC_CHIRP_MAX_S,
                    Field::ChirpDurationS,
                )?;
                check((1..=SYNC_MAX_TONES).contains(&tones), Field::Tones)
            }
            CommandKind::SetRlCompensation { params: None } => Ok(()),
            CommandKind::SetRlCompensation {
                params:
                    Some(RlParams {
                        resistance_ohm,
                        inductance_h,
                        ke_v_s_per_rad,
                        diode_drop_v,
                    }),
            } => {
                check(
                    resistance_ohm.is_finite()
                        && resistance_ohm > 0.0
                        && resistance_ohm <= RL_RESISTANCE_MAX_OHM,
                    Field::RlResistanceOhm,
                )?;
                check(
                    inductance_h.is_finite()
                        && inductance_h > 0.0
                        && inductance_h <= RL_INDUCTANCE_MAX_H,
                    Field::RlInductanceH,
                )?;
                check(
                    ke_v_s_per_rad.is_finite()
                        && (0.0..=RL_KE_MAX_V_S_PER_RAD).contains(&ke_v_s_per_rad),
                    Field::RlKeVSPerRad,
                )?;
                check(
                    diode_drop_v.is_finite() && (0.0..=RL_DIODE_DROP_MAX_V).contains(&diode_drop_v),
                    Field::RlDiodeDropV,
                )
            }
        }
    }

    /// The frame type this command is sent as.
    ///
    /// ```
    /// use dsa_telemetry::{Command, CommandKind, ControllerMode, FrameType, WingMask};
    /// let c = Command { wings: WingMask::BOTH, kind: CommandKind::SetMode { mode: ControllerMode::Off } };
    /// assert_eq!(c.frame_type(), FrameType::SetMode);
    /// ```
    pub const fn frame_type(&self) -> FrameType {
        match self.kind {
            CommandKind::SetDsa { .. } => FrameType::SetDsa,
            CommandKind::SetDutyLimit { .. } => FrameType::SetDutyLimit,
            CommandKind::SetMode { .. } => FrameType::SetMode,
            CommandKind::SetSync { .. } => FrameType::SetSync,
            CommandKind::SetRlCompensation { .. } => FrameType::SetRlCompensation,
            CommandKind::SetSyncBand { .. } => FrameType::SetSyncBand,
        }
    }
}

fn check(ok: bool, field: Field) -> Result<(), Field> {
    if ok {
        Ok(())
    } else {
        Err(field)
    }
}

/// Command bookkeeping (firmware → host), sent after each command frame and periodically.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Status {
    /// Commands accepted and applied since reset (saturating).
    pub accepted: u32,
    /// Frames received and rejected since reset (saturating), whatever the reason.
    pub rejected: u32,
    /// Sequence number of the last accepted command: the acknowledgement.
    pub last_accepted_seq: u16,
    /// Why the last rejected frame was rejected; `None` if none has been.
    pub last_reject: Option<DecodeError>,
}

/// The content of a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Message {
    /// Per-period sample of one wing (firmware → host).
    Sample(Sample),
    /// Parameter or mode change (host → firmware).
    Command(Command),
    /// Command counters and acknowledgement (firmware → host).
    Status(Status),
}

impl Message {
    /// The frame type this message is sent as.
    ///
    /// ```
    /// use dsa_telemetry::{FrameType, Message, Status};
    /// let m = Message::Status(Status { accepted: 0, rejected: 0, last_accepted_seq: 0, last_reject: None });
    /// assert_eq!(m.frame_type(), FrameType::Status);
    /// ```
    pub const fn frame_type(&self) -> FrameType {
        match self {
            Self::Sample(_) => FrameType::Sample,
            Self::Status(_) => FrameType::Status,
            Self::Command(c) => c.frame_type(),
        }
    }
}

impl From<Sample> for Message {
    fn from(s: Sample) -> Self {
        Self::Sample(s)
    }
}

impl From<Command> for Message {
    fn from(c: Command) -> Self {
        Self::Command(c)
    }
}

impl From<Status> for Message {
    fn from(s: Status) -> Self {
        Self::Status(s)
    }
}

/// A whole frame: sequence number and message. The version byte is implied ([`crate::VERSION`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Sender's sequence number; each sender counts its own frames, wrapping at `u16::MAX`.
    pub seq: u16,
    /// The content.
    pub message: Message,
}

impl Frame {
    /// A frame from a sequence number and anything convertible to a [`Message`].
    ///
    /// ```
    /// use dsa_telemetry::{Frame, Status};
    /// let f = Frame::new(3, Status { accepted: 1, rejected: 0, last_accepted_seq: 2, last_reject: None });
    /// assert_eq!(f.seq, 3);
    /// ```
    pub fn new(seq: u16, message: impl Into<Message>) -> Self {
        Self {
            seq,
            message: message.into(),
        }
    }
}

/// Frame type codes (the second payload byte) with their fixed body lengths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameType {
    /// [`Sample`], code `0x01`, 34-byte body.
    Sample = 0x01,
    /// [`Status`], code `0x02`, 12-byte body.
    Status = 0x02,
    /// [`CommandKind::SetDsa`], code `0x10`, 13-byte body.
    SetDsa = 0x10,
    /// [`CommandKind::SetDutyLimit`], code `0x11`, 5-byte body.
    SetDutyLimit = 0x11,
    /// [`CommandKind::SetMode`], code `0x12`, 2-byte body.
    SetMode = 0x12,
    /// [`CommandKind::SetSync`], code `0x13`, 13-byte body.
    SetSync = 0x13,
    /// [`CommandKind::SetRlCompensation`], code `0x14`, 18-byte body (protocol version 1,
    /// added in revision 1.1: an older receiver rejects it as an unknown type).
    SetRlCompensation = 0x14,
    /// [`CommandKind::SetSyncBand`], code `0x15`, 15-byte body (revision 1.2).
    SetSyncBand = 0x15,
}

impl FrameType {
    /// Largest body of any type (that of [`FrameType::Sample`]).
    pub const MAX_BODY_LEN: usize = 34;

    /// Every frame type, in code order.
    pub const ALL: [Self; 8] = [
        Self::Sample,
        Self::Status,
        Self::SetDsa,
        Self::SetDutyLimit,
        Self::SetMode,
        Self::SetSync,
        Self::SetRlCompensation,
        Self::SetSyncBand,
    ];

    /// Wire code.
    ///
    /// ```
    /// assert_eq!(dsa_telemetry::FrameType::SetSync.code(), 0x13);
    /// ```
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// Frame type for a wire code, `None` for unknown codes.
    ///
    /// ```
    /// use dsa_telemetry::FrameType;
    /// assert_eq!(FrameType::from_code(0x02), Some(FrameType::Status));
    /// assert_eq!(FrameType::from_code(0x03), None);
    /// ```
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0x01 => Some(Self::Sample),
            0x02 => Some(Self::Status),
            0x10 => Some(Self::SetDsa),
            0x11 => Some(Self::SetDutyLimit),
            0x12 => Some(Self::SetMode),
            0x13 => Some(Self::SetSync),
            0x14 => Some(Self::SetRlCompensation),
            0x15 => Some(Self::SetSyncBand),
            _ => None,
        }
    }

    /// Fixed body length in bytes (between the sequence number and the CRC).
    ///
    /// ```
    /// assert_eq!(dsa_telemetry::FrameType::SetMode.body_len(), 2);
    /// ```
    pub const fn body_len(self) -> usize {
        match self {
            Self::Sample => 34,
            Self::Status => 12,
            Self::SetDsa | Self::SetSync => 13,
            Self::SetDutyLimit => 5,
            Self::SetMode => 2,
            Self::SetRlCompensation => 18,
            Self::SetSyncBand => 15,
        }
    }

    /// Whether this type carries a [`Command`] (host → firmware).
    ///
    /// ```
    /// use dsa_telemetry::FrameType;
    /// assert!(FrameType::SetDsa.is_command());
    /// assert!(!FrameType::Sample.is_command());
    /// ```
    pub const fn is_command(self) -> bool {
        matches!(
            self,
            Self::SetDsa
                | Self::SetDutyLimit
                | Self::SetMode
                | Self::SetSync
                | Self::SetRlCompensation
                | Self::SetSyncBand
        )
    }
}
