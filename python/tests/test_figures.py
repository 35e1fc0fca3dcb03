"""The figures module: draws on the caller's Figure/Axes, leaves the backend and open
figures alone, gives its data as arrays, saves only when asked (coarse grids here; the
full ones in `make demo`)."""

from __future__ import annotations

import os
import subprocess
import sys

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

import dsa_wing
from dsa_wing import figures

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    with open(path, "rb") as f:
        return f.read(8) == PNG


@pytest.fixture
def interactive_like_backend():
    """A non-Agg backend (matplotlib's template backend, which a library that forces Agg
    would replace), restored afterwards."""
    import matplotlib.pyplot as plt

    old = matplotlib.get_backend()
    plt.switch_backend("module://matplotlib.backends.backend_template")
    yield "module://matplotlib.backends.backend_template"
    plt.close("all")
    plt.switch_backend(old)


def test_backend_unchanged_and_no_figure_closed(interactive_like_backend, tmp_path):
    # Expected: after every figure function (drawing into new pyplot figures, and one
    # with save=), the backend is the one set before, the user's open figure is still
    # open, every returned figure is open, and nothing was written unless save= was given.
    import matplotlib.pyplot as plt

    mine = plt.figure()
    before = os.listdir(tmp_path)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        results = [
            figures.fig3ab(mu=[60, 150], r3=[30, 90]),
            figures.fig3cd(mu=[60, 125], r3=[30, 90]),
            figures.fig3f(inertia_g_mm2=[612, 854]),
            figures.fig4(angles_deg=[45, 0]),
            figures.fig5ef(duration_s=0.6),
            figures.fig5gh(ratios=[0.9, 1.1]),
            figures.fig6cd(cuts=[0, 0.25], save=tmp_path / "saved" / "fig6cd.png"),
        ]
    finally:
        os.chdir(cwd)
    assert matplotlib.get_backend() == interactive_like_backend
    open_nums = plt.get_fignums()
    assert mine.number in open_nums
    for r in results:
        assert r.fig.number in open_nums
        assert r.data and all(isinstance(v, np.ndarray) for v in r.data.values())
    assert sorted(os.listdir(tmp_path)) == sorted(before + ["saved"])
    assert _is_png(tmp_path / "saved" / "fig6cd.png")


def test_ax_and_fig_are_drawn_into():
    # Expected: fig3f(ax=ax) draws its lines into that Axes and returns its figure; a
    # two-panel figure draws into two given Axes; fig= adds the panels to that Figure
    # (or SubFigure) only.
    f = Figure()
    ax = f.add_subplot()
    r = figures.fig3f(ax=ax, inertia_g_mm2=[612, 700, 854])
    assert r.fig is f and r.axes["F"] is ax
    (x, y) = ax.lines[0].get_data()
    assert np.array_equal(x, r.data["inertia_g_mm2"])
    assert np.array_equal(y, r.data["frequency_hz"], equal_nan=True)

    f2 = Figure()
    a, b = f2.subplots(1, 2)
    r2 = figures.fig5gh(ax=(a, b), ratios=[0.9, 1.1])
    assert r2.axes == {"G": a, "H": b} and len(a.lines) == 4 and len(b.lines) == 4
    assert np.array_equal(a.lines[0].get_ydata(), r2.data["coupled_frequency_left"])

    f3 = Figure()
    left, right = f3.subfigures(1, 2)
    r3 = figures.fig3cd(fig=right, mu=[60, 125], r3=[30, 90])
    assert r3.fig is right and not left.axes and len(right.axes) == 4
    with pytest.raises(ValueError, match="2 panel"):
        figures.fig5gh(ax=a, ratios=[1.0])


def test_fig3ab_data_and_threshold_style():
    res = dsa_wing.sweep(np.linspace(40, 200, 5), np.linspace(20, 120, 4), duration_s=0.8)
    r = figures.fig3ab(result=res, fig=Figure())
    assert r.result is res
    assert np.array_equal(r.data["amplitude_deg"], res.amplitude_deg)
    mu_c, _ = dsa_wing.threshold_curve(r.data["threshold_r3"], res.scenario)
    assert np.array_equal(r.data["threshold_mu"], mu_c, equal_nan=True)
    # The threshold curve is white dashed (as the docstring says), in both panels.
    for p in ("A", "B"):
        (line,) = [ln for ln in r.axes[p].lines if ln.get_label().startswith("linear threshold")]
        assert matplotlib.colors.to_rgb(line.get_color()) == (1.0, 1.0, 1.0)
        assert line.get_linestyle() == "--"


def test_sizes_and_legends():
    # Expected: every default figure at most the paper's two-column width, 7.2 in, and
    # every legend text at least 8 pt (Fig. 4 with its time-series panel B).
    r = figures.fig4(angles_deg=[45, 0, -22.5])
    assert r.fig.get_figwidth() <= 7.2
    legends = [a.get_legend() for a in r.fig.axes if a.get_legend() is not None]
    assert len(legends) == 5
    assert min(t.get_fontsize() for lg in legends for t in lg.get_texts()) >= 8
    assert all(w <= 7.2 for w, _ in figures.FIGSIZE.values())


def test_fig5ef_panel_letters():
    # The paper: E = the coupled robot (Δs and φ), F = the uncoupled one.
    r = figures.fig5ef(duration_s=0.6, fig=Figure())
    assert list(r.axes) == ["E_angle", "E_stretch", "F_angle"]
    titles = [r.axes[k].get_title(loc="left") for k in r.axes]
    assert [t.split()[0] for t in titles] == ["E", "E", "F"]
    assert "uncoupled" in titles[2] and "coupled" in titles[0]
    assert r.data["coupled_stretch_mm"].shape == (r.data["t_s"].size, 2)


def test_fig6cd_distributions_match_the_study():
    # Expected: the per-cycle values of each run combine to the damage study's numbers
    # (cycles / Σ periods = frequency, mean amplitude = amplitude, to 1e-9 relative: the
    # same analysis as dsa_sim, ported), at least 4 cycles per box, and no "-0.0 %" label.
    r = figures.fig6cd(cuts=[0, 0.25], fig=Figure())
    st = r.result
    for i, c in enumerate(st.cut_fraction):
        for key in ("dsa", "sync"):
            fr = r.data[f"{key}_frequency_hz_cut{c:g}"]
            amp = r.data[f"{key}_amplitude_deg_cut{c:g}"]
            assert fr.size == amp.size >= 4
            f_mean = fr.size / np.sum(1.0 / fr)
            assert f_mean == pytest.approx(getattr(st, key).frequency_hz[i], rel=1e-9)
            assert amp.mean() == pytest.approx(getattr(st, key).amplitude_deg[i], rel=1e-9)
    texts = [t.get_text() for a in r.fig.axes for t in a.texts]
    assert texts and not any("-0.0" in t for t in texts)
    assert "0.0 %" in texts  # the intact wing: dSA and sync run at the same point
    # Boxes, not bars.
    assert not any(a.patches and type(a.patches[0]).__name__ == "Rectangle" for a in r.fig.axes)


def test_pct_label():
    assert figures._pct(-0.04) == "0.0 %" and figures._pct(0.0) == "0.0 %"
    assert figures._pct(11.63) == "+11.6 %" and figures._pct(-9.04) == "-9.0 %"


def test_missing_matplotlib_names_the_extra():
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "import dsa_wing\n"
        "try:\n"
        "    import dsa_wing.figures\n"
        "except ImportError as e:\n"
        "    print(e)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert 'pip install "dsa_wing[figures]"' in p.stdout


def test_module_entry_point(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "dsa_wing.figures", "--out", str(tmp_path), "--quick",
         "--only", "fig3ab"],
        capture_output=True, text=True, check=True,
    )
    assert "fig3ab.png" in p.stdout
    assert _is_png(tmp_path / "fig3ab.png")


def test_entry_point_comma_separated_only(tmp_path):
    # Expected: `--only a,b c` writes exactly those figures; an unknown name is a usage
    # error (exit 2, argparse) naming it.
    p = subprocess.run(
        [sys.executable, "-m", "dsa_wing.figures", "--out", str(tmp_path), "--quick",
         "--only", "fig4,fig6cd", "fig5gh"],
        capture_output=True, text=True, check=True,
    )
    assert sorted(x.name for x in tmp_path.iterdir()) == ["fig4.png", "fig5gh.png", "fig6cd.png"]
    assert all(_is_png(x) for x in tmp_path.iterdir())
    assert (tmp_path / "fig4.png").stat().st_size > 10_000
    assert "3 figure(s)" in p.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "dsa_wing.figures", "--out", str(tmp_path), "--only", "fig9"],
        capture_output=True, text=True,
    )
    assert bad.returncode == 2 and "fig9" in bad.stderr


def test_resonance():
    # The packaged nominal scenario's lumped wing: √(k/I)/2π with 600 + 541 g·mm².
    assert figures.resonance_hz() == np.sqrt(12.9e-3 / 1141e-9) / (2 * np.pi)
    # The default robot's blade-element wing has no such I from the keys: refused by name.
    with pytest.raises(dsa_wing.ParameterError, match="wing.model"):
        figures.resonance_hz(None)


def test_drive_gain_curve():
    # Expected (docs/physics.md §13's table, measured with both plants at ω = 0): the
    # uncompensated drive's gain rises with the duty, is lower for a larger L at every
    # duty, and reads 0.303 at d = 0.001 with L = 10 µH and 0.177 at d = 0.01 with 200 µH
    # (±2 %: the figure's runs start from zero current like the table's, and the frozen
    # wing moves < 1e-4 rad/s); the two plants agree within 1e-3. Drawn into the given Axes.
    f = Figure()
    ax = f.add_subplot()
    r = figures.drive_gain(ax=ax, duties=[0.001, 0.01, 0.1], inductances_uh=[10, 200])
    assert r.fig is f and r.axes["gain"] is ax
    g, w = r.data["gain_averaged"], r.data["gain_switching"]
    assert g.shape == (2, 3)
    assert np.all(np.diff(g, axis=1) > 0) and np.all(g[1] < g[0])
    assert g[0, 0] == pytest.approx(0.303, rel=0.02)
    assert g[1, 1] == pytest.approx(0.177, rel=0.02)
    assert np.allclose(g, w, rtol=1e-3)
