"""Property tests (hypothesis) over the arguments of identify, tune and calibrate, as
``test_hypothesis.py`` does for the other public functions: whatever is passed, the call
returns or raises a documented exception type (``ValueError`` with ``ParameterError``,
``KeyError``, ``TypeError``, ``OSError``), never anything else (a Rust panic would be a
``PanicException``, a ``BaseException``). Budgets as there: short runs, few examples
(≈ 5 s for this file)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dsa_wing
from test_hypothesis import _long, _sections, call, junk, overrides, short_duration

wings = st.one_of(st.none(), st.sampled_from(["wing0", "left", "x"]), junk)


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """A 1.2 s chirp log (long enough to identify) and a 0.05 s run's log, as bytes."""
    d = tmp_path_factory.mktemp("hyp_identify")
    chirp = d / "chirp.mcap"
    dsa_wing.simulate(duration_s=1.2, sim={"mode": "sync", "analysis_window_s": 1.2},
                      sync={"waveform": "chirp", "amplitude": 0.3}).to_mcap(chirp)
    short = d / "short.mcap"
    dsa_wing.simulate(duration_s=0.05).to_mcap(short)
    return chirp, short.read_bytes()


@given(ke=junk, r=junk, current=junk | st.booleans(), supply=junk, kernel=junk, wing=wings)
@settings(max_examples=12)
def test_identify_any_arguments(logs, ke, r, current, supply, kernel, wing):
    call(dsa_wing.identify, logs[0], ke_v_s_per_rad=ke, resistance_ohm=r, current=current,
         supply_v=supply, kernel_ms=kernel, wing=wing)


@given(data=st.binary(max_size=600), cut=st.integers(0, 10**6), flips=st.lists(
    st.tuples(st.integers(0, 10**6), st.integers(0, 7)), max_size=3),
    text=st.text(max_size=300), wing=wings)
@settings(max_examples=20)
def test_identify_and_calibrate_any_log_bytes(logs, tmp_path, data, cut, flips, text, wing):
    """Random bytes, random text and a real log cut and bit-flipped, as identify's log and
    as calibrate's: an accepted result or a documented exception."""
    small = logs[1]
    p = tmp_path / "x.log"
    for content in (data, text.encode(), b"v_diff_v,omega_ref_rad_s\n" + text.encode(),
                    small[: cut % (len(small) + 1)]):
        b = bytearray(content)
        for pos, bit in flips:
            if b:
                b[pos % len(b)] ^= 1 << bit
        p.write_bytes(bytes(b))
        call(dsa_wing.identify, p, wing=wing)
        call(dsa_wing.calibrate, log=p, wing=wing, min_speed_rad_s=0)


@given(path=junk | st.sampled_from(["", "/", "/nonexistent/x.mcap", "/dev/null"]))
@settings(max_examples=8)
def test_identify_and_calibrate_any_path(path):
    call(dsa_wing.identify, path)
    call(dsa_wing.calibrate, log=path)


@given(f=junk | st.floats(0, 600), a=junk | st.floats(0, 200), flat=overrides)
@settings(max_examples=8)
def test_tune_any_arguments(f, a, flat):
    call(dsa_wing.tune, f, a, duration_s=0.05, **_sections(flat))


@given(points=junk | st.integers(-3, 20), min_speed=junk, duration_s=short_duration,
       flat=overrides)
@settings(max_examples=10)
def test_calibrate_any_arguments(points, min_speed, duration_s, flat):
    if duration_s is None or isinstance(duration_s, bool):
        duration_s = 0.05
    call(dsa_wing.calibrate, points=points, min_speed_rad_s=min_speed,
         duration_s=duration_s if not _long(duration_s) else 0.05, **_sections(flat))

