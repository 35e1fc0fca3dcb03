"""The Python API: scenarios as dicts, runs as numpy arrays, stability."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import dsa_wing


def test_default_robot_is_a_plain_nested_dict_with_units_in_keys():
    robot = dsa_wing.default_robot()
    assert list(robot) == list(dsa_wing.SECTIONS)
    assert robot["wing"]["inertia_g_mm2"] == 600.0
    assert robot["wing"]["stiffness_n_mm_per_rad"] == 12.9
    assert robot["dsa"]["mu"] == 125.0 and robot["dsa"]["r3_per_s"] == 60.0
    assert robot["adc"]["bits"] == 12 and isinstance(robot["adc"]["bits"], int)
    assert robot["sim"]["fidelity"] == "averaged"
    # Every key documented in key_specs, with the same default.
    specs = {k: d for k, _kind, d, _doc in dsa_wing.key_specs()}
    flat = {f"{s}.{k}": v for s, body in robot.items() for k, v in body.items()}
    assert flat == specs
    # The dict itself is a valid scenario (round trip).
    assert dsa_wing.scenario(robot) == dsa_wing.Scenario()


def test_load_scenario_and_toml_round_trip(tmp_path):
    sc = dsa_wing.scenario(wing={"span_mm": 65}, dsa={"mu": 100, "numerator": "raw"})
    path = tmp_path / "s.toml"
    path.write_text(sc.to_toml())
    back = dsa_wing.load_scenario(path)
    assert back == sc
    assert back["wing.span_mm"] == 65.0 and back["dsa.numerator"] == "raw"
    assert pickle.loads(pickle.dumps(sc)) == sc
    assert "dsa.mu=100" in repr(sc)


def test_overrides_by_section_and_by_dotted_key_agree():
    a = dsa_wing.simulate(duration_s=0.3, wing={"span_mm": 65}, dsa={"mu": 100})
    b = dsa_wing.simulate({"wing.span_mm": 65, "dsa.mu": 100, "sim.duration_s": 0.3,
                           "sim.analysis_window_s": 0.15})
    assert a.summary() == b.summary()
    np.testing.assert_array_equal(a.phi, b.phi)
    # A string for a number key is refused, as in a scenario file (issue 14; see
    # test_reliability_io.py::test_python_mu_string_refused); words stay words.
    with pytest.raises(dsa_wing.ParameterError, match=r'^dsa.mu = "100": must be a number'):
        dsa_wing.simulate(duration_s=0.3, dsa={"mu": "100"})
    c = dsa_wing.simulate(duration_s=0.3, wing={"span_mm": 65}, dsa={"mu": 100},
                          sim={"fidelity": "averaged"})
    assert c.summary() == a.summary()


def test_run_arrays():
    run = dsa_wing.simulate(duration_s=0.5)
    n = len(run)
    assert n == 1000 and run.period_s == 1 / 2000
    for name in dsa_wing.TRACE_FIELDS:
        a = getattr(run, name)
        assert isinstance(a, np.ndarray) and a.shape == (n,), name
        assert not a.flags.writeable, name
    assert run.phi.dtype == np.float64 and run.valid.dtype == np.bool_
    assert run.bridge_mode.dtype == np.uint8 and run.fault.dtype == np.uint16
    np.testing.assert_allclose(run.t, (np.arange(n) + 1) * run.period_s, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(run.v_terminal, run.v_terminal1 - run.v_terminal2)
    assert set(run.arrays()) == set(dsa_wing.TRACE_FIELDS)
    s = run.samples
    assert set(s) == {"t", "v1", "v2", "omega_true"} and s["t"].size >= n
    assert np.all(np.abs(run.duty) <= 0.7 + 1e-12)
    with pytest.raises(ValueError):
        run.phi[0] = 1.0
    summary = run.summary()
    for key in ("frequency_hz", "amplitude_deg", "converged", "oscillating", "power", "params"):
        assert key in summary
    assert run.scenario["sim.duration_s"] == 0.5


def test_nominal_point_oscillates_near_the_papers_numbers():
    # Paper: 22 Hz and 68° (half amplitude) at μ = 125, r3 = 60 in simulation.
    s = dsa_wing.simulate().summary()
    assert s["converged"]
    assert 20.0 < s["frequency_hz"] < 24.0
    assert 60.0 < s["amplitude_deg"] < 76.0


def test_record_false_keeps_the_summary_only():
    full = dsa_wing.simulate(duration_s=0.4)
    bare = dsa_wing.simulate(duration_s=0.4, record=False)
    assert len(bare) == 0 and bare.phi.size == 0
    assert bare.summary() == full.summary()


def test_stability_eigenvalues_match_the_documented_linear_model():
    # Independent: build the 4×4 matrix of host-sim/src/studies/stability.rs's doc comment from the
    # scenario keys and compare numpy's eigenvalues with the report's.
    # The lumped wing, whose inertia is the two keys below (the blade-element wing's is its
    # geometry: host-sim's unit test checks that one against the plant).
    sys_keys = dsa_wing.scenario(wing={"model": "lumped"}, dsa={"mu": 80, "r3_per_s": 70}).to_flat()
    rep = dsa_wing.stability(sys_keys)
    inertia = (sys_keys["wing.inertia_g_mm2"] + sys_keys["motor.inertia_g_mm2"]) * 1e-9
    k = sys_keys["wing.stiffness_n_mm_per_rad"] * 1e-3
    b = sys_keys["motor.viscous_n_mm_s_per_rad"] * 1e-3
    g = (80 * sys_keys["mapper.gain_per_unit"] * sys_keys["motor.kt_n_mm_per_a"] * 1e-3
         * sys_keys["bridge.supply_v"] / sys_keys["motor.resistance_ohm"])
    r3, kappa = 70.0, sys_keys["dsa.kappa"]
    from scipy_model import peak_normalized_b0

    b0 = peak_normalized_b0(r3, kappa)
    a = np.array([[0, 1, 0, 0], [-k / inertia, -b / inertia, g / inertia, 0], [0, 0, 0, 1],
                  [0, -b0, -kappa * r3**2, -r3 * (1 + kappa)]])
    ours = np.sort_complex(np.linalg.eigvals(a))
    theirs = np.sort_complex(dsa_wing.eigenvalues(sys_keys))
    np.testing.assert_allclose(theirs, ours, rtol=1e-6)
    assert rep["unstable"] == bool(np.max(ours.real) > 0)
    # The μ threshold is where the largest real part crosses zero.
    mu_c = rep["mu_threshold"]
    assert mu_c is not None
    below = dsa_wing.eigenvalues(sys_keys, dsa={"mu": mu_c * 0.999})
    above = dsa_wing.eigenvalues(sys_keys, dsa={"mu": mu_c * 1.001})
    assert below.real.max() < 0 < above.real.max()
    mu_curve, f_curve = dsa_wing.threshold_curve([70.0], sys_keys)
    assert mu_curve[0] == pytest.approx(mu_c, rel=1e-12)
    assert f_curve[0] == pytest.approx(rep["threshold_frequency_hz"], rel=1e-12)


def test_gil_is_released_during_simulate():
    # A Python thread keeps running while another simulates (it would not if the
    # extension held the GIL for the whole run).
    import threading
    import time

    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    try:
        t0 = time.perf_counter()
        dsa_wing.simulate(duration_s=120.0, record=False)  # ≈ 0.1–0.2 s of work
        t1 = time.perf_counter()
    finally:
        stop.set()
        th.join()
    during = [t for t in ticks if t0 < t < t1]
    assert t1 - t0 > 0.02
    assert len(during) >= 3, (t1 - t0, len(during))
