//! Telemetry and command frames shared by the dsa-wing firmware and the host simulator.
//!
//! The crate is `no_std` and never allocates: it builds for the STM32G4 firmware
//! (`thumbv7em-none-eabihf`) and for the host alike. Every encode and decode path is
//! panic-free (the crate denies `indexing_slicing`, `unwrap`, `expect` and `panic` outside
//! tests) and runs in time bounded by the buffer length.
//!
//! # Wire format (version [`VERSION`])
//! A *payload* is
//!
//! ```text
//! [version u8][type u8][seq u16 LE][body ...][crc u16 LE]
//! ```
//!
//! where the CRC is CRC-16/IBM-3740 (also called CRC-16/CCITT-FALSE: polynomial 0x1021,
//! initial value 0xFFFF, no reflection, no final XOR) over every byte before it. All
//! multi-byte fields are little-endian, floats are IEEE-754 `f32` bit patterns. The
//! payload is COBS-stuffed (see [`cobs`]) and terminated by a single `0x00` byte, so a
//! receiver resynchronises at the next `0x00` after any garbage. `docs/telemetry.md`
//! gives every body byte by byte.
//!
//! # Example
//! ```
//! use dsa_telemetry::{
//!     encode_into, Command, CommandKind, Decoder, Frame, Message, WingMask, MAX_FRAME_LEN,
//! };
//!
//! let cmd = Command {
//!     wings: WingMask::BOTH,
//!     kind: CommandKind::SetDutyLimit { duty_max: 0.8 },
//! };
//! let frame = Frame::new(7, Message::Command(cmd));
//! let mut wire = [0u8; MAX_FRAME_LEN];
//! let n = encode_into(&frame, &mut wire).unwrap();
//!
//! let mut rx: Decoder<{ dsa_telemetry::MAX_PAYLOAD_LEN }> = Decoder::new();
//! let got: Vec<_> = rx.feed(&wire[..n]).collect();
//! assert_eq!(got, [Ok(frame)]);
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![cfg_attr(
    not(test),
    deny(
        clippy::indexing_slicing,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

pub mod cobs;
mod decoder;
mod error;
mod message;
mod types;
mod wire;

pub use decoder::{Decoder, Feed};
pub use error::{DecodeError, EncodeError, Field};
pub use message::{
    Command, CommandKind, Frame, FrameType, Message, RlParams, Sample, Status, SyncShape, MU_MAX,
    R3_MAX_PER_S, RL_DIODE_DROP_MAX_V, RL_INDUCTANCE_MAX_H, RL_KE_MAX_V_S_PER_RAD,
    RL_RESISTANCE_MAX_OHM, SYNC_CHIRP_MAX_S, SYNC_FREQUENCY_MAX_HZ, SYNC_MAX_TONES,
};
pub use types::{BridgeMode, ControllerMode, FaultFlags, Wing, WingMask};
pub use wire::{checksum, decode_payload, encode_into, encode_payload};

/// Protocol version carried in the first payload byte. A receiver rejects any other value
/// with [`DecodeError::UnknownVersion`]; a change of any body layout, type code, range or
/// the CRC bumps it. A *new* frame type does not (an older receiver rejects it as
/// [`DecodeError::UnknownType`] and applies nothing; every existing frame is unchanged):
/// revision 1.1 of version 1 added [`FrameType::SetRlCompensation`] (`0x14`) and field
/// codes 15–19, revision 1.2 [`FrameType::SetSyncBand`] (`0x15`) and field codes 20–24.
///
/// ```
/// assert_eq!(dsa_telemetry::VERSION, 1);
/// ```
pub const VERSION: u8 = 1;

/// Bytes before the body: version, type, and the `u16` sequence number.
///
/// ```
/// assert_eq!(dsa_telemetry::HEADER_LEN, 4);
/// ```
pub const HEADER_LEN: usize = 4;

/// Bytes of the trailing CRC-16.
///
/// ```
/// assert_eq!(dsa_telemetry::CRC_LEN, 2);
/// ```
pub const CRC_LEN: usize = 2;

/// Longest unstuffed payload of any frame type: header, the largest body
/// ([`Sample`], 34 bytes) and the CRC.
///
/// ```
/// assert_eq!(dsa_telemetry::MAX_PAYLOAD_LEN, 40);
/// ```
pub const MAX_PAYLOAD_LEN: usize = HEADER_LEN + FrameType::MAX_BODY_LEN + CRC_LEN;

/// Longest frame on the wire: the COBS-stuffed [`MAX_PAYLOAD_LEN`] plus the `0x00`
/// terminator. A buffer of this size always suffices for [`encode_into`].
///
/// ```
/// // 40 payload bytes need one COBS code byte (a block holds up to 254), plus the 0x00.
/// assert_eq!(dsa_telemetry::MAX_FRAME_LEN, 42);
/// ```
pub const MAX_FRAME_LEN: usize = cobs::max_encoded_len(MAX_PAYLOAD_LEN) + 1;
