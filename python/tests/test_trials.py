"""dsa_wing.trials (paper Fig. 7F–H): the CLI's trials, paired between the drives, the
same outcomes through any executor (a local dask cluster, a thread pool with progress),
one trial flown again, bad arguments refused by name, and the Fig. 7 figure.

Flights are shortened (0.2 s held, 0.3 s flown): these tests are about the bookkeeping,
not the physics (docs/freeflight.md "Trials" has the long runs)."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from matplotlib.figure import Figure

import dsa_wing
from dsa_wing import figures

SHORT = {"flight": {"release_s": 0.2, "duration_s": 0.3}, "sim": {"analysis_window_s": 0.2}}
SCENARIO = "fig7_trials_open_air"

ARRAYS = ("index", "noise_seed", "outcome", "outcome_code", "release_x_m", "release_y_m",
          "release_yaw_rad", "release_roll_rad", "release_pitch_rad", "failure_time_s",
          "top_time_s", "max_height_mm", "final_height_mm", "max_tilt_deg", "max_radius_mm",
          "mean_yaw_rate_deg_per_s", "lift_mn")


def same(a: dsa_wing.TrialsResult, b: dsa_wing.TrialsResult) -> None:
    for f in ARRAYS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert (a.successes, a.wilson95, a.failures) == (b.successes, b.wilson95, b.failures)
    assert a.trials == b.trials


@pytest.fixture(scope="module")
def reference() -> dsa_wing.TrialsResult:
    return dsa_wing.trials(SCENARIO, mode="async", n=4, seed=3, **SHORT)


def test_trials_are_the_clis(cli, reference):
    # Expected: `dsa-sim trials --json` for the same scenario, mode, n, seed and keys
    # lists the same trials (every field, exact floats) and the same aggregate.
    sets = [a for k, v in (("flight.release_s", 0.2), ("flight.duration_s", 0.3),
                           ("sim.analysis_window_s", 0.2)) for a in ("--set", f"{k}={v}")]
    p = cli("trials", f"scenarios/{SCENARIO}.toml", "--mode", "async", "--n", "4",
            "--seed", "3", "--json", *sets)
    j = json.loads(p.stdout)
    assert j["trials"] == reference.trials
    assert (j["n"], j["successes"], j["mode"], j["seed"]) == (4, reference.successes, "async", 3)
    assert tuple(j["wilson95"]) == reference.wilson95
    assert j["failures"] == reference.failures
    assert list(reference.outcome) == [t["outcome"] for t in j["trials"]]
    assert np.array_equal(reference.index, np.arange(4))
    # Counts add up and the interval is the library's Wilson interval of them.
    assert reference.successes + sum(reference.failures.values()) == 4
    assert reference.wilson95 == dsa_wing._core.wilson95(reference.successes, 4)


def test_dask_local_cluster_gives_the_local_outcomes(reference):
    # Expected: the trials split over tasks of a local dask.distributed cluster (two
    # workers) are identical, field by field, to one local call.
    import distributed  # in the test extras and python/venv.sh: a missing one fails

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ex = client.get_executor()
        r = dsa_wing.trials(SCENARIO, mode="async", n=4, seed=3, executor=ex,
                            trials_per_task=1, threads=1, **SHORT)
    same(r, reference)


def test_thread_pool_progress_and_batches(reference):
    # Expected: any split of the trials (executor tasks of 3, local batches of 1) gives
    # the same trials; progress rises to n.
    calls: list[tuple[int, int]] = []
    with ThreadPoolExecutor(max_workers=2) as ex:
        r = dsa_wing.trials(SCENARIO, mode="async", n=4, seed=3, executor=ex,
                            trials_per_task=3, progress=lambda d, t: calls.append((d, t)),
                            **SHORT)
    same(r, reference)
    assert sorted(calls) == calls and calls[-1] == (4, 4) and len(calls) == 2
    calls.clear()
    r2 = dsa_wing.trials(SCENARIO, mode="async", n=4, seed=3, trials_per_task=1,
                         progress=lambda d, t: calls.append((d, t)), **SHORT)
    same(r2, reference)
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]


def test_paired_releases_and_one_trial_again(reference):
    # Expected: the synchronous series of the same seed starts from the same releases
    # and noise seeds (paired), flies different flights; trial_flight(i) is trial i.
    y = dsa_wing.trials(SCENARIO, mode="sync", n=4, seed=3, **SHORT)
    for f in ("release_x_m", "release_y_m", "release_yaw_rad", "release_roll_rad",
              "release_pitch_rad", "noise_seed"):
        np.testing.assert_array_equal(getattr(y, f), getattr(reference, f), err_msg=f)
    assert not np.array_equal(y.lift_mn, reference.lift_mn)
    # Release spreads of the scenario: yaw in [0, 60°), offset within 10 mm.
    assert np.all((reference.release_yaw_rad >= 0) & (reference.release_yaw_rad < np.pi / 3))
    assert np.all(np.hypot(reference.release_x_m, reference.release_y_m) <= 0.010)
    tf = dsa_wing.trial_flight(SCENARIO, mode="async", index=2, seed=3, **SHORT)
    assert tf.outcome == reference.outcome[2]
    assert tf.summary["max_height_mm"] == reference.max_height_mm[2]
    assert tf.release["x_m"] == reference.release_x_m[2]
    # The recorded trajectory starts at the release point and spans the 0.3 s flight.
    assert tf.x_m[0] == pytest.approx(reference.release_x_m[2], abs=1e-4)
    assert tf.t_s[-1] == pytest.approx(0.3, abs=1e-3)
    assert 1e3 * (tf.z_m.max() - tf.z_m[0]) == pytest.approx(reference.max_height_mm[2], rel=0.02)


@pytest.mark.parametrize("kw,key", [({"n": 0}, "n"), ({"n": 10_001}, "n"), ({"n": True}, "n"),
                                    ({"n": 2.0}, "n"), ({"mode": "off"}, "mode"),
                                    ({"mode": 1}, "mode"), ({"seed": -1}, "seed"),
                                    ({"threads": 0}, "threads")])
def test_bad_arguments_name_the_field(kw, key):
    args = {"mode": "async", "n": 2, **kw}
    with pytest.raises(dsa_wing.ParameterError) as e:
        dsa_wing.trials(SCENARIO, **args, **SHORT)
    assert str(e.value).startswith(f"{key} = ")


def test_fig7_draws_the_rates_and_trajectories(reference):
    # Expected: the figure's rates and intervals are the trials' own; the paper's are
    # 9/12 and 2/12 with their Wilson intervals (tabulated: [0.4677, 0.9111] and
    # [0.0470, 0.4480]); one trajectory per drive in the height and top-view panels.
    y = dsa_wing.trials(SCENARIO, mode="sync", n=4, seed=3, **SHORT)
    r = figures.fig7(results=(reference, y), trajectories=1, fig=Figure())
    assert list(r.axes) == ["rates", "height", "top"]
    np.testing.assert_array_equal(r.data["success_rate"], [reference.success_rate, y.success_rate])
    np.testing.assert_array_equal(r.data["wilson95"], [reference.wilson95, y.wilson95])
    np.testing.assert_allclose(r.data["paper_rate"], [0.75, 2 / 12])
    np.testing.assert_allclose(r.data["paper_wilson95"], [[0.4677, 0.9111], [0.0470, 0.4480]],
                               atol=5e-5)
    assert len(r.axes["height"].lines) == 3  # two trajectories and the top line
    assert r.data["height_mm_dsa_0"].size == r.data["t_s_dsa_0"].size > 0


def test_fig7_draws_into_given_axes_and_saves_only_when_asked(reference, tmp_path, monkeypatch):
    # Expected: ax= (three Axes) is drawn into and its figure returned; nothing is written
    # without save=; save= writes a PNG there.
    monkeypatch.chdir(tmp_path)
    f = Figure()
    axes = f.subplots(1, 3)
    r = figures.fig7(results=(reference, reference), trajectories=1, ax=axes)
    assert r.fig is f and [r.axes[k] for k in ("rates", "height", "top")] == list(axes)
    assert list(tmp_path.iterdir()) == []
    r.save(tmp_path / "fig7.png")
    assert (tmp_path / "fig7.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="3 panel"):
        figures.fig7(results=(reference, reference), ax=axes[:2])
