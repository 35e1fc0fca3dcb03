"""The paper's Fig. 4–6 studies: collisions, the two-wing pair, inertia ratio, wing damage.

Each function is one call of the Rust library (``dsa_sim::collision``, ``dsa_sim::pair``,
``dsa_sim::inertia_ratio``, ``dsa_sim::damage``) through ``dsa_wing._core``, the same
computation as the matching ``dsa-sim`` subcommand (``collisions``, ``pair``,
``inertia-ratio``, ``damage``) for the same scenario and options; the results carry
numpy arrays and the CLI's CSV text (:meth:`to_csv`). The GIL is released while the
studies run (in parallel, on a pool of ``threads`` threads; all cores by default).

The scenarios of the paper's figures are the repository's ``scenarios/``, shipped in the
package (:mod:`dsa_wing.scenarios`) and accepted by name: ``"fig4_collision_neutral"``,
``"fig5_coupled_wings"``, ``"fig5gh_inertia_ratio"``, ``"fig6_damage_intact"``;
``scenario=None`` is the default robot, as everywhere in :mod:`dsa_wing`.

``collision_sweep``, ``inertia_ratio_sweep`` and ``damage_sweep`` take ``progress``, a
callable ``progress(done, total)`` in runs of the study (as :func:`dsa_wing.sweep`'s in
grid points): called from the calling thread with increasing ``done`` ending at
``total`` as the runs finish; a callback that raises stops the study (the runs already
going finish) and its exception propagates, with no result. With tqdm:
``bar = tqdm(total=N)``, ``N`` the run count each function states, and
``progress=lambda done, total: bar.update(done - bar.n)``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _core
from ._api import Progress, ScenarioLike, _numbers, _run_overrides, _scenario
from ._core import PairRun, ParameterError, Scenario, TrackwayRun


def _prepared(
    scenario: ScenarioLike,
    duration_s: float | None,
    fidelity: str | None,
    seed: int | None,
    sections: Mapping[str, Any],
) -> Scenario:
    """The scenario a CLI call with the same options runs: the base, ``--set`` (the
    section dicts), ``--fidelity``, ``--duration-s``, ``--seed``, then the cross-key check."""
    base = _scenario(scenario)
    flat = _run_overrides(base, duration_s, fidelity, seed, sections)
    return base.replace(flat) if flat else base


def _progress(progress: Progress | None) -> Progress | None:
    """``progress`` checked as :func:`dsa_wing.sweep` checks it."""
    if progress is not None and not callable(progress):
        raise TypeError("progress: must be a callable progress(done, total)")
    return progress


def _list(name: str, values: Iterable[float]) -> list[float]:
    """A 1-D list of floats for the study argument ``name``; its length and values are
    checked by the library (which names ``name`` too). Strings and bools are refused, as
    by the CLI (:func:`dsa_wing._api._numbers`)."""
    a = _numbers(name, values)
    if a is None or a.ndim != 1:
        err = ParameterError(f"{name} = {values!r}: must be a 1-D sequence of numbers")
        err.key, err.value, err.allowed = name, repr(values), "must be a 1-D sequence of numbers"
        raise err
    return a.tolist()


# --------------------------------------------------------------------------- Fig. 4


@dataclass(frozen=True)
class CollisionSeries:
    """One drive mode of a :class:`CollisionSweep`, one entry per obstacle angle."""

    #: Steady frequency during the collision (Hz; NaN when stopped).
    frequency_hz: np.ndarray
    #: Half amplitude (max − min)/2 during the collision (°; 0 when stopped).
    amplitude_deg: np.ndarray
    #: Mean FIR-filtered collision force over the analysis window (N).
    mean_force_n: np.ndarray
    #: Peak FIR-filtered collision force (N).
    peak_force_n: np.ndarray
    #: Fraction of periods in contact.
    contact_fraction: np.ndarray
    #: Whether the wing stopped (half amplitude below 1°, or not oscillating).
    stopped: np.ndarray


@dataclass(frozen=True)
class CollisionSweep:
    """Paper Fig. 4C–E: a rigid obstacle at each φ* (switched in at ``obstacle.t_on_s``),
    in dSA mode (:attr:`dsa`) and under the synchronous drive at the unobstructed dSA
    frequency (:attr:`sync`)."""

    #: Obstacle angles φ* (°), as given.
    angles_deg: np.ndarray
    #: Unobstructed dSA frequency (Hz): also the synchronous drive's.
    free_frequency_hz: float
    #: Unobstructed dSA half amplitude (°).
    free_amplitude_deg: float
    #: dSA (``sim.mode = "async"``).
    dsa: CollisionSeries
    #: Synchronous drive (``sim.mode = "sync"`` at :attr:`free_frequency_hz`).
    sync: CollisionSeries
    #: The library's points, in its order (φ* × (async, sync)), as dicts.
    points: list[dict[str, Any]] = field(repr=False)
    scenario: Scenario = field(repr=False)
    csv: str = field(repr=False)

    def to_csv(self) -> str:
        """The CSV text ``dsa-sim collisions --out`` writes for the same inputs."""
        return self.csv


def collision_sweep(
    angles_deg: Iterable[float],
    scenario: ScenarioLike = None,
    *,
    duration_s: float | None = None,
    fidelity: str | None = None,
    seed: int | None = None,
    threads: int | None = None,
    progress: Progress | None = None,
    **sections: Mapping[str, Any],
) -> CollisionSweep:
    """Fig. 4C–E: mean collision force, frequency and amplitude against the obstacle
    angle φ* (°), dSA against the synchronous drive — ``dsa-sim collisions SCENARIO
    --angles-deg ...``. The whole analysis window must lie after ``obstacle.t_on_s``
    (``scenarios/fig4_collision_neutral.toml``: obstacle at 1 s, last 1 s of 2 s).
    ``progress(done, total)`` (module doc) counts 1 + 2 × len(angles_deg) runs: the
    unobstructed wing, then both drives at each angle."""
    sc = _prepared(scenario, duration_s, fidelity, seed, sections)
    d = _core.collision_sweep(
        sc, _list("angles_deg", angles_deg), None, threads, _progress(progress)
    )

    def series(m: Mapping[str, np.ndarray]) -> CollisionSeries:
        return CollisionSeries(**{k: np.asarray(v) for k, v in m.items()})

    return CollisionSweep(
        angles_deg=np.asarray(d["angles_deg"]),
        free_frequency_hz=float(d["free_frequency_hz"]),
        free_amplitude_deg=float(d["free_amplitude_deg"]),
        dsa=series(d["async"]),
        sync=series(d["sync"]),
        points=d["points"],
        scenario=sc,
        csv=d["csv"],
    )


# --------------------------------------------------------------------------- Fig. 5


def simulate_pair(
    scenario: ScenarioLike = None,
    *,
    duration_s: float | None = None,
    fidelity: str | None = None,
    seed: int | None = None,
    record: bool = True,
    **sections: Mapping[str, Any],
) -> PairRun:
    """Fig. 5: two full wings, each with its own motor, bridge, ADC and dsa-core
    controller, coupled by the crossed strings (``coupling.strings = "crossed"``) or not
    (``"none"``) — ``dsa-sim pair``. Returns a :class:`PairRun`: ``left`` and ``right``
    are :class:`Run` objects, ``phi_left``/``phi_right``, ``stretch_m`` and
    ``string_torque_n_m`` (shape ``(n, 2)``), ``summary()`` (= ``dsa-sim pair --json``)
    and ``to_mcap(path)`` (= ``dsa-sim pair --out``). Options as in :func:`simulate`;
    ``scenarios/fig5_coupled_wings.toml`` is the paper's Sync → Async switch."""
    sc = _prepared(scenario, duration_s, fidelity, seed, sections)
    return _core.simulate_pair(sc, None, record)


# --------------------------------------------------------------------------- Fig. 6B,E


def trackway(
    scenario: ScenarioLike = "fig6_trackway_intact_async",
    *,
    duration_s: float | None = None,
    fidelity: str | None = None,
    seed: int | None = None,
    record: bool = True,
    **sections: Mapping[str, Any],
) -> TrackwayRun:
    """Fig. 6B,E,F,G: the robot on the vertical trackway — two blade-element wings
    (``wing.model = "blade_element"``), each with its own motor, bridge, ADC and controller
    and the crossed strings between them, lifting the 5 g body on its rails
    (``dsa-sim trackway``). Returns a :class:`TrackwayRun`: ``t``, ``height_m``,
    ``lift_n`` and ``pitch_rad`` (``(n, 2)``: left, right), ``left``/``right`` :class:`Run`
    objects, ``summary()`` (= ``dsa-sim trackway --json``: ``max_height_mm``,
    ``steady_height_mm``, ``climb_time_s``, ...) and ``to_mcap(path)``. The scenario
    defaults to the packaged ``fig6_trackway_intact_async``; the others are
    ``fig6_trackway_{intact,quarter,half}_{async,sync}`` and
    ``fig6_trackway_obstacle_{async,sync}``."""
    sc = _prepared(scenario, duration_s, fidelity, seed, sections)
    return _core.simulate_trackway(sc, None, record)


@dataclass(frozen=True)
class PairSeries:
    """The pair, coupled or not, at each inertia ratio of an :class:`InertiaRatioSweep`."""

    #: Left wing's (wing 1, inertia I1) steady frequency (Hz; NaN when not oscillating).
    frequency_left_hz: np.ndarray
    #: Right wing's (wing 2, inertia I2) steady frequency (Hz).
    frequency_right_hz: np.ndarray
    #: Left wing's half amplitude (°).
    amplitude_left_deg: np.ndarray
    #: Right wing's half amplitude (°).
    amplitude_right_deg: np.ndarray
    #: Phase of φ2 relative to φ1 over the window (°; 180 is symmetric flapping).
    phase_difference_deg: np.ndarray
    #: Phase drift between the window's halves (°; ≈ 0 when phase-locked).
    phase_drift_deg: np.ndarray
    #: Largest string stretch over the window (mm; 0 uncoupled).
    max_stretch_mm: np.ndarray


@dataclass(frozen=True)
class InertiaRatioSweep:
    """Paper Fig. 5G,H: the pair at each inertia ratio I1/I2, with the scenario's strings
    (:attr:`coupled`) and without (:attr:`uncoupled`)."""

    #: ``coupling.inertia_ratio`` = I1/I2, as given.
    inertia_ratio: np.ndarray
    #: Left wing's total shaft inertia (g·mm²).
    i1_g_mm2: np.ndarray
    #: Right wing's total shaft inertia (g·mm²).
    i2_g_mm2: np.ndarray
    coupled: PairSeries
    uncoupled: PairSeries
    points: list[dict[str, Any]] = field(repr=False)
    scenario: Scenario = field(repr=False)
    csv: str = field(repr=False)

    def to_csv(self) -> str:
        """The CSV text ``dsa-sim inertia-ratio --out`` writes for the same inputs."""
        return self.csv


def inertia_ratio_sweep(
    ratios: Iterable[float],
    scenario: ScenarioLike = None,
    *,
    duration_s: float | None = None,
    fidelity: str | None = None,
    seed: int | None = None,
    threads: int | None = None,
    progress: Progress | None = None,
    **sections: Mapping[str, Any],
) -> InertiaRatioSweep:
    """Fig. 5G,H: frequency and amplitude of both wings against I1/I2, coupled and
    uncoupled — ``dsa-sim inertia-ratio SCENARIO --ratios ...``. The scenario must attach
    the strings (``coupling.strings = "crossed"``); ``scenarios/fig5gh_inertia_ratio.toml``
    is the paper's (inertial beams, I2 = 695 g·mm²).
    ``progress(done, total)`` (module doc) counts 2 × len(ratios) pair runs: coupled
    and uncoupled at each ratio."""
    sc = _prepared(scenario, duration_s, fidelity, seed, sections)
    d = _core.inertia_ratio_sweep(
        sc, _list("ratios", ratios), None, threads, _progress(progress)
    )

    def series(m: Mapping[str, np.ndarray]) -> PairSeries:
        return PairSeries(**{k: np.asarray(v) for k, v in m.items()})

    return InertiaRatioSweep(
        inertia_ratio=np.asarray(d["inertia_ratio"]),
        i1_g_mm2=np.asarray(d["i1_g_mm2"]),
        i2_g_mm2=np.asarray(d["i2_g_mm2"]),
        coupled=series(d["coupled"]),
        uncoupled=series(d["uncoupled"]),
        points=d["points"],
        scenario=sc,
        csv=d["csv"],
    )


# --------------------------------------------------------------------------- Fig. 6


@dataclass(frozen=True)
class DriveSeries:
    """One drive of a :class:`DamageSweep`, one entry per cut."""

    #: Steady frequency (Hz; NaN when not oscillating).
    frequency_hz: np.ndarray
    #: Half amplitude (°).
    amplitude_deg: np.ndarray
    #: Whether the stroke reaches the stroke stop (within 3° of ``wing.stop_deg``).
    at_stop: np.ndarray


@dataclass(frozen=True)
class DamageSweep:
    """Paper Fig. 6C,D: wing cuts, dSA (:attr:`dsa`, μ and r3 unchanged) against the
    synchronous drive kept at the intact wing's dSA frequency and stroke (:attr:`sync`)."""

    #: ``wing.cut_fraction`` of each point, as given.
    cut_fraction: np.ndarray
    #: Total shaft inertia (g·mm²).
    inertia_g_mm2: np.ndarray
    #: Undamped resonance √(k/I)/2π (Hz).
    resonance_hz: np.ndarray
    dsa: DriveSeries
    sync: DriveSeries
    #: f_dSA / f_sync − 1 (%).
    frequency_rise_pct: np.ndarray
    #: A_dSA / A_sync − 1 (%).
    amplitude_change_pct: np.ndarray
    #: Intact dSA frequency f0 (Hz): the synchronous drive's frequency.
    intact_frequency_hz: float
    #: Intact dSA half amplitude A0 (°): the synchronous drive's target stroke.
    intact_amplitude_deg: float
    #: Calibrated synchronous duty amplitude.
    sync_amplitude: float
    #: Intact stroke under that synchronous drive (°).
    sync_intact_amplitude_deg: float
    points: list[dict[str, Any]] = field(repr=False)
    scenario: Scenario = field(repr=False)
    csv: str = field(repr=False)

    def to_csv(self) -> str:
        """The CSV text ``dsa-sim damage --out`` writes for the same inputs."""
        return self.csv


def damage_sweep(
    cuts: Iterable[float],
    scenario: ScenarioLike = None,
    *,
    duration_s: float | None = None,
    fidelity: str | None = None,
    seed: int | None = None,
    threads: int | None = None,
    progress: Progress | None = None,
    **sections: Mapping[str, Any],
) -> DamageSweep:
    """Fig. 6C,D: frequency and amplitude of a cut wing (``wing.cut_fraction`` = each of
    ``cuts``), dSA against a synchronous drive that is not retuned — ``dsa-sim damage
    SCENARIO --cuts ...`` (protocol: ``dsa_sim::damage``, docs/physics.md §12).
    ``progress(done, total)`` (module doc) counts 12 + 2 × len(cuts) runs: the
    calibration's 12 one after the other, then both drives at each cut in parallel."""
    sc = _prepared(scenario, duration_s, fidelity, seed, sections)
    d = _core.damage_sweep(sc, _list("cuts", cuts), None, threads, _progress(progress))

    def series(m: Mapping[str, np.ndarray]) -> DriveSeries:
        return DriveSeries(**{k: np.asarray(v) for k, v in m.items()})

    return DamageSweep(
        cut_fraction=np.asarray(d["cut_fraction"]),
        inertia_g_mm2=np.asarray(d["inertia_g_mm2"]),
        resonance_hz=np.asarray(d["resonance_hz"]),
        dsa=series(d["dsa"]),
        sync=series(d["sync"]),
        frequency_rise_pct=np.asarray(d["frequency_rise_pct"]),
        amplitude_change_pct=np.asarray(d["amplitude_change_pct"]),
        intact_frequency_hz=float(d["intact_frequency_hz"]),
        intact_amplitude_deg=float(d["intact_amplitude_deg"]),
        sync_amplitude=float(d["sync_amplitude"]),
        sync_intact_amplitude_deg=float(d["sync_intact_amplitude_deg"]),
        points=d["points"],
        scenario=sc,
        csv=d["csv"],
    )
