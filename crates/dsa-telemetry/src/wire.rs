//! Payload layout: hand-written little-endian encode and decode of every body.

use crate::cobs;
use crate::error::{DecodeError, EncodeError, Field};
use crate::message::{
    Command, CommandKind, Frame, FrameType, Message, RlParams, Sample, Status, SyncShape,
};
use crate::types::{BridgeMode, ControllerMode, FaultFlags, Wing, WingMask};
use crate::{CRC_LEN, HEADER_LEN, MAX_PAYLOAD_LEN, VERSION};

/// CRC-16/IBM-3740 (CRC-16/CCITT-FALSE): poly 0x1021, init 0xFFFF, not reflected, xorout 0.
/// The STM32G4 CRC peripheral computes the same with POLYSIZE = 16, POLY = 0x1021.
const CRC16: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_IBM_3740);

/// The frame checksum: CRC-16/IBM-3740 (also known as CRC-16/CCITT-FALSE; polynomial
/// 0x1021, initial value 0xFFFF, no input or output reflection, no final XOR).
///
/// ```
/// // The catalogue's check value: the CRC of the ASCII string "123456789".
/// assert_eq!(dsa_telemetry::checksum(b"123456789"), 0x29B1);
/// ```
pub fn checksum(bytes: &[u8]) -> u16 {
    CRC16.checksum(bytes)
}

/// Sequential writer into a fixed buffer; remembers, instead of panicking, if it ran out.
struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
    overflow: bool,
}

impl<'a> Writer<'a> {
    fn new(buf: &'a mut [u8]) -> Self {
        Self {
            buf,
            pos: 0,
            overflow: false,
        }
    }

    fn bytes(&mut self, src: &[u8]) {
        let end = self.pos.saturating_add(src.len());
        match self.buf.get_mut(self.pos..end) {
            Some(dst) => {
                dst.copy_from_slice(src);
                self.pos = end;
            }
            None => self.overflow = true,
        }
    }

    fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }

    fn u16(&mut self, v: u16) {
        self.bytes(&v.to_le_bytes());
    }

    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }

    fn f32(&mut self, v: f32) {
        self.bytes(&v.to_le_bytes());
    }
}

/// Sequential reader over a slice whose length was already checked. A read past the end
/// (impossible after that check) yields [`DecodeError::WrongLength`] rather than a panic.
struct Reader<'a> {
    rest: &'a [u8],
    frame_type: u8,
}

impl Reader<'_> {
    fn array<const K: usize>(&mut self) -> Result<[u8; K], DecodeError> {
        match self.rest.split_first_chunk::<K>() {
            Some((head, rest)) => {
                self.rest = rest;
                Ok(*head)
            }
            None => Err(DecodeError::WrongLength {
                frame_type: self.frame_type,
            }),
        }
    }

    fn u8(&mut self) -> Result<u8, DecodeError> {
        let [b] = self.array::<1>()?;
        Ok(b)
    }

    fn u16(&mut self) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes(self.array()?))
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    fn f32(&mut self) -> Result<f32, DecodeError> {
        Ok(f32::from_le_bytes(self.array()?))
    }
}

fn out_of_range(field: Field) -> DecodeError {
    DecodeError::OutOfRange { field }
}

/// Unstuffed payload length of `frame`: header, body and CRC.
fn payload_len(frame: &Frame) -> usize {
    HEADER_LEN + frame.message.frame_type().body_len() + CRC_LEN
}

/// Writes the unstuffed payload `[version][type][seq][body][crc]` of `frame` into `out`
/// and returns its length. Commands are validated first ([`Command::validate`]) and an
/// invalid one is refused with [`EncodeError::Invalid`], since the receiver would reject
/// it. Use this for transports that frame by themselves; [`encode_into`] adds COBS.
///
/// ```
/// use dsa_telemetry::{encode_payload, Frame, Status, MAX_PAYLOAD_LEN};
/// let f = Frame::new(0x0102, Status { accepted: 5, rejected: 0, last_accepted_seq: 9, last_reject: None });
/// let mut buf = [0u8; MAX_PAYLOAD_LEN];
/// let n = encode_payload(&f, &mut buf).unwrap();
/// assert_eq!(n, 4 + 12 + 2);
/// assert_eq!(&buf[..4], &[1, 0x02, 0x02, 0x01]); // version, type, seq LE
/// ```
pub fn encode_payload(frame: &Frame, out: &mut [u8]) -> Result<usize, EncodeError> {
    if let Message::Command(cmd) = &frame.message {
        cmd.validate()
            .map_err(|field| EncodeError::Invalid { field })?;
    }
    let needed = payload_len(frame);
    let Some(buf) = out.get_mut(..needed) else {
        return Err(EncodeError::BufferTooSmall { needed });
    };
    let mut w = Writer::new(buf);
    w.u8(VERSION);
    w.u8(frame.message.frame_type().code());
    w.u16(frame.seq);
    match &frame.message {
        Message::Sample(s) => {
            w.u8(s.wing.code());
            w.u8(u8::from(s.omega_valid));
            w.u8(s.bridge.code());
            w.u8(s.controller_mode.code());
            w.u32(s.period_index);
            w.f32(s.v1_v);
            w.f32(s.v2_v);
            w.f32(s.omega_est_rad_s);
            w.f32(s.tau_d);
            w.f32(s.duty);
            w.f32(s.supply_v);
            w.u16(s.faults.bits());
        }
        Message::Status(s) => {
            w.u32(s.accepted);
            w.u32(s.rejected);
            w.u16(s.last_accepted_seq);
            w.bytes(&match s.last_reject {
                Some(e) => e.to_wire(),
                None => [0, 0],
            });
        }
        Message::Command(c) => {
            w.u8(c.wings.bits());
            match c.kind {
                CommandKind::SetDsa {
                    mu,
                    r3_per_s,
                    kappa,
                } => {
                    w.f32(mu);
                    w.f32(r3_per_s);
                    w.f32(kappa);
                }
                CommandKind::SetDutyLimit { duty_max } => w.f32(duty_max),
                CommandKind::SetMode { mode } => w.u8(mode.code()),
                CommandKind::SetSync {
                    amplitude,
                    frequency_hz,
                    phase_rad,
                } => {
                    w.f32(amplitude);
                    w.f32(frequency_hz);
                    w.f32(phase_rad);
                }
                CommandKind::SetSyncBand {
                    shape,
                    band_start_hz,
                    band_end_hz,
                    chirp_duration_s,
                    tones,
                } => {
                    w.u8(shape.code());
                    w.f32(band_start_hz);
                    w.f32(band_end_hz);
                    w.f32(chirp_duration_s);
                    w.u8(tones);
                }
                CommandKind::SetRlCompensation { params } => {
                    // Off: the on/off byte 0 and four zeros (the only valid off body).
                    let p = params.unwrap_or(RlParams {
                        resistance_ohm: 0.0,
                        inductance_h: 0.0,
                        ke_v_s_per_rad: 0.0,
                        diode_drop_v: 0.0,
                    });
                    w.u8(u8::from(params.is_some()));
                    w.f32(p.resistance_ohm);
                    w.f32(p.inductance_h);
                    w.f32(p.ke_v_s_per_rad);
                    w.f32(p.diode_drop_v);
                }
            }
        }
    }
    let crc = w.buf.get(..w.pos).map_or(0, checksum);
    w.u16(crc);
    if w.overflow || w.pos != needed {
        // Unreachable with the fixed body lengths above; reported, not panicked on.
        return Err(EncodeError::BufferTooSmall { needed });
    }
    Ok(needed)
}

/// Encodes `frame` for the wire into `out`: COBS-stuffed payload followed by the `0x00`
/// terminator. Returns the number of bytes written, at most
/// [`MAX_FRAME_LEN`](crate::MAX_FRAME_LEN).
///
/// Errors: [`EncodeError::Invalid`] for a command with an out-of-range value,
/// [`EncodeError::BufferTooSmall`] if `out` cannot hold the frame (an `out` of
/// [`MAX_FRAME_LEN`](crate::MAX_FRAME_LEN) bytes always can).
///
/// ```
/// use dsa_telemetry::{encode_into, Frame, Status, MAX_FRAME_LEN};
/// let f = Frame::new(1, Status { accepted: 0, rejected: 0, last_accepted_seq: 0, last_reject: None });
/// let mut wire = [0u8; MAX_FRAME_LEN];
/// let n = encode_into(&f, &mut wire).unwrap();
/// assert_eq!(n, 4 + 12 + 2 + 2); // payload, one COBS code byte, the terminator
/// assert_eq!(wire[n - 1], 0x00);
/// assert!(!wire[..n - 1].contains(&0x00));
/// ```
pub fn encode_into(frame: &Frame, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut payload = [0u8; MAX_PAYLOAD_LEN];
    let len = encode_payload(frame, &mut payload)?;
    let needed = cobs::max_encoded_len(len) + 1;
    let too_small = EncodeError::BufferTooSmall { needed };
    let src = payload.get(..len).ok_or(too_small)?;
    let stuffed = cobs::encode(src, out).ok_or(too_small)?;
    let end = out.get_mut(stuffed).ok_or(too_small)?;
    *end = 0x00;
    Ok(stuffed + 1)
}

/// Decodes and validates one unstuffed payload (without COBS and without the terminator).
///
/// Checks, in this order: length at least header + CRC ([`DecodeError::TooShort`]), CRC
/// ([`DecodeError::Crc`]), version, type, exact body length, then every field's range.
/// The result is the whole validated frame or an error; nothing is returned half-parsed.
/// Runs in time linear in `payload.len()` and never panics, whatever the input.
///
/// ```
/// use dsa_telemetry::{decode_payload, encode_payload, DecodeError, Frame, Status, MAX_PAYLOAD_LEN};
/// let f = Frame::new(4, Status { accepted: 1, rejected: 2, last_accepted_seq: 3, last_reject: Some(DecodeError::Crc) });
/// let mut buf = [0u8; MAX_PAYLOAD_LEN];
/// let n = encode_payload(&f, &mut buf).unwrap();
/// assert_eq!(decode_payload(&buf[..n]), Ok(f));
/// buf[5] ^= 0x10; // flip one bit of the body
/// assert_eq!(decode_payload(&buf[..n]), Err(DecodeError::Crc));
/// ```
pub fn decode_payload(payload: &[u8]) -> Result<Frame, DecodeError> {
    if payload.len() < HEADER_LEN + CRC_LEN {
        return Err(DecodeError::TooShort);
    }
    let Some((data, crc_bytes)) = payload.split_last_chunk::<CRC_LEN>() else {
        return Err(DecodeError::TooShort);
    };
    if checksum(data) != u16::from_le_bytes(*crc_bytes) {
        return Err(DecodeError::Crc);
    }
    let Some((&[version, type_code, seq_lo, seq_hi], body)) =
        data.split_first_chunk::<HEADER_LEN>()
    else {
        return Err(DecodeError::TooShort);
    };
    if version != VERSION {
        return Err(DecodeError::UnknownVersion { version });
    }
    let Some(frame_type) = FrameType::from_code(type_code) else {
        return Err(DecodeError::UnknownType {
            frame_type: type_code,
        });
    };
    if body.len() != frame_type.body_len() {
        return Err(DecodeError::WrongLength {
            frame_type: type_code,
        });
    }
    let mut r = Reader {
        rest: body,
        frame_type: type_code,
    };
    let message = match frame_type {
        FrameType::Sample => Message::Sample(decode_sample(&mut r)?),
        FrameType::Status => Message::Status(decode_status(&mut r)?),
        FrameType::SetDsa
        | FrameType::SetDutyLimit
        | FrameType::SetMode
        | FrameType::SetSync
        | FrameType::SetRlCompensation
        | FrameType::SetSyncBand => Message::Command(decode_command(frame_type, &mut r)?),
    };
    Ok(Frame {
        seq: u16::from_le_bytes([seq_lo, seq_hi]),
        message,
    })
}

fn decode_sample(r: &mut Reader<'_>) -> Result<Sample, DecodeError> {
    let wing = Wing::from_code(r.u8()?).ok_or(out_of_range(Field::Wing))?;
    let omega_valid = match r.u8()? {
        0 => false,
        1 => true,
        _ => return Err(out_of_range(Field::OmegaValid)),
    };
    let bridge = BridgeMode::from_code(r.u8()?).ok_or(out_of_range(Field::BridgeMode))?;
    let controller_mode =
        ControllerMode::from_code(r.u8()?).ok_or(out_of_range(Field::ControllerMode))?;
    Ok(Sample {
        wing,
        omega_valid,
        bridge,
        controller_mode,
        period_index: r.u32()?,
        v1_v: r.f32()?,
        v2_v: r.f32()?,
        omega_est_rad_s: r.f32()?,
        tau_d: r.f32()?,
        duty: r.f32()?,
        supply_v: r.f32()?,
        faults: FaultFlags::from_bits_retain(r.u16()?),
    })
}

fn decode_status(r: &mut Reader<'_>) -> Result<Status, DecodeError> {
    Ok(Status {
        accepted: r.u32()?,
        rejected: r.u32()?,
        last_accepted_seq: r.u16()?,
        last_reject: DecodeError::from_wire(r.array::<2>()?)?,
    })
}

fn decode_command(frame_type: FrameType, r: &mut Reader<'_>) -> Result<Command, DecodeError> {
    let wings = WingMask::from_bits(r.u8()?).ok_or(out_of_range(Field::WingMask))?;
    let kind = match frame_type {
        FrameType::SetDsa => CommandKind::SetDsa {
            mu: r.f32()?,
            r3_per_s: r.f32()?,
            kappa: r.f32()?,
        },
        FrameType::SetDutyLimit => CommandKind::SetDutyLimit { duty_max: r.f32()? },
        FrameType::SetMode => CommandKind::SetMode {
            mode: ControllerMode::from_code(r.u8()?).ok_or(out_of_range(Field::Mode))?,
        },
        FrameType::SetSync => CommandKind::SetSync {
            amplitude: r.f32()?,
            frequency_hz: r.f32()?,
            phase_rad: r.f32()?,
        },
        FrameType::SetRlCompensation => decode_rl(r)?,
        FrameType::SetSyncBand => CommandKind::SetSyncBand {
            shape: SyncShape::from_code(r.u8()?).ok_or(out_of_range(Field::SyncShape))?,
            band_start_hz: r.f32()?,
            band_end_hz: r.f32()?,
            chirp_duration_s: r.f32()?,
            tones: r.u8()?,
        },
        // Not a command type: the caller only passes command types.
        FrameType::Sample | FrameType::Status => {
            return Err(DecodeError::UnknownType {
                frame_type: frame_type.code(),
            })
        }
    };
    let cmd = Command { wings, kind };
    cmd.validate().map_err(out_of_range)?;
    Ok(cmd)
}

/// `SetRlCompensation` after the wing mask: the on/off byte, then R, L, Ke, Vf. On, the
/// values are range-checked by [`Command::validate`]; off, each must be `+0.0` exactly
/// (one encoding per command), else it is rejected with its field.
fn decode_rl(r: &mut Reader<'_>) -> Result<CommandKind, DecodeError> {
    let enabled = r.u8()?;
    let p = RlParams {
        resistance_ohm: r.f32()?,
        inductance_h: r.f32()?,
        ke_v_s_per_rad: r.f32()?,
        diode_drop_v: r.f32()?,
    };
    match enabled {
        1 => Ok(CommandKind::SetRlCompensation { params: Some(p) }),
        0 => {
            for (v, field) in [
                (p.resistance_ohm, Field::RlResistanceOhm),
                (p.inductance_h, Field::RlInductanceH),
                (p.ke_v_s_per_rad, Field::RlKeVSPerRad),
                (p.diode_drop_v, Field::RlDiodeDropV),
            ] {
                if v.to_bits() != 0 {
                    return Err(out_of_range(field));
                }
            }
            Ok(CommandKind::SetRlCompensation { params: None })
        }
        _ => Err(out_of_range(Field::RlEnabled)),
    }
}
