"""The paper's simulation figures, regenerated from the simulator as PNG (matplotlib).

Each function runs what its figure needs through :mod:`dsa_wing` (sweeps in parallel,
the linear stability analysis for threshold curves and eigenvalues) and writes one PNG.

- :func:`fig3ab` — Fig. 3A,B: (μ, r3) heatmaps of steady half amplitude and frequency,
  the linear Hopf threshold μ_c(r3), the nominal point (star) and the eigenvalues of the
  linearised loop there (inset).
- :func:`fig3cd` — Fig. 3C,D: μ sweep at r3 = 60 s⁻¹ and r3 sweep at μ = 125.
- :func:`fig3f` — Fig. 3F: inertial beam instead of the wing
  (``scenarios/fig3f_inertia_beam.toml``), total inertia 612–854 g·mm²: emergent
  frequency against the mechanical resonance.

``python -m dsa_wing.figures --out DIR`` writes all of them (``--only fig3ab`` for one,
``--quick`` for coarse grids). The collision (Fig. 4), coupling (Fig. 5) and damage
(Fig. 6) figures need scenarios the simulator does not have yet.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from typing import Any

import numpy as np

from .. import _api
from .._api import ScenarioLike, SweepResult

#: Paper values of the nominal operating point.
NOMINAL_MU = 125.0
NOMINAL_R3 = 60.0


def _pyplot() -> Any:
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _out(path: str | os.PathLike[str]) -> str:
    p = os.fspath(path)
    d = os.path.dirname(p)
    if d:
        os.makedirs(d, exist_ok=True)
    return p


def resonance_hz(scenario: ScenarioLike = None, **sections: Mapping[str, Any]) -> float:
    """Undamped mechanical resonance ``sqrt(k/I)/2π`` of a scenario, with
    ``I = wing.inertia_g_mm2 + motor.inertia_g_mm2`` and ``k = wing.stiffness``."""
    sc = _api.scenario(scenario, **sections)
    inertia = (float(sc["wing.inertia_g_mm2"]) + float(sc["motor.inertia_g_mm2"])) * 1e-9
    stiffness = float(sc["wing.stiffness_n_mm_per_rad"]) * 1e-3
    return math.sqrt(stiffness / inertia) / (2.0 * math.pi)


def fig3ab(
    out: str | os.PathLike[str] = "fig3ab.png",
    *,
    mu: Sequence[float] | np.ndarray | None = None,
    r3: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    result: SweepResult | None = None,
    executor: Executor | None = None,
    dpi: int = 150,
) -> str:
    """Fig. 3A,B: half amplitude (A) and frequency (B) over the (μ, r3) grid.

    Points that do not oscillate are left blank. The white dashed curve is the linear
    Hopf threshold μ_c(r3) (the rest state is unstable to its right); the star is the
    nominal point of the scenario (μ = 125, r3 = 60 s⁻¹ by default); the inset of B shows
    the eigenvalues of the linearised loop there. Pass ``result`` to plot an existing
    sweep. Returns the path written.

    The linear threshold assumes the drive torque is linear in the duty near rest (the
    ideal PWM average); with the default exact RL period average (``sim.averaged_model =
    "rl"``) a small duty barely raises the winding current within its on-time, so the
    observed onset lies to the right of the curve. ``scenario=dsa_wing.scenario(sim=
    {"averaged_model": "ideal"})`` shows the onset on the curve.
    """
    plt = _pyplot()
    sc = _api.scenario(scenario)
    if result is None:
        mu_a = np.linspace(5.0, 250.0, 50) if mu is None else np.asarray(mu, float)
        r3_a = np.linspace(5.0, 150.0, 30) if r3 is None else np.asarray(r3, float)
        result = _api.sweep(mu_a, r3_a, sc, executor=executor)
    res = result
    r3_fine = np.linspace(res.r3.min(), res.r3.max(), 400)
    mu_c, _ = _api.threshold_curve(r3_fine, res.scenario)
    star = (float(res.scenario["dsa.mu"]), float(res.scenario["dsa.r3_per_s"]))
    eig = _api.eigenvalues(res.scenario)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    panels = (
        ("A", "half amplitude (°, zero to peak)", res.amplitude_deg, "viridis"),
        ("B", "frequency (Hz)", res.frequency_hz, "magma"),
    )
    for ax, (letter, label, z, cmap) in zip(axes, panels):
        zm = np.ma.masked_where(~res.oscillating | ~np.isfinite(z), z)
        mesh = ax.pcolormesh(res.mu, res.r3, zm, shading="nearest", cmap=cmap)
        fig.colorbar(mesh, ax=ax, label=label)
        ok = np.isfinite(mu_c)
        ax.plot(mu_c[ok], r3_fine[ok], "--", color="0.15", lw=1.5, label="linear threshold μ_c(r3)")
        ax.plot(*star, marker="*", ms=16, color="red", mec="white", ls="none", label="nominal")
        ax.set_xlim(res.mu.min(), res.mu.max())
        ax.set_ylim(res.r3.min(), res.r3.max())
        ax.set_xlabel("μ (dSA gain)")
        ax.set_ylabel("r3 (1/s)")
        ax.set_title(f"{letter}  steady {label.split(' (')[0]}", loc="left")
    axes[0].legend(loc="upper left", fontsize=8, framealpha=0.8)
    ins = axes[1].inset_axes([0.09, 0.52, 0.3, 0.34])
    ins.axhline(0, color="0.7", lw=0.5)
    ins.axvline(0, color="0.7", lw=0.5)
    ins.plot(eig.real, eig.imag, "x", color="C0", ms=5)
    ins.set_title("eigenvalues at ★ (Re, Im in 1/s)", fontsize=7)
    ins.tick_params(labelsize=6)
    fig.suptitle(
        "Fig. 3A,B — emergent wingbeat over (μ, r3), "
        f"{res.scenario['sim.fidelity']} plant, {res.scenario['sim.duration_s']:g} s runs"
    )
    path = _out(out)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def fig3cd(
    out: str | os.PathLike[str] = "fig3cd.png",
    *,
    mu: Sequence[float] | np.ndarray | None = None,
    r3: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    dpi: int = 150,
) -> str:
    """Fig. 3C,D: frequency and amplitude against μ at the scenario's r3 (C) and
    against r3 at the scenario's μ (D), with the mechanical resonance (dashed)."""
    plt = _pyplot()
    sc = _api.scenario(scenario)
    mu0, r30 = float(sc["dsa.mu"]), float(sc["dsa.r3_per_s"])
    mu_a = np.linspace(5.0, 250.0, 50) if mu is None else np.asarray(mu, float)
    r3_a = np.linspace(5.0, 150.0, 50) if r3 is None else np.asarray(r3, float)
    c = _api.sweep(mu_a, [r30], sc)
    d = _api.sweep([mu0], r3_a, sc)
    f_res = resonance_hz(sc)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.0), constrained_layout=True)
    rows = (
        (axes[0], c.mu, c.frequency_hz[0], c.amplitude_deg[0], c.oscillating[0], "μ", f"C  r3 = {r30:g} 1/s"),
        (axes[1], d.r3, d.frequency_hz[:, 0], d.amplitude_deg[:, 0], d.oscillating[:, 0], "r3 (1/s)", f"D  μ = {mu0:g}"),
    )
    for ax, x, f, a, osc, xlabel, title in rows:
        amp = np.where(osc, a, np.nan)
        ax.plot(x, f, "o-", color="C0", ms=3, label="frequency")
        ax.axhline(f_res, color="C0", ls="--", lw=1, label=f"resonance √(k/I)/2π = {f_res:.1f} Hz")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("frequency (Hz)", color="C0")
        ax2 = ax.twinx()
        ax2.plot(x, amp, "s-", color="C3", ms=3, label="half amplitude")
        ax2.set_ylabel("half amplitude (°)", color="C3")
        ax.set_title(title, loc="left")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, loc="lower right", fontsize=8)
    fig.suptitle("Fig. 3C,D — line sweeps through the nominal point")
    path = _out(out)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def scenario_path(name: str) -> str:
    """Path of the repository scenario ``scenarios/<name>.toml``: looked up in
    ``$DSA_WING_SCENARIOS``, then in the checkout this package was built from (an
    editable ``maturin develop`` install), then under the working directory."""
    candidates = []
    env = os.environ.get("DSA_WING_SCENARIOS")
    if env:
        candidates.append(os.path.join(env, f"{name}.toml"))
    here = os.path.dirname(os.path.abspath(__file__))
    for _ in range(6):
        here = os.path.dirname(here)
        candidates.append(os.path.join(here, "scenarios", f"{name}.toml"))
    candidates.append(os.path.join(os.getcwd(), "scenarios", f"{name}.toml"))
    for c in candidates:
        if os.path.isfile(c):
            return c
    raise FileNotFoundError(
        f"scenario {name!r} not found (looked in $DSA_WING_SCENARIOS, the source checkout "
        f"and ./scenarios); pass scenario= explicitly"
    )


def fig3f(
    out: str | os.PathLike[str] = "fig3f.png",
    *,
    inertia_g_mm2: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    dpi: int = 150,
) -> str:
    """Fig. 3F: an inertial beam in place of the wing, **total** shaft inertia (motor +
    beam) from 612 to 854 g·mm² by default — the reading under which the paper's
    "23 → 20.5 Hz" resonances fit k (docs/physics.md §8). The scenario defaults to the
    repository's ``scenarios/fig3f_inertia_beam.toml`` (the beam's damping and start
    are chosen there); each point sets ``wing.inertia_g_mm2 = total − motor.inertia_g_mm2``.
    Plots the emergent frequency with the resonance ``sqrt(k/I)/2π`` (dashed) and the half
    amplitude. The runs go through a thread pool (each releases the GIL)."""
    plt = _pyplot()
    totals = np.linspace(612.0, 854.0, 9) if inertia_g_mm2 is None else np.asarray(inertia_g_mm2, float)
    base = _api.scenario(scenario_path("fig3f_inertia_beam") if scenario is None else scenario)
    motor = float(base["motor.inertia_g_mm2"])
    if np.any(totals <= motor):
        raise ValueError(f"inertia_g_mm2: the total inertia must exceed the motor's {motor:g} g·mm²")

    def one(total: float) -> tuple[float, float, float, bool]:
        wing = {"inertia_g_mm2": float(total) - motor}
        s = _api.simulate(base, record=False, wing=wing).summary()
        f = s["frequency_hz"]
        return (
            float("nan") if f is None else float(f),
            float(s["amplitude_deg"]),
            resonance_hz(base, wing=wing),
            bool(s["oscillating"]),
        )

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        rows = list(ex.map(one, totals))
    f, a, fr, osc = (np.array(x) for x in zip(*rows))
    stop = float(base["wing.stop_deg"])
    amp = np.where(osc, a, np.nan)
    fig, ax = plt.subplots(figsize=(6.2, 4.2), constrained_layout=True)
    ax.plot(totals, f, "o-", color="C0", label="emergent frequency")
    ax.plot(totals, fr, "--", color="C0", label="resonance √(k/I)/2π")
    ax.set_xlabel("total shaft inertia I (g·mm², motor + beam)")
    ax.set_ylabel("frequency (Hz)", color="C0")
    ax2 = ax.twinx()
    ax2.plot(totals, amp, "s-", color="C3", label="half amplitude")
    if np.nanmax(amp, initial=0.0) >= stop:
        ax2.axhline(stop, color="C3", ls=":", lw=1, label=f"stroke stop {stop:g}°")
    ax2.set_ylabel("half amplitude (°)", color="C3")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper center")
    ax.set_title("Fig. 3F — inertial beam in place of the wing", loc="left", fontsize=10)
    path = _out(out)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


#: Every figure: name → function(out=..., **options).
FIGURES: dict[str, Callable[..., str]] = {
    "fig3ab": fig3ab,
    "fig3cd": fig3cd,
    "fig3f": fig3f,
}

#: Coarse grids for ``--quick``.
QUICK: dict[str, dict[str, Any]] = {
    "fig3ab": {"mu": np.linspace(10.0, 250.0, 16), "r3": np.linspace(10.0, 150.0, 12)},
    "fig3cd": {"mu": np.linspace(10.0, 250.0, 13), "r3": np.linspace(10.0, 150.0, 13)},
    "fig3f": {"inertia_g_mm2": np.linspace(612.0, 854.0, 4)},
}


def write_all(
    out_dir: str | os.PathLike[str],
    *,
    only: Sequence[str] | None = None,
    quick: bool = False,
    scenario: ScenarioLike = None,
) -> list[str]:
    """Writes the figures (all, or those named in ``only``) as ``DIR/<name>.png``.
    ``scenario`` is the base of the (μ, r3) figures 3A–D; Fig. 3F always uses its beam
    scenario."""
    names = list(FIGURES) if not only else list(only)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise KeyError(f"unknown figure(s) {unknown}; available: {', '.join(FIGURES)}")
    paths = []
    for n in names:
        opts = dict(QUICK[n]) if quick else {}
        if n != "fig3f":
            opts["scenario"] = scenario
        paths.append(FIGURES[n](os.path.join(os.fspath(out_dir), f"{n}.png"), **opts))
    return paths
