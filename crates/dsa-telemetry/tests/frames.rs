//! Payload layout, round trips, CRC and validation of every frame type.

mod common;

use common::*;
use dsa_telemetry::{
    checksum, decode_payload, encode_into, encode_payload, BridgeMode, Command, CommandKind,
    ControllerMode, DecodeError, EncodeError, FaultFlags, Field, Frame, FrameType, Message,
    RlParams, Sample, Status, SyncShape, Wing, WingMask, MAX_FRAME_LEN, MAX_PAYLOAD_LEN, VERSION,
};
use proptest::prelude::*;

fn sample() -> Sample {
    Sample {
        wing: Wing::Right,
        period_index: 0x0102_0304,
        v1_v: 1.0,
        v2_v: 0.0,
        omega_est_rad_s: -2.0,
        omega_valid: true,
        tau_d: 0.5,
        duty: 0.25,
        bridge: BridgeMode::Forward,
        controller_mode: ControllerMode::Async,
        faults: FaultFlags::ESTIMATE_LOST | FaultFlags::STALL,
        supply_v: 12.0,
    }
}

fn payload(frame: &Frame) -> Vec<u8> {
    let mut buf = [0u8; MAX_PAYLOAD_LEN];
    let n = encode_payload(frame, &mut buf).expect("valid frame");
    buf[..n].to_vec()
}

fn cmd(wings: WingMask, kind: CommandKind) -> Message {
    Message::Command(Command { wings, kind })
}

// The crate's CRC is CRC-16/IBM-3740; its catalogue check value (CRC of ASCII
// "123456789") is 0x29B1. The bitwise reference in tests/common must agree, since every
// hand-built payload below relies on it.
#[test]
fn crc_matches_catalogue_and_reference() {
    assert_eq!(checksum(b"123456789"), 0x29B1);
    assert_eq!(reference_crc(b"123456789"), 0x29B1);
    let bytes: Vec<u8> = (0..=255u8).collect();
    assert_eq!(checksum(&bytes), reference_crc(&bytes));
}

// The Sample payload, byte by byte as docs/telemetry.md lays it out. The expected body is
// written by hand from the layout and IEEE-754 (1.0 = 0x3F800000, -2.0 = 0xC0000000,
// 0.5 = 0x3F000000, 0.25 = 0x3E800000, 12.0 = 0x41400000); the CRC comes from the
// independent bitwise reference.
#[test]
fn sample_layout_is_as_documented() {
    let body = [
        0x01, // wing: right
        0x01, // omega_valid
        0x01, // bridge: forward
        0x01, // controller mode: async
        0x04, 0x03, 0x02, 0x01, // period_index 0x01020304
        0x00, 0x00, 0x80, 0x3F, // v1_v 1.0
        0x00, 0x00, 0x00, 0x00, // v2_v 0.0
        0x00, 0x00, 0x00, 0xC0, // omega_est_rad_s -2.0
        0x00, 0x00, 0x00, 0x3F, // tau_d 0.5
        0x00, 0x00, 0x80, 0x3E, // duty 0.25
        0x00, 0x00, 0x40, 0x41, // supply_v 12.0
        0x24, 0x00, // faults: ESTIMATE_LOST (bit 2) | STALL (bit 5)
    ];
    assert_eq!(body.len(), FrameType::Sample.body_len());
    let expected = raw_payload(1, 0x01, 0xBEEF, &body);
    let frame = Frame::new(0xBEEF, sample());
    assert_eq!(payload(&frame), expected);
    assert_eq!(expected.len(), MAX_PAYLOAD_LEN);
}

// The SetDutyLimit frame of the worked example in docs/telemetry.md, all the way to the
// wire. Payload from the layout (0.5 = 0x3F000000), CRC from the bitwise reference
// (0xD9FF, as printed in the doc), stuffing worked by hand: zeros sit at payload offsets
// 3, 5, 6, 7, so the blocks are 01 11 05 | 03 | - | - | 3F FF D9 with codes 04 02 01 01 04.
#[test]
fn duty_limit_wire_bytes_are_as_documented() {
    let frame = Frame::new(
        5,
        cmd(WingMask::BOTH, CommandKind::SetDutyLimit { duty_max: 0.5 }),
    );
    let expected_payload = [
        0x01, 0x11, 0x05, 0x00, 0x03, 0x00, 0x00, 0x00, 0x3F, 0xFF, 0xD9,
    ];
    assert_eq!(reference_crc(&expected_payload[..9]), 0xD9FF);
    assert_eq!(payload(&frame), expected_payload);
    let expected_wire = [
        0x04, 0x01, 0x11, 0x05, 0x02, 0x03, 0x01, 0x01, 0x04, 0x3F, 0xFF, 0xD9, 0x00,
    ];
    assert_eq!(wire(&frame), expected_wire);
}

// Command and Status bodies, byte by byte from the documented layout.
#[test]
fn command_and_status_layouts_are_as_documented() {
    let cases: Vec<(Message, u8, Vec<u8>)> = vec![
        (
            cmd(
                WingMask::LEFT,
                CommandKind::SetDsa {
                    mu: 2.0,
                    r3_per_s: 100.0,
                    kappa: 0.5,
                },
            ),
            0x10,
            [vec![0x01], f32s(&[2.0, 100.0, 0.5])].concat(),
        ),
        (
            cmd(
                WingMask::RIGHT,
                CommandKind::SetDutyLimit { duty_max: 0.75 },
            ),
            0x11,
            [vec![0x02], f32s(&[0.75])].concat(),
        ),
        (
            cmd(
                WingMask::BOTH,
                CommandKind::SetMode {
                    mode: ControllerMode::Sync,
                },
            ),
            0x12,
            vec![0x03, 0x02],
        ),
        (
            cmd(
                WingMask::BOTH,
                CommandKind::SetSync {
                    amplitude: 0.6,
                    frequency_hz: 25.0,
                    phase_rad: -1.5,
                },
            ),
            0x13,
            [vec![0x03], f32s(&[0.6, 25.0, -1.5])].concat(),
        ),
        (
            cmd(
                WingMask::BOTH,
                CommandKind::SetRlCompensation {
                    params: Some(RlParams {
                        resistance_ohm: 9.0,
                        inductance_h: 200e-6,
                        ke_v_s_per_rad: 0.0157,
                        diode_drop_v: 0.8,
                    }),
                },
            ),
            0x14,
            [vec![0x03, 0x01], f32s(&[9.0, 200e-6, 0.0157, 0.8])].concat(),
        ),
        (
            cmd(
                WingMask::LEFT,
                CommandKind::SetRlCompensation { params: None },
            ),
            0x14,
            [vec![0x01, 0x00], vec![0u8; 16]].concat(),
        ),
        (
            cmd(
                WingMask::BOTH,
                CommandKind::SetSyncBand {
                    shape: SyncShape::Chirp,
                    band_start_hz: 5.0,
                    band_end_hz: 40.0,
                    chirp_duration_s: 4.0,
                    tones: 12,
                },
            ),
            0x15,
            [vec![0x03, 0x01], f32s(&[5.0, 40.0, 4.0]), vec![12]].concat(),
        ),
        (
            Message::Status(Status {
                accepted: 0x0A0B_0C0D,
                rejected: 3,
                last_accepted_seq: 0x1234,
                last_reject: Some(DecodeError::OutOfRange {
                    field: Field::Kappa,
                }),
            }),
            0x02,
            vec![
                0x0D, 0x0C, 0x0B, 0x0A, 0x03, 0x00, 0x00, 0x00, 0x34, 0x12, 0x08, 0x08,
            ],
        ),
    ];
    for (message, code, body) in cases {
        assert_eq!(message.frame_type().code(), code);
        assert_eq!(body.len(), message.frame_type().body_len());
        let frame = Frame::new(77, message);
        assert_eq!(payload(&frame), raw_payload(VERSION, code, 77, &body));
    }
}

// One frame of each type (and each command kind) survives encode → wire → decode
// unchanged; these values are finite so `PartialEq` applies directly.
#[test]
fn round_trip_every_frame_type() {
    let messages = [
        Message::Sample(sample()),
        Message::Status(Status {
            accepted: u32::MAX,
            rejected: 0,
            last_accepted_seq: u16::MAX,
            last_reject: None,
        }),
        cmd(
            WingMask::LEFT,
            CommandKind::SetDsa {
                mu: 1.0e4,
                r3_per_s: 1.0e4,
                kappa: 0.999,
            },
        ),
        cmd(WingMask::RIGHT, CommandKind::SetDutyLimit { duty_max: 0.9 }),
        cmd(
            WingMask::BOTH,
            CommandKind::SetMode {
                mode: ControllerMode::Off,
            },
        ),
        cmd(
            WingMask::BOTH,
            CommandKind::SetSync {
                amplitude: 1.0,
                frequency_hz: 1000.0,
                phase_rad: 3.1,
            },
        ),
        cmd(
            WingMask::BOTH,
            CommandKind::SetRlCompensation {
                params: Some(RlParams {
                    resistance_ohm: 1.0e4,
                    inductance_h: 1.0,
                    ke_v_s_per_rad: 0.0,
                    diode_drop_v: 10.0,
                }),
            },
        ),
        cmd(
            WingMask::RIGHT,
            CommandKind::SetRlCompensation { params: None },
        ),
        cmd(
            WingMask::LEFT,
            CommandKind::SetSyncBand {
                shape: SyncShape::Multisine,
                band_start_hz: 0.0,
                band_end_hz: 1000.0,
                chirp_duration_s: 1.0e4,
                tones: 32,
            },
        ),
    ];
    let mut rx = dsa_telemetry::Decoder::<MAX_PAYLOAD_LEN>::new();
    for (seq, message) in messages.into_iter().enumerate() {
        let frame = Frame::new(seq as u16, message);
        let bytes = wire(&frame);
        assert!(bytes.len() <= MAX_FRAME_LEN);
        let got: Vec<_> = rx.feed(&bytes).collect();
        assert_eq!(got, [Ok(frame)]);
    }
    assert_eq!((rx.frame_count(), rx.error_count()), (9, 0));
}

// A sample's non-finite floats are telemetry, not errors: NaN (with its payload bits),
// +inf and -inf must come back bit for bit.
#[test]
fn sample_non_finite_values_round_trip_bit_exact() {
    let mut s = sample();
    s.v1_v = f32::from_bits(0x7FC0_1234); // a NaN with payload
    s.v2_v = f32::INFINITY;
    s.tau_d = f32::NEG_INFINITY;
    s.faults = FaultFlags::NON_FINITE_SAMPLE | FaultFlags::from_bits_retain(0x8000);
    let frame = Frame::new(1, s);
    let Ok(Frame {
        message: Message::Sample(got),
        ..
    }) = decode_payload(&payload(&frame))
    else {
        panic!("sample did not decode");
    };
    assert_eq!(got.v1_v.to_bits(), 0x7FC0_1234);
    assert_eq!(got.v2_v, f32::INFINITY);
    assert_eq!(got.tau_d, f32::NEG_INFINITY);
    // Reserved bit 15 is kept as received.
    assert_eq!(got.faults.bits(), 0x8001);
}

// CRC-16 detects every single-bit error (the polynomial has more than one term), so
// flipping any one bit of any payload byte, CRC included, must give `Crc` — and in
// particular a corrupted version or type byte reads as a CRC error, not as a header
// error, because the CRC is checked first.
#[test]
fn every_single_bit_flip_is_a_crc_error() {
    let frames = [
        Frame::new(0x0102, sample()),
        Frame::new(
            3,
            cmd(
                WingMask::BOTH,
                CommandKind::SetDsa {
                    mu: 5.0,
                    r3_per_s: 40.0,
                    kappa: 0.3,
                },
            ),
        ),
    ];
    for frame in frames {
        let good = payload(&frame);
        for i in 0..good.len() {
            for bit in 0..8 {
                let mut bad = good.clone();
                bad[i] ^= 1 << bit;
                assert_eq!(
                    decode_payload(&bad),
                    Err(DecodeError::Crc),
                    "byte {i} bit {bit}"
                );
            }
        }
    }
}

// On the wire a flipped bit may also break the COBS structure or create a 0x00 that
// splits the frame; whatever happens, no frame may be accepted.
#[test]
fn wire_bit_flip_never_yields_a_frame() {
    let good = wire(&Frame::new(9, sample()));
    for i in 0..good.len() - 1 {
        for bit in 0..8 {
            let mut bad = good.clone();
            bad[i] ^= 1 << bit;
            let mut rx = dsa_telemetry::Decoder::<MAX_PAYLOAD_LEN>::new();
            for r in rx.feed(&bad) {
                assert!(r.is_err(), "byte {i} bit {bit} accepted: {r:?}");
            }
            assert_eq!(rx.frame_count(), 0);
        }
    }
}

// Header checks after a valid CRC, built by hand: wrong version, unknown type, each body
// one byte short and one byte long, and a payload shorter than header + CRC.
#[test]
fn header_errors_are_named() {
    let body = [0x03, 0x01]; // SetMode both → async
    assert!(decode_payload(&raw_payload(1, 0x12, 0, &body)).is_ok());
    assert_eq!(
        decode_payload(&raw_payload(2, 0x12, 0, &body)),
        Err(DecodeError::UnknownVersion { version: 2 })
    );
    assert_eq!(
        decode_payload(&raw_payload(1, 0x7F, 0, &body)),
        Err(DecodeError::UnknownType { frame_type: 0x7F })
    );
    for t in FrameType::ALL {
        let n = t.body_len();
        for len in [n - 1, n + 1] {
            assert_eq!(
                decode_payload(&raw_payload(1, t.code(), 0, &vec![1u8; len])),
                Err(DecodeError::WrongLength {
                    frame_type: t.code()
                }),
                "{t:?} with {len} body bytes"
            );
        }
    }
    for len in 0..6 {
        assert_eq!(decode_payload(&[1u8; 6][..len]), Err(DecodeError::TooShort));
    }
    // Six bytes is the shortest payload that gets past the length check (empty body);
    // with a good CRC it then fails on the body length of its type.
    assert_eq!(
        decode_payload(&raw_payload(1, 0x12, 0, &[])),
        Err(DecodeError::WrongLength { frame_type: 0x12 })
    );
}

// Enum and flag bytes outside their code lists are rejected with the field named.
#[test]
fn bad_enum_bytes_name_their_field() {
    let good = payload(&Frame::new(0, sample()));
    // Body offsets 0..4 (payload offsets 4..8): wing, omega_valid, bridge, mode.
    let fields = [
        (0, 2, Field::Wing),
        (1, 2, Field::OmegaValid),
        (2, 4, Field::BridgeMode),
        (3, 3, Field::ControllerMode),
    ];
    for (offset, value, field) in fields {
        let mut body = good[4..good.len() - 2].to_vec();
        body[offset] = value;
        assert_eq!(
            decode_payload(&raw_payload(1, 0x01, 0, &body)),
            Err(DecodeError::OutOfRange { field })
        );
    }
    for mask in [0u8, 4, 7, 0xFF] {
        assert_eq!(
            decode_payload(&raw_payload(1, 0x12, 0, &[mask, 1])),
            Err(DecodeError::OutOfRange {
                field: Field::WingMask
            })
        );
    }
    assert_eq!(
        decode_payload(&raw_payload(1, 0x12, 0, &[3, 3])),
        Err(DecodeError::OutOfRange { field: Field::Mode })
    );
    // SetSyncBand's shape byte: 0 sine, 1 chirp, 2 multisine.
    let band = [f32s(&[5.0, 40.0, 4.0]), vec![12]].concat();
    for shape in [3u8, 0x80, 0xFF] {
        assert_eq!(
            decode_payload(&raw_payload(1, 0x15, 0, &[&[3, shape][..], &band].concat())),
            Err(DecodeError::OutOfRange {
                field: Field::SyncShape
            })
        );
    }
    // Status reject pair: unknown code, and CRC code with a non-zero detail.
    for pair in [[9u8, 0], [4, 1], [8, 0], [8, 25], [0, 1]] {
        let body = [&[0u8; 10][..], &pair].concat();
        assert_eq!(
            decode_payload(&raw_payload(1, 0x02, 0, &body)),
            Err(DecodeError::OutOfRange {
                field: Field::LastReject
            }),
            "{pair:?}"
        );
    }
}

/// The next f32 above `x` (for x > 0), so that "just outside" a closed bound is exact.
fn next_up(x: f32) -> f32 {
    f32::from_bits(x.to_bits() + 1)
}

// Boundary values of every command field, by hand: the bound itself is accepted where
// the range is closed and rejected where it is open, the next float beyond is rejected,
// and NaN / ±inf are always rejected. Each rejection must name the field.
#[test]
fn command_bounds_are_exact() {
    let dsa = |mu, r3_per_s, kappa| CommandKind::SetDsa {
        mu,
        r3_per_s,
        kappa,
    };
    let sync = |amplitude, frequency_hz, phase_rad| CommandKind::SetSync {
        amplitude,
        frequency_hz,
        phase_rad,
    };
    let duty = |duty_max| CommandKind::SetDutyLimit { duty_max };
    let band = |band_start_hz, band_end_hz, chirp_duration_s, tones| CommandKind::SetSyncBand {
        shape: SyncShape::Chirp,
        band_start_hz,
        band_end_hz,
        chirp_duration_s,
        tones,
    };
    let rl = |resistance_ohm, inductance_h, ke_v_s_per_rad, diode_drop_v| {
        CommandKind::SetRlCompensation {
            params: Some(RlParams {
                resistance_ohm,
                inductance_h,
                ke_v_s_per_rad,
                diode_drop_v,
            }),
        }
    };
    let accepted = [
        rl(1.0e4, 1.0, 0.0, 0.0),
        rl(f32::MIN_POSITIVE, f32::MIN_POSITIVE, 100.0, 10.0),
        CommandKind::SetRlCompensation { params: None },
        dsa(1.0e4, 1.0, 0.5),
        dsa(f32::MIN_POSITIVE, 1.0e4, 0.5),
        dsa(1.0, f32::MIN_POSITIVE, 1.0 - f32::EPSILON / 2.0),
        duty(1.0 - f32::EPSILON / 2.0),
        duty(f32::from_bits(1)), // smallest subnormal, still > 0
        sync(0.0, 0.0, 0.0),
        sync(1.0, 1000.0, -1.0e30),
        band(0.0, 1000.0, 1.0e4, 1),
        band(1000.0, 0.0, f32::from_bits(1), 32),
    ];
    for kind in accepted {
        let c = Command {
            wings: WingMask::BOTH,
            kind,
        };
        assert_eq!(c.validate(), Ok(()), "{kind:?}");
    }
    let nonfinite = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    let mut rejected = vec![
        (dsa(0.0, 1.0, 0.5), Field::Mu),
        (dsa(-1.0, 1.0, 0.5), Field::Mu),
        (dsa(next_up(1.0e4), 1.0, 0.5), Field::Mu),
        (dsa(1.0, 0.0, 0.5), Field::R3PerS),
        (dsa(1.0, next_up(1.0e4), 0.5), Field::R3PerS),
        (dsa(1.0, 1.0, 0.0), Field::Kappa),
        (dsa(1.0, 1.0, 1.0), Field::Kappa),
        (duty(0.0), Field::DutyMax),
        (duty(1.0), Field::DutyMax),
        (duty(-0.5), Field::DutyMax),
        (sync(-f32::MIN_POSITIVE, 10.0, 0.0), Field::Amplitude),
        (sync(next_up(1.0), 10.0, 0.0), Field::Amplitude),
        (sync(0.5, -1.0, 0.0), Field::FrequencyHz),
        (sync(0.5, next_up(1000.0), 0.0), Field::FrequencyHz),
        (rl(0.0, 1e-4, 0.01, 0.8), Field::RlResistanceOhm),
        (rl(next_up(1.0e4), 1e-4, 0.01, 0.8), Field::RlResistanceOhm),
        (rl(9.0, 0.0, 0.01, 0.8), Field::RlInductanceH),
        (rl(9.0, next_up(1.0), 0.01, 0.8), Field::RlInductanceH),
        (rl(9.0, 1e-4, -f32::MIN_POSITIVE, 0.8), Field::RlKeVSPerRad),
        (rl(9.0, 1e-4, next_up(100.0), 0.8), Field::RlKeVSPerRad),
        (rl(9.0, 1e-4, 0.01, -1.0), Field::RlDiodeDropV),
        (rl(9.0, 1e-4, 0.01, next_up(10.0)), Field::RlDiodeDropV),
        // Wire order: the first invalid field is named.
        (rl(-1.0, -1.0, -1.0, -1.0), Field::RlResistanceOhm),
        (band(-f32::MIN_POSITIVE, 40.0, 4.0, 12), Field::BandStartHz),
        (band(5.0, next_up(1000.0), 4.0, 12), Field::BandEndHz),
        (band(5.0, 40.0, 0.0, 12), Field::ChirpDurationS),
        (band(5.0, 40.0, next_up(1.0e4), 12), Field::ChirpDurationS),
        (band(5.0, 40.0, 4.0, 0), Field::Tones),
        (band(5.0, 40.0, 4.0, 33), Field::Tones),
    ];
    for x in nonfinite {
        rejected.push((dsa(x, 1.0, 0.5), Field::Mu));
        rejected.push((dsa(1.0, x, 0.5), Field::R3PerS));
        rejected.push((dsa(1.0, 1.0, x), Field::Kappa));
        rejected.push((duty(x), Field::DutyMax));
        rejected.push((sync(x, 1.0, 0.0), Field::Amplitude));
        rejected.push((sync(0.5, x, 0.0), Field::FrequencyHz));
        rejected.push((sync(0.5, 1.0, x), Field::PhaseRad));
        rejected.push((rl(x, 1e-4, 0.01, 0.8), Field::RlResistanceOhm));
        rejected.push((rl(9.0, x, 0.01, 0.8), Field::RlInductanceH));
        rejected.push((rl(9.0, 1e-4, x, 0.8), Field::RlKeVSPerRad));
        rejected.push((rl(9.0, 1e-4, 0.01, x), Field::RlDiodeDropV));
        rejected.push((band(x, 40.0, 4.0, 12), Field::BandStartHz));
        rejected.push((band(5.0, x, 4.0, 12), Field::BandEndHz));
        rejected.push((band(5.0, 40.0, x, 12), Field::ChirpDurationS));
    }
    for (kind, field) in rejected {
        let c = Command {
            wings: WingMask::LEFT,
            kind,
        };
        assert_eq!(c.validate(), Err(field), "{kind:?}");
        // The encoder refuses it with the same field...
        let mut out = [0u8; MAX_FRAME_LEN];
        assert_eq!(
            encode_into(&Frame::new(0, c), &mut out),
            Err(EncodeError::Invalid { field })
        );
        // ...and a hand-built frame carrying it is rejected by the decoder.
        assert_eq!(
            decode_payload(&command_payload(&c)),
            Err(DecodeError::OutOfRange { field })
        );
    }
}

/// The payload of a command written by hand, without validation.
fn command_payload(c: &Command) -> Vec<u8> {
    let (code, fields): (u8, Vec<u8>) = match c.kind {
        CommandKind::SetDsa {
            mu,
            r3_per_s,
            kappa,
        } => (0x10, f32s(&[mu, r3_per_s, kappa])),
        CommandKind::SetDutyLimit { duty_max } => (0x11, f32s(&[duty_max])),
        CommandKind::SetMode { mode } => (0x12, vec![mode.code()]),
        CommandKind::SetSync {
            amplitude,
            frequency_hz,
            phase_rad,
        } => (0x13, f32s(&[amplitude, frequency_hz, phase_rad])),
        CommandKind::SetSyncBand {
            shape,
            band_start_hz,
            band_end_hz,
            chirp_duration_s,
            tones,
        } => (
            0x15,
            [
                vec![shape.code()],
                f32s(&[band_start_hz, band_end_hz, chirp_duration_s]),
                vec![tones],
            ]
            .concat(),
        ),
        CommandKind::SetRlCompensation { params: None } => (0x14, vec![0u8; 17]),
        CommandKind::SetRlCompensation { params: Some(p) } => (
            0x14,
            [
                vec![1],
                f32s(&[
                    p.resistance_ohm,
                    p.inductance_h,
                    p.ke_v_s_per_rad,
                    p.diode_drop_v,
                ]),
            ]
            .concat(),
        ),
    };
    raw_payload(1, code, 0, &[&[c.wings.bits()][..], &fields].concat())
}

// Encoding into a buffer shorter than the frame reports the size needed (for the Sample,
// 40 payload bytes + 1 COBS code byte + the terminator = MAX_FRAME_LEN) and never panics.
#[test]
fn encode_reports_short_buffer() {
    let frame = Frame::new(0, sample());
    for len in 0..MAX_FRAME_LEN {
        let mut out = vec![0u8; len];
        assert_eq!(
            encode_into(&frame, &mut out),
            Err(EncodeError::BufferTooSmall {
                needed: MAX_FRAME_LEN
            })
        );
    }
    let mut short = [0u8; MAX_PAYLOAD_LEN - 1];
    assert_eq!(
        encode_payload(&frame, &mut short),
        Err(EncodeError::BufferTooSmall {
            needed: MAX_PAYLOAD_LEN
        })
    );
}

// Display texts name the field and its requirement, so a host can show them as is.
#[test]
fn errors_display_the_field() {
    let e = DecodeError::OutOfRange { field: Field::Mu };
    assert_eq!(
        e.to_string(),
        "mu out of range (requires finite, 0 < mu <= 1e4)"
    );
    let e = EncodeError::Invalid {
        field: Field::FrequencyHz,
    };
    assert_eq!(
        e.to_string(),
        "frequency_hz out of range (requires finite, 0 <= frequency_hz <= 1000)"
    );
    assert_eq!(DecodeError::Crc.to_string(), "CRC mismatch");
    assert_eq!(
        DecodeError::UnknownType { frame_type: 0x7f }.to_string(),
        "unknown frame type 0x7f"
    );
}

// Every field code and every reject pair maps back to itself: Status frames carry them.
#[test]
fn wire_codes_are_bijective() {
    for (i, field) in Field::ALL.into_iter().enumerate() {
        assert_eq!(field.code() as usize, i + 1);
        assert_eq!(Field::from_code(field.code()), Some(field));
        let e = DecodeError::OutOfRange { field };
        assert_eq!(DecodeError::from_wire(e.to_wire()), Ok(Some(e)));
    }
    for t in FrameType::ALL {
        assert_eq!(FrameType::from_code(t.code()), Some(t));
    }
    assert_eq!(
        FrameType::ALL.iter().map(|t| t.body_len()).max(),
        Some(FrameType::MAX_BODY_LEN)
    );
}

/// The next f32 below `x` (for x >= 0).
fn next_down(x: f32) -> f32 {
    if x == 0.0 {
        -f32::from_bits(1)
    } else {
        f32::from_bits(x.to_bits() - 1)
    }
}

/// Values a field with range `lo..hi` must reject: non-finite, the bounds themselves where
/// the range is open (`open_lo`, `open_hi`), the nearest floats outside where it is closed,
/// values just outside, and values out to ±f32::MAX.
fn outside(lo: f32, hi: f32, open_lo: bool, open_hi: bool) -> BoxedStrategy<f32> {
    let edge_below = if open_lo { lo } else { next_down(lo) };
    let edge_above = if open_hi { hi } else { next_up(hi) };
    prop_oneof![
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(edge_below),
        Just(edge_above),
        (edge_below - 10.0..=edge_below),
        (-f32::MAX..=edge_below),
        (edge_above..=edge_above + 10.0),
        (edge_above..=f32::MAX),
    ]
    .boxed()
}

proptest! {
    // Any valid frame round-trips bit for bit: re-encoding the decoded frame gives the
    // same wire bytes (NaN payloads included, where `PartialEq` would not apply).
    #[test]
    fn round_trip_any_frame(frame in any_frame()) {
        let bytes = wire(&frame);
        prop_assert_eq!(*bytes.last().unwrap(), 0);
        prop_assert!(!bytes[..bytes.len() - 1].contains(&0));
        let mut rx = dsa_telemetry::Decoder::<MAX_PAYLOAD_LEN>::new();
        let got: Vec<_> = rx.feed(&bytes).collect();
        prop_assert_eq!(got.len(), 1);
        let decoded = got[0].expect("valid frame decodes");
        prop_assert_eq!(wire(&decoded), bytes);
    }

    // Any payload the decoder accepts is canonical: the encoder writes exactly those bytes
    // back. Header bytes are drawn mostly valid and the CRC is correct, so that the body
    // checks are what is exercised; rejected payloads must simply not panic.
    #[test]
    fn accepted_payloads_are_canonical(
        version in prop_oneof![Just(1u8), any::<u8>()],
        frame_type in prop_oneof![
            proptest::sample::select(FrameType::ALL.iter().map(|t| t.code()).collect::<Vec<_>>()),
            any::<u8>()
        ],
        seq in any::<u16>(),
        body in proptest::collection::vec(prop_oneof![0u8..4, any::<u8>()], 0..40),
    ) {
        let p = raw_payload(version, frame_type, seq, &body);
        if let Ok(frame) = decode_payload(&p) {
            prop_assert_eq!(payload(&frame), p);
        }
    }

    // Out-of-range values for each numeric command field, drawn from just outside each
    // bound out to ±f32::MAX plus NaN and ±inf, are rejected naming that field (the other
    // fields hold valid values), by the decoder and by the encoder.
    #[test]
    fn out_of_range_commands_name_the_field(
        case in prop_oneof![
            outside(0.0, 1.0e4, true, false).prop_map(|x| (CommandKind::SetDsa { mu: x, r3_per_s: 1.0, kappa: 0.5 }, Field::Mu)),
            outside(0.0, 1.0e4, true, false).prop_map(|x| (CommandKind::SetDsa { mu: 1.0, r3_per_s: x, kappa: 0.5 }, Field::R3PerS)),
            outside(0.0, 1.0, true, true).prop_map(|x| (CommandKind::SetDsa { mu: 1.0, r3_per_s: 1.0, kappa: x }, Field::Kappa)),
            outside(0.0, 1.0, true, true).prop_map(|x| (CommandKind::SetDutyLimit { duty_max: x }, Field::DutyMax)),
            outside(0.0, 1.0, false, false).prop_map(|x| (CommandKind::SetSync { amplitude: x, frequency_hz: 1.0, phase_rad: 0.0 }, Field::Amplitude)),
            outside(0.0, 1000.0, false, false).prop_map(|x| (CommandKind::SetSync { amplitude: 0.5, frequency_hz: x, phase_rad: 0.0 }, Field::FrequencyHz)),
        ],
        wings in any_mask(),
    ) {
        let (kind, field) = case;
        let c = Command { wings, kind };
        prop_assert_eq!(decode_payload(&command_payload(&c)), Err(DecodeError::OutOfRange { field }));
        let mut out = [0u8; MAX_FRAME_LEN];
        prop_assert_eq!(encode_into(&Frame::new(0, c), &mut out), Err(EncodeError::Invalid { field }));
    }

    // Arbitrary bytes handed to decode_payload never panic, whatever their length.
    #[test]
    fn decode_payload_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..128)) {
        let _ = decode_payload(&bytes);
    }
}

// SetRlCompensation's on/off byte: 0 or 1, else field code 15; off, the four values must
// be +0.0 exactly (one encoding for "off"): a non-zero one (−0.0, NaN, a valid value) is
// rejected with its own field, before any range check.
#[test]
fn rl_compensation_off_body_is_canonical() {
    let on = |b: u8, vals: [f32; 4]| [vec![0x03, b], f32s(&vals)].concat();
    assert_eq!(
        decode_payload(&raw_payload(1, 0x14, 0, &on(0, [0.0; 4]))).map(|f| f.message),
        Ok(cmd(
            WingMask::BOTH,
            CommandKind::SetRlCompensation { params: None }
        ))
    );
    for b in [2u8, 0x80, 0xFF] {
        assert_eq!(
            decode_payload(&raw_payload(1, 0x14, 0, &on(b, [9.0, 2e-4, 0.0157, 0.8]))),
            Err(DecodeError::OutOfRange {
                field: Field::RlEnabled
            })
        );
    }
    let fields = [
        Field::RlResistanceOhm,
        Field::RlInductanceH,
        Field::RlKeVSPerRad,
        Field::RlDiodeDropV,
    ];
    for (i, field) in fields.into_iter().enumerate() {
        for v in [-0.0f32, f32::NAN, 9.0, f32::from_bits(1)] {
            let mut vals = [0.0f32; 4];
            vals[i] = v;
            assert_eq!(
                decode_payload(&raw_payload(1, 0x14, 0, &on(0, vals))),
                Err(DecodeError::OutOfRange { field }),
                "{field:?} = {v}"
            );
        }
    }
    // The frame is 26 bytes on the wire (24-byte payload + COBS code + terminator)...
    let f = Frame::new(
        0,
        cmd(
            WingMask::BOTH,
            CommandKind::SetRlCompensation {
                params: Some(RlParams {
                    resistance_ohm: 9.0,
                    inductance_h: 200e-6,
                    ke_v_s_per_rad: 0.0157,
                    diode_drop_v: 0.8,
                }),
            },
        ),
    );
    assert_eq!(payload(&f).len(), 24);
    assert_eq!(wire(&f).len(), 26);
    // The body docs/telemetry.md gives as the example.
    assert_eq!(
        payload(&f)[4..22],
        [
            0x03, 0x01, 0x00, 0x00, 0x10, 0x41, 0x17, 0xB7, 0x51, 0x39, 0x49, 0x9D, 0x80, 0x3C,
            0xCD, 0xCC, 0x4C, 0x3F
        ]
    );
    // ...and its reject detail survives a Status frame.
    let st = Status {
        accepted: 0,
        rejected: 1,
        last_accepted_seq: 0,
        last_reject: Some(DecodeError::OutOfRange {
            field: Field::RlDiodeDropV,
        }),
    };
    let sf = Frame::new(1, Message::Status(st));
    assert_eq!(decode_payload(&payload(&sf)), Ok(sf));
}
