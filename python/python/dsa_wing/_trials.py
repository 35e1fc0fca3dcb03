"""Paper Fig. 7F–H: Monte Carlo flight trials, dSA against the synchronous drive.

:func:`trials` is ``dsa-sim trials``: trial ``i`` of a seed (``sim.seed``) is one free
flight from a release drawn over the cage's symmetry (``trials.*`` keys: yaw over 60°,
an offset within ``trials.offset_radius_mm``, roll and pitch of spread
``trials.tilt_sd_deg``), the same for both drives, so two calls with the same seed, one per
``mode``, are paired trial by trial. The trials run in the Rust library with the GIL
released (rayon), or as tasks of any ``concurrent.futures.Executor`` (a process pool,
``dask.distributed``, Ray), exactly as :func:`dsa_wing.sweep` does: trial ``i`` depends on
the seed and ``i`` only, so any split of the trials over tasks gives the same outcomes.

:func:`trial_flight` flies one trial again with its trajectory recorded (Fig. 7F's
trajectories, :func:`dsa_wing.figures.fig7`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _core
from ._api import Progress, ScenarioLike, _run_overrides, _scenario
from ._core import ParameterError, Scenario

#: Outcome words, in the order of their codes (``outcome_code``).
OUTCOMES: tuple[str, ...] = tuple(_core.TRIAL_OUTCOMES)

#: The per-trial float arrays of a :class:`TrialsResult`, as the library returns them.
_FLOAT_FIELDS = (
    "release_x_m",
    "release_y_m",
    "release_yaw_rad",
    "release_roll_rad",
    "release_pitch_rad",
    "failure_time_s",
    "top_time_s",
    "max_height_mm",
    "final_height_mm",
    "max_tilt_deg",
    "max_radius_mm",
    "mean_yaw_rate_deg_per_s",
    "lift_mn",
)
_ARRAY_FIELDS = ("index", "noise_seed", "outcome_code", *_FLOAT_FIELDS)


@dataclass(frozen=True)
class TrialsResult:
    """A series of flight trials of one drive (``dsa-sim trials --json``): the aggregate
    and, per trial (in index order), its release and its outcome as numpy arrays."""

    #: ``"async"`` (dSA) or ``"sync"``.
    mode: str
    #: The base seed ``sim.seed`` the releases are drawn from.
    seed: int
    #: Number of trials.
    n: int
    #: Successes: top reached and airborne, upright and inside, to the end.
    successes: int
    #: ``successes / n``.
    success_rate: float
    #: Wilson 95 % score interval of the success rate ``(low, high)``.
    wilson95: tuple[float, float]
    #: Failures by cause: ``{"tip_over": .., "sinking": .., "escape": ..}``.
    failures: dict[str, int]
    #: Trial indices ``0 .. n-1``.
    index: np.ndarray
    #: ``sim.seed`` of each trial's flight (ADC noise).
    noise_seed: np.ndarray
    #: Outcome word of each trial (:data:`OUTCOMES`).
    outcome: np.ndarray
    #: Outcome code (0 success, 1 tip_over, 2 sinking, 3 escape).
    outcome_code: np.ndarray
    #: Release centre of mass, world x (m).
    release_x_m: np.ndarray
    #: Release centre of mass, world y (m).
    release_y_m: np.ndarray
    #: Release yaw (rad).
    release_yaw_rad: np.ndarray
    #: Release roll (rad).
    release_roll_rad: np.ndarray
    #: Release pitch (rad).
    release_pitch_rad: np.ndarray
    #: When a failure happened (s after the release; NaN for a success).
    failure_time_s: np.ndarray
    #: When the top was first reached (s after the release; NaN: never).
    top_time_s: np.ndarray
    #: Highest rise above the release height (mm).
    max_height_mm: np.ndarray
    #: Rise at the end of the flight (mm).
    final_height_mm: np.ndarray
    #: Largest tilt from the vertical (°).
    max_tilt_deg: np.ndarray
    #: Largest distance from the cage axis (mm).
    max_radius_mm: np.ndarray
    #: Mean yaw rate (°/s).
    mean_yaw_rate_deg_per_s: np.ndarray
    #: Both wings' mean force along the stroke axis (mN).
    lift_mn: np.ndarray
    #: Per-trial dicts, as in ``dsa-sim trials --json``'s ``trials``.
    trials: list[dict[str, Any]] = field(repr=False)
    #: The scenario flown (``sim.mode`` is replaced by :attr:`mode` in each flight).
    scenario: Scenario = field(repr=False)

    def airborne_s(self, duration_s: float | None = None) -> np.ndarray:
        """Time each flight stayed airborne (Fig. 7G): its failure time, or the whole
        flight (``flight.duration_s`` of the scenario, or ``duration_s``) for a success."""
        d = float(self.scenario.get("flight.duration_s")) if duration_s is None else duration_s
        return np.where(np.isnan(self.failure_time_s), d, self.failure_time_s)


@dataclass(frozen=True)
class TrialFlight:
    """One trial flown again with its trajectory recorded (:func:`trial_flight`): the
    centre of mass from the release on."""

    #: ``"async"`` or ``"sync"``.
    mode: str
    #: Trial index.
    index: int
    #: Time after the release (s).
    t_s: np.ndarray
    #: Centre of mass, world x (m; origin on the cage axis).
    x_m: np.ndarray
    #: Centre of mass, world y (m).
    y_m: np.ndarray
    #: Centre of mass, world z (m; above the floor).
    z_m: np.ndarray
    #: Tilt of the body axis from the vertical (°).
    tilt_deg: np.ndarray
    #: Release conditions (SI), as in ``dsa-sim trials --json``.
    release: dict[str, float]
    #: ``dsa-sim fly --json`` of this flight (``outcome``, ``top_time_s``, ...).
    summary: dict[str, Any] = field(repr=False)

    @property
    def outcome(self) -> str:
        """How the flight ended (:data:`OUTCOMES`)."""
        return str(self.summary["outcome"])


def _integer(name: str, value: Any, low: int, high: int) -> int:
    """``value`` as an int in ``[low, high]`` (bools and floats refused), or a
    :class:`ParameterError` naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        ok = False
    else:
        ok = low <= int(value) <= high
    if not ok:
        allowed = f"must be an integer in [{low}, {high}]"
        err = ParameterError(f"{name} = {value!r}: {allowed}")
        err.key, err.value, err.allowed = name, repr(value), allowed
        raise err
    return int(value)


def _mode(mode: Any) -> str:
    if not isinstance(mode, str):
        allowed = "must be one of async, sync"
        err = ParameterError(f"mode = {mode!r}: {allowed}")
        err.key, err.value, err.allowed = "mode", repr(mode), allowed
        raise err
    _core.check_mode(mode)
    return mode


def _trials_range(
    base: Scenario, mode: str, first: int, count: int, threads: int | None
) -> dict[str, Any]:
    """One executor task: trials ``first .. first + count`` (picklable, importable)."""
    return _core.trials(base, mode, first, count, None, threads)


def _join(parts: list[dict[str, Any]]) -> dict[str, Any]:
    d: dict[str, Any] = {k: np.concatenate([np.asarray(p[k]) for p in parts]) for k in _ARRAY_FIELDS}
    d["trials"] = [t for p in parts for t in p["trials"]]
    return d


def trials(
    scenario: ScenarioLike = "fig7_trials_cage",
    *,
    mode: str = "async",
    n: int = 12,
    seed: int | None = None,
    executor: Executor | None = None,
    threads: int | None = None,
    trials_per_task: int | None = None,
    progress: Progress | None = None,
    **sections: Mapping[str, Any],
) -> TrialsResult:
    """Fig. 7F–H: ``n`` flights (trials ``0 .. n-1``) of ``scenario`` under drive
    ``mode`` (``"async"``: dSA, ``"sync"``: the synchronous drive; replaces ``sim.mode``)
    from randomised releases drawn from ``seed`` (``sim.seed``; the scenario's when None)
    — ``dsa-sim trials SCENARIO --mode MODE --n N --seed S``, the same trials and outcomes.
    Section dicts override keys (``flight={"duration_s": 1.0}``, ``trials={...}``).

    By default the trials run in parallel on all cores (``threads=n``: a pool of ``n``)
    with the GIL released. ``executor`` (any ``concurrent.futures.Executor``: a process
    pool, a dask.distributed ``Client.get_executor()``, Ray) receives one task per
    ``trials_per_task`` consecutive trials (default: 16 tasks in all); each runs with the
    extension's own parallelism on its worker. ``progress(done, total)`` is called from
    the calling thread with increasing ``done`` ending at ``n``: after each batch of trials
    (default: about 20 batches), or with an ``executor`` as each task completes.
    """
    n = _integer("n", n, 1, int(_core.MAX_TRIALS))
    mode = _mode(mode)
    if seed is not None:
        seed = _integer("seed", seed, 0, 9_007_199_254_740_991)
    _core.check_threads(threads)
    if progress is not None and not callable(progress):
        raise TypeError("progress: must be a callable progress(done, total)")
    base = _scenario(scenario)
    flat = _run_overrides(base, None, None, seed, sections)
    sc = base.replace(flat) if flat else base
    if executor is None and progress is None:
        d = _core.trials(sc, mode, 0, n, None, threads)
    else:
        if trials_per_task is None:
            if executor is None:
                trials_per_task = max(4 * (threads or os.cpu_count() or 1), math.ceil(n / 20))
            else:
                trials_per_task = max(1, math.ceil(n / 16))
        trials_per_task = _integer("trials_per_task", trials_per_task, 1, int(_core.MAX_TRIALS))
        ranges = [(i, min(trials_per_task, n - i)) for i in range(0, n, trials_per_task)]
        if executor is None:
            parts = []
            done = 0
            for first, count in ranges:
                parts.append(_core.trials(sc, mode, first, count, None, threads))
                done += count
                progress(done, n)  # type: ignore[misc]
        else:
            futures = [executor.submit(_trials_range, sc, mode, f, c, threads) for f, c in ranges]
            if progress is not None:
                size = {f: c for f, (_, c) in zip(futures, ranges)}
                done = 0
                for fut in as_completed(futures):
                    fut.result()
                    done += size[fut]
                    progress(done, n)
            parts = [f.result() for f in futures]
        d = _join(parts)
    codes = np.asarray(d["outcome_code"])
    successes = int(np.count_nonzero(codes == 0))
    lo, hi = _core.wilson95(successes, n)
    return TrialsResult(
        mode=mode,
        seed=int(sc.get("sim.seed")),
        n=n,
        successes=successes,
        success_rate=successes / n,
        wilson95=(float(lo), float(hi)),
        failures={OUTCOMES[c]: int(np.count_nonzero(codes == c)) for c in (1, 2, 3)},
        outcome=np.array([OUTCOMES[c] for c in codes], dtype=object).astype(str),
        trials=d["trials"],
        scenario=sc,
        **{k: np.asarray(d[k]) for k in _ARRAY_FIELDS},
    )


def trial_flight(
    scenario: ScenarioLike = "fig7_trials_cage",
    *,
    mode: str = "async",
    index: int = 0,
    seed: int | None = None,
    **sections: Mapping[str, Any],
) -> TrialFlight:
    """Trial ``index`` of :func:`trials` (same scenario, ``mode``, ``seed`` and
    sections) flown again with its trajectory recorded: the same flight, the same
    outcome."""
    mode = _mode(mode)
    index = _integer("index", index, 0, int(_core.MAX_TRIALS) - 1)
    if seed is not None:
        seed = _integer("seed", seed, 0, 9_007_199_254_740_991)
    base = _scenario(scenario)
    flat = _run_overrides(base, None, None, seed, sections)
    sc = base.replace(flat) if flat else base
    d = _core.trial_flight(sc, mode, index, None)
    return TrialFlight(
        mode=mode,
        index=int(d["index"]),
        t_s=np.asarray(d["t_s"]),
        x_m=np.asarray(d["x_m"]),
        y_m=np.asarray(d["y_m"]),
        z_m=np.asarray(d["z_m"]),
        tilt_deg=np.asarray(d["tilt_deg"]),
        release=dict(d["release"]),
        summary=dict(d["summary"]),
    )
