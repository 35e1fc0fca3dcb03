"""Sweeps from threads and through executors give the same results as one plain sweep.

Timing (whether two threads finish in less than twice one sweep) is a benchmark, not a
test: see python/benchmarks/bench_threads.py.
"""

from __future__ import annotations

import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

import dsa_wing

MU = np.linspace(60.0, 200.0, 5)
R3 = np.linspace(30.0, 120.0, 4)
OPTS = {"duration_s": 0.8}

FIELDS = ("frequency_hz", "amplitude_deg", "converged", "oscillating", "growth_per_s",
          "max_real_eigenvalue", "electrical_w", "mu_threshold_linear", "mu", "r3")


def same(a: dsa_wing.SweepResult, b: dsa_wing.SweepResult) -> None:
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


@pytest.fixture(scope="module")
def reference() -> dsa_wing.SweepResult:
    return dsa_wing.sweep(MU, R3, **OPTS)


def test_sweep_grid_is_each_points_own_run(reference):
    assert reference.shape == (4, 5)
    assert reference.frequency_hz.shape == (4, 5) and reference.mu_threshold_linear.shape == (4,)
    # Point (i, j) is exactly simulate() at (r3[i], mu[j]).
    for i, j in [(0, 0), (2, 3), (3, 4)]:
        s = dsa_wing.simulate(dsa={"mu": MU[j], "r3_per_s": R3[i]}, record=False, **OPTS).summary()
        f = s["frequency_hz"]
        assert (f is None and np.isnan(reference.frequency_hz[i, j])) or f == reference.frequency_hz[i, j]
        assert s["amplitude_deg"] == reference.amplitude_deg[i, j]
        assert s["converged"] == reference.converged[i, j]


def test_two_threads_sweeping_get_the_right_results(reference):
    results: dict[str, dsa_wing.SweepResult] = {}
    errors: list[BaseException] = []

    def work(name: str, threads: int | None) -> None:
        try:
            results[name] = dsa_wing.sweep(MU, R3, threads=threads, **OPTS)
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    ths = [threading.Thread(target=work, args=("a", None)),
           threading.Thread(target=work, args=("b", 1)),
           threading.Thread(target=work, args=("c", 2))]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    assert not errors, errors
    for r in results.values():
        same(r, reference)


def test_thread_pool_executor(reference):
    with ThreadPoolExecutor(max_workers=2) as ex:
        same(dsa_wing.sweep(MU, R3, executor=ex, threads=1, **OPTS), reference)


def test_process_pool_executor(reference):
    with ProcessPoolExecutor(max_workers=2) as ex:
        same(dsa_wing.sweep(MU, R3, executor=ex, rows_per_task=3, **OPTS), reference)
