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

- :func:`fig4` — Fig. 4B–E: a rigid obstacle at φ* (``scenarios/fig4_collision_neutral.toml``),
  dSA against the synchronous drive at the free dSA frequency: force and wing angle
  against time at φ* = 0 (B), mean collision force (C), half amplitude (D) and frequency
  (E) against φ*.
- :func:`fig5ef` — Fig. 5E,F: two wings through the Sync → Async switch
  (``scenarios/fig5_coupled_wings.toml``), coupled by the crossed strings and not: wing
  angles (E) and string stretches Δs (F) against time.
- :func:`fig5gh` — Fig. 5G,H: frequency (G) and half amplitude (H) of both wings against
  the inertia ratio I1/I2 (``scenarios/fig5gh_inertia_ratio.toml``), coupled and not.
- :func:`fig6cd` — Fig. 6C,D: frequency (C) and half amplitude (D) of the intact, quarter-
  and half-cut wing (``scenarios/fig6_damage_intact.toml``), dSA against the synchronous
  drive that is not retuned.

``python -m dsa_wing.figures --out DIR`` writes all of them (``--only fig3ab fig4`` for
some, ``--quick`` for coarse grids).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from typing import Any

import numpy as np

from .. import _api, _studies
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


def _twin_legend(ax: Any, ax2: Any, **kw: Any) -> None:
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, **kw)


#: Obstacle angles φ* (°) of Fig. 4C–E by default: the paper's five and the midpoints.
FIG4_ANGLES = np.linspace(67.5, -22.5, 9)

#: Line styles of the two drives (dSA, synchronous) in Figs. 4 and 6.
_DRIVES = (("dsa", "dSA (async)", "C0", "o"), ("sync", "synchronous", "C3", "s"))


def fig4(
    out: str | os.PathLike[str] = "fig4.png",
    *,
    angles_deg: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    trace_angle_deg: float | None = 0.0,
    dpi: int = 150,
) -> str:
    """Fig. 4B–E: one wing against a rigid obstacle at φ* (it blocks φ > φ*), put in
    place at ``obstacle.t_on_s`` after free flapping; dSA against the synchronous drive
    ``A sin(2π f t)`` at the unobstructed dSA frequency (:func:`dsa_wing.collision_sweep`).

    B: filtered sensor force and wing angle against time at φ* = ``trace_angle_deg`` for
    both drives, around the moment the obstacle goes in (``None`` leaves B out). C–E:
    mean collision force, half amplitude and frequency over the analysis window against
    φ* (stopped wings drawn hollow at 0 amplitude, no frequency). The scenario defaults to
    the repository's ``scenarios/fig4_collision_neutral.toml``."""
    plt = _pyplot()
    angles = FIG4_ANGLES if angles_deg is None else np.asarray(angles_deg, float)
    base = _api.scenario(scenario_path("fig4_collision_neutral") if scenario is None else scenario)
    sw = _studies.collision_sweep(angles, base)
    if trace_angle_deg is None:
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.9), constrained_layout=True)
    else:
        fig = plt.figure(figsize=(16, 4.4), constrained_layout=True)
        gs = fig.add_gridspec(2, 4)
        ax_f = fig.add_subplot(gs[0, 0])
        ax_p = fig.add_subplot(gs[1, 0], sharex=ax_f)
        axes = [fig.add_subplot(gs[:, k]) for k in (1, 2, 3)]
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
            ax_f.plot(t[sel], run.load["force_n"][sel], color=color, lw=0.9, label=label)
            ax_p.plot(t[sel], np.degrees(run.phi[sel]), color=color, lw=0.9, label=label)
        for ax in (ax_f, ax_p):
            ax.axvline(t_on, color="0.5", lw=0.8, ls="--")
        ax_p.axhline(float(trace_angle_deg), color="0.3", lw=0.6, label=f"φ* = {trace_angle_deg:g}°")
        ax_f.set_ylabel("force (N)")
        ax_p.set_ylabel("wing angle φ (°)")
        ax_p.set_xlabel("time (s)")
        ax_f.tick_params(labelbottom=False)
        ax_f.set_title(f"B  φ* = {trace_angle_deg:g}°, obstacle in at {t_on:g} s (dashed)",
                       loc="left", fontsize=10)
        ax_f.legend(fontsize=7, loc="upper left")
        ax_p.legend(fontsize=7, loc="lower left", ncol=3)
    panels = (
        ("C", "mean collision force (N)", "mean_force_n"),
        ("D", "half amplitude (°)", "amplitude_deg"),
        ("E", "frequency (Hz)", "frequency_hz"),
    )
    for ax, (letter, label, attr) in zip(axes, panels):
        for key, name, color, marker in _DRIVES:
            s = getattr(sw, key)
            y = getattr(s, attr)
            ax.plot(sw.angles_deg, y, marker=marker, color=color, ms=4, label=name)
            if s.stopped.any() and attr == "amplitude_deg":
                ax.plot(sw.angles_deg[s.stopped], y[s.stopped], marker, color=color, mfc="white",
                        ms=7, ls="none", label=f"{name}: stopped")
        if attr == "frequency_hz":
            ax.axhline(sw.free_frequency_hz, color="0.5", ls="--", lw=0.8,
                       label=f"free dSA {sw.free_frequency_hz:.2f} Hz")
        ax.invert_xaxis()
        ax.set_xlabel("obstacle angle φ* (°)")
        ax.set_ylabel(label)
        ax.set_title(f"{letter}  {label.split(' (')[0]}", loc="left", fontsize=10)
        ax.legend(fontsize=7)
    fig.suptitle("Fig. 4 — collisions with a rigid obstacle at φ*: dSA against the synchronous drive")
    path = _out(out)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def fig5ef(
    out: str | os.PathLike[str] = "fig5ef.png",
    *,
    scenario: ScenarioLike = None,
    duration_s: float | None = None,
    dpi: int = 150,
) -> str:
    """Fig. 5E,F: two full wings (own motor, bridge, ADC and controller each) started by
    the synchronous drive with the right wing ahead in phase, switched to dSA at
    ``sim.switch_time_s`` (:func:`dsa_wing.simulate_pair`). E: both wings' angles with the
    crossed strings (top) and without (middle); F: the string stretches Δs₁, Δs₂ of the
    coupled pair (the uncoupled pair has no strings). The phase φ₂ − φ₁ before the switch
    and over the analysis window is in the titles. The scenario defaults to the
    repository's ``scenarios/fig5_coupled_wings.toml``."""
    plt = _pyplot()
    base = _api.scenario(scenario_path("fig5_coupled_wings") if scenario is None else scenario)
    runs = {
        strings: _studies.simulate_pair(base, duration_s=duration_s, coupling={"strings": strings})
        for strings in ("crossed", "none")
    }
    t_sw = float(base["sim.switch_time_s"]) if base["sim.switch_mode"] != "none" else None
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.4), sharex=True, constrained_layout=True)
    for ax, (strings, letter, what) in zip(
        axes[:2], (("crossed", "E", "coupled (crossed strings)"), ("none", "E", "uncoupled"))
    ):
        r = runs[strings]
        s = r.summary()
        ax.plot(r.t, np.degrees(r.phi_left), color="C0", lw=0.8, label="φ₁ (left)")
        ax.plot(r.t, np.degrees(r.phi_right), color="C1", lw=0.8, label="φ₂ (right)")
        ax.set_ylabel("wing angle (°)")
        before = s["phase_difference_before_switch_deg"]
        after = s["phase_difference_deg"]
        ph = "" if before is None else f"φ₂ − φ₁ {before:.0f}° before the switch → "
        ph += "" if after is None else f"{after:.1f}° at the end"
        ax.set_title(f"{letter}  {what}: {ph}", loc="left", fontsize=10)
        ax.legend(fontsize=7, loc="upper right", ncol=2)
    r = runs["crossed"]
    axes[2].plot(r.t, 1e3 * r.stretch_m[:, 0], color="C2", lw=0.8, label="Δs₁")
    axes[2].plot(r.t, 1e3 * r.stretch_m[:, 1], color="C4", lw=0.8, label="Δs₂")
    axes[2].axhline(0.0, color="0.4", lw=0.6)
    axes[2].set_ylabel("string stretch Δs (mm; < 0 slack)")
    axes[2].set_xlabel("time (s)")
    axes[2].set_title(f"F  coupled: string stretches (max over the window "
                      f"{r.summary()['max_stretch_mm']:.2f} mm)", loc="left", fontsize=10)
    axes[2].legend(fontsize=7, loc="upper right")
    for ax in axes:
        if t_sw is not None:
            ax.axvline(t_sw, color="0.3", ls="--", lw=0.8)
    if t_sw is not None:
        axes[0].annotate("Sync → Async", (t_sw, 1.0), xycoords=("data", "axes fraction"),
                         xytext=(4, -12), textcoords="offset points", fontsize=8)
    fig.suptitle("Fig. 5E,F — two wings with their own controllers, with and without the strings")
    path = _out(out)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


#: Inertia ratios I1/I2 of Fig. 5G,H by default (the paper's 0.88 → 1.23).
FIG5GH_RATIOS = np.round(np.linspace(0.88, 1.23, 8), 2)


def fig5gh(
    out: str | os.PathLike[str] = "fig5gh.png",
    *,
    ratios: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    dpi: int = 150,
) -> str:
    """Fig. 5G,H: frequency (G) and half amplitude (H) of both wings against the inertia
    ratio I1/I2 (:func:`dsa_wing.inertia_ratio_sweep`), coupled (solid) and uncoupled
    (dashed). The scenario defaults to the repository's
    ``scenarios/fig5gh_inertia_ratio.toml`` (inertial beams, I2 = 695 g·mm²)."""
    plt = _pyplot()
    rs = FIG5GH_RATIOS if ratios is None else np.asarray(ratios, float)
    base = _api.scenario(scenario_path("fig5gh_inertia_ratio") if scenario is None else scenario)
    sw = _studies.inertia_ratio_sweep(rs, base)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for ax, (letter, label, attr) in zip(
        axes, (("G", "frequency (Hz)", "frequency"), ("H", "half amplitude (°)", "amplitude"))
    ):
        unit = "hz" if attr == "frequency" else "deg"
        for tag, ls, mfc in (("coupled", "-", None), ("uncoupled", "--", "white")):
            s = getattr(sw, tag)
            for side, color, marker, name in (("left", "C0", "o", "wing 1 (I1)"),
                                              ("right", "C1", "s", "wing 2 (I2)")):
                ax.plot(sw.inertia_ratio, getattr(s, f"{attr}_{side}_{unit}"), ls=ls,
                        marker=marker, color=color, mfc=mfc or color, ms=4,
                        label=f"{name}, {tag}")
        ax.set_xlabel("inertia ratio I1/I2")
        ax.set_ylabel(label)
        ax.set_title(f"{letter}  {label.split(' (')[0]}", loc="left", fontsize=10)
        ax.legend(fontsize=7)
    i2 = float(sw.i2_g_mm2[0]) if sw.i2_g_mm2.size else float("nan")
    fig.suptitle(f"Fig. 5G,H — unequal wings (I2 = {i2:.0f} g·mm²), coupled by the strings and not")
    path = _out(out)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


#: Cuts of Fig. 6C,D by default: intact, quarter, half.
FIG6_CUTS = (0.0, 0.25, 0.5)


def fig6cd(
    out: str | os.PathLike[str] = "fig6cd.png",
    *,
    cuts: Sequence[float] | np.ndarray | None = None,
    scenario: ScenarioLike = None,
    dpi: int = 150,
) -> str:
    """Fig. 6C,D: frequency (C) and half amplitude (D) of a cut wing
    (:func:`dsa_wing.damage_sweep`): dSA at unchanged μ, r3 against the synchronous drive
    kept at the intact wing's dSA frequency and stroke; the mechanical resonance √(k/I)/2π
    (C) and the stroke stop (D) for reference, the dSA frequency rise and amplitude change
    on the bars. The scenario defaults to the repository's
    ``scenarios/fig6_damage_intact.toml``."""
    plt = _pyplot()
    cs = np.asarray(FIG6_CUTS if cuts is None else cuts, float)
    base = _api.scenario(scenario_path("fig6_damage_intact") if scenario is None else scenario)
    st = _studies.damage_sweep(cs, base)
    names = {0.0: "intact", 0.25: "quarter", 0.5: "half"}
    labels = [names.get(float(c), f"cut {c:g}") for c in st.cut_fraction]
    x = np.arange(st.cut_fraction.size)
    w = 0.38
    stop = float(base["wing.stop_deg"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for ax, (letter, label, attr, note) in zip(
        axes,
        (("C", "frequency (Hz)", "frequency_hz", st.frequency_rise_pct),
         ("D", "half amplitude (°)", "amplitude_deg", st.amplitude_change_pct)),
    ):
        for k, (key, name, color, _) in enumerate(_DRIVES):
            s = getattr(st, key)
            bars = ax.bar(x + (k - 0.5) * w, getattr(s, attr), w, color=color, label=name)
            if key == "dsa":
                for b, pct in zip(bars, note):
                    if np.isfinite(pct):
                        ax.annotate(f"{pct:+.1f} %", (b.get_x() + b.get_width() / 2, b.get_height()),
                                    xytext=(0, 2), textcoords="offset points", ha="center",
                                    fontsize=7)
        if attr == "frequency_hz":
            ax.hlines(st.resonance_hz, x - 0.4, x + 0.4, colors="k", lw=1.5,
                      label="resonance √(k/I)/2π")
        else:
            ax.axhline(stop, color="0.3", ls=":", lw=1, label=f"stroke stop {stop:g}°")
        ax.set_xticks(x, [f"{n}\n(c = {c:g})" for n, c in zip(labels, st.cut_fraction)])
        ax.set_ylabel(label)
        ax.set_title(f"{letter}  {label.split(' (')[0]} (dSA change vs synchronous on the bars)",
                     loc="left", fontsize=10)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Fig. 6C,D — wing damage; synchronous drive {st.sync_amplitude:.4f} sin at "
                 f"{st.intact_frequency_hz:.2f} Hz (the intact dSA wing's)")
    path = _out(out)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


#: Every figure: name → function(out=..., **options).
FIGURES: dict[str, Callable[..., str]] = {
    "fig3ab": fig3ab,
    "fig3cd": fig3cd,
    "fig3f": fig3f,
    "fig4": fig4,
    "fig5ef": fig5ef,
    "fig5gh": fig5gh,
    "fig6cd": fig6cd,
}

#: Figures whose base scenario ``write_all(scenario=...)`` sets (the others use their
#: repository scenarios).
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
}


def write_all(
    out_dir: str | os.PathLike[str],
    *,
    only: Sequence[str] | None = None,
    quick: bool = False,
    scenario: ScenarioLike = None,
) -> list[str]:
    """Writes the figures (all, or those named in ``only``) as ``DIR/<name>.png``.
    ``scenario`` is the base of the (μ, r3) figures 3A–D; Fig. 3F and Figs. 4–6 always use
    their repository scenarios."""
    names = list(FIGURES) if not only else list(only)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise KeyError(f"unknown figure(s) {unknown}; available: {', '.join(FIGURES)}")
    paths = []
    for n in names:
        opts = dict(QUICK[n]) if quick else {}
        if n in ON_BASE_SCENARIO:
            opts["scenario"] = scenario
        paths.append(FIGURES[n](os.path.join(os.fspath(out_dir), f"{n}.png"), **opts))
    return paths
