//! Helpers shared by the integration tests: an independent bitwise CRC, a hand-written
//! payload builder (so tests can send what the encoder refuses to), and proptest
//! strategies for valid frames.
#![allow(dead_code)] // each test binary uses a different subset

use dsa_telemetry::{
    cobs, encode_into, BridgeMode, Command, CommandKind, ControllerMode, DecodeError, FaultFlags,
    Field, Frame, Message, RlParams, Sample, Status, SyncShape, Wing, WingMask, MAX_FRAME_LEN,
};
use proptest::prelude::*;

/// CRC-16/IBM-3740 computed bit by bit from its definition (poly 0x1021, init 0xFFFF,
/// MSB first, no reflection, no final XOR), independently of the `crc` crate's tables.
pub fn reference_crc(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// A payload `[version][type][seq LE][body][crc LE]` written by hand with a correct CRC.
pub fn raw_payload(version: u8, frame_type: u8, seq: u16, body: &[u8]) -> Vec<u8> {
    let mut p = vec![version, frame_type];
    p.extend_from_slice(&seq.to_le_bytes());
    p.extend_from_slice(body);
    let crc = reference_crc(&p);
    p.extend_from_slice(&crc.to_le_bytes());
    p
}

/// COBS-stuffs a payload and appends the terminator.
pub fn stuff(payload: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; cobs::max_encoded_len(payload.len()) + 1];
    let n = cobs::encode(payload, &mut out).expect("sized by max_encoded_len");
    out[n] = 0;
    out.truncate(n + 1);
    out
}

/// The wire bytes of a valid frame.
pub fn wire(frame: &Frame) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME_LEN];
    let n = encode_into(frame, &mut out).expect("valid frame encodes");
    out[..n].to_vec()
}

/// Little-endian bytes of a list of f32.
pub fn f32s(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

pub fn any_wing() -> impl Strategy<Value = Wing> {
    prop_oneof![Just(Wing::Left), Just(Wing::Right)]
}

pub fn any_mask() -> impl Strategy<Value = WingMask> {
    prop_oneof![
        Just(WingMask::LEFT),
        Just(WingMask::RIGHT),
        Just(WingMask::BOTH)
    ]
}

pub fn any_controller_mode() -> impl Strategy<Value = ControllerMode> {
    prop_oneof![
        Just(ControllerMode::Off),
        Just(ControllerMode::Async),
        Just(ControllerMode::Sync)
    ]
}

pub fn any_bridge() -> impl Strategy<Value = BridgeMode> {
    prop_oneof![
        Just(BridgeMode::Coast),
        Just(BridgeMode::Forward),
        Just(BridgeMode::Reverse),
        Just(BridgeMode::Brake)
    ]
}

/// Any f32 bit pattern, NaNs and infinities included (samples carry them verbatim).
pub fn any_f32_bits() -> impl Strategy<Value = f32> {
    any::<u32>().prop_map(f32::from_bits)
}

pub fn any_sample() -> impl Strategy<Value = Sample> {
    (
        (any_wing(), any::<u32>(), any_f32_bits(), any_f32_bits()),
        (
            any_f32_bits(),
            any::<bool>(),
            any_f32_bits(),
            any_f32_bits(),
        ),
        (
            any_bridge(),
            any_controller_mode(),
            any::<u16>(),
            any_f32_bits(),
        ),
    )
        .prop_map(
            |(
                (wing, period_index, v1_v, v2_v),
                (omega_est_rad_s, omega_valid, tau_d, duty),
                (bridge, controller_mode, faults, supply_v),
            )| Sample {
                wing,
                period_index,
                v1_v,
                v2_v,
                omega_est_rad_s,
                omega_valid,
                tau_d,
                duty,
                bridge,
                controller_mode,
                faults: FaultFlags::from_bits_retain(faults),
                supply_v,
            },
        )
}

pub fn any_reject() -> impl Strategy<Value = Option<DecodeError>> {
    prop_oneof![
        Just(None),
        Just(Some(DecodeError::Overflow)),
        Just(Some(DecodeError::Cobs)),
        Just(Some(DecodeError::TooShort)),
        Just(Some(DecodeError::Crc)),
        any::<u8>().prop_map(|version| Some(DecodeError::UnknownVersion { version })),
        any::<u8>().prop_map(|frame_type| Some(DecodeError::UnknownType { frame_type })),
        any::<u8>().prop_map(|frame_type| Some(DecodeError::WrongLength { frame_type })),
        proptest::sample::select(Field::ALL.to_vec())
            .prop_map(|field| Some(DecodeError::OutOfRange { field })),
    ]
}

pub fn any_status() -> impl Strategy<Value = Status> {
    (any::<u32>(), any::<u32>(), any::<u16>(), any_reject()).prop_map(
        |(accepted, rejected, last_accepted_seq, last_reject)| Status {
            accepted,
            rejected,
            last_accepted_seq,
            last_reject,
        },
    )
}

/// Command values drawn from inside each documented range, bounds included where the
/// range includes them.
pub fn any_command() -> impl Strategy<Value = Command> {
    let kind = prop_oneof![
        (
            prop_oneof![f32::MIN_POSITIVE..=1.0e4f32, Just(1.0e4f32)],
            prop_oneof![f32::MIN_POSITIVE..=1.0e4f32, Just(1.0e4f32)],
            f32::MIN_POSITIVE..1.0f32,
        )
            .prop_map(|(mu, r3_per_s, kappa)| CommandKind::SetDsa {
                mu,
                r3_per_s,
                kappa
            }),
        (f32::MIN_POSITIVE..1.0f32).prop_map(|duty_max| CommandKind::SetDutyLimit { duty_max }),
        any_controller_mode().prop_map(|mode| CommandKind::SetMode { mode }),
        (
            prop_oneof![0.0f32..=1.0f32, Just(0.0f32), Just(1.0f32)],
            prop_oneof![0.0f32..=1000.0f32, Just(1000.0f32)],
            -1.0e6f32..1.0e6f32,
        )
            .prop_map(
                |(amplitude, frequency_hz, phase_rad)| CommandKind::SetSync {
                    amplitude,
                    frequency_hz,
                    phase_rad
                }
            ),
        (
            0u8..3,
            prop_oneof![0.0f32..=1000.0f32, Just(0.0f32), Just(1000.0f32)],
            prop_oneof![0.0f32..=1000.0f32, Just(1000.0f32)],
            prop_oneof![f32::MIN_POSITIVE..=1.0e4f32, Just(1.0e4f32)],
            1u8..=32,
        )
            .prop_map(
                |(shape, band_start_hz, band_end_hz, chirp_duration_s, tones)| {
                    CommandKind::SetSyncBand {
                        shape: SyncShape::from_code(shape).unwrap_or(SyncShape::Sine),
                        band_start_hz,
                        band_end_hz,
                        chirp_duration_s,
                        tones,
                    }
                }
            ),
        Just(CommandKind::SetRlCompensation { params: None }),
        (
            prop_oneof![f32::MIN_POSITIVE..=1.0e4f32, Just(1.0e4f32)],
            prop_oneof![f32::MIN_POSITIVE..=1.0f32, Just(1.0f32)],
            prop_oneof![0.0f32..=100.0f32, Just(0.0f32), Just(100.0f32)],
            prop_oneof![0.0f32..=10.0f32, Just(0.0f32), Just(10.0f32)],
        )
            .prop_map(
                |(resistance_ohm, inductance_h, ke_v_s_per_rad, diode_drop_v)| {
                    CommandKind::SetRlCompensation {
                        params: Some(RlParams {
                            resistance_ohm,
                            inductance_h,
                            ke_v_s_per_rad,
                            diode_drop_v,
                        }),
                    }
                }
            ),
    ];
    (any_mask(), kind).prop_map(|(wings, kind)| Command { wings, kind })
}

pub fn any_message() -> impl Strategy<Value = Message> {
    prop_oneof![
        any_sample().prop_map(Message::Sample),
        any_status().prop_map(Message::Status),
        any_command().prop_map(Message::Command),
    ]
}

pub fn any_frame() -> impl Strategy<Value = Frame> {
    (any::<u16>(), any_message()).prop_map(|(seq, message)| Frame { seq, message })
}
