"""Firmware telemetry → MCAP → read_mcap, analysed like a simulated run.

The capture is written here with an encoder of our own, straight from the wire format in
``docs/telemetry.md`` (COBS, CRC-16/IBM-3740, the Sample body table) — independent of the
Rust ``dsa-telemetry`` crate that decodes it — from a simulated run, reporting every second
period as the firmware does. The expected values are the run's own arrays, rounded to f32
(the wire's precision).
"""

from __future__ import annotations

import struct

import numpy as np
import pytest

import dsa_wing


def crc16_ibm3740(data: bytes) -> int:
    """CRC-16/IBM-3740: poly 0x1021, init 0xFFFF, no reflection, no final XOR."""
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def test_crc_check_value():
    # The catalogue check value of CRC-16/IBM-3740 (docs/telemetry.md).
    assert crc16_ibm3740(b"123456789") == 0x29B1


def cobs(payload: bytes) -> bytes:
    out, block = bytearray(), bytearray()
    for b in payload:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += bytes([255]) + block
                block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out) + b"\x00"


def sample_frame(seq: int, wing: int, period: int, v1: float, v2: float, omega: float,
                 valid: bool, tau_d: float, duty: float, bridge: int, mode: int,
                 faults: int, supply: float) -> bytes:
    body = struct.pack("<BBBBIffffffH", wing, int(valid), bridge, mode, period,
                       v1, v2, omega, tau_d, duty, supply, faults)
    assert len(body) == 34  # docs/telemetry.md: Sample body 34 bytes
    payload = struct.pack("<BBH", 1, 0x01, seq) + body
    return cobs(payload + struct.pack("<H", crc16_ibm3740(payload)))


def test_capture_reads_back_like_the_run(tmp_path):
    run = dsa_wing.simulate(duration_s=0.1)
    n = len(run)
    f32 = lambda x: np.float32(x).item()  # noqa: E731
    wire = bytearray(b"\x00")
    reported = list(range(0, n - 1, 2))  # the firmware reports every second period
    for seq, p in enumerate(reported):
        wire += sample_frame(
            seq, 0, p, f32(run.v_terminal1[p]), f32(run.v_terminal2[p]),
            f32(run.omega_est[p]), bool(run.valid[p]), f32(run.tau_d[p]),
            f32(run.duty[p + 1]), int(run.bridge_mode[p + 1]), 1, int(run.fault[p]), 15.0)
    wire[40] ^= 0x01  # corrupt the first frame: a CRC error, counted and skipped
    cap = tmp_path / "capture.bin"
    cap.write_bytes(bytes(wire))
    out = tmp_path / "recorded.mcap"
    summary = dsa_wing.telemetry_to_mcap(cap, out)
    assert summary["decode_errors"] == 1
    assert summary["left"]["samples"] == len(reported) - 1
    assert summary["lost_frames"] == 0  # the first decoded frame starts the count

    log = dsa_wing.read_mcap(out)
    assert log.is_telemetry and log.summary() is None
    assert log.capture()["frames"] == len(reported) - 1
    assert log.period_s == pytest.approx(1 / 2000, rel=1e-15)
    p = np.array(reported[1:])
    # Tick times: the end of each reported period, (p + 1) T, as the run's t.
    np.testing.assert_allclose(log.t, run.t[p], rtol=0, atol=1e-9)
    f = lambda a: a.astype(np.float32).astype(np.float64)  # noqa: E731
    np.testing.assert_array_equal(log.omega_est, f(run.omega_est[p]))
    np.testing.assert_array_equal(log.valid, run.valid[p])
    np.testing.assert_array_equal(log.tau_d, f(run.tau_d[p]))
    np.testing.assert_array_equal(log.v_terminal1, f(run.v_terminal1[p]))
    # The command issued at tick p is the run's duty of period p + 1.
    np.testing.assert_array_equal(log.duty_next, f(run.duty[p + 1]))
    np.testing.assert_array_equal(log.bridge_mode_next, run.bridge_mode[p + 1])
    np.testing.assert_array_equal(log.period_index, p.astype(np.uint32))
    assert np.all(log.supply_v == 15.0) and np.all(log.controller_mode == 1)
    assert not hasattr(log, "phi")  # the board does not measure the stroke angle


def test_bad_captures_raise(tmp_path):
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"not telemetry\x00\x01\x02\x00")
    out = tmp_path / "x.mcap"
    with pytest.raises(ValueError, match="no valid telemetry Sample frame"):
        dsa_wing.telemetry_to_mcap(junk, out)
    with pytest.raises(FileNotFoundError):
        dsa_wing.telemetry_to_mcap(tmp_path / "missing.bin", out)
    with pytest.raises(ValueError, match="pwm_hz"):
        dsa_wing.telemetry_to_mcap(junk, out, pwm_hz=0.0)
    assert not out.exists()


def test_pair_log_reads_either_wing(tmp_path):
    pair = dsa_wing.simulate_pair(duration_s=0.1)
    path = tmp_path / "pair.mcap"
    pair.to_mcap(path)
    for wing, ref in (("left", pair.left), ("right", pair.right)):
        log = dsa_wing.read_mcap(path, wing=wing)
        np.testing.assert_array_equal(log.phi, ref.phi)
        np.testing.assert_array_equal(log.duty, ref.duty)
    with pytest.raises(ValueError, match="no topics for wing 'wing7'"):
        dsa_wing.read_mcap(path, wing="wing7")
