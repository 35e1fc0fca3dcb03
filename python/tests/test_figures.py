"""The figures module writes PNGs (coarse grids here; the full ones in `make demo`)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

import dsa_wing
from dsa_wing import figures

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    with open(path, "rb") as f:
        return f.read(8) == PNG


def test_fig3ab_from_a_given_sweep(tmp_path):
    res = dsa_wing.sweep(np.linspace(40, 200, 5), np.linspace(20, 120, 4), duration_s=0.8)
    out = figures.fig3ab(tmp_path / "a" / "fig3ab.png", result=res)
    assert _is_png(out)


def test_line_sweeps_and_beam(tmp_path):
    assert _is_png(figures.fig3cd(tmp_path / "cd.png", mu=[60, 125, 200], r3=[30, 60, 120]))
    assert _is_png(figures.fig3f(tmp_path / "f.png", inertia_g_mm2=[612, 854]))
    assert figures.scenario_path("fig3f_inertia_beam").endswith("scenarios/fig3f_inertia_beam.toml")
    assert figures.resonance_hz() == np.sqrt(12.9e-3 / 1141e-9) / (2 * np.pi)


def test_module_entry_point(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "dsa_wing.figures", "--out", str(tmp_path), "--quick",
         "--only", "fig3ab"],
        capture_output=True, text=True, check=True,
    )
    assert "fig3ab.png" in p.stdout
    assert _is_png(tmp_path / "fig3ab.png")


# Figs. 4–6 on their repository scenarios with few points. Expected: a PNG file (the
# signature) that is not empty; the numbers themselves are checked in test_studies.py.


def test_fig4_collisions(tmp_path):
    out = figures.fig4(tmp_path / "fig4.png", angles_deg=[45, 0, -22.5])
    assert _is_png(out) and (tmp_path / "fig4.png").stat().st_size > 10_000
    # Without the time-series panel B.
    assert _is_png(figures.fig4(tmp_path / "fig4_ce.png", angles_deg=[0], trace_angle_deg=None))


def test_fig5_pair_and_inertia_ratio(tmp_path):
    assert _is_png(figures.fig5ef(tmp_path / "fig5ef.png", duration_s=0.8))
    assert _is_png(figures.fig5gh(tmp_path / "fig5gh.png", ratios=[0.9, 1.2]))


def test_fig6_damage(tmp_path):
    out = figures.fig6cd(tmp_path / "fig6cd.png", cuts=[0, 0.25])
    assert _is_png(out) and (tmp_path / "fig6cd.png").stat().st_size > 10_000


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
    assert "3 figure(s)" in p.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "dsa_wing.figures", "--out", str(tmp_path), "--only", "fig9"],
        capture_output=True, text=True,
    )
    assert bad.returncode == 2 and "fig9" in bad.stderr
