"""The Python face of the simulator: scenarios as dicts, runs, sweeps, stability.

Everything numeric is computed by the Rust library ``dsa_sim`` through ``dsa_wing._core``;
this module only turns Python arguments into scenario keys and results into numpy arrays.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any, Union

import numpy as np

from . import _core
from ._core import Run, Scenario, UnknownKeyError

ScenarioLike = Union[Scenario, Mapping[str, Any], str, "os.PathLike[str]", None]

#: Scenario sections, in documentation order (``wing``, ``motor``, ``dsa``, ...).
SECTIONS: tuple[str, ...] = tuple(dict.fromkeys(k.split(".", 1)[0] for k, *_ in _core.key_specs()))


def _unknown(key: str, valid: list[str], hint: str | None = None) -> UnknownKeyError:
    msg = f"unknown key `{key}`"
    if hint:
        msg += f" (did you mean `{hint}`?)"
    msg += "; valid: " + ", ".join(valid)
    err = UnknownKeyError(msg)
    err.key = key
    err.hint = hint
    err.valid_keys = valid
    return err


def _flatten(sections: Mapping[str, Any]) -> dict[str, Any]:
    """``{"wing": {"inertia_g_mm2": 900}}`` → ``{"wing.inertia_g_mm2": 900}``.

    Flat dotted keys (``{"wing.inertia_g_mm2": 900}``) pass through unchanged, so both
    spellings of the scenario TOML are accepted.
    """
    flat: dict[str, Any] = {}
    for sec, body in sections.items():
        if "." in sec:
            flat[sec] = body
            continue
        if sec not in SECTIONS:
            close = [s for s in SECTIONS if s.startswith(sec[:2])]
            raise _unknown(sec, list(SECTIONS), close[0] if close else None)
        if not isinstance(body, Mapping):
            keys = [k for k, *_ in _core.key_specs() if k.startswith(sec + ".")]
            raise _core.ParameterError(
                f"{sec}: overrides of a section are a dict of its keys, e.g. "
                f"{sec}={{{keys[0].split('.', 1)[1]!r}: ...}}; keys: {', '.join(keys)}"
            )
        for name, value in body.items():
            flat[f"{sec}.{name}"] = value
    return flat


def _scenario(scenario: ScenarioLike) -> Scenario:
    if scenario is None:
        return Scenario()
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, Mapping):
        return Scenario(_flatten(scenario))
    if isinstance(scenario, (str, os.PathLike)):
        return Scenario.load(os.fspath(scenario))
    raise TypeError(
        "scenario must be a Scenario, a dict of sections, a TOML path or None, "
        f"not {type(scenario).__name__}"
    )


def _run_overrides(
    base: Scenario,
    duration_s: float | None,
    fidelity: str | None,
    seed: int | None,
    sections: Mapping[str, Any],
) -> dict[str, Any]:
    """The flat overrides of one call, in the order the CLI applies them: ``--set``
    (here: the section dicts), then ``--fidelity``, ``--duration-s`` (which keeps the
    analysis window inside a shortened run, as the CLI does), ``--seed``."""
    flat = _flatten(sections)
    if fidelity is not None:
        flat["sim.fidelity"] = fidelity
    if duration_s is not None:
        flat["sim.duration_s"] = duration_s
        window = flat.get("sim.analysis_window_s", base.get("sim.analysis_window_s"))
        if isinstance(duration_s, (int, float)) and isinstance(window, (int, float)):
            if window > duration_s:
                flat["sim.analysis_window_s"] = duration_s * 0.5
    if seed is not None:
        flat["sim.seed"] = seed
    return flat


def default_robot() -> dict[str, dict[str, Any]]:
    """The full default parameter set as a plain nested dict ``{section: {key: value}}``,
    units in the key names, exactly as in a scenario TOML."""
    return Scenario().to_dict()


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Reads a scenario TOML file (every key optional over the default robot)."""
    return Scenario.load(os.fspath(path))


def scenario(scenario: ScenarioLike = None, **sections: Mapping[str, Any]) -> Scenario:
    """A validated :class:`Scenario` from a base (default robot, dict, TOML path or
    Scenario) and section overrides, e.g. ``scenario(dsa={"mu": 100})``."""
    base = _scenario(scenario)
    flat = _flatten(sections)
    return base.replace(flat) if flat else base


def simulate(
    scenario: ScenarioLike = None,
    *,
    duration_s: float | None = None,
    fidelity: str | None = None,
    seed: int | None = None,
    record: bool = True,
    **sections: Mapping[str, Any],
) -> Run:
    """Runs the closed loop (plant ⇄ ADC ⇄ dsa-core controller) and returns a :class:`Run`.

    ``scenario`` is the base (default robot when None). ``duration_s``, ``fidelity``
    (``"averaged"`` or ``"switching"``) and ``seed`` act like the CLI's ``--duration-s``,
    ``--fidelity`` and ``--seed``; when None the scenario's own values apply (the default
    robot runs 2 s, averaged). Section keyword arguments override keys with the CLI's
    names: ``simulate(wing={"inertia_g_mm2": 900}, dsa={"mu": 100})``.

    The GIL is released while simulating. Invalid values raise :class:`ParameterError`
    (a ``ValueError``) naming the key and its range; unknown keys raise
    :class:`UnknownKeyError` (a ``KeyError``) listing the valid ones.
    """
    base = _scenario(scenario)
    flat = _run_overrides(base, duration_s, fidelity, seed, sections)
    return _core.simulate(base, flat, record)


@dataclass(frozen=True)
class SweepResult:
    """A (μ, r3) grid. 2-D arrays are indexed ``[i_r3, j_mu]`` (rows: r3, columns: μ),
    so ``plt.pcolormesh(res.mu, res.r3, res.frequency_hz)`` draws the paper's heatmap."""

    mu: np.ndarray
    r3: np.ndarray
    frequency_hz: np.ndarray
    amplitude_deg: np.ndarray
    converged: np.ndarray
    oscillating: np.ndarray
    growth_per_s: np.ndarray
    max_real_eigenvalue: np.ndarray
    electrical_w: np.ndarray
    #: Linear Hopf threshold in μ for each r3 (NaN: the rest state is unstable for every μ).
    mu_threshold_linear: np.ndarray
    scenario: Scenario = field(repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.r3.size, self.mu.size)


_GRID_FIELDS = (
    "frequency_hz",
    "amplitude_deg",
    "converged",
    "oscillating",
    "growth_per_s",
    "max_real_eigenvalue",
    "electrical_w",
)


def _axis(name: str, values: Any) -> np.ndarray:
    a = np.atleast_1d(np.asarray(values, dtype=float))
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"{name}: must be a non-empty 1-D sequence of numbers")
    return a


def _sweep_rows(
    base: Scenario, mu: list[float], r3: list[float], threads: int | None
) -> dict[str, np.ndarray]:
    """One executor task: the rows ``r3`` of the grid (picklable, importable)."""
    return _core.sweep(base, mu, r3, None, threads)


def sweep(
    mu: Iterable[float],
    r3: Iterable[float],
    scenario: ScenarioLike = None,
    *,
    duration_s: float | None = None,
    fidelity: str | None = None,
    executor: Executor | None = None,
    threads: int | None = None,
    rows_per_task: int = 1,
    **sections: Mapping[str, Any],
) -> SweepResult:
    """Steady frequency and amplitude over a (μ, r3) grid, with the linear threshold.

    Each point is a full closed-loop run, the same as ``dsa-sim sweep``. By default the
    points run in parallel on all cores (rayon) with the GIL released; ``threads=n``
    uses a pool of ``n`` threads instead. ``duration_s`` and ``fidelity`` act as in
    :func:`simulate` (and as the CLI's options). ``executor`` (any
    ``concurrent.futures.Executor``: a process pool, a dask.distributed or Ray executor)
    receives one task per ``rows_per_task`` rows of r3; each task runs its rows with the
    extension's own parallelism on the worker.
    """
    base = scenario_ = _scenario(scenario)
    flat = _run_overrides(base, duration_s, fidelity, None, sections)
    if flat:
        scenario_ = base.replace(flat)
    mu_a, r3_a = _axis("mu", mu), _axis("r3", r3)
    if executor is None:
        d = _core.sweep(scenario_, mu_a.tolist(), r3_a.tolist(), None, threads)
    else:
        if rows_per_task < 1:
            raise ValueError("rows_per_task: must be ≥ 1")
        mu_l = mu_a.tolist()
        chunks = [r3_a[i : i + rows_per_task].tolist() for i in range(0, r3_a.size, rows_per_task)]
        futures = [executor.submit(_sweep_rows, scenario_, mu_l, c, threads) for c in chunks]
        parts = [f.result() for f in futures]
        d = {k: np.concatenate([p[k] for p in parts], axis=0) for k in _GRID_FIELDS}
        d["mu_threshold_linear"] = np.concatenate([p["mu_threshold_linear"] for p in parts])
        d["mu"], d["r3"] = mu_a, r3_a
    return SweepResult(
        mu=np.asarray(d["mu"]),
        r3=np.asarray(d["r3"]),
        mu_threshold_linear=np.asarray(d["mu_threshold_linear"]),
        scenario=scenario_,
        **{k: np.asarray(d[k]) for k in _GRID_FIELDS},
    )


def stability(scenario: ScenarioLike = None, **sections: Mapping[str, Any]) -> dict[str, Any]:
    """Linear stability of the rest state: ``eigenvalues`` (list of ``{"re", "im"}``,
    largest real part first), ``unstable``, ``mu_threshold`` and
    ``threshold_frequency_hz`` (Hopf threshold in μ at this r3; None when unstable for
    every μ > 0), ``r3_thresholds`` (at this μ), the paper's Eq. 3 for comparison, and the
    ``model`` constants (SI). Exactly what ``dsa-sim stability --json`` prints."""
    base = _scenario(scenario)
    return _core.stability(base, _flatten(sections))


def eigenvalues(scenario: ScenarioLike = None, **sections: Mapping[str, Any]) -> np.ndarray:
    """The linearisation's eigenvalues as a complex numpy array (largest real part first)."""
    rep = stability(scenario, **sections)
    return np.array([complex(e["re"], e["im"]) for e in rep["eigenvalues"]])


def threshold_curve(
    r3: Iterable[float], scenario: ScenarioLike = None, **sections: Mapping[str, Any]
) -> tuple[np.ndarray, np.ndarray]:
    """The linear Hopf threshold ``mu_c(r3)`` and the frequency (Hz) born there, on any r3
    grid (NaN where the rest state is unstable for every μ > 0)."""
    base = _scenario(scenario)
    mu_c, f_c = _core.mu_thresholds(base, _axis("r3", r3).tolist(), _flatten(sections))
    return np.asarray(mu_c), np.asarray(f_c)
