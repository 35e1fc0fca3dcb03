"""The ``progress=`` callback of the Fig. 4–6 studies (``collision_sweep``,
``inertia_ratio_sweep``, ``damage_sweep``): the semantics of :func:`dsa_wing.sweep`'s.

Expected values: the run counts are those of the Rust studies
(``host-sim/src/studies/{collision,inertia_ratio,damage}.rs``: 1 + 2 per angle; 2 per
ratio; 3 + ``CALIBRATION_STEPS`` (9) + 2 per cut); the results with a callback must equal
the same call without one exactly (the CLI's CSV text, which test_studies.py checks
against ``dsa-sim``).
"""

from __future__ import annotations

import threading

import pytest

import dsa_wing
from conftest import REPO

SCEN = REPO / "scenarios"

# (function, first argument, scenario, options, runs in all)
CASES = [
    pytest.param(
        dsa_wing.collision_sweep, [45.0, 0.0], "fig4_collision_neutral.toml",
        {"duration_s": 1.6, "sim": {"analysis_window_s": 0.5}}, 1 + 2 * 2, id="collision",
    ),
    pytest.param(
        dsa_wing.inertia_ratio_sweep, [0.9, 1.2], "fig5gh_inertia_ratio.toml",
        {"duration_s": 0.6}, 2 * 2, id="inertia_ratio",
    ),
    pytest.param(
        dsa_wing.damage_sweep, [0.0, 0.5], "fig6_damage_intact.toml",
        {"duration_s": 0.8}, 3 + 9 + 2 * 2, id="damage",
    ),
]


@pytest.mark.parametrize("fn,arg,scenario,opts,total", CASES)
def test_progress_is_monotone_ends_at_total_and_changes_nothing(fn, arg, scenario, opts, total):
    calls = []
    threads = set()

    def progress(done, t):
        calls.append((done, t))
        threads.add(threading.get_ident())

    got = fn(arg, SCEN / scenario, progress=progress, **opts)
    plain = fn(arg, SCEN / scenario, **opts)
    assert got.to_csv() == plain.to_csv()
    # Strictly increasing `done`, always out of the study's run count, ending at it.
    assert calls, "progress was never called"
    dones = [d for d, _ in calls]
    assert dones == sorted(set(dones)), calls
    assert all(t == total for _, t in calls), calls
    assert calls[-1] == (total, total)
    assert 1 <= dones[0] and len(calls) <= total
    # From the calling thread, as sweep(progress=).
    assert threads == {threading.get_ident()}


@pytest.mark.parametrize("fn,arg,scenario,opts,total", CASES)
def test_an_exception_in_progress_propagates_and_stops_the_study(fn, arg, scenario, opts, total):
    class Stop(Exception):
        pass

    calls = []

    def stop(done, t):
        calls.append((done, t))
        raise Stop(f"stopped at {done}/{t}")

    with pytest.raises(Stop, match=r"stopped at \d+/%d" % total):
        fn(arg, SCEN / scenario, progress=stop, **opts)
    # Called once: nothing after the exception.
    assert len(calls) == 1
    # The extension is usable afterwards and gives the plain result.
    again = fn(arg, SCEN / scenario, **opts)
    assert again.to_csv() == fn(arg, SCEN / scenario, **opts).to_csv()


def test_progress_must_be_callable():
    # Refused before anything runs, as dsa_wing.sweep(progress=3); also by the extension.
    with pytest.raises(TypeError, match="progress"):
        dsa_wing.collision_sweep([0.0], SCEN / "fig4_collision_neutral.toml", progress=3)
    with pytest.raises(TypeError, match="progress"):
        dsa_wing.damage_sweep([0.0], progress="no")
    sc = dsa_wing.Scenario.load(str(SCEN / "fig5gh_inertia_ratio.toml"))
    with pytest.raises(TypeError, match="progress"):
        dsa_wing._core.inertia_ratio_sweep(sc, [1.0], None, None, 3)


def test_a_bad_study_input_raises_before_any_progress():
    # The study's own error (an empty angle list: ParameterError naming angles_deg), with
    # no run done, so no call.
    calls = []
    with pytest.raises(dsa_wing.ParameterError, match="angles_deg"):
        dsa_wing.collision_sweep([], SCEN / "fig4_collision_neutral.toml",
                                 progress=lambda d, t: calls.append(d))
    assert calls == []
