"""The paper's simulation figures, drawn from the simulator with matplotlib.

Each function runs what its figure needs through :mod:`dsa_wing` (sweeps in parallel, the
linear stability analysis for threshold curves and eigenvalues), draws it and returns a
:class:`FigureResult`:

- ``.fig`` — the matplotlib ``Figure`` (or ``SubFigure``) drawn on; ``.axes`` — its Axes
  by panel (``"A"``, ``"B"``, ``"C_amplitude"`` for a twin axis, ...);
- ``.data`` — every plotted quantity as numpy arrays (``dict[str, np.ndarray]``), and
  ``.result`` — the study object they come from (``SweepResult``, ``DamageSweep``, ...);
- ``.save(path, dpi=150)`` — writes the figure (the only place a file is written).

Where they draw: multi-panel figures take ``fig=`` (a ``Figure`` or ``SubFigure``: the
panels are added to it); the one-panel :func:`fig3f` and the two-panel figures also take
``ax=`` (one Axes, or a sequence of two); with neither, a new pyplot figure (so that a
notebook's inline backend shows it). No function calls ``matplotlib.use``,
``plt.close`` or ``savefig``; ``save=PATH`` saves after drawing (the figure stays open).

Figures 3–6C,D were derived with the lumped wing and draw it by default (their packaged
scenarios, ``nominal`` for 3A–D, name ``wing.model = "lumped"``); Fig. 6B,E and 7 fly
the blade-element wing (the default robot's).

- :func:`fig3ab` — Fig. 3A,B: (μ, r3) heatmaps of steady half amplitude and frequency,
  the linear Hopf threshold μ_c(r3), the nominal point (star) and the eigenvalues of the
  linearised loop there (inset).
- :func:`fig3cd` — Fig. 3C,D: μ sweep at r3 = 60 s⁻¹ and r3 sweep at μ = 125.
- :func:`fig3f` — Fig. 3F: inertial beam instead of the wing
  (``fig3f_inertia_beam``), total inertia 612–854 g·mm²: emergent frequency against the
  mechanical resonance.
- :func:`fig4` — Fig. 4B–E: a rigid obstacle at φ* (``fig4_collision_neutral``), dSA
  against the synchronous drive at the free dSA frequency.
- :func:`fig5ef` — Fig. 5E,F: two wings through the Sync → Async switch
  (``fig5_coupled_wings``): wing angles and string stretches of the coupled pair (E),
  wing angles of the uncoupled pair (F).
- :func:`fig5gh` — Fig. 5G,H: frequency (G) and half amplitude (H) of both wings against
  the inertia ratio I1/I2 (``fig5gh_inertia_ratio``), coupled and not.
- :func:`fig6cd` — Fig. 6C,D: per-cycle frequency (C) and half amplitude (D) of the
  intact, quarter- and half-cut wing (``fig6_damage_intact``) as box plots, dSA against
  the synchronous drive that is not retuned.
- :func:`fig7` — Fig. 7F–H: Monte Carlo flights in the cage (``fig7_trials_cage``), success
  rates of both drives with Wilson 95 % intervals beside the paper's 9/12 and 2/12, and a
  few trajectories (height over time, top view among the poles).
- :func:`drive_gain` — issue 9 (docs/physics.md §13): the uncompensated drive's
  small-signal gain (mean current over the ideal) against the duty, for L = 10–300 µH.

The scenario names are the packaged ones (:mod:`dsa_wing.scenarios`). ``python -m
dsa_wing.figures --out DIR`` writes all of them as PNG (``--only fig3ab fig4`` for some,
``--quick`` for coarse grids); :func:`write_all` is the same from Python.
"""

from __future__ import annotations

try:
    import matplotlib as _matplotlib  # noqa: F401  (only to fail early with a hint)
except ImportError as _e:  # pragma: no cover - exercised in a subprocess test
    raise ImportError(
        'dsa_wing.figures needs matplotlib, which is not installed: '
        'pip install "dsa_wing[figures]"'
    ) from _e

import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _api, _studies
from .. import scenarios as _scenarios
from .._api import Progress, ScenarioLike, SweepResult

#: Paper values of the nominal operating point.
NOMINAL_MU = 125.0
NOMINAL_R3 = 60.0

#: The paper's two-column width (inches): no default figure is wider.
TWO_COLUMN_IN = 7.2

#: Smallest legend font size (pt) of every figure.
LEGEND_PT = 8

#: Colours of the two drives, as in the paper's Fig. 6 (blue: asynchronous/dSA, orange:
#: synchronous), in Figs. 4 and 6: (key, label, colour, marker).
_DRIVES = (("dsa", "dSA (async)", "C0", "o"), ("sync", "synchronous", "C1", "s"))


@dataclass
class FigureResult:
    """What a figure function drew: ``fig`` (Figure or SubFigure), ``axes`` by panel,
    ``data`` (the plotted arrays by name) and ``result`` (the study they come from)."""

    fig: Any
    axes: dict[str, Any]
    data: dict[str, np.ndarray]
    result: Any = field(default=None, repr=False)

    def save(self, path: str | os.PathLike[str], *, dpi: int = 150, **savefig: Any) -> str:
        """Writes the figure (the whole root figure when drawn on a SubFigure) to
        ``path`` (parent directories created) and returns the path."""
        p = _out(path)
        root = getattr(self.fig, "figure", None) or self.fig  # a SubFigure's root Figure
        root.savefig(p, dpi=dpi, **savefig)
        return p

    def __repr__(self) -> str:
        return f"FigureResult(panels={list(self.axes)}, data={list(self.data)})"


def _out(path: str | os.PathLike[str]) -> str:
    p = os.fspath(path)
    d = os.path.dirname(p)
    if d:
        os.makedirs(d, exist_ok=True)
    return p


def _new_figure(fig: Any, figsize: tuple[float, float]) -> tuple[Any, bool]:
    """The figure to draw on: the caller's, or a new pyplot one (constrained layout).
    Returns it and whether it is ours (then the function sets its title)."""
    if fig is not None:
        return fig, True
    import matplotlib.pyplot as plt

    return plt.figure(figsize=figsize, layout="constrained"), True


def _panels(fig: Any, ax: Any, n: int, figsize: tuple[float, float]) -> tuple[Any, list[Any], bool]:
    """``n`` side-by-side Axes: the caller's ``ax`` (one Axes when n = 1, else a sequence
    of n), or new ones in ``fig`` (or a new figure). Returns (figure, axes, whether the
    figure-level title is ours to set)."""
    if ax is not None:
        if fig is not None:
            raise TypeError("pass fig= or ax=, not both")
        axes = [ax] if n == 1 and not isinstance(ax, (list, tuple, np.ndarray)) else list(np.ravel(ax))
        if len(axes) != n:
            raise ValueError(f"ax: this figure draws {n} panel(s); got {len(axes)} Axes")
        return axes[0].figure, axes, False
    f, own = _new_figure(fig, figsize)
    axes = f.subplots(1, n, squeeze=False)[0].tolist()
    return f, axes, own


def _suptitle(fig: Any, own: bool, text: str) -> None:
    if own:
        fig.suptitle(text, fontsize=10)


def _twin_legend(ax: Any, ax2: Any, **kw: Any) -> None:
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, **kw)


def _pct(x: float) -> str:
    """``+11.6 %``; values that round to zero are ``0.0 %`` (never ``-0.0 %``)."""
    s = f"{x:+.1f} %"
    return "0.0 %" if s in ("+0.0 %", "-0.0 %") else s


def _finish(res: FigureResult, save: str | os.PathLike[str] | None, dpi: int) -> FigureResult:
    if save is not None:
        res.save(save, dpi=dpi)
    return res


def scenario_path(name: str) -> str:
    """Path of the packaged scenario ``name`` (= :func:`dsa_wing.scenarios.path`)."""
    return _scenarios.path(name)


def resonance_hz(scenario: ScenarioLike = "nominal", **sections: Mapping[str, Any]) -> float:
    """Undamped mechanical resonance ``sqrt(k/I)/2π`` of a lumped-wing scenario (the
    packaged ``nominal`` by default), with ``I = wing.inertia_g_mm2 + motor.inertia_g_mm2``
    and ``k = wing.stiffness``. A scenario with another ``wing.model`` (the default robot's
    blade-element wing, whose inertia is its geometry) raises :class:`ParameterError`
    naming ``wing.model``."""
    sc = _api.scenario(scenario, **sections)
    if sc["wing.model"] != "lumped":
        raise _api.ParameterError(
            f'wing.model = "{sc["wing.model"]}": resonance_hz needs "lumped" (its I is '
            "wing.inertia_g_mm2 + motor.inertia_g_mm2, which the blade-element wing does not use)"
        )
    inertia = (float(sc["wing.inertia_g_mm2"]) + float(sc["motor.inertia_g_mm2"])) * 1e-9
    stiffness = float(sc["wing.stiffness_n_mm_per_rad"]) * 1e-3
    return math.sqrt(stiffness / inertia) / (2.0 * math.pi)


def _vertex(y: np.ndarray, i: int) -> float:
    if i == 0 or i + 1 >= y.size:
        return float(y[i])
    a, b, c = float(y[i - 1]), float(y[i]), float(y[i + 1])
    den = a - 2.0 * b + c
    if den == 0.0:
        return b
    p = 0.5 * (a - c) / den
    return b - 0.25 * (a - c) * p


def per_cycle(run: Any) -> dict[str, np.ndarray]:
    """Per-cycle values of a :class:`dsa_wing.Run` over its analysis window (the last
    ``sim.analysis_window_s``), cut as ``dsa_sim::sim::analysis::steady_state`` cuts them:
    upward zero crossings of ``φ − mean(φ)`` interpolated between PWM periods, half
    amplitude ``(max − min)/2`` per cycle with parabolic refinement of the extremes.
    Returns ``period_s``, ``frequency_hz`` (1/period), ``amplitude_deg`` and ``t_s`` (the
    cycle's start). ``cycles / sum(period_s)`` and ``mean(amplitude_deg)`` are the run's
    ``summary()`` frequency and amplitude (to rounding)."""
    sc = run.scenario
    period = 1.0 / float(sc["control.pwm_hz"])
    n_win = min(int(round(float(sc["sim.analysis_window_s"]) / period)), len(run.t))
    t = np.asarray(run.t, float)[-n_win:]
    phi = np.asarray(run.phi, float)[-n_win:]
    y = phi - phi.sum() / phi.size
    i = np.nonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    tc = t[i] + (-y[i] / (y[i + 1] - y[i])) * (t[i + 1] - t[i])
    amps = []
    for a, b in zip(i[:-1], i[1:]):
        seg = y[a : b + 2]
        amps.append(0.5 * (_vertex(seg, int(np.argmax(seg))) - _vertex(seg, int(np.argmin(seg)))))
    periods = np.diff(tc)
    return {
        "period_s": periods,
        "frequency_hz": 1.0 / periods,
        "amplitude_deg": np.degrees(np.asarray(amps, float)),
        "t_s": tc[:-1],
    }


# --------------------------------------------------------------------------- Fig. 3


def fig3ab(
    *,
    mu: Sequence[float] | np.ndarray | None = None,
    r3: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    result: SweepResult | None = None,
    executor: Executor | None = None,
    progress: Progress | None = None,
    fig: Any = None,
    ax: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Fig. 3A,B: half amplitude (A) and frequency (B) over the (μ, r3) grid.

    Points that do not oscillate are light grey. The white dashed curve (outlined in
    black, so that it shows on the grey and on both colour maps) is the linear Hopf
    threshold μ_c(r3) (the rest state is unstable to its right); the star is the
    nominal point of the scenario (the packaged ``nominal``, the lumped wing the figure was
    derived with, by default: μ = 125, r3 = 60 s⁻¹); the inset of B shows
    the eigenvalues of the linearised loop there. Pass ``result`` to plot an existing
    sweep; ``progress`` goes to :func:`dsa_wing.sweep`. ``ax`` = two Axes (A, B).

    The linear threshold assumes the drive torque is linear in the duty near rest (the
    ideal PWM average). The exact RL period average (``sim.averaged_model = "rl"``) is
    quadratic in small duties; the mapper's default on-time compensation
    (``mapper.rl_compensation = "on"``, docs/physics.md §13) restores the linear gain, so
    the observed onset lies on the curve; with it ``"off"`` the onset lies to its right.

    ``data``: ``mu``, ``r3``, ``amplitude_deg``, ``frequency_hz``, ``oscillating`` (2-D,
    ``[i_r3, j_mu]``), ``threshold_r3``, ``threshold_mu``, ``nominal`` (μ, r3),
    ``eigenvalues`` (complex).
    """
    import matplotlib.patheffects as pe

    sc = _api.scenario("nominal" if scenario is None else scenario)
    if result is None:
        mu_a = np.linspace(5.0, 250.0, 50) if mu is None else np.asarray(mu, float)
        r3_a = np.linspace(5.0, 150.0, 30) if r3 is None else np.asarray(r3, float)
        result = _api.sweep(mu_a, r3_a, sc, executor=executor, progress=progress)
    res = result
    r3_fine = np.linspace(res.r3.min(), res.r3.max(), 400)
    mu_c, _ = _api.threshold_curve(r3_fine, res.scenario)
    star = (float(res.scenario["dsa.mu"]), float(res.scenario["dsa.r3_per_s"]))
    eig = _api.eigenvalues(res.scenario)

    f, axes, own = _panels(fig, ax, 2, (TWO_COLUMN_IN, 3.3))
    panels = (
        ("A", "half amplitude (°)", res.amplitude_deg, "viridis"),
        ("B", "frequency (Hz)", res.frequency_hz, "magma"),
    )
    outline = [pe.Stroke(linewidth=2.6, foreground="black"), pe.Normal()]
    for a, (letter, label, z, cmap) in zip(axes, panels):
        zm = np.ma.masked_where(~res.oscillating | ~np.isfinite(z), z)
        a.set_facecolor("0.85")
        mesh = a.pcolormesh(res.mu, res.r3, zm, shading="nearest", cmap=cmap)
        f.colorbar(mesh, ax=a, label=label)
        ok = np.isfinite(mu_c)
        a.plot(mu_c[ok], r3_fine[ok], "--", color="white", lw=1.4, path_effects=outline,
               label="linear threshold μ_c(r3)")
        a.plot(*star, marker="*", ms=13, color="red", mec="white", ls="none", label="nominal")
        a.set_xlim(res.mu.min(), res.mu.max())
        a.set_ylim(res.r3.min(), res.r3.max())
        a.set_xlabel("μ (dSA gain)")
        a.set_ylabel("r3 (1/s)")
        a.set_title(f"{letter}  steady {label.split(' (')[0]}", loc="left", fontsize=10)
    axes[0].legend(loc="upper left", fontsize=LEGEND_PT, framealpha=0.8)
    ins = axes[1].inset_axes([0.09, 0.52, 0.32, 0.36])
    ins.axhline(0, color="0.7", lw=0.5)
    ins.axvline(0, color="0.7", lw=0.5)
    ins.plot(eig.real, eig.imag, "x", color="C0", ms=5)
    ins.set_title("eigenvalues at ★ (1/s)", fontsize=7)
    ins.tick_params(labelsize=6)
    _suptitle(f, own, "Fig. 3A,B — emergent wingbeat over (μ, r3), "
              f"{res.scenario['sim.fidelity']} plant, {res.scenario['sim.duration_s']:g} s runs")
    data = {
        "mu": res.mu, "r3": res.r3, "amplitude_deg": res.amplitude_deg,
        "frequency_hz": res.frequency_hz, "oscillating": res.oscillating,
        "threshold_r3": r3_fine, "threshold_mu": mu_c, "nominal": np.array(star),
        "eigenvalues": eig,
    }
    return _finish(FigureResult(f, {"A": axes[0], "B": axes[1], "B_inset": ins}, data, res), save, dpi)


def fig3cd(
    *,
    mu: Sequence[float] | np.ndarray | None = None,
    r3: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    fig: Any = None,
    ax: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Fig. 3C,D: frequency and amplitude against μ at the scenario's r3 (C) and
    against r3 at the scenario's μ (D), with the mechanical resonance (dashed). The
    scenario defaults to the packaged ``nominal`` (the lumped wing, :func:`resonance_hz`).
    ``ax`` = two Axes (C, D); their twin amplitude axes are ``axes["C_amplitude"]``, ...

    ``data``: ``C_mu``, ``C_frequency_hz``, ``C_amplitude_deg`` (NaN where not
    oscillating), ``D_r3``, ``D_frequency_hz``, ``D_amplitude_deg``, ``resonance_hz``."""
    sc = _api.scenario("nominal" if scenario is None else scenario)
    mu0, r30 = float(sc["dsa.mu"]), float(sc["dsa.r3_per_s"])
    mu_a = np.linspace(5.0, 250.0, 50) if mu is None else np.asarray(mu, float)
    r3_a = np.linspace(5.0, 150.0, 50) if r3 is None else np.asarray(r3, float)
    c = _api.sweep(mu_a, [r30], sc)
    d = _api.sweep([mu0], r3_a, sc)
    f_res = resonance_hz(sc)
    f, axes, own = _panels(fig, ax, 2, (TWO_COLUMN_IN, 3.0))
    rows = (
        ("C", c.mu, c.frequency_hz[0], c.amplitude_deg[0], c.oscillating[0], "μ", f"r3 = {r30:g} 1/s"),
        ("D", d.r3, d.frequency_hz[:, 0], d.amplitude_deg[:, 0], d.oscillating[:, 0], "r3 (1/s)", f"μ = {mu0:g}"),
    )
    out_axes: dict[str, Any] = {}
    data: dict[str, np.ndarray] = {"resonance_hz": np.array(f_res)}
    for a, (letter, x, fr, amp_all, osc, xlabel, title) in zip(axes, rows):
        amp = np.where(osc, amp_all, np.nan)
        a.plot(x, fr, "o-", color="C0", ms=3, label="frequency")
        a.axhline(f_res, color="C0", ls="--", lw=1, label=f"resonance {f_res:.1f} Hz")
        a.set_xlabel(xlabel)
        a.set_ylabel("frequency (Hz)", color="C0")
        a2 = a.twinx()
        a2.plot(x, amp, "s-", color="C3", ms=3, label="half amplitude")
        a2.set_ylabel("half amplitude (°)", color="C3")
        a.set_title(f"{letter}  {title}", loc="left", fontsize=10)
        _twin_legend(a, a2, loc="lower right", fontsize=LEGEND_PT)
        out_axes[letter], out_axes[f"{letter}_amplitude"] = a, a2
        data[f"{letter}_{'mu' if letter == 'C' else 'r3'}"] = x
        data[f"{letter}_frequency_hz"] = fr
        data[f"{letter}_amplitude_deg"] = amp
    _suptitle(f, own, "Fig. 3C,D — line sweeps through the nominal point")
    return _finish(FigureResult(f, out_axes, data, {"C": c, "D": d}), save, dpi)


def fig3f(
    *,
    inertia_g_mm2: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    fig: Any = None,
    ax: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Fig. 3F: an inertial beam in place of the wing, **total** shaft inertia (motor +
    beam) from 612 to 854 g·mm² by default — the reading under which the paper's
    "23 → 20.5 Hz" resonances fit k (docs/physics.md §8). The scenario defaults to the
    packaged ``fig3f_inertia_beam`` (the beam's damping and start are chosen there); each
    point sets ``wing.inertia_g_mm2 = total − motor.inertia_g_mm2``. Plots the emergent
    frequency with the resonance ``sqrt(k/I)/2π`` (dashed) and the half amplitude (twin
    axis ``axes["F_amplitude"]``). The runs go through a thread pool (each releases the
    GIL).

    ``data``: ``inertia_g_mm2``, ``frequency_hz``, ``resonance_hz``, ``amplitude_deg``
    (NaN where not oscillating)."""
    totals = np.linspace(612.0, 854.0, 9) if inertia_g_mm2 is None else np.asarray(inertia_g_mm2, float)
    base = _api.scenario("fig3f_inertia_beam" if scenario is None else scenario)
    motor = float(base["motor.inertia_g_mm2"])
    if np.any(totals <= motor):
        raise ValueError(f"inertia_g_mm2: the total inertia must exceed the motor's {motor:g} g·mm²")

    def one(total: float) -> tuple[float, float, float, bool]:
        wing = {"inertia_g_mm2": float(total) - motor}
        s = _api.simulate(base, record=False, wing=wing).summary()
        fr = s["frequency_hz"]
        return (
            float("nan") if fr is None else float(fr),
            float(s["amplitude_deg"]),
            resonance_hz(base, wing=wing),
            bool(s["oscillating"]),
        )

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        rows = list(ex.map(one, totals))
    fr, a, fres, osc = (np.array(x) for x in zip(*rows))
    stop = float(base["wing.stop_deg"])
    amp = np.where(osc, a, np.nan)
    f, (a1,), own = _panels(fig, ax, 1, (4.6, 3.3))
    a1.plot(totals, fr, "o-", color="C0", label="emergent frequency")
    a1.plot(totals, fres, "--", color="C0", label="resonance √(k/I)/2π")
    a1.set_xlabel("total shaft inertia I (g·mm², motor + beam)")
    a1.set_ylabel("frequency (Hz)", color="C0")
    a2 = a1.twinx()
    a2.plot(totals, amp, "s-", color="C3", label="half amplitude")
    if np.nanmax(amp, initial=0.0) >= stop:
        a2.axhline(stop, color="C3", ls=":", lw=1, label=f"stroke stop {stop:g}°")
    a2.set_ylabel("half amplitude (°)", color="C3")
    _twin_legend(a1, a2, fontsize=LEGEND_PT, loc="upper center")
    a1.set_title("F  inertial beam in place of the wing", loc="left", fontsize=10)
    _suptitle(f, own, "Fig. 3F")
    data = {"inertia_g_mm2": totals, "frequency_hz": fr, "resonance_hz": fres, "amplitude_deg": amp}
    return _finish(FigureResult(f, {"F": a1, "F_amplitude": a2}, data), save, dpi)


# --------------------------------------------------------------------------- Fig. 4

#: Obstacle angles φ* (°) of Fig. 4C–E by default: the paper's five and the midpoints.
FIG4_ANGLES = np.linspace(67.5, -22.5, 9)


def fig4(
    *,
    angles_deg: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    trace_angle_deg: float | None = 0.0,
    fig: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Fig. 4B–E: one wing against a rigid obstacle at φ* (it blocks φ > φ*), put in
    place at ``obstacle.t_on_s`` after free flapping; dSA against the synchronous drive
    ``A sin(2π f t)`` at the unobstructed dSA frequency (:func:`dsa_wing.collision_sweep`).

    B (two stacked Axes ``"B_force"``, ``"B_angle"``): filtered sensor force and wing
    angle against time at φ* = ``trace_angle_deg`` for both drives, around the moment the
    obstacle goes in (``None`` leaves B out). C–E: mean collision force, half amplitude
    and frequency over the analysis window against φ* (stopped wings drawn hollow at 0
    amplitude, no frequency). The scenario defaults to the packaged
    ``fig4_collision_neutral``. 7.2 × 5.6 in by default (the paper's two-column width).

    ``data``: ``angles_deg``, ``free_frequency_hz``, ``{dsa,sync}_{mean_force_n,
    amplitude_deg, frequency_hz, stopped}``, and with B ``trace_{dsa,sync}_{t_s, force_n,
    phi_deg}``."""
    angles = FIG4_ANGLES if angles_deg is None else np.asarray(angles_deg, float)
    base = _api.scenario("fig4_collision_neutral" if scenario is None else scenario)
    sw = _studies.collision_sweep(angles, base)
    data: dict[str, np.ndarray] = {
        "angles_deg": sw.angles_deg, "free_frequency_hz": np.array(sw.free_frequency_hz),
    }
    out_axes: dict[str, Any] = {}
    if trace_angle_deg is None:
        f, own = _new_figure(fig, (TWO_COLUMN_IN, 2.8))
        axes = f.subplots(1, 3)
    else:
        f, own = _new_figure(fig, (TWO_COLUMN_IN, 5.6))
        gs = f.add_gridspec(3, 3, height_ratios=(1.0, 1.0, 1.5))
        ax_f = f.add_subplot(gs[0, :])
        ax_p = f.add_subplot(gs[1, :], sharex=ax_f)
        axes = [f.add_subplot(gs[2, k]) for k in range(3)]
        t_on = float(base["obstacle.t_on_s"])
        for key, label, color, _ in _DRIVES:
            mode: dict[str, dict[str, Any]] = {
                "sim": {"mode": "async" if key == "dsa" else "sync"},
                "obstacle": {"mode": "rigid", "angle_deg": float(trace_angle_deg)},
            }
            if key == "sync":
                mode["sync"] = {"frequency_hz": sw.free_frequency_hz}
            run = _api.simulate(base, **mode)
            t = run.t
            sel = (t >= t_on - 0.1) & (t <= t_on + 0.25)
            force, phi = run.load["force_n"][sel], np.degrees(run.phi[sel])
            ax_f.plot(t[sel], force, color=color, lw=0.9, label=label)
            ax_p.plot(t[sel], phi, color=color, lw=0.9, label=label)
            data[f"trace_{key}_t_s"], data[f"trace_{key}_force_n"] = t[sel], force
            data[f"trace_{key}_phi_deg"] = phi
        for a in (ax_f, ax_p):
            a.axvline(t_on, color="0.5", lw=0.8, ls="--")
        ax_p.axhline(float(trace_angle_deg), color="0.3", lw=0.6, label=f"φ* = {trace_angle_deg:g}°")
        ax_f.set_ylabel("force (N)")
        ax_p.set_ylabel("φ (°)")
        ax_p.set_xlabel("time (s)")
        ax_f.tick_params(labelbottom=False)
        ax_f.set_title(f"B  φ* = {trace_angle_deg:g}°, obstacle in at {t_on:g} s (dashed)",
                       loc="left", fontsize=10)
        ax_f.legend(fontsize=LEGEND_PT, loc="upper left")
        ax_p.legend(fontsize=LEGEND_PT, loc="lower left", ncol=3)
        out_axes["B_force"], out_axes["B_angle"] = ax_f, ax_p
    panels = (
        ("C", "mean force (N)", "mean_force_n"),
        ("D", "half amplitude (°)", "amplitude_deg"),
        ("E", "frequency (Hz)", "frequency_hz"),
    )
    for a, (letter, label, attr) in zip(axes, panels):
        for key, name, color, marker in _DRIVES:
            s = getattr(sw, key)
            y = getattr(s, attr)
            data[f"{key}_{attr}"] = y
            a.plot(sw.angles_deg, y, marker=marker, color=color, ms=4, label=name)
            if s.stopped.any() and attr == "amplitude_deg":
                a.plot(sw.angles_deg[s.stopped], y[s.stopped], marker, color=color, mfc="white",
                       ms=7, ls="none", label="stopped")
        if attr == "frequency_hz":
            a.axhline(sw.free_frequency_hz, color="0.5", ls="--", lw=0.8,
                      label=f"free {sw.free_frequency_hz:.1f} Hz")
        a.invert_xaxis()
        a.set_xlabel("obstacle angle φ* (°)")
        a.set_ylabel(label)
        a.set_title(letter, loc="left", fontsize=10)
        a.legend(fontsize=LEGEND_PT)
        out_axes[letter] = a
    for key, *_ in _DRIVES:
        data[f"{key}_stopped"] = getattr(sw, key).stopped
    _suptitle(f, own, "Fig. 4 — collisions with a rigid obstacle at φ*: dSA against the synchronous drive")
    return _finish(FigureResult(f, out_axes, data, sw), save, dpi)


# --------------------------------------------------------------------------- Fig. 5


def fig5ef(
    *,
    scenario: ScenarioLike = None,
    duration_s: float | None = None,
    fig: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Fig. 5E,F as in the paper: two full wings (own motor, bridge, ADC and controller
    each) started by the synchronous drive with the right wing ahead in phase, switched
    to dSA at ``sim.switch_time_s`` (:func:`dsa_wing.simulate_pair`). E, the coupled
    robot (crossed strings): both wings' angles (``axes["E_angle"]``) and the string
    stretches Δs₁, Δs₂ (``axes["E_stretch"]``); F, the uncoupled robot: both wings'
    angles (``axes["F_angle"]``; without strings there is no Δs). The phase φ₂ − φ₁ before
    the switch and at the end is in the titles. The scenario defaults to the packaged
    ``fig5_coupled_wings``.

    ``data``: ``t_s``, ``{coupled,uncoupled}_phi_{left,right}_deg``,
    ``coupled_stretch_mm`` (``(n, 2)``), ``{coupled,uncoupled}_phase_difference_deg``."""
    base = _api.scenario("fig5_coupled_wings" if scenario is None else scenario)
    runs = {
        strings: _studies.simulate_pair(base, duration_s=duration_s, coupling={"strings": strings})
        for strings in ("crossed", "none")
    }
    t_sw = float(base["sim.switch_time_s"]) if base["sim.switch_mode"] != "none" else None
    f, own = _new_figure(fig, (TWO_COLUMN_IN, 5.6))
    axes = f.subplots(3, 1, sharex=True)
    data: dict[str, np.ndarray] = {"t_s": runs["crossed"].t}
    for a, (strings, tag, title) in zip(
        (axes[0], axes[2]),
        (("crossed", "coupled", "E  coupled (crossed strings)"), ("none", "uncoupled", "F  uncoupled")),
    ):
        r = runs[strings]
        s = r.summary()
        pl, pr = np.degrees(r.phi_left), np.degrees(r.phi_right)
        a.plot(r.t, pl, color="C0", lw=0.8, label="φ₁ (left)")
        a.plot(r.t, pr, color="C1", lw=0.8, label="φ₂ (right)")
        a.set_ylabel("wing angle (°)")
        before = s["phase_difference_before_switch_deg"]
        after = s["phase_difference_deg"]
        ph = "" if before is None else f": φ₂ − φ₁ {before:.0f}° before the switch"
        ph += "" if after is None else f" → {after:.1f}° at the end"
        a.set_title(f"{title}{ph}", loc="left", fontsize=10)
        a.legend(fontsize=LEGEND_PT, loc="upper right", ncol=2)
        data[f"{tag}_phi_left_deg"], data[f"{tag}_phi_right_deg"] = pl, pr
        data[f"{tag}_phase_difference_deg"] = np.array(np.nan if after is None else after)
    r = runs["crossed"]
    stretch = 1e3 * np.asarray(r.stretch_m)
    axes[1].plot(r.t, stretch[:, 0], color="C2", lw=0.8, label="Δs₁")
    axes[1].plot(r.t, stretch[:, 1], color="C4", lw=0.8, label="Δs₂")
    axes[1].axhline(0.0, color="0.4", lw=0.6)
    axes[1].set_ylabel("Δs (mm; < 0 slack)")
    axes[1].set_title(f"E  coupled: string stretches (max over the window "
                      f"{r.summary()['max_stretch_mm']:.2f} mm)", loc="left", fontsize=10)
    axes[1].legend(fontsize=LEGEND_PT, loc="upper right", ncol=2)
    axes[2].set_xlabel("time (s)")
    data["coupled_stretch_mm"] = stretch
    for a in axes:
        if t_sw is not None:
            a.axvline(t_sw, color="0.3", ls="--", lw=0.8)
    if t_sw is not None:
        axes[0].annotate("Sync → Async", (t_sw, 0.0), xycoords=("data", "axes fraction"),
                         xytext=(4, 4), textcoords="offset points", fontsize=8)
    _suptitle(f, own, "Fig. 5E,F — two wings with their own controllers, with and without the strings")
    out_axes = {"E_angle": axes[0], "E_stretch": axes[1], "F_angle": axes[2]}
    return _finish(FigureResult(f, out_axes, data, runs), save, dpi)


#: Inertia ratios I1/I2 of Fig. 5G,H by default (the paper's 0.88 → 1.23).
FIG5GH_RATIOS = np.round(np.linspace(0.88, 1.23, 8), 2)


def fig5gh(
    *,
    ratios: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    fig: Any = None,
    ax: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Fig. 5G,H: frequency (G) and half amplitude (H) of both wings against the inertia
    ratio I1/I2 (:func:`dsa_wing.inertia_ratio_sweep`), coupled (solid) and uncoupled
    (dashed, hollow). The scenario defaults to the packaged ``fig5gh_inertia_ratio``
    (inertial beams, I2 = 695 g·mm²). ``ax`` = two Axes (G, H).

    ``data``: ``inertia_ratio``, ``{coupled,uncoupled}_{frequency,amplitude}_{left,right}``
    (Hz, °)."""
    rs = FIG5GH_RATIOS if ratios is None else np.asarray(ratios, float)
    base = _api.scenario("fig5gh_inertia_ratio" if scenario is None else scenario)
    sw = _studies.inertia_ratio_sweep(rs, base)
    f, axes, own = _panels(fig, ax, 2, (TWO_COLUMN_IN, 3.2))
    data: dict[str, np.ndarray] = {"inertia_ratio": sw.inertia_ratio}
    for a, (letter, label, attr) in zip(
        axes, (("G", "frequency (Hz)", "frequency"), ("H", "half amplitude (°)", "amplitude"))
    ):
        unit = "hz" if attr == "frequency" else "deg"
        for tag, ls, mfc in (("coupled", "-", None), ("uncoupled", "--", "white")):
            s = getattr(sw, tag)
            for side, color, marker, name in (("left", "C0", "o", "wing 1"),
                                              ("right", "C1", "s", "wing 2")):
                y = getattr(s, f"{attr}_{side}_{unit}")
                data[f"{tag}_{attr}_{side}"] = y
                a.plot(sw.inertia_ratio, y, ls=ls, marker=marker, color=color, mfc=mfc or color,
                       ms=4, label=f"{name}, {tag}")
        a.set_xlabel("inertia ratio I1/I2")
        a.set_ylabel(label)
        a.set_title(letter, loc="left", fontsize=10)
        a.legend(fontsize=LEGEND_PT)
    i2 = float(sw.i2_g_mm2[0]) if sw.i2_g_mm2.size else float("nan")
    _suptitle(f, own, f"Fig. 5G,H — unequal wings (I2 = {i2:.0f} g·mm²), coupled and not")
    return _finish(FigureResult(f, {"G": axes[0], "H": axes[1]}, data, sw), save, dpi)


# --------------------------------------------------------------------------- Fig. 6

#: Cuts of Fig. 6C,D by default: intact, quarter, half.
FIG6_CUTS = (0.0, 0.25, 0.5)


def _damage_runs(st: Any, base: Any, cuts: np.ndarray) -> dict[tuple[str, float], Any]:
    """The runs behind a :class:`dsa_wing.DamageSweep`, recorded: dSA at each cut with
    μ, r3 unchanged, and the synchronous drive at the intact dSA frequency and the
    calibrated duty amplitude (``dsa_sim::damage``'s protocol)."""
    common = {"sim": {"mode": "async", "switch_mode": "none"}, "obstacle": {"mode": "none"}}

    def one(job: tuple[str, float]) -> Any:
        key, c = job
        sec: dict[str, dict[str, Any]] = {k: dict(v) for k, v in common.items()}
        sec["wing"] = {"cut_fraction": float(c)}
        if key == "sync":
            sec["sim"]["mode"] = "sync"
            sec["sync"] = {"frequency_hz": st.intact_frequency_hz, "amplitude": st.sync_amplitude}
        return _api.simulate(base, **sec)

    jobs = [(key, float(c)) for c in cuts for key, *_ in _DRIVES]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        return dict(zip(jobs, ex.map(one, jobs)))


def fig6cd(
    *,
    cuts: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    fig: Any = None,
    ax: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Fig. 6C,D: frequency (C) and half amplitude (D) of a cut wing, as in the paper's
    box plots (blue dSA, orange synchronous): the distribution over the cycles of the
    analysis window (:func:`per_cycle`) of each run of :func:`dsa_wing.damage_sweep` —
    dSA at unchanged μ, r3 against the synchronous drive kept at the intact wing's dSA
    frequency and stroke — with the cycles as dots. The simulated wing is deterministic
    and steady, so the boxes are narrow (spreads ~1e-4 relative); the paper's spread is
    over five flights. The mechanical resonance √(k/I)/2π (C) and the stroke stop (D) for
    reference; above each cut the dSA change against synchronous. The scenario defaults
    to the packaged ``fig6_damage_intact``. ``ax`` = two Axes (C, D).

    ``data``: ``cut_fraction``, ``resonance_hz``, ``frequency_rise_pct``,
    ``amplitude_change_pct``, and per drive and cut ``{dsa,sync}_{frequency_hz,
    amplitude_deg}_cut{c:g}`` (the per-cycle values)."""
    cs = np.asarray(FIG6_CUTS if cuts is None else cuts, float)
    base = _api.scenario("fig6_damage_intact" if scenario is None else scenario)
    st = _studies.damage_sweep(cs, base)
    runs = _damage_runs(st, base, st.cut_fraction)
    names = {0.0: "intact", 0.25: "quarter", 0.5: "half"}
    labels = [names.get(float(c), f"cut {c:g}") for c in st.cut_fraction]
    x = np.arange(st.cut_fraction.size, dtype=float)
    w = 0.32
    stop = float(base["wing.stop_deg"])
    f, axes, own = _panels(fig, ax, 2, (TWO_COLUMN_IN, 3.3))
    data: dict[str, np.ndarray] = {
        "cut_fraction": st.cut_fraction, "resonance_hz": st.resonance_hz,
        "frequency_rise_pct": st.frequency_rise_pct, "amplitude_change_pct": st.amplitude_change_pct,
    }
    rng = np.random.default_rng(0)
    for a, (letter, label, attr, note) in zip(
        axes,
        (("C", "frequency (Hz)", "frequency_hz", st.frequency_rise_pct),
         ("D", "half amplitude (°)", "amplitude_deg", st.amplitude_change_pct)),
    ):
        tops = np.full(x.size, -np.inf)
        for k, (key, name, color, _) in enumerate(_DRIVES):
            pos = x + (k - 0.5) * w * 1.15
            values = []
            for c in st.cut_fraction:
                v = per_cycle(runs[(key, float(c))])[attr]
                data[f"{key}_{attr}_cut{c:g}"] = v
                values.append(v)
            bp = a.boxplot(values, positions=pos, widths=w, patch_artist=True, showfliers=False,
                           manage_ticks=False)
            for box in bp["boxes"]:
                box.set(facecolor=color, alpha=0.35, edgecolor=color)
            for part in ("whiskers", "caps", "medians"):
                for line in bp[part]:
                    line.set(color=color)
            for p, v in zip(pos, values):
                a.plot(p + rng.uniform(-0.3, 0.3, v.size) * w, v, ".", color=color, ms=3)
            a.plot([], [], "s", color=color, alpha=0.6, label=name)
            tops = np.maximum(tops, [np.max(v) if v.size else -np.inf for v in values])
        if attr == "frequency_hz":
            a.hlines(st.resonance_hz, x - 0.45, x + 0.45, colors="k", lw=1.2,
                     label="resonance √(k/I)/2π")
            tops = np.maximum(tops, st.resonance_hz)
        else:
            a.axhline(stop, color="0.3", ls=":", lw=1, label=f"stroke stop {stop:g}°")
            tops = np.maximum(tops, stop)
        for xi, top, pct in zip(x, tops, note):
            if np.isfinite(pct):
                a.annotate(_pct(float(pct)), (xi, top), xytext=(0, 3), textcoords="offset points",
                           ha="center", fontsize=8)
        lo, hi = a.get_ylim()
        a.set_ylim(lo, hi + 0.08 * (hi - lo))
        a.set_xticks(x, [f"{n}\n(c = {c:g})" for n, c in zip(labels, st.cut_fraction)])
        a.set_xlim(-0.6, x[-1] + 0.6)
        a.set_ylabel(label)
        a.set_title(f"{letter}  per cycle (dSA vs synchronous above)", loc="left", fontsize=10)
        a.legend(fontsize=LEGEND_PT, loc="upper left" if letter == "C" else "lower right")
    _suptitle(f, own, f"Fig. 6C,D — wing damage; synchronous {st.sync_amplitude:.3f} sin at "
              f"{st.intact_frequency_hz:.2f} Hz (the intact dSA wing's)")
    return _finish(FigureResult(f, {"C": axes[0], "D": axes[1]}, data, st), save, dpi)


def fig6be(
    *,
    cuts: Sequence[str] = ("intact", "quarter", "half"),
    duration_s: float | None = None,
    fig: Any = None,
    ax: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Fig. 6B,E: the robot on the vertical trackway (:func:`dsa_wing.trackway`, the
    packaged ``fig6_trackway_<cut>_<drive>`` scenarios, blade-element wings). B, height
    over time for each cut (line style) and drive (colour: blue dSA, orange synchronous,
    as the paper; ``axes["B"]``); E, the highest point reached per cut and drive
    (``axes["E"]``), the top stop dashed.

    ``data``: ``t_s``, ``height_mm_<cut>_<drive>``, ``max_height_mm`` (``(cuts, 2)``: dSA,
    sync), ``lift_mn`` (the same shape, window means)."""
    runs = {
        (c, d): _studies.trackway(f"fig6_trackway_{c}_{d}", duration_s=duration_s)
        for c in cuts
        for d in ("async", "sync")
    }
    f, axes, own = _panels(fig, ax, 2, (TWO_COLUMN_IN, 3.3))
    styles = {"intact": "-", "quarter": "--", "half": ":"}
    data: dict[str, np.ndarray] = {}
    top = None
    for (c, d), r in runs.items():
        colour = "C0" if d == "async" else "C1"
        h = 1e3 * np.asarray(r.height_m)
        label = f"{c}, {'dSA' if d == 'async' else 'sync'}"
        axes[0].plot(r.t, h, color=colour, ls=styles.get(c, "-"), lw=1.0, label=label)
        data["t_s"] = np.asarray(r.t)
        data[f"height_mm_{c}_{d}"] = h
        top = float(r.scenario["trackway.top_mm"])
    if top is not None:
        axes[0].axhline(top, color="0.4", ls="--", lw=0.6)
    axes[0].set_xlabel("time (s)")
    axes[0].set_ylabel("height (mm)")
    axes[0].set_title("B  height on the trackway", loc="left", fontsize=10)
    axes[0].legend(fontsize=LEGEND_PT, ncol=2, loc="center right")
    drives = ("async", "sync")
    mx = np.array([[runs[(c, d)].summary()["max_height_mm"] for d in drives] for c in cuts])
    lift = np.array([[runs[(c, d)].summary()["lift_mn"] for d in drives] for c in cuts])
    x = np.arange(len(cuts))
    for j, (_key, label, colour, _marker) in enumerate(_DRIVES):
        axes[1].bar(x + (j - 0.5) * 0.38, mx[:, j], width=0.36, color=colour, label=label)
    if top is not None:
        axes[1].axhline(top, color="0.4", ls="--", lw=0.6)
    axes[1].set_xticks(x, list(cuts))
    axes[1].set_ylabel("maximum height (mm)")
    axes[1].set_title("E  maximum height", loc="left", fontsize=10)
    axes[1].legend(fontsize=LEGEND_PT)
    data["max_height_mm"], data["lift_mn"] = mx, lift
    _suptitle(f, own, "Fig. 6B,E — vertical trackway, intact and cut blade-element wings")
    return _finish(FigureResult(f, {"B": axes[0], "E": axes[1]}, data, runs), save, dpi)


# --------------------------------------------------------------------------- drive gain

#: Winding inductances (µH) of :func:`drive_gain` by default: the plausible range of the
#: 6 mm motor (docs/physics.md §13).
GAIN_INDUCTANCES_UH = (10.0, 90.0, 200.0, 300.0)


def drive_gain(
    *,
    duties: Sequence[float] | np.ndarray | None = None,
    inductances_uh: Sequence[float] | None = None,
    scenario: ScenarioLike = None,
    fidelities: Sequence[str] = ("averaged", "switching"),
    fig: Any = None,
    ax: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
) -> FigureResult:
    """Issue 9 / docs/physics.md §13: the drive's small-signal torque gain against the
    commanded duty — the period-average winding current at rest over the ideal
    ``|d| V_s / R`` — for several winding inductances, measured with the simulator's own
    plants (lines: averaged, markers: switching).

    Each point is a short run of the scenario (the packaged ``nominal`` by default) in
    ``sync`` mode at 0 Hz and 90° phase, i.e. a constant duty ``d`` straight to the bridge
    (the synchronous drive bypasses the mapper, so this is the uncompensated drive), with
    the wing frozen (the lumped wing, ``wing.model = "lumped"``, with
    ``wing.inertia_g_mm2`` = 1e6 and no spring): the mean current of periods 3–8. Below
    ``|d| ≈ τ/T`` the current is quadratic in the duty and the gain falls to zero; the
    mapper's RL compensation (``mapper.rl_compensation = "on"``) chooses the on-time so
    that the average current is the ideal one, gain 1 (dashed).

    ``data``: ``duty``, ``inductance_uh``, ``gain_<fidelity>`` (2-D, ``[i_L, j_duty]``)."""
    d = np.geomspace(5e-4, 0.7, 15) if duties is None else np.asarray(duties, float)
    ls = np.asarray(GAIN_INDUCTANCES_UH if inductances_uh is None else inductances_uh, float)
    base = _api.scenario("nominal" if scenario is None else scenario)
    vs, r = float(base["bridge.supply_v"]), float(base["motor.resistance_ohm"])

    def one(job: tuple[str, float, float]) -> float:
        fid, l_uh, duty = job
        run = _api.simulate(
            base, record=True,
            sim={"fidelity": fid, "mode": "sync", "initial_phi_deg": 0.0,
                 "duration_s": 0.004, "analysis_window_s": 0.004},
            sync={"amplitude": float(duty), "frequency_hz": 0.0, "phase_deg": 90.0},
            motor={"inductance_uh": float(l_uh)},
            wing={"model": "lumped", "inertia_g_mm2": 1e6, "stiffness_n_mm_per_rad": 0.0},
        )
        return float(np.mean(np.asarray(run.current)[2:8])) / (duty * vs / r)

    gains: dict[str, np.ndarray] = {}
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        for fid in fidelities:
            jobs = [(fid, l_uh, x) for l_uh in ls for x in d]
            gains[fid] = np.array(list(ex.map(one, jobs))).reshape(len(ls), len(d))
    f, (a,), own = _panels(fig, ax, 1, (4.6, 3.3))
    for i, l_uh in enumerate(ls):
        c = f"C{i}"
        for fid, g in gains.items():
            if fid == "averaged":
                a.plot(d, g[i], "-", color=c, label=f"L = {l_uh:g} µH")
            else:
                a.plot(d, g[i], "o", color=c, ms=3.5, mfc="none", ls="none",
                       label=f"{fid} plant" if i == 0 else None)
    a.axhline(1.0, color="0.3", ls="--", lw=1, label="ideal = RL-compensated")
    a.set_xscale("log")
    a.set_ylim(0.0, 1.05)
    a.set_xlabel("commanded duty |d|")
    a.set_ylabel("mean current / ideal |d|V_s/R")
    a.legend(fontsize=LEGEND_PT, loc="lower right")
    a.set_title("drive gain at rest, uncompensated", loc="left", fontsize=10)
    _suptitle(f, own, "Issue 9 — small-signal drive gain (docs/physics.md §13)")
    data = {"duty": d, "inductance_uh": ls}
    data.update({f"gain_{k}": v for k, v in gains.items()})
    return _finish(FigureResult(f, {"gain": a}, data), save, dpi)


# --------------------------------------------------------------------------- Fig. 7

#: The paper's Fig. 7 counts: flights that reached the top and stayed airborne for 4 s,
#: of 12 per drive (dSA 9, synchronous 2).
PAPER_FIG7 = {"dsa": (9, 12), "sync": (2, 12)}


def cage_poles_mm(scenario: ScenarioLike) -> tuple[np.ndarray, np.ndarray, float]:
    """The cage's pole centres ``(x_mm, y_mm)`` in the world frame and the pole diameter
    (mm) of a scenario with ``cage.layout = "hexagon"`` (six poles on the circumradius
    ``cage.spacing_mm/√3``, the first at ``cage.yaw_deg``, as ``plant/cage.rs``); empty
    arrays for open air or a build without the cage keys."""
    sc = _api.scenario(scenario) if not isinstance(scenario, _api.Scenario) else scenario
    if "cage.layout" not in sc or sc["cage.layout"] != "hexagon":
        return np.zeros(0), np.zeros(0), 0.0
    r = float(sc["cage.spacing_mm"]) / math.sqrt(3.0)
    a = np.deg2rad(float(sc["cage.yaw_deg"])) + np.arange(6) * math.pi / 3.0
    return r * np.cos(a), r * np.sin(a), float(sc["cage.pole_diameter_mm"])


def fig7(
    *,
    scenario: ScenarioLike = "fig7_trials_cage",
    n: int = 100,
    seed: int = 1,
    results: tuple[Any, Any] | None = None,
    trajectories: int = 3,
    executor: Executor | None = None,
    fig: Any = None,
    ax: Any = None,
    save: str | os.PathLike[str] | None = None,
    dpi: int = 150,
    **sections: Mapping[str, Any],
) -> FigureResult:
    """Fig. 7F–H: Monte Carlo flights (:func:`dsa_wing.trials`), dSA against the
    synchronous drive from the same ``n`` paired releases of ``seed``. Left
    (``axes["rates"]``): success rate of each drive with its Wilson 95 % interval, beside
    the paper's 9/12 and 2/12 (hollow markers, their Wilson intervals). Middle
    (``axes["height"]``): height of the centre of mass above the floor over time for the first
    ``trajectories`` trials of each drive (:func:`dsa_wing.trial_flight`; blue dSA, orange
    synchronous; line style by trial), the top dashed (the cage's open top, or in open air
    ``flight.top_height_mm`` above the release). Right (``axes["top"]``): the same flights seen from
    above, among the cage's poles when the scenario has them (:func:`cage_poles_mm`).

    ``results`` = ``(dsa, sync)`` :class:`dsa_wing.TrialsResult` skips the trials (their
    scenario and seed are then used for the trajectories); ``executor`` is passed to
    :func:`dsa_wing.trials`. ``data``: ``success_rate`` and ``wilson95`` (rows dSA,
    sync), ``paper_rate``, ``paper_wilson95``, ``outcome_code_<drive>``, per trajectory
    ``t_s_<drive>_<i>``, ``height_mm_<drive>_<i>``, ``x_mm_<drive>_<i>``,
    ``y_mm_<drive>_<i>``, ``outcome_<drive>_<i>``, and ``poles_x_mm``, ``poles_y_mm``."""
    from .. import _core
    from .. import _trials

    if results is None:
        results = tuple(
            _trials.trials(scenario, mode=m, n=n, seed=seed, executor=executor, **sections)
            for m in ("async", "sync")
        )
    dsa, sync = results
    f, axes, own = _panels(fig, ax, 3, (TWO_COLUMN_IN, 3.0))
    data: dict[str, np.ndarray] = {}
    rates = np.array([r.success_rate for r in (dsa, sync)])
    wil = np.array([r.wilson95 for r in (dsa, sync)])
    paper = np.array([k / m for k, m in PAPER_FIG7.values()])
    pwil = np.array([_core.wilson95(k, m) for k, m in PAPER_FIG7.values()])
    a = axes[0]
    x = np.arange(2)
    for j, (_key, label, colour, marker) in enumerate(_DRIVES):
        err = np.maximum(0.0, [[rates[j] - wil[j, 0]], [wil[j, 1] - rates[j]]])
        perr = np.maximum(0.0, [[paper[j] - pwil[j, 0]], [pwil[j, 1] - paper[j]]])
        a.errorbar(x[j] - 0.12, rates[j], yerr=err,
                   fmt=marker, color=colour, capsize=3,
                   label=f"simulated, n = {(dsa, sync)[j].n}" if j == 0 else None)
        a.errorbar(x[j] + 0.12, paper[j], yerr=perr,
                   fmt=marker, color=colour, mfc="none", capsize=3,
                   label="paper, n = 12" if j == 0 else None)
    a.set_xticks(x, ["dSA", "sync"])
    a.set_xlim(-0.6, 1.6)
    a.set_ylim(-0.02, 1.4)  # room above 1 for the legend
    a.set_yticks([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    a.set_ylabel("success rate (Wilson 95 %)")
    a.set_title("success: top, 4 s", loc="left", fontsize=10)
    a.legend(fontsize=LEGEND_PT, loc="upper right")
    px, py, pd = cage_poles_mm(dsa.scenario)
    # "The top": the cage's open top above the floor, or in open air a rise of
    # flight.top_height_mm above the release height (as the flight loop decides).
    top_mm: float | None = float(dsa.scenario["cage.height_mm"]) if px.size else None
    styles = ("-", "--", ":", "-.")
    for r, (key, label, colour, _m) in zip((dsa, sync), _DRIVES):
        data[f"outcome_code_{key}"] = np.asarray(r.outcome_code)
        for i in range(min(trajectories, r.n)):
            tf = _trials.trial_flight(r.scenario, mode=r.mode, index=i)
            h = 1e3 * tf.z_m
            if top_mm is None:
                top_mm = h[0] + float(dsa.scenario["flight.top_height_mm"])
            xs, ys = 1e3 * tf.x_m, 1e3 * tf.y_m
            ls = styles[i % len(styles)]
            axes[1].plot(tf.t_s, h, color=colour, ls=ls, lw=1.0, label=label if i == 0 else None)
            axes[2].plot(xs, ys, color=colour, ls=ls, lw=1.0)
            axes[2].plot(xs[:1], ys[:1], "o", color=colour, ms=3)
            data[f"t_s_{key}_{i}"], data[f"height_mm_{key}_{i}"] = tf.t_s, h
            data[f"outcome_{key}_{i}"] = np.array(tf.outcome)
            data[f"x_mm_{key}_{i}"], data[f"y_mm_{key}_{i}"] = xs, ys
    if top_mm is not None:
        axes[1].axhline(top_mm, color="0.4", ls="--", lw=0.6)
    axes[1].set_xlabel("time after release (s)")
    axes[1].set_ylabel("CoM height (mm)")
    axes[1].set_title("F  height above the floor", loc="left", fontsize=10)
    axes[1].legend(fontsize=LEGEND_PT, loc="upper right")
    if px.size:
        from matplotlib.patches import Circle

        for cx, cy in zip(px, py):
            axes[2].add_patch(Circle((cx, cy), max(pd, 1.0) / 2.0, color="0.2"))
        lim = 1.6 * float(np.max(np.hypot(px, py)))
        axes[2].set_xlim(-lim, lim)
        axes[2].set_ylim(-lim, lim)
        axes[2].set_title("F  top view, poles", loc="left", fontsize=10)
    else:
        axes[2].set_title("F  top view (open air)", loc="left", fontsize=10)
    axes[2].set_aspect("equal", adjustable="box")
    axes[2].set_xlabel("x (mm)")
    axes[2].set_ylabel("y (mm)")
    data.update(success_rate=rates, wilson95=wil, paper_rate=paper, paper_wilson95=pwil,
                poles_x_mm=px, poles_y_mm=py)
    _suptitle(f, own, f"Fig. 7F–H — {dsa.n} paired flights per drive ({dsa.scenario['sim.name']})")
    return _finish(
        FigureResult(f, {"rates": axes[0], "height": axes[1], "top": axes[2]}, data, results),
        save, dpi,
    )


# --------------------------------------------------------------------------- all

#: Every figure: name → function(**options) → FigureResult.
FIGURES: dict[str, Callable[..., FigureResult]] = {
    "fig3ab": fig3ab,
    "fig3cd": fig3cd,
    "fig3f": fig3f,
    "fig4": fig4,
    "fig5ef": fig5ef,
    "fig5gh": fig5gh,
    "fig6cd": fig6cd,
    "fig6be": fig6be,
    "fig7": fig7,
    "drive_gain": drive_gain,
}

#: Figures whose base scenario ``write_all(scenario=...)`` sets (the others use their
#: packaged scenarios).
ON_BASE_SCENARIO = ("fig3ab", "fig3cd")

#: Coarse grids for ``--quick``.
QUICK: dict[str, dict[str, Any]] = {
    "fig3ab": {"mu": np.linspace(10.0, 250.0, 16), "r3": np.linspace(10.0, 150.0, 12)},
    "fig3cd": {"mu": np.linspace(10.0, 250.0, 13), "r3": np.linspace(10.0, 150.0, 13)},
    "fig3f": {"inertia_g_mm2": np.linspace(612.0, 854.0, 4)},
    "fig4": {"angles_deg": np.linspace(67.5, -22.5, 5)},
    "fig5ef": {},
    "fig5gh": {"ratios": [0.88, 1.0, 1.23]},
    "fig6cd": {},
    "fig6be": {"cuts": ("intact", "half"), "duration_s": 1.2},
    "fig7": {"n": 12, "trajectories": 2},
    "drive_gain": {"duties": np.geomspace(1e-3, 0.7, 6)},
}

#: Size (inches) of each figure in :func:`write_all`.
FIGSIZE: dict[str, tuple[float, float]] = {
    "fig3ab": (TWO_COLUMN_IN, 3.3),
    "fig3cd": (TWO_COLUMN_IN, 3.0),
    "fig3f": (4.6, 3.3),
    "fig4": (TWO_COLUMN_IN, 5.6),
    "fig5ef": (TWO_COLUMN_IN, 5.6),
    "fig5gh": (TWO_COLUMN_IN, 3.2),
    "fig6cd": (TWO_COLUMN_IN, 3.3),
    "fig6be": (TWO_COLUMN_IN, 3.3),
    "fig7": (TWO_COLUMN_IN, 3.0),
    "drive_gain": (4.6, 3.3),
}


def write_all(
    out_dir: str | os.PathLike[str],
    *,
    only: Sequence[str] | None = None,
    quick: bool = False,
    scenario: ScenarioLike = None,
    dpi: int = 150,
) -> list[str]:
    """Writes the figures (all, or those named in ``only``) as ``DIR/<name>.png`` and
    returns the paths. ``scenario`` is the base of the (μ, r3) figures 3A–D; Fig. 3F and
    Figs. 4–6 always use their packaged scenarios. Each is drawn on a
    ``matplotlib.figure.Figure`` of its own, outside pyplot (no backend needed, nothing
    left open)."""
    from matplotlib.figure import Figure

    names = list(FIGURES) if not only else list(only)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise KeyError(f"unknown figure(s) {unknown}; available: {', '.join(FIGURES)}")
    paths = []
    for n in names:
        opts = dict(QUICK[n]) if quick else {}
        if n in ON_BASE_SCENARIO:
            opts["scenario"] = scenario
        fig = Figure(figsize=FIGSIZE[n], layout="constrained")
        res = FIGURES[n](fig=fig, **opts)
        paths.append(res.save(os.path.join(os.fspath(out_dir), f"{n}.png"), dpi=dpi))
    return paths
