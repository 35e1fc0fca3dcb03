"""Property tests (hypothesis) over the arguments of every public function of dsa_wing:
whatever is passed, the call returns or raises one of the documented exception types —
``ParameterError`` / ``McapError`` (both ``ValueError``), ``UnknownKeyError``
(``KeyError``), ``TypeError`` for an argument of the wrong type, ``OSError`` for a path
that cannot be used — and never crashes the interpreter or raises anything else (a Rust
panic surfaces as ``pyo3_runtime.PanicException``, a ``BaseException``, and fails).

Budgets: simulated durations are kept short (≤ 0.05 s where a value is accepted) and
``max_examples`` small so that the whole file runs in about 30 s; deadlines are off (a
call's time depends on the machine's load, not on a bug). `make long`-style deeper runs:
``HYPOTHESIS_PROFILE=long``.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dsa_wing

DOCUMENTED = (ValueError, KeyError, TypeError, OSError)

settings.register_profile(
    "ci", max_examples=12, deadline=None, derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.register_profile(
    "long", max_examples=500, deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# Anything a caller might pass by mistake.
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, -1.0, 1e-300, 5e-324, 1e300, math.inf, -math.inf, math.nan]),
    st.text(max_size=8),
    st.lists(st.floats(-1e3, 1e3), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)
short_duration = st.one_of(st.floats(0.0, 0.05), junk.filter(lambda v: not _long(v)))
# Keys whose any accepted value keeps a 0.05 s run cheap, and some unknown ones.
KEYS = ["dsa.mu", "dsa.r3_per_s", "dsa.kappa", "wing.inertia_g_mm2", "mapper.duty_max",
        "wing.stiffness_n_mm_per_rad", "sim.seed", "sim.fidelity", "dsa.nope", "nosuch.key"]
overrides = st.dictionaries(st.sampled_from(KEYS), junk, max_size=3)


def _long(v) -> bool:
    """Durations that would be accepted and simulate for long (not a bug, just slow)."""
    try:
        x = float(v)
    except (TypeError, ValueError, OverflowError):
        return False
    return math.isfinite(x) and x > 0.05


def _sections(flat: dict) -> dict:
    out: dict = {}
    for k, v in flat.items():
        sec, name = k.split(".", 1)
        out.setdefault(sec, {})[name] = v
    return out


def call(f, *args, **kwargs):
    """Calls f; an exception of a documented type is an accepted outcome."""
    try:
        return f(*args, **kwargs)
    except DOCUMENTED:
        return None


@settings(max_examples=8)
@given(duration_s=short_duration, fidelity=junk | st.sampled_from(["averaged", "switching"]),
       seed=junk, record=st.booleans(), flat=overrides)
def test_simulate_any_arguments(duration_s, fidelity, seed, record, flat):
    if _long(duration_s):
        return
    run = call(dsa_wing.simulate, duration_s=duration_s if duration_s is not None else 0.02,
               fidelity=fidelity, seed=seed, record=record, **_sections(flat))
    if run is not None:
        s = run.summary()
        assert isinstance(s, dict)


@given(scenario=junk, flat=overrides)
def test_scenario_stability_eigenvalues_any_arguments(scenario, flat):
    sections = _sections(flat)
    call(dsa_wing.scenario, scenario, **sections)
    call(dsa_wing.stability, scenario, **sections)
    call(dsa_wing.eigenvalues, scenario, **sections)


@given(r3=st.one_of(junk, st.lists(junk, max_size=4)), flat=overrides)
def test_threshold_curve_any_arguments(r3, flat):
    call(dsa_wing.threshold_curve, r3, **_sections(flat))


@given(mu=st.one_of(junk, st.lists(junk, max_size=2)),
       r3=st.one_of(junk, st.lists(junk, max_size=2)),
       duration_s=short_duration, threads=st.one_of(st.none(), st.integers(-2, 4), junk),
       rows_per_task=st.one_of(st.integers(-2, 3), junk))
@settings(max_examples=8)
def test_sweep_any_arguments(mu, r3, duration_s, threads, rows_per_task):
    if _long(duration_s) or duration_s is None or (isinstance(threads, int) and threads > 4):
        return
    call(dsa_wing.sweep, mu, r3, duration_s=duration_s, threads=threads,
         rows_per_task=rows_per_task)


@pytest.mark.parametrize("study,arg", [("collision_sweep", "angles_deg"),
                                       ("inertia_ratio_sweep", "ratios"),
                                       ("damage_sweep", "cuts")])
@given(values=st.one_of(junk, st.lists(junk, max_size=2)), duration_s=short_duration,
       seed=junk)
@settings(max_examples=5)
def test_studies_any_arguments(study, arg, values, duration_s, seed):
    if _long(duration_s) or duration_s is None:
        return
    call(getattr(dsa_wing, study), values, duration_s=duration_s, seed=seed, threads=1)


# Flights of 0.03 s after 0.01 s held: any accepted n (≤ 3 here) stays cheap.
TINY_FLIGHT = {"flight": {"release_s": 0.01, "duration_s": 0.03}, "sim": {"analysis_window_s": 0.02}}


@given(n=st.one_of(st.integers(-2, 3), junk.filter(lambda v: not (isinstance(v, int) and v > 3))),
       mode=junk | st.sampled_from(["async", "sync", "off", "ASYNC"]), seed=junk,
       threads=st.one_of(st.none(), st.integers(-1, 2)),
       trials_per_task=st.one_of(st.none(), st.integers(-1, 3), junk),
       index=st.one_of(st.integers(-2, 3), junk))
@settings(max_examples=8)
def test_trials_any_arguments(n, mode, seed, threads, trials_per_task, index):
    r = call(dsa_wing.trials, "fig7_trials_open_air", mode=mode, n=n, seed=seed,
             threads=threads, trials_per_task=trials_per_task,
             progress=(lambda d, t: None) if trials_per_task is not None else None,
             **TINY_FLIGHT)
    if r is not None:
        assert r.n == n and r.index.size == n and 0 <= r.wilson95[0] <= r.wilson95[1] <= 1
    call(dsa_wing.trial_flight, "fig7_trials_open_air", mode=mode, index=index, seed=seed,
         **TINY_FLIGHT)


@given(duration_s=short_duration, seed=junk, flat=overrides)
@settings(max_examples=5)
def test_simulate_pair_any_arguments(duration_s, seed, flat):
    if _long(duration_s) or duration_s is None:
        return
    call(dsa_wing.simulate_pair, duration_s=duration_s, seed=seed, **_sections(flat))


@given(text=st.one_of(st.text(max_size=200), st.from_regex(
    r"\[(sim|dsa|wing|mapper)\]\n[a-z_]{1,12} = (-?[0-9.e]{1,8}|\"[a-z]{0,6}\"|\[[0-9., ]{0,8}\])\n",
    fullmatch=True)), key=junk | st.sampled_from(KEYS), value=junk)
def test_scenario_methods_any_arguments(text, key, value):
    sc = call(dsa_wing.Scenario.from_toml, text)
    base = dsa_wing.scenario()
    call(base.get, key)
    call(base.replace, {key: value} if isinstance(key, str) else key)
    call(lambda: key in base)
    if sc is not None:
        assert dsa_wing.Scenario.from_toml(sc.to_toml()) == sc


@given(path=junk | st.sampled_from(["", "/", "/nonexistent/x.toml", "/dev/null"]))
def test_load_scenario_any_path(path, tmp_path):
    call(dsa_wing.load_scenario, path)


@pytest.fixture(scope="module")
def small_log(tmp_path_factory) -> bytes:
    p = tmp_path_factory.mktemp("hyp") / "run.mcap"
    dsa_wing.simulate(duration_s=0.05).to_mcap(p)
    return p.read_bytes()


@given(data=st.binary(max_size=600), cut=st.integers(0, 10**6), flips=st.lists(
    st.tuples(st.integers(0, 10**6), st.integers(0, 7)), max_size=3),
    partial=st.booleans(), wing=st.one_of(st.none(), st.sampled_from(["wing0", "left", "x"]), junk))
@settings(max_examples=40)
def test_read_mcap_any_bytes(small_log, tmp_path, data, cut, flips, partial, wing):
    """Random bytes, and a real log cut and bit-flipped: McapError (a ValueError) or a
    RecordedRun, never another exception."""
    p = tmp_path / "x.mcap"
    for content in (data, small_log[: cut % (len(small_log) + 1)]):
        b = bytearray(content)
        for pos, bit in flips:
            if b:
                b[pos % len(b)] ^= 1 << bit
        p.write_bytes(bytes(b))
        try:
            r = dsa_wing.read_mcap(p, wing=wing, partial=partial)
        except dsa_wing.McapError:
            continue
        assert len(r) == r.t.size


@given(path=junk)
def test_read_mcap_any_path(path):
    with pytest.raises(dsa_wing.McapError):
        dsa_wing.read_mcap(path if path not in ("",) else "/nonexistent/" + str(path))


@given(data=st.binary(max_size=400), pwm_hz=junk | st.floats(1, 1e6))
@settings(max_examples=20)
def test_telemetry_to_mcap_any_capture(tmp_path, data, pwm_hz):
    cap = tmp_path / "cap.bin"
    cap.write_bytes(data)
    call(dsa_wing.telemetry_to_mcap, cap, tmp_path / "out.mcap", pwm_hz=pwm_hz)


@given(path=junk | st.sampled_from(["/", "/nonexistent/dir/x.mcap"]))
@settings(max_examples=8)
def test_to_mcap_any_path(path):
    run = dsa_wing.simulate(duration_s=0.01)
    if isinstance(path, str) and path and not path.startswith("/"):
        return  # a relative name would write into the working directory
    call(run.to_mcap, path)


def test_key_specs_and_default_robot_are_total():
    specs = dsa_wing.key_specs()
    assert specs and all(len(s) == 4 for s in specs)
    robot = dsa_wing.default_robot()
    assert dsa_wing.scenario(**robot) == dsa_wing.scenario()
    assert np.all(np.isfinite(dsa_wing.eigenvalues().real))
