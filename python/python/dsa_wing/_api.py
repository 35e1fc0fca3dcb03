"""The Python face of the simulator: scenarios as dicts, runs, sweeps, stability.

Everything numeric is computed by the Rust library ``dsa_sim`` through ``dsa_wing._core``;
this module only turns Python arguments into scenario keys and results into numpy arrays.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from typing import Any, Union

import numpy as np

from . import _core
from . import scenarios as _scenarios
from ._core import ParameterError, Run, Scenario, UnknownKeyError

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
        if _scenarios.is_name(scenario):
            return _scenarios.load(str(scenario))
        return Scenario.load(os.fspath(scenario))
    raise TypeError(
        "scenario must be a Scenario, a dict of sections, a TOML path, the name of a "
        "packaged scenario or None, "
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
        # The CLI checks every --set value against its range before --duration-s reads the
        # window: an infinite or out-of-range window is refused, not halved.
        _core.check_overrides(base, flat)
        flat["sim.duration_s"] = duration_s
        window = flat.get("sim.analysis_window_s", base.get("sim.analysis_window_s"))
        if _is_real(duration_s) and _is_real(window) and window > duration_s:
            flat["sim.analysis_window_s"] = duration_s * 0.5
    if seed is not None:
        flat["sim.seed"] = seed
    return flat


def _is_real(x: Any) -> bool:
    """A finite real number, not a bool (which is an int to Python)."""
    return (
        isinstance(x, (int, float, np.integer, np.floating))
        and not isinstance(x, (bool, np.bool_))
        and math.isfinite(x)
    )


def default_robot() -> dict[str, dict[str, Any]]:
    """The full default parameter set as a plain nested dict ``{section: {key: value}}``,
    units in the key names, exactly as in a scenario TOML."""
    return Scenario().to_dict()


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Reads a scenario TOML file (every key optional over the default robot), or the
    packaged scenario of that name: ``load_scenario("fig4_collision_22deg")`` (the
    repository's ``scenarios/``, shipped in the package: :mod:`dsa_wing.scenarios`).
    A string that is an existing file is read as a file. Every ``scenario=`` argument of
    this package accepts the same."""
    return _scenario(path)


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
    names: ``simulate(wing={"span_mm": 65}, dsa={"mu": 100})``.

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

    def to_xarray(self) -> Any:
        """The grid as an ``xarray.Dataset`` with dimensions ``("r3", "mu")`` (coordinates
        ``r3`` in 1/s and ``mu``), one variable per 2-D field, ``mu_threshold_linear``
        along ``r3``, units in each variable's ``attrs["units"]`` and the scenario's TOML
        in ``attrs["scenario_toml"]`` (so ``to_netcdf`` keeps it). Needs xarray
        (``pip install "dsa_wing[xarray]"``)."""
        try:
            import xarray as xr
        except ImportError as e:
            raise ImportError(
                'SweepResult.to_xarray needs xarray: pip install "dsa_wing[xarray]"'
            ) from e
        dims = ("r3", "mu")
        data = {
            k: xr.DataArray(getattr(self, k), dims=dims, attrs={"units": _UNITS[k]})
            for k in _GRID_FIELDS
        }
        data["mu_threshold_linear"] = xr.DataArray(
            self.mu_threshold_linear, dims=("r3",), attrs={"units": "1"}
        )
        return xr.Dataset(
            data,
            coords={
                "r3": ("r3", self.r3, {"units": "1/s", "long_name": "dsa.r3_per_s"}),
                "mu": ("mu", self.mu, {"units": "1", "long_name": "dsa.mu"}),
            },
            attrs={"scenario_toml": self.scenario.to_toml()},
        )

    def to_dataframe(self) -> Any:
        """The grid as a long ``pandas.DataFrame``, one row per point in the order of
        ``dsa-sim sweep --out`` (r3 outer, μ inner) and its CSV's columns: ``mu``,
        ``r3_per_s``, the 2-D fields, and ``mu_threshold_linear`` (the row's r3). Needs
        pandas (``pip install "dsa_wing[pandas]"``)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError(
                'SweepResult.to_dataframe needs pandas: pip install "dsa_wing[pandas]"'
            ) from e
        n_r3, n_mu = self.shape
        cols: dict[str, np.ndarray] = {
            "mu": np.tile(self.mu, n_r3),
            "r3_per_s": np.repeat(self.r3, n_mu),
        }
        for k in _GRID_FIELDS:
            cols[k] = np.asarray(getattr(self, k)).reshape(-1)
        cols["mu_threshold_linear"] = np.repeat(self.mu_threshold_linear, n_mu)
        order = list(_CSV_COLUMNS)
        return pd.DataFrame({k: cols[k] for k in order})


_GRID_FIELDS = (
    "frequency_hz",
    "amplitude_deg",
    "converged",
    "oscillating",
    "growth_per_s",
    "max_real_eigenvalue",
    "electrical_w",
)


#: Units of the grid fields (``to_xarray`` attrs).
_UNITS = {
    "frequency_hz": "Hz",
    "amplitude_deg": "deg",
    "converged": "1",
    "oscillating": "1",
    "growth_per_s": "1/s",
    "max_real_eigenvalue": "1/s",
    "electrical_w": "W",
}

#: Column order of ``dsa-sim sweep --out`` (``to_dataframe``).
_CSV_COLUMNS = (
    "mu",
    "r3_per_s",
    "frequency_hz",
    "amplitude_deg",
    "converged",
    "oscillating",
    "growth_per_s",
    "mu_threshold_linear",
    "max_real_eigenvalue",
    "electrical_w",
)

#: A progress callback: ``progress(done, total)`` in grid points (or runs).
Progress = Callable[[int, int], Any]


def _numbers(name: str, values: Any) -> np.ndarray | None:
    """``values`` as a float array (a scalar as one element), or None when it is not
    numbers. Strings and bools are not numbers here, though ``float()`` would take them
    (``"100"``, ``True``): the CLI refuses them too."""
    if isinstance(values, (str, bytes)):
        return None
    if isinstance(values, (list, tuple)) and any(
        isinstance(x, (str, bytes, bool, np.bool_)) for x in values
    ):
        return None
    try:
        raw = np.atleast_1d(np.asarray(values))
        if raw.dtype.kind not in "iufO":
            return None
        return raw.astype(float)
    except (TypeError, ValueError):
        return None


def _axis(name: str, values: Any) -> np.ndarray:
    """A non-empty 1-D float array of the numbers ``values``; anything else (strings,
    bools) is refused with a :class:`ParameterError` (a ``ValueError``)."""
    a = _numbers(name, values)
    if a is None:
        raise _not_numbers(name, values)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"{name}: must be a non-empty 1-D sequence of numbers")
    return a


def _not_numbers(name: str, values: Any) -> ParameterError:
    """The :class:`ParameterError` of a sequence argument that is not of numbers."""
    allowed = "must be a 1-D sequence of numbers (not strings or bools)"
    shown = repr(values)
    if len(shown) > 80:
        shown = shown[:77] + "..."
    err = ParameterError(f"{name} = {shown}: {allowed}")
    err.key, err.value, err.allowed = name, shown, allowed
    return err


def _sweep_rows(
    base: Scenario, mu: list[float], r3: list[float], threads: int | None
) -> dict[str, np.ndarray]:
    """One executor task: the rows ``r3`` of the grid (picklable, importable)."""
    return _core.sweep(base, mu, r3, None, threads)


def _sweep_batched(
    base: Scenario,
    mu: np.ndarray,
    r3: np.ndarray,
    threads: int | None,
    progress: Progress,
    batch: int | None,
) -> dict[str, np.ndarray]:
    """The grid as parallel calls of at most ``batch`` points within one r3 row, with
    ``progress(done, total)`` after each (each point is an independent run: the numbers
    are those of one call over the whole grid)."""
    total = mu.size * r3.size
    if batch is None:
        batch = max(4 * (threads or os.cpu_count() or 1), math.ceil(total / 20))
    if batch < 1:
        raise ValueError("progress_batch: must be ≥ 1")
    # Equal pieces per row (50 points in batches of ≤ 16: 4 × 12-13, not 16, 16, 16, 2).
    n_pieces = math.ceil(mu.size / batch)
    edges = [round(k * mu.size / n_pieces) for k in range(n_pieces + 1)]
    mu_l = mu.tolist()
    rows: list[dict[str, np.ndarray]] = []
    thresholds = []
    done = 0
    for r in r3.tolist():
        pieces = []
        for j0, j1 in zip(edges[:-1], edges[1:]):
            pieces.append(_core.sweep(base, mu_l[j0:j1], [r], None, threads))
            done += j1 - j0
            progress(done, total)
        rows.append({k: np.concatenate([p[k] for p in pieces], axis=1) for k in _GRID_FIELDS})
        thresholds.append(pieces[0]["mu_threshold_linear"])
    d = {k: np.concatenate([row[k] for row in rows], axis=0) for k in _GRID_FIELDS}
    d["mu_threshold_linear"] = np.concatenate(thresholds)
    d["mu"], d["r3"] = mu, r3
    return d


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
    progress: Progress | None = None,
    progress_batch: int | None = None,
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

    ``progress(done, total)`` (``total`` = the number of grid points) is called, from the
    calling thread, with increasing ``done`` ending at ``total``: after each batch of at
    most ``progress_batch`` points of one r3 row (default ``max(4 × threads, total/20)``:
    about 20 calls, whole rows on large grids) — the grid then runs as one parallel call
    per batch, the same points and numbers (each batch waits for its slowest point; a 50 ×
    30 grid on 2 busy cores: 2.1–3.3 s plain, 2.0–3.2 s in 30 row batches, within the
    noise); with an ``executor``, as each task completes. A callback that raises stops
    the sweep after its batch. With tqdm: ``bar = tqdm(total=mu.size * r3.size)`` and
    ``progress=lambda done, total: bar.update(done - bar.n)``.
    """
    base = scenario_ = _scenario(scenario)
    flat = _run_overrides(base, duration_s, fidelity, None, sections)
    if flat:
        scenario_ = base.replace(flat)
    mu_a, r3_a = _axis("mu", mu), _axis("r3", r3)
    # Before any grid is built or any thread started (the Rust side checks again).
    _core.check_sweep_size(mu_a.size, r3_a.size)
    _core.check_threads(threads)
    if progress is not None and not callable(progress):
        raise TypeError("progress: must be a callable progress(done, total)")
    total = mu_a.size * r3_a.size
    if executor is None and progress is None:
        d = _core.sweep(scenario_, mu_a.tolist(), r3_a.tolist(), None, threads)
    elif executor is None:
        d = _sweep_batched(scenario_, mu_a, r3_a, threads, progress, progress_batch)
    else:
        if rows_per_task < 1:
            raise ValueError("rows_per_task: must be ≥ 1")
        mu_l = mu_a.tolist()
        chunks = [r3_a[i : i + rows_per_task].tolist() for i in range(0, r3_a.size, rows_per_task)]
        futures = [executor.submit(_sweep_rows, scenario_, mu_l, c, threads) for c in chunks]
        if progress is not None:
            size = {f: len(c) * mu_a.size for f, c in zip(futures, chunks)}
            done = 0
            for f in as_completed(futures):
                f.result()
                done += size[f]
                progress(done, total)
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
