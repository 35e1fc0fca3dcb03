"""simulate → to_mcap → read_mcap gives identical arrays."""

from __future__ import annotations

import numpy as np

import dsa_wing


def test_round_trip_identical_arrays(tmp_path):
    run = dsa_wing.simulate(duration_s=0.6, dsa={"mu": 110})
    path = tmp_path / "run.mcap"
    run.to_mcap(path)
    log = dsa_wing.read_mcap(path)
    assert len(log) == len(run) == 1200
    for name in dsa_wing.TRACE_FIELDS:
        a, b = getattr(log, name), getattr(run, name)
        assert a.dtype == b.dtype, name
        np.testing.assert_array_equal(a, b, err_msg=name)  # exact; NaN == NaN
    # Sample values are exact; sample times are log times, kept to the nanosecond.
    for name in ("v1", "v2", "omega_true"):
        np.testing.assert_array_equal(log.samples[name], run.samples[name], err_msg=name)
    np.testing.assert_array_equal(np.round(run.samples["t"] * 1e9).astype(np.int64),
                                  np.round(log.samples["t"] * 1e9).astype(np.int64))
    assert np.max(np.abs(log.samples["t"] - run.samples["t"])) < 1e-9
    assert log.summary() == run.summary()
    assert log.scenario == run.scenario
    assert log.period_s == run.period_s


def test_every_documented_topic_is_in_the_log(tmp_path):
    from mcap.reader import make_reader

    run = dsa_wing.simulate(duration_s=0.1)
    path = tmp_path / "run.mcap"
    run.to_mcap(path)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    topics = {c.topic: c for c in summary.channels.values()}
    assert set(topics) == {t for t, _ in dsa_wing.MCAP_TOPICS}
    assert all(c.message_encoding == "json" for c in topics.values())


def test_switching_run_round_trip(tmp_path):
    run = dsa_wing.simulate(duration_s=0.1, fidelity="switching")
    path = tmp_path / "sw.mcap"
    run.to_mcap(path)
    log = dsa_wing.read_mcap(path)
    for name in dsa_wing.TRACE_FIELDS:
        np.testing.assert_array_equal(getattr(log, name), getattr(run, name), err_msg=name)
