"""dsa_wing against the same model written directly with scipy's solve_ivp.

    .venv/bin/python python/benchmarks/bench_vs_scipy.py [--full] [--json out.json]

1. The 2 s nominal run (μ = 125, r3 = 60): ``dsa_wing.simulate()`` against
   ``scipy_model`` in its two timings — ``continuous`` (the paper's ODEs, one
   ``solve_ivp`` call) and ``sampled`` (the controller's PWM-period timing, the model the
   simulator really integrates, one ``solve_ivp`` call per period).
2. A 20×20 (μ, r3) sweep of 2 s runs: ``dsa_wing.sweep`` (all cores) against the scipy
   models over the same grid on a process pool with one worker per core. The continuous
   baseline runs the whole grid; the sampled one runs a spread subset of
   ``--sampled-points`` points and is scaled to 400 (``--full`` runs all 400).

Same machine, same run; the ratios are printed at the end.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scipy_model  # noqa: E402

import dsa_wing  # noqa: E402

MU = np.linspace(20.0, 250.0, 20)
R3 = np.linspace(10.0, 150.0, 20)


def timed(fn, repeat: int) -> tuple[float, object]:
    """Median wall time of ``repeat`` calls, and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _point(args: tuple[dict, str]) -> tuple[float, float]:
    flat, timing = args
    return scipy_model.frequency_amplitude(flat, timing)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--full", action="store_true", help="run the sampled scipy sweep on all 400 points")
    ap.add_argument("--sampled-points", type=int, default=20)
    ap.add_argument("--json", help="write the numbers here")
    a = ap.parse_args()
    workers = os.cpu_count() or 2
    res: dict[str, float] = {}

    # The lumped wing: the model scipy_model implements (the default robot's is blade_element).
    base = dsa_wing.scenario("nominal")
    flat = base.to_flat()
    ideal = dsa_wing.scenario(base, sim={"averaged_model": "ideal"}, mapper={"rl_compensation": "off"})

    # --- one run
    res["rust_run_s"], run = timed(lambda: dsa_wing.simulate(base), 20)
    res["rust_run_ideal_s"], _ = timed(lambda: dsa_wing.simulate(ideal), 20)
    res["scipy_continuous_run_s"], _ = timed(lambda: scipy_model.frequency_amplitude(flat, "continuous"), 3)
    res["scipy_sampled_run_s"], _ = timed(lambda: scipy_model.frequency_amplitude(flat, "sampled"), 2)
    s = run.summary()
    print(f"nominal 2 s run: {s['frequency_hz']:.3f} Hz, {s['amplitude_deg']:.2f}°")
    print(f"  dsa_wing.simulate           {1e3 * res['rust_run_s']:9.2f} ms   (ideal average: {1e3 * res['rust_run_ideal_s']:.2f} ms)")
    print(f"  scipy continuous (1 call)   {1e3 * res['scipy_continuous_run_s']:9.1f} ms")
    print(f"  scipy sampled (per period)  {1e3 * res['scipy_sampled_run_s']:9.1f} ms")

    # --- 20×20 sweep
    res["rust_sweep_s"], sw = timed(lambda: dsa_wing.sweep(MU, R3, base), 3)
    grid = [(dict(flat, **{"dsa.mu": float(m), "dsa.r3_per_s": float(r)})) for r in R3 for m in MU]
    with ProcessPoolExecutor(max_workers=workers) as ex:
        t0 = time.perf_counter()
        cont = list(ex.map(_point, [(g, "continuous") for g in grid], chunksize=4))
        res["scipy_continuous_sweep_s"] = time.perf_counter() - t0
        pts = grid if a.full else grid[:: max(1, len(grid) // a.sampled_points)][: a.sampled_points]
        t0 = time.perf_counter()
        list(ex.map(_point, [(g, "sampled") for g in pts], chunksize=1))
        dt = time.perf_counter() - t0
        res["scipy_sampled_sweep_s"] = dt * len(grid) / len(pts)
        res["scipy_sampled_sweep_points_run"] = len(pts)
    f_cont = np.array([c[0] for c in cont]).reshape(sw.frequency_hz.shape)
    both = sw.oscillating & np.isfinite(f_cont)
    dev = np.abs(f_cont[both] / sw.frequency_hz[both] - 1) if both.any() else np.array([np.nan])
    print(f"20×20 sweep of 2 s runs on {workers} cores (continuous scipy vs simulator, where both "
          f"oscillate: median frequency deviation {100 * np.median(dev):.1f} %, largest "
          f"{100 * dev.max():.1f} % near the onset, where the RL drive average differs from the ideal one)")
    print(f"  dsa_wing.sweep              {res['rust_sweep_s']:9.3f} s")
    print(f"  scipy continuous            {res['scipy_continuous_sweep_s']:9.1f} s")
    scaled = "" if a.full else f" (scaled from {len(pts)} points)"
    print(f"  scipy sampled               {res['scipy_sampled_sweep_s']:9.1f} s{scaled}")

    res["ratio_run_continuous"] = res["scipy_continuous_run_s"] / res["rust_run_s"]
    res["ratio_run_sampled"] = res["scipy_sampled_run_s"] / res["rust_run_s"]
    res["ratio_sweep_continuous"] = res["scipy_continuous_sweep_s"] / res["rust_sweep_s"]
    res["ratio_sweep_sampled"] = res["scipy_sampled_sweep_s"] / res["rust_sweep_s"]
    print("ratios (scipy time / dsa_wing time; goal ≥ 100× per run, ≥ 500× per sweep):")
    print(f"  one run:  {res['ratio_run_continuous']:8.0f}× (continuous)  {res['ratio_run_sampled']:8.0f}× (sampled)")
    print(f"  sweep:    {res['ratio_sweep_continuous']:8.0f}× (continuous)  {res['ratio_sweep_sampled']:8.0f}× (sampled)")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
