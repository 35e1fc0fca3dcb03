"""scripts/trials_dt_check.py, the dt-halving comparison of `make trials-dt` (issue 11):
its Fisher exact test against published values and against scipy, and its verdicts."""

from __future__ import annotations

import importlib.util
import json
import pathlib

import pytest
from scipy.stats import fisher_exact

ROOT = pathlib.Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("trials_dt_check", ROOT / "scripts" / "trials_dt_check.py")
tdc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tdc)


def test_fisher_matches_the_tea_tasting_and_scipy():
    # Agresti (2002) Table 3.8, the tea-tasting experiment: two-sided p = 0.486.
    assert tdc.fisher_two_sided(3, 1, 1, 3) == pytest.approx(0.4857142857, rel=1e-9)
    # An independent computation: scipy's two-sided Fisher test, on tables like ours.
    for t in [(1, 9, 11, 3), (10, 90, 0, 100), (0, 100, 0, 100), (31, 69, 41, 59), (50, 0, 47, 3)]:
        want = fisher_exact([[t[0], t[1]], [t[2], t[3]]], alternative="two-sided").pvalue
        assert tdc.fisher_two_sided(*t) == pytest.approx(want, rel=1e-9, abs=1e-15)


def _run(outcomes, mode="async"):
    return {
        "scenario": "s",
        "mode": mode,
        "seed": 1,
        "n": len(outcomes),
        "trials": [{"outcome": o} for o in outcomes],
    }


def _check(tmp_path, base, half):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(base))
    b.write_text(json.dumps(half))
    return tdc.main([str(a), str(b)])


def test_verdicts(tmp_path, capsys):
    same = ["tip_over"] * 60 + ["escape"] * 40
    assert _check(tmp_path, _run(same), _run(same)) == 0
    assert "0/100 trials change outcome" in capsys.readouterr().out
    # 60 tip-overs against 20: Fisher p ~ 1e-8, far below 0.01/4: the check must fail.
    moved = ["tip_over"] * 20 + ["escape"] * 80
    assert _check(tmp_path, _run(same), _run(moved)) == 1
    # Not the same drive: refused, nothing compared.
    assert _check(tmp_path, _run(same), _run(same, mode="sync")) == 2
