"""dsa_wing.identify / tune / calibrate against the CLI (issue 12 item 5).

The expected values are the outputs of the `dsa-sim` release binary for the same inputs
(`identify LOG --json --out robot.toml`, `tune --json`, `calibrate --json --out cal.toml`),
compared exactly: the Python functions are the same library calls. The physics checks
(identified I and k within 2 % of the simulated robot, tune within 0.3 Hz / 2°) are the
issue's tolerances, also asserted in `host-sim/tests/identify.rs` and `tune.rs`.
"""

from __future__ import annotations

import json
import math

import pytest

import dsa_wing

# The 4 s chirp log of docs/identify.md (default robot with the lumped wing, the model
# identify fits, and 0.3 N·mm gearbox friction).
CHIRP = {
    "wing": {"model": "lumped"},
    "sim": {"mode": "sync", "analysis_window_s": 4.0},
    "sync": {"waveform": "chirp", "amplitude": 0.3},
    "motor": {"coulomb_n_mm": 0.3},
}


@pytest.fixture(scope="module")
def chirp_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("identify") / "chirp.mcap"
    dsa_wing.simulate(duration_s=4.0, **CHIRP).to_mcap(path)
    return path


@pytest.mark.parametrize("args,kwargs", [
    ([], {}),
    (["--no-current", "--resistance-ohm", "9"], {"current": False, "resistance_ohm": 9}),
])
def test_identify_equals_cli(chirp_log, tmp_path, cli, args, kwargs):
    out = tmp_path / "robot.toml"
    expected = json.loads(cli("identify", str(chirp_log), "--json", "--out", str(out), *args).stdout)
    got = dsa_wing.identify(chirp_log, **kwargs)
    assert got.report == expected
    for k, v in expected.items():
        if k != "parameters":
            assert getattr(got, k) == v, k
    assert [e.__dict__ for e in got.parameters] == expected["parameters"]
    assert got.physical and got.robot is not None
    assert got.toml == out.read_text()
    # The robot simulates, and its inertia and stiffness are the true ones within 2 %
    # (issue 12; the lumped wing's robot: wing 600 + motor 541 g·mm², k 12.9 N·mm/rad).
    robot = dsa_wing.default_robot()
    total = robot["wing"]["inertia_g_mm2"] + robot["motor"]["inertia_g_mm2"]
    assert abs(got.value("inertia_total_g_mm2") / total - 1) < 0.02
    k = got.value("wing.stiffness_n_mm_per_rad")
    assert abs(k / robot["wing"]["stiffness_n_mm_per_rad"] - 1) < 0.02
    assert got.robot.get("wing.stiffness_n_mm_per_rad") == k


def test_identify_groups_only_without_r_and_current(chirp_log, cli):
    expected = json.loads(cli("identify", str(chirp_log), "--json", "--no-current").stdout)
    got = dsa_wing.identify(chirp_log, current=False)
    assert got.report == expected
    assert not got.physical and got.robot is None and got.toml is None
    assert got.electrical == "groups only"
    assert "I·R/Ke²" in [e.name for e in got.parameters]
    # And `--out` is refused by the CLI for the same reason.
    p = cli("identify", str(chirp_log), "--no-current", "--out", "/tmp/never.toml", check=False)
    assert p.returncode == 2 and "only parameter groups" in p.stderr


def test_identify_refusals_are_value_and_os_errors(tmp_path):
    # A 0.5 s self-excited run: too short and a single frequency (ValueError naming the
    # chirp run to record); a truncated file (OSError); a bad option (ParameterError).
    short = tmp_path / "short.mcap"
    dsa_wing.simulate(duration_s=0.5).to_mcap(short)
    with pytest.raises(ValueError, match="too short.*sync.waveform=chirp"):
        dsa_wing.identify(short)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(short.read_bytes()[:2000])
    with pytest.raises(OSError, match="MCAP"):
        dsa_wing.identify(cut)
    with pytest.raises(dsa_wing.ParameterError, match="kernel_ms") as e:
        dsa_wing.identify(short, kernel_ms=-1)
    assert e.value.key == "kernel_ms"
    with pytest.raises(dsa_wing.ParameterError) as e:
        dsa_wing.identify(short, resistance_ohm=True)
    assert e.value.key == "resistance_ohm"
    with pytest.raises(dsa_wing.ParameterError, match=r"\[0.01, 10000\]"):
        dsa_wing.identify(short, resistance_ohm=math.nan)


TUNE_CLI = ["--duration-s", "1.5", "--set", "sim.analysis_window_s=0.75"]
TUNE_PY = {"duration_s": 1.5, "sim": {"analysis_window_s": 0.75}}


def test_tune_equals_cli_and_reaches_the_target(cli_json):
    expected = cli_json("tune", "--frequency-hz", "22", "--amplitude-deg", "68", *TUNE_CLI)
    got = dsa_wing.tune(22, 68, **TUNE_PY)
    assert got.report == expected
    assert (got.mu, got.r3_per_s, got.kappa) == (
        expected["dsa.mu"], expected["dsa.r3_per_s"], expected["dsa.kappa"])
    assert got.reachable and got.hopf_margin > 0
    assert got.scenario.get("dsa.mu") == got.mu
    # The tuned scenario simulates to the target within 0.3 Hz / 2° (issue 12).
    s = dsa_wing.simulate(got.scenario).summary()
    assert abs(s["frequency_hz"] - 22) <= 0.3 and abs(s["amplitude_deg"] - 68) <= 2
    assert dsa_wing.Scenario.from_toml(got.toml) == got.scenario


def test_tune_unreachable_target_equals_cli(cli_json):
    expected = cli_json("tune", "--frequency-hz", "60", "--amplitude-deg", "60", *TUNE_CLI)
    got = dsa_wing.tune(60, 60, **TUNE_PY)
    assert got.report == expected
    assert not got.reachable and "unreachable" in got.message


@pytest.mark.parametrize("f,a,key", [(0, 60, "frequency_hz"), ("22", 60, "frequency_hz"),
                                     (22, math.inf, "amplitude_deg")])
def test_tune_refuses_bad_targets(f, a, key):
    with pytest.raises(dsa_wing.ParameterError) as e:
        dsa_wing.tune(f, a)
    assert e.value.key == key


def test_calibrate_simulated_and_from_a_log_equal_cli(tmp_path, cli, cli_json):
    out = tmp_path / "cal.toml"
    expected = json.loads(cli("calibrate", "--points", "7", "--json", "--out", str(out)).stdout)
    got = dsa_wing.calibrate(points=7)
    assert got.report == expected and got.toml == out.read_text()
    assert got.volts == expected["volts"] and got.samples == expected["samples"]
    # A rig log from the simulated calibration run (reference = the true speed at each
    # reading): the same table (the numbers round-trip through repr).
    run = dsa_wing.simulate(sim={"mode": "sync"})
    sa = run.samples
    log = tmp_path / "rig.csv"
    rows = ["t_s,v1_v,v2_v,omega_ref_rad_s"] + [
        f"{t!r},{a!r},{b!r},{w!r}" for t, a, b, w in zip(
            sa["t"].tolist(), sa["v1"].tolist(), sa["v2"].tolist(), sa["omega_true"].tolist())
    ]
    log.write_text("\n".join(rows) + "\n")
    from_log = dsa_wing.calibrate(log=log, points=7)
    assert from_log.report == cli_json("calibrate", "--points", "7", "--log", str(log))
    assert from_log.volts == pytest.approx(got.volts, abs=1e-12)
    assert from_log.omega_rad_s == pytest.approx(got.omega_rad_s, abs=1e-9)
    # Too narrow a speed range: refused (ValueError), as by the CLI.
    with pytest.raises(ValueError, match="does not cover the speed range"):
        dsa_wing.calibrate(log=log, min_speed_rad_s=500)
    with pytest.raises(dsa_wing.ParameterError) as e:
        dsa_wing.calibrate(points=1)
    assert e.value.key == "points"
    with pytest.raises(FileNotFoundError):
        dsa_wing.calibrate(log=tmp_path / "missing.csv")
