"""Does ``dsa_wing.sweep`` release the GIL? Two Python threads sweeping at once.

    .venv/bin/python python/benchmarks/bench_threads.py

Each sweep runs on a one-thread pool (``threads=1``), so that one sweep keeps one core
busy: if the GIL were held, two threads would take twice one sweep's time; released, on
2 cores they take about one sweep's time. Also shown: the default (all cores) sweep, for
which two concurrent sweeps share the cores and take about twice as long as one.
"""

from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np

import dsa_wing

MU = np.linspace(40.0, 250.0, 12)
R3 = np.linspace(20.0, 150.0, 10)


def one(threads: int | None) -> float:
    t0 = time.perf_counter()
    dsa_wing.sweep(MU, R3, threads=threads)
    return time.perf_counter() - t0


def two_threads(threads: int | None) -> float:
    ths = [threading.Thread(target=dsa_wing.sweep, args=(MU, R3), kwargs={"threads": threads})
           for _ in range(2)]
    t0 = time.perf_counter()
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    return time.perf_counter() - t0


def best(fn, *args, n: int = 3) -> float:
    return min(fn(*args) for _ in range(n))


def main() -> int:
    print(f"{MU.size}×{R3.size} sweeps of 2 s runs, {os.cpu_count()} cores")
    t1 = best(one, 1)
    t2 = best(two_threads, 1)
    print(f"threads=1 per sweep: one sweep {t1:.3f} s, two sweeps from two Python threads {t2:.3f} s"
          f" → {t2 / t1:.2f}× one sweep (2.00× if the GIL were held)")
    a1 = best(one, None)
    a2 = best(two_threads, None)
    print(f"all cores per sweep: one sweep {a1:.3f} s, two concurrent {a2:.3f} s → {a2 / a1:.2f}×")
    return 0


if __name__ == "__main__":
    sys.exit(main())
