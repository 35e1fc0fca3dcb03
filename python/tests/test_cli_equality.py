"""Python and the CLI compute the same thing: the same numbers, compared exactly.

The expected values are the outputs of the `dsa-sim` release binary for the same scenario
(`run --json`, `stability --json`, `sweep --out grid.csv`).
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import dsa_wing

SCENARIO_TOML = """
[sim]
name = "py-vs-cli"
duration_s = 1.5
analysis_window_s = 0.75
[wing]
span_mm = 66
[dsa]
mu = 110
r3_per_s = 75
"""


def test_default_run_equals_cli(cli_json):
    expected = cli_json("run", "--quiet")
    got = dsa_wing.simulate().summary()
    assert got == expected


def test_summary_json_text_parses_to_the_cli_summary(cli_json):
    import json

    expected = cli_json("run", "--quiet", "--set", "dsa.mu=90")
    run = dsa_wing.simulate(dsa={"mu": 90})
    assert json.loads(run.summary_json()) == expected


@pytest.mark.parametrize("record", [True, False])
def test_scenario_file_with_overrides_equals_cli(tmp_path, cli_json, record):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO_TOML)
    expected = cli_json(
        "run", str(path), "--quiet", "--set", "motor.resistance_ohm=8.5",
        "--set", "dsa.kappa=0.4", "--seed", "7",
    )
    got = dsa_wing.simulate(
        dsa_wing.load_scenario(path), seed=7, record=record,
        motor={"resistance_ohm": 8.5}, dsa={"kappa": 0.4},
    ).summary()
    assert got == expected
    assert got["name"] == "py-vs-cli" and got["params"]["wing.span_mm"] == 66


def test_duration_and_fidelity_options_equal_cli(cli_json):
    # --duration-s shortens the analysis window as the CLI does; switching fidelity.
    expected = cli_json("run", "--quiet", "--fidelity", "switching", "--duration-s", "0.4")
    got = dsa_wing.simulate(fidelity="switching", duration_s=0.4).summary()
    assert got == expected
    assert got["fidelity"] == "switching" and got["params"]["sim.analysis_window_s"] == 0.2


def test_stability_equals_cli(cli_json):
    expected = cli_json("stability", "--set", "dsa.r3_per_s=90", "--set", "wing.span_mm=68")
    got = dsa_wing.stability(dsa={"r3_per_s": 90}, wing={"span_mm": 68})
    assert got == expected


def _f(text: str) -> float:
    return float(text)  # Rust prints f64 with the shortest round-trip digits, NaN as "NaN"


def test_sweep_equals_cli_csv(tmp_path, cli):
    out = tmp_path / "grid.csv"
    cli("sweep", "--quiet", "--mu", "40:160:4", "--r3", "30:90:3", "--duration-s", "1.0",
        "--out", str(out))
    rows = list(csv.DictReader(out.open()))
    res = dsa_wing.sweep(np.linspace(40, 160, 4), np.linspace(30, 90, 3), duration_s=1.0)
    # CLI order: r3 outer, mu inner; ours: [i_r3, j_mu].
    assert len(rows) == res.frequency_hz.size
    for n, row in enumerate(rows):
        i, j = divmod(n, res.mu.size)
        assert _f(row["mu"]) == res.mu[j] and _f(row["r3_per_s"]) == res.r3[i]
        for key in ("frequency_hz", "amplitude_deg", "growth_per_s", "max_real_eigenvalue",
                    "electrical_w"):
            a, b = _f(row[key]), getattr(res, key)[i, j]
            assert (math.isnan(a) and math.isnan(b)) or a == b, (key, row, b)
        # Booleans are true/false in every CLI CSV (docs/mcap.md).
        assert row["converged"] == str(bool(res.converged[i, j])).lower()
        assert row["oscillating"] == str(bool(res.oscillating[i, j])).lower()
        a, b = _f(row["mu_threshold_linear"]), res.mu_threshold_linear[i]
        assert (math.isnan(a) and math.isnan(b)) or a == b


def test_mcap_from_cli_reads_like_a_python_run(tmp_path, cli):
    path = tmp_path / "cli.mcap"
    cli("run", "--quiet", "--duration-s", "0.5", "--out", str(path))
    log = dsa_wing.read_mcap(path)
    run = dsa_wing.simulate(duration_s=0.5)
    for name in dsa_wing.TRACE_FIELDS:
        np.testing.assert_array_equal(getattr(log, name), getattr(run, name), err_msg=name)
    assert log.summary() == run.summary()
    assert log.scenario == run.scenario
