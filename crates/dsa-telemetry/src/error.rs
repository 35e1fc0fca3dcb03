//! Error types: why a frame was rejected, and why one could not be encoded.

use core::fmt;

/// A body field that can hold an invalid value, named in [`DecodeError::OutOfRange`] and
/// [`EncodeError::Invalid`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Field {
    /// `Sample` wing id (wire code 1).
    Wing = 1,
    /// `Sample` estimate-valid flag (wire code 2).
    OmegaValid = 2,
    /// `Sample` bridge mode (wire code 3).
    BridgeMode = 3,
    /// `Sample` controller mode (wire code 4).
    ControllerMode = 4,
    /// Command wing mask (wire code 5).
    WingMask = 5,
    /// `SetDsa::mu` (wire code 6).
    Mu = 6,
    /// `SetDsa::r3_per_s` (wire code 7).
    R3PerS = 7,
    /// `SetDsa::kappa` (wire code 8).
    Kappa = 8,
    /// `SetDutyLimit::duty_max` (wire code 9).
    DutyMax = 9,
    /// `SetMode::mode` (wire code 10).
    Mode = 10,
    /// `SetSync::amplitude` (wire code 11).
    Amplitude = 11,
    /// `SetSync::frequency_hz` (wire code 12).
    FrequencyHz = 12,
    /// `SetSync::phase_rad` (wire code 13).
    PhaseRad = 13,
    /// `Status` last-reject code and detail (wire code 14).
    LastReject = 14,
    /// `SetRlCompensation` on/off byte (wire code 15).
    RlEnabled = 15,
    /// `SetRlCompensation::resistance_ohm` (wire code 16).
    RlResistanceOhm = 16,
    /// `SetRlCompensation::inductance_h` (wire code 17).
    RlInductanceH = 17,
    /// `SetRlCompensation::ke_v_s_per_rad` (wire code 18).
    RlKeVSPerRad = 18,
    /// `SetRlCompensation::diode_drop_v` (wire code 19).
    RlDiodeDropV = 19,
    /// `SetSyncBand::shape` (wire code 20; revision 1.2).
    SyncShape = 20,
    /// `SetSyncBand::band_start_hz` (wire code 21).
    BandStartHz = 21,
    /// `SetSyncBand::band_end_hz` (wire code 22).
    BandEndHz = 22,
    /// `SetSyncBand::chirp_duration_s` (wire code 23).
    ChirpDurationS = 23,
    /// `SetSyncBand::tones` (wire code 24).
    Tones = 24,
}

impl Field {
    /// Every field, in wire-code order.
    pub const ALL: [Self; 24] = [
        Self::Wing,
        Self::OmegaValid,
        Self::BridgeMode,
        Self::ControllerMode,
        Self::WingMask,
        Self::Mu,
        Self::R3PerS,
        Self::Kappa,
        Self::DutyMax,
        Self::Mode,
        Self::Amplitude,
        Self::FrequencyHz,
        Self::PhaseRad,
        Self::LastReject,
        Self::RlEnabled,
        Self::RlResistanceOhm,
        Self::RlInductanceH,
        Self::RlKeVSPerRad,
        Self::RlDiodeDropV,
        Self::SyncShape,
        Self::BandStartHz,
        Self::BandEndHz,
        Self::ChirpDurationS,
        Self::Tones,
    ];

    /// The field's name as written in the docs and in the Rust structs.
    ///
    /// ```
    /// assert_eq!(dsa_telemetry::Field::R3PerS.name(), "r3_per_s");
    /// ```
    pub const fn name(self) -> &'static str {
        match self {
            Self::Wing => "wing",
            Self::OmegaValid => "omega_valid",
            Self::BridgeMode => "bridge",
            Self::ControllerMode => "controller_mode",
            Self::WingMask => "wings",
            Self::Mu => "mu",
            Self::R3PerS => "r3_per_s",
            Self::Kappa => "kappa",
            Self::DutyMax => "duty_max",
            Self::Mode => "mode",
            Self::Amplitude => "amplitude",
            Self::FrequencyHz => "frequency_hz",
            Self::PhaseRad => "phase_rad",
            Self::LastReject => "last_reject",
            Self::RlEnabled => "enabled",
            Self::RlResistanceOhm => "resistance_ohm",
            Self::RlInductanceH => "inductance_h",
            Self::RlKeVSPerRad => "ke_v_s_per_rad",
            Self::RlDiodeDropV => "diode_drop_v",
            Self::SyncShape => "shape",
            Self::BandStartHz => "band_start_hz",
            Self::BandEndHz => "band_end_hz",
            Self::ChirpDurationS => "chirp_duration_s",
            Self::Tones => "tones",
        }
    }

    /// What a valid value of the field is, in words.
    ///
    /// ```
    /// assert_eq!(dsa_telemetry::Field::Kappa.requirement(), "finite, 0 < kappa < 1");
    /// ```
    pub const fn requirement(self) -> &'static str {
        match self {
            Self::Wing => "0 (left) or 1 (right)",
            Self::OmegaValid => "0 or 1",
            Self::BridgeMode => "0 coast, 1 forward, 2 reverse or 3 brake",
            Self::ControllerMode | Self::Mode => "0 off, 1 async or 2 sync",
            Self::WingMask => "1 left, 2 right or 3 both",
            Self::Mu => "finite, 0 < mu <= 1e4",
            Self::R3PerS => "finite, 0 < r3_per_s <= 1e4",
            Self::Kappa => "finite, 0 < kappa < 1",
            Self::DutyMax => "finite, 0 < duty_max < 1",
            Self::Amplitude => "finite, 0 <= amplitude <= 1",
            Self::FrequencyHz => "finite, 0 <= frequency_hz <= 1000",
            Self::PhaseRad => "finite",
            Self::LastReject => "a known reject code with a known detail",
            Self::RlEnabled => "0 off or 1 on",
            Self::RlResistanceOhm => "finite, 0 < resistance_ohm <= 1e4 (0 when off)",
            Self::RlInductanceH => "finite, 0 < inductance_h <= 1 (0 when off)",
            Self::RlKeVSPerRad => "finite, 0 <= ke_v_s_per_rad <= 100 (0 when off)",
            Self::RlDiodeDropV => "finite, 0 <= diode_drop_v <= 10 (0 when off)",
            Self::SyncShape => "0 sine, 1 chirp or 2 multisine",
            Self::BandStartHz => "finite, 0 <= band_start_hz <= 1000",
            Self::BandEndHz => "finite, 0 <= band_end_hz <= 1000",
            Self::ChirpDurationS => "finite, 0 < chirp_duration_s <= 1e4",
            Self::Tones => "1 <= tones <= 32",
        }
    }

    /// Wire code, used in [`crate::Status`] to report the field of the last reject.
    ///
    /// ```
    /// assert_eq!(dsa_telemetry::Field::Mu.code(), 6);
    /// ```
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// Field for a wire code, `None` for 0 or any code above 24.
    ///
    /// ```
    /// use dsa_telemetry::Field;
    /// assert_eq!(Field::from_code(8), Some(Field::Kappa));
    /// assert_eq!(Field::from_code(0), None);
    /// ```
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            1 => Some(Self::Wing),
            2 => Some(Self::OmegaValid),
            3 => Some(Self::BridgeMode),
            4 => Some(Self::ControllerMode),
            5 => Some(Self::WingMask),
            6 => Some(Self::Mu),
            7 => Some(Self::R3PerS),
            8 => Some(Self::Kappa),
            9 => Some(Self::DutyMax),
            10 => Some(Self::Mode),
            11 => Some(Self::Amplitude),
            12 => Some(Self::FrequencyHz),
            13 => Some(Self::PhaseRad),
            14 => Some(Self::LastReject),
            15 => Some(Self::RlEnabled),
            16 => Some(Self::RlResistanceOhm),
            17 => Some(Self::RlInductanceH),
            18 => Some(Self::RlKeVSPerRad),
            19 => Some(Self::RlDiodeDropV),
            20 => Some(Self::SyncShape),
            21 => Some(Self::BandStartHz),
            22 => Some(Self::BandEndHz),
            23 => Some(Self::ChirpDurationS),
            24 => Some(Self::Tones),
            _ => None,
        }
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a received frame was rejected. A frame is either returned whole and validated, or
/// not at all with one of these.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DecodeError {
    /// The frame was longer than the decoder's buffer; bytes up to the next `0x00` were
    /// dropped.
    Overflow,
    /// Malformed COBS: the frame ended inside a block.
    Cobs,
    /// Fewer bytes than a header and a CRC.
    TooShort,
    /// The CRC-16 over the payload does not match the one received.
    Crc,
    /// The version byte is not [`crate::VERSION`].
    UnknownVersion {
        /// The version received.
        version: u8,
    },
    /// The type byte names no frame type.
    UnknownType {
        /// The type code received.
        frame_type: u8,
    },
    /// The body length is not the fixed length of its frame type.
    WrongLength {
        /// The type code of the frame.
        frame_type: u8,
    },
    /// A field holds a value outside its valid range (see [`Field::requirement`]).
    OutOfRange {
        /// The offending field.
        field: Field,
    },
}

impl DecodeError {
    /// The `[code, detail]` pair with which [`crate::Status`] reports this error.
    ///
    /// Codes: 1 overflow, 2 COBS, 3 too short, 4 CRC (detail 0 for these), 5 unknown
    /// version, 6 unknown type, 7 wrong length (detail = the version or type code),
    /// 8 out of range (detail = [`Field::code`]). Code 0 means "no reject".
    ///
    /// ```
    /// use dsa_telemetry::{DecodeError, Field};
    /// assert_eq!(DecodeError::OutOfRange { field: Field::Mu }.to_wire(), [8, 6]);
    /// assert_eq!(DecodeError::Crc.to_wire(), [4, 0]);
    /// ```
    pub const fn to_wire(self) -> [u8; 2] {
        match self {
            Self::Overflow => [1, 0],
            Self::Cobs => [2, 0],
            Self::TooShort => [3, 0],
            Self::Crc => [4, 0],
            Self::UnknownVersion { version } => [5, version],
            Self::UnknownType { frame_type } => [6, frame_type],
            Self::WrongLength { frame_type } => [7, frame_type],
            Self::OutOfRange { field } => [8, field.code()],
        }
    }

    /// Inverse of [`DecodeError::to_wire`]: `Ok(None)` for code 0 (with detail 0),
    /// `Ok(Some(_))` for a known pair, and for anything else the error a `Status` frame
    /// carrying it is rejected with, `OutOfRange { field: Field::LastReject }`.
    ///
    /// ```
    /// use dsa_telemetry::DecodeError;
    /// use dsa_telemetry::Field;
    /// assert_eq!(DecodeError::from_wire([4, 0]), Ok(Some(DecodeError::Crc)));
    /// assert_eq!(DecodeError::from_wire([0, 0]), Ok(None));
    /// assert_eq!(
    ///     DecodeError::from_wire([9, 0]),
    ///     Err(DecodeError::OutOfRange { field: Field::LastReject })
    /// );
    /// ```
    pub const fn from_wire(pair: [u8; 2]) -> Result<Option<Self>, Self> {
        const BAD: DecodeError = DecodeError::OutOfRange {
            field: Field::LastReject,
        };
        let [code, detail] = pair;
        match (code, detail) {
            (0, 0) => Ok(None),
            (1, 0) => Ok(Some(Self::Overflow)),
            (2, 0) => Ok(Some(Self::Cobs)),
            (3, 0) => Ok(Some(Self::TooShort)),
            (4, 0) => Ok(Some(Self::Crc)),
            (5, version) => Ok(Some(Self::UnknownVersion { version })),
            (6, frame_type) => Ok(Some(Self::UnknownType { frame_type })),
            (7, frame_type) => Ok(Some(Self::WrongLength { frame_type })),
            (8, code) => match Field::from_code(code) {
                Some(field) => Ok(Some(Self::OutOfRange { field })),
                None => Err(BAD),
            },
            _ => Err(BAD),
        }
    }
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Overflow => f.write_str("frame longer than the decoder buffer"),
            Self::Cobs => f.write_str("malformed COBS framing"),
            Self::TooShort => f.write_str("frame shorter than header and CRC"),
            Self::Crc => f.write_str("CRC mismatch"),
            Self::UnknownVersion { version } => write!(f, "unknown protocol version {version}"),
            Self::UnknownType { frame_type } => write!(f, "unknown frame type 0x{frame_type:02x}"),
            Self::WrongLength { frame_type } => {
                write!(f, "wrong body length for frame type 0x{frame_type:02x}")
            }
            Self::OutOfRange { field } => write!(
                f,
                "{} out of range (requires {})",
                field.name(),
                field.requirement()
            ),
        }
    }
}

impl core::error::Error for DecodeError {}

/// Why a frame could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EncodeError {
    /// The output buffer is too small; `needed` bytes would have sufficed.
    BufferTooSmall {
        /// Bytes the frame needs.
        needed: usize,
    },
    /// A command field is out of range; the receiver would reject it, so it is not sent.
    Invalid {
        /// The offending field.
        field: Field,
    },
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::BufferTooSmall { needed } => {
                write!(f, "output buffer too small: {needed} bytes needed")
            }
            Self::Invalid { field } => write!(
                f,
                "{} out of range (requires {})",
                field.name(),
                field.requirement()
            ),
        }
    }
}

impl core::error::Error for EncodeError {}
